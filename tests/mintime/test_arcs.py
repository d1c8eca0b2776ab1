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
