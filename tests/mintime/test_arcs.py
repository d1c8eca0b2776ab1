"""The phase-plane solver's arc driver (:mod:`tens_ocp.mintime.arcs`) against
``scipy.integrate.solve_ivp``, which it replaces for the switching curves: the same solver
class, so the same steps; the same event rules, so the same roots; the same DOP853
polynomials, so the same dense output (compared to 1e-14, i.e. round-off of the order of
evaluation)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import DOP853, solve_ivp

from tens_ocp.mintime.arcs import integrate_arc


def rhs(t, y):
    return [np.cos(3.0 * t) - 0.5 * y[0]]


def _event(value: float, direction: float):
    def event(t, y):
        return y[0] - value

    event.terminal, event.direction = True, direction
    return event


@pytest.mark.parametrize("t0, t1, y0, events", [
    (0.0, 5.0, [0.0], [_event(0.5, 1.0), _event(-10.0, -1.0)]),   # the first event fires
    (0.0, 5.0, [0.0], [_event(-10.0, -1.0), _event(0.5, 0.0)]),   # the second, either direction
    (5.0, 0.0, [0.2], [_event(0.45, 1.0)]),                       # integrating backwards
    (0.0, 2.0, [0.0], [_event(9.0, 1.0)]),                        # none: the interval's end
])
def test_same_steps_roots_and_dense_output_as_solve_ivp(t0, t1, y0, events):
    ref = solve_ivp(rhs, (t0, t1), y0, method=DOP853, rtol=1e-10, atol=1e-12, dense_output=True, events=events)
    arc = integrate_arc(DOP853(rhs, t0, y0, t1, rtol=1e-10, atol=1e-12), events)
    assert arc.status == ref.status
    assert arc.t_end == ref.t[-1]
    assert arc.fired == tuple(te.size > 0 for te in ref.t_events)
    assert arc.steps == ref.t.size - 1
    ts = np.linspace(t0, arc.t_end, 97)
    np.testing.assert_allclose(arc.dense(ts)[0], ref.sol(ts)[0], rtol=0, atol=1e-14)
    for t in ts[::8]:  # the scalar path (floats) agrees with the vectorized one
        assert arc.dense(t)[0] == pytest.approx(ref.sol(t)[0], abs=1e-14)


def test_zero_length_interval():
    """A curve started at its bound: no step, the start value everywhere (scipy's solver
    reports one zero-length step with a constant dense output)."""
    arc = integrate_arc(DOP853(rhs, 1.0, [0.3], 1.0, rtol=1e-10, atol=1e-12), [_event(9.0, 1.0)])
    assert arc.status == 0 and arc.t_end == 1.0 and arc.fired == (False,)
    assert arc.dense(1.0)[0] == 0.3


class _Flaky:
    """A right-hand side that is wrong (offset by ``offset``) at t in [lo, hi] until a check
    finds it, and the :class:`~tens_ocp.mintime.arcs.Checkpoints` that find it every
    ``every``-th check (a batched certification) or at the final one; models the
    phase-plane solver's deferred certified queries. ``found_at_final`` records where."""

    def __init__(self, lo: float, hi: float, offset: float, every: int) -> None:
        self.lo, self.hi, self.offset, self.every = lo, hi, offset, every
        self.wrong, self.first_bad, self.step, self.checks, self.rewinds = True, None, 0, 0, 0
        self.found_at_final: list[bool] = []

    def rhs(self, t, y):
        value = rhs(t, y)[0]
        if self.wrong and self.lo <= t <= self.hi:
            self.first_bad = self.step if self.first_bad is None else min(self.first_bad, self.step)
            value += self.offset
        return [value]

    def mark(self, steps: int) -> None:
        self.step = steps

    def check(self, final: bool):
        self.checks += 1
        if (not final and self.checks % self.every) or self.first_bad is None:
            return None
        k, self.first_bad, self.wrong = self.first_bad, None, False  # learnt: right from now on
        self.rewinds += 1
        self.found_at_final.append(final)
        return k


BATCHED, FINAL_ONLY = 4, 10**6  # a check every 4 steps, or only where the integration would end


@pytest.mark.parametrize("lo, hi, offset, events, every", [
    (1.0, 1.6, 0.8, [_event(9.0, 1.0)], BATCHED),       # wrong values inside, a batched check finds them
    (0.3, 0.6, 5.0, [_event(0.5, 1.0)], BATCHED),       # they would fire the event early
    (4.7, 5.0, -3.0, [_event(9.0, 1.0)], BATCHED),      # in the last steps
    (1.0, 1.6, 0.8, [_event(9.0, 1.0)], FINAL_ONLY),    # found when the interval's end is reached
    (0.3, 0.6, 5.0, [_event(0.5, 1.0)], FINAL_ONLY),    # found after the early event: it is undone
    (1.0, 1.6, np.nan, [_event(9.0, 1.0)], FINAL_ONLY),  # NaN: the step fails; the check before failing
])
def test_rewinding_to_a_wrong_value_gives_the_integration_with_right_values(lo, hi, offset, events, every):
    """Against solve_ivp with the right values throughout: going back to the step where a
    wrong value was first asked for, with the solver's state saved there, continues exactly
    as if it had never been wrong (the same steps, roots and dense output), whether the
    wrong value is found by a batched check, at the end of the integration (after an
    event or at the interval's end), or when the step it spoiled fails."""
    t0, t1, y0 = 0.0, 5.0, [0.0]
    ref = solve_ivp(rhs, (t0, t1), y0, method=DOP853, rtol=1e-10, atol=1e-12, dense_output=True, events=events)
    flaky = _Flaky(lo, hi, offset, every)
    unchecked = integrate_arc(DOP853(_Flaky(lo, hi, offset, every).rhs, t0, y0, t1, rtol=1e-10, atol=1e-12),
                              events)
    arc = integrate_arc(DOP853(flaky.rhs, t0, y0, t1, rtol=1e-10, atol=1e-12), events, checkpoints=flaky)
    ts = np.linspace(t0, ref.t[-1], 97)
    assert flaky.rewinds == 1 and flaky.found_at_final == [every == FINAL_ONLY]
    if np.isnan(offset):
        assert unchecked.status == -1  # the wrong values matter: without the check the step fails
    else:
        assert np.max(np.abs(unchecked.dense(ts)[0] - ref.sol(ts)[0])) > 1e-3  # the wrong values matter
    assert (arc.status, arc.t_end, arc.fired, arc.steps) == \
        (ref.status, ref.t[-1], tuple(te.size > 0 for te in ref.t_events), ref.t.size - 1)
    np.testing.assert_allclose(arc.dense(ts)[0], ref.sol(ts)[0], rtol=0, atol=1e-14)
