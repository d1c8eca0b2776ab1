"""One switching curve of the phase-plane solver: an adaptive integration with terminal
events and its piecewise dense output.

:func:`integrate_arc` drives a scipy Runge–Kutta solver (the phase-plane solver's DOP853)
step by step with the event rules of ``scipy.integrate.solve_ivp`` (values at the step
ends, a sign change in the event's direction, the root by Brent's method on the step's
dense output to 4 ε), so it takes the same steps and finds the same roots. What it leaves
out is what a switching curve does not need: the generic bookkeeping per step and
:class:`scipy.integrate.OdeSolution`, whose evaluation at a single point (one per event
test on a boundary curve) costs ~20 µs of numpy overhead on one-element arrays.
:class:`PiecewiseDense` evaluates the same DOP853 polynomials in floats at a point and
vectorized over arrays.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

import numpy as np
from scipy.integrate import OdeSolver
from scipy.optimize import brentq

__all__ = ["ArcResult", "Checkpoints", "PiecewiseDense", "integrate_arc"]

_EPS = np.finfo(float).eps
_POWER = 7  # DOP853's interpolant: 7 coefficient rows (scipy's INTERPOLATOR_POWER)


class PiecewiseDense:
    """The dense output of an integration of one state, step by step.

    Each step holds scipy's DOP853 interpolant ``y(t_old + x h) = y_old + F_0 x (1 − x)…``
    (the coefficients ``F`` of ``Dop853DenseOutput``, evaluated in the same order), so the
    values equal those of ``OdeSolution`` to round-off. ``__call__`` returns shape (1,) for
    a scalar and (1, k) for k points, as ``OdeSolution``.
    """

    def __init__(self, t0: float, direction: float) -> None:
        self._sign = 1.0 if direction >= 0 else -1.0
        self._keys: list[float] = [self._sign * t0]  # breakpoints, increasing in key
        self._t_old: list[float] = []
        self._h: list[float] = []
        self._y_old: list[float] = []
        self._F: list[list[float]] = []  # reversed F of each step
        self._arrays: tuple | None = None

    def add(self, dense) -> None:
        """Append one step's ``Dop853DenseOutput`` (its t_old, h, y_old and F)."""
        self._keys.append(self._sign * float(dense.t))
        self._t_old.append(float(dense.t_old))
        F = getattr(dense, "F", None)
        if F is None:  # a zero-length step (t_old = t): scipy's ConstantDenseOutput
            self._h.append(1.0)
            self._y_old.append(float(np.ravel(dense.value)[0]))
            self._F.append([0.0] * _POWER)
        else:
            self._h.append(float(dense.h))
            self._y_old.append(float(dense.y_old[0]))
            self._F.append([float(f) for f in F[::-1, 0]])
        self._arrays = None

    def end(self, t: float) -> None:
        """Cut the last step at ``t`` (a terminal event inside it)."""
        self._keys[-1] = self._sign * float(t)

    def truncate(self, k: int) -> None:
        """Keep the first ``k`` steps only."""
        del self._keys[k + 1:], self._t_old[k:], self._h[k:], self._y_old[k:], self._F[k:]
        self._arrays = None

    def breaks(self) -> np.ndarray:
        """The step ends (where the interpolant may not be smooth), in increasing t."""
        return np.sort(self._sign * np.array(self._keys))

    def _segment(self, key: float) -> int:
        return min(max(bisect.bisect_left(self._keys, key) - 1, 0), len(self._h) - 1)

    def __call__(self, t):
        if np.ndim(t) == 0:
            k = self._segment(self._sign * float(t))
            x = (float(t) - self._t_old[k]) / self._h[k]
            y = 0.0
            for i, f in enumerate(self._F[k]):
                y = (y + f) * (x if i % 2 == 0 else 1.0 - x)
            return np.array([y + self._y_old[k]])
        if self._arrays is None:
            self._arrays = (np.array(self._keys), np.array(self._t_old), np.array(self._h),
                            np.array(self._y_old), np.array(self._F))
        keys, t_old, h, y_old, F = self._arrays
        t = np.asarray(t, float)
        k = np.clip(np.searchsorted(keys, self._sign * t, side="left") - 1, 0, h.size - 1)
        x = (t - t_old[k]) / h[k]
        y = np.zeros_like(t)
        for i in range(F.shape[1]):
            y = (y + F[k, i]) * (x if i % 2 == 0 else 1.0 - x)
        return (y + y_old[k])[None, :]


@dataclass
class ArcResult:
    """The outcome of :func:`integrate_arc`.

    Attributes
    ----------
    status : int
        0: reached the end of the interval; 1: a terminal event; −1: the solver failed.
    message : str
    t_end : float
        Where the integration stopped (the event's root for status 1).
    fired : tuple of bool
        Which events stopped it (at most one is True; in ``events`` order).
    dense : PiecewiseDense
        ``y(t)`` between the start and ``t_end``.
    steps : int
        Accepted steps.
    """

    status: int
    message: str
    t_end: float
    fired: tuple[bool, ...]
    dense: PiecewiseDense
    steps: int


class Checkpoints(Protocol):
    """Deferred checks of the right-hand side's values, with a rewind (see :func:`integrate_arc`)."""

    def mark(self, steps: int) -> None:
        """The values asked for from now on belong to the step after ``steps`` accepted ones."""

    def check(self, final: bool) -> int | None:
        """None: every value so far holds (or the check is not due yet; ``final``: the
        integration is about to end, so it is). An integer k: a value asked for during
        the step after k accepted steps was wrong; the integration goes back there."""


#: Solver attributes that carry a scipy Runge–Kutta solver from one step to the next.
_STATE = ("t", "y", "f", "h_abs", "t_old", "h_previous", "y_old", "status")


def _state(solver: OdeSolver) -> dict:
    return {k: (v.copy() if isinstance(v, np.ndarray) else v)
            for k, v in ((k, getattr(solver, k, None)) for k in _STATE)}


def integrate_arc(solver: OdeSolver, events: Sequence[Callable],
                  checkpoints: Checkpoints | None = None) -> ArcResult:
    """Integrate ``solver`` (a DOP853-family scipy solver of one state) to its bound or to
    the first terminal event, with ``solve_ivp``'s event rules.

    Parameters
    ----------
    solver : scipy.integrate.OdeSolver
        Constructed at the start point; its ``dense_output()`` must give ``F`` as
        ``Dop853DenseOutput``.
    events : sequence of callables
        ``event(t, y) -> float``, each terminal, with a ``direction`` attribute (0: any
        sign change, +1: negative to positive, −1: positive to negative).
    checkpoints : Checkpoints, optional
        Told before every step how many steps were accepted (:meth:`Checkpoints.mark`)
        and asked after it (:meth:`Checkpoints.check`, final where the integration would
        end). When it answers k, the solver's state after the first k accepted steps is
        restored (their dense output kept, the later steps dropped, the event values
        recomputed there) and the integration goes on from it: with right-hand-side values
        that are only checked in batches (the phase-plane solver's certified queries), a
        wrong value costs the steps from where it was asked, not the whole curve.

    Returns
    -------
    ArcResult
    """
    direction = np.array([float(getattr(e, "direction", 0.0)) for e in events])
    dense = PiecewiseDense(solver.t, solver.direction)
    steps = 0

    def event_values() -> np.ndarray:
        return np.array([e(solver.t, solver.y) for e in events], float)

    if checkpoints is not None:
        checkpoints.mark(0)
    g = event_values()
    saved = [_state(solver)] if checkpoints is not None else []  # after 0, 1, … accepted steps

    def rewind(k: int) -> np.ndarray:
        for key, value in saved[k].items():
            setattr(solver, key, value.copy() if isinstance(value, np.ndarray) else value)
        del saved[k + 1:]
        dense.truncate(k)
        checkpoints.mark(k)
        return event_values()

    while True:
        if checkpoints is not None:
            checkpoints.mark(steps)
        message = solver.step()
        if solver.status == "failed":
            k = None if checkpoints is None else checkpoints.check(final=True)  # failed on a wrong value?
            if k is not None:
                g, steps = rewind(k), k
                continue
            return ArcResult(-1, message or "the step failed", float(solver.t), (False,) * len(events), dense, steps)
        steps += 1
        t_old, t = float(solver.t_old), float(solver.t)
        sol = solver.dense_output()
        dense.add(sol)
        g_new = event_values()
        up, down = (g <= 0) & (g_new >= 0), (g >= 0) & (g_new <= 0)
        active = np.nonzero((up & (direction > 0)) | (down & (direction < 0)) | ((up | down) & (direction == 0)))[0]
        result = None
        if active.size:
            roots = np.array([brentq(lambda x, e=events[i]: e(x, sol(x)), t_old, t, xtol=4 * _EPS, rtol=4 * _EPS)
                              for i in active])
            j = int(np.argmin(roots) if t > t_old else np.argmax(roots))  # the first in the direction
            fired = tuple(i == active[j] for i in range(len(events)))
            result = ArcResult(1, "a termination event occurred", float(roots[j]), fired, dense, steps)
        elif solver.status == "finished":
            result = ArcResult(0, "the solver successfully reached the end of the integration interval",
                               t, (False,) * len(events), dense, steps)
        if checkpoints is not None:
            k = checkpoints.check(final=result is not None)
            if k is not None:
                g, steps = rewind(k), k
                continue
            saved.append(_state(solver))
        if result is not None:
            if result.status == 1:
                dense.end(result.t_end)
            return result
        g = g_new
