"""Reference trajectories q_d(t) for tracking control, built from a min-time solution.

A :class:`~tens_ocp.solution.Solution` gives the path parameter on a grid: ``s_k``,
``ṡ_k``, ``s̈_k`` at times ``t_k``. The reference interpolates ``s(t)`` by a piecewise
quintic that matches ``s``, ``ṡ`` and ``s̈`` at every grid time (a Bernstein-basis
Hermite interpolant, :meth:`scipy.interpolate.BPoly.from_derivatives`), so ``s``, ``ṡ``,
``s̈`` are exact derivatives of one C² function. The joint reference is then

.. math::  q_d = q(s), \\quad \\dot q_d = q′(s)\\,\\dot s, \\quad
           \\ddot q_d = q′(s)\\,\\ddot s + q″(s)\\,\\dot s^2

(seed §5, ERRATA), mutually consistent: a loop that realises ``q̈ = q̈_d`` exactly
reproduces ``q_d(t)`` to integrator tolerance. Between grid times that straddle a
bang-bang switch the quintic smooths the jump of ``s̈``; the reference then differs from
the min-time profile by that smoothing (it shrinks with the grid) but stays a smooth,
physically meaningful trajectory on the path. After ``T`` the reference rests at the
path's end (rest-to-rest maneuvers) so that settling can be observed.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import BPoly, PPoly

from ..errors import TensOcpError
from ..path import GeometricPath
from ..solution import Solution

__all__ = ["Reference", "reference_from_solution"]


@dataclass(frozen=True)
class Reference:
    """A reference ``q_d(t)`` along a geometric path.

    Attributes
    ----------
    path : GeometricPath
    s_of_t : scipy.interpolate.PPoly
        ``s(t)`` on ``[0, T]`` (quintic, C², in the power basis of each interval).
    T : float
        Duration of the maneuver, seconds.
    end_speed : float
        ``ṡ(T)`` (1/s); zero for rest-to-rest maneuvers.
    """

    path: GeometricPath
    s_of_t: PPoly
    T: float
    end_speed: float
    _breaks: list = field(init=False, repr=False, compare=False)
    _coef: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # power-basis coefficients of s, ṡ, s̈ per interval: one search and three Horner
        # sums per call (a control loop evaluates the reference at every step)
        pp = self.s_of_t
        object.__setattr__(self, "_breaks", pp.x.tolist())
        object.__setattr__(self, "_coef", (pp.c.T.copy(), pp.derivative(1).c.T.copy(), pp.derivative(2).c.T.copy()))

    def path_state(self, t: float) -> tuple[float, float, float]:
        """``(s, ṡ, s̈)`` at time ``t`` (seconds); held at the end after ``T``."""
        if t >= self.T:
            return 1.0, self.end_speed, 0.0
        if t <= 0.0:
            t = 0.0
        x = self._breaks
        i = min(max(bisect.bisect_right(x, t) - 1, 0), len(x) - 2)
        h = t - x[i]
        out = []
        for c in self._coef:
            acc = 0.0
            for a in c[i]:
                acc = acc * h + a
            out.append(float(acc))
        return out[0], out[1], out[2]

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q_d, q̇_d, q̈_d`` at time ``t`` (coordinate units: rad or m, per s, per s²)."""
        s, sd, sdd = self.path_state(t)
        q, dq, ddq = (np.asarray(o, float).ravel() for o in self.path.function(s))
        return q, dq * sd, dq * sdd + ddq * (sd * sd)

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`at` on an array of times; arrays of shape ``(K, n)``."""
        times = np.asarray(times, float)
        inside = np.clip(times, 0.0, self.T)
        s = np.where(times >= self.T, 1.0, self.s_of_t(inside))
        sd = np.where(times >= self.T, self.end_speed, self.s_of_t(inside, 1))
        sdd = np.where(times >= self.T, 0.0, self.s_of_t(inside, 2))
        q, dq, ddq = self.path.evaluate(s)
        return q, dq * sd[:, None], dq * sdd[:, None] + ddq * (sd * sd)[:, None]


def reference_from_solution(solution: Solution) -> Reference:
    """The reference of an ``ok`` min-time solution that carries its problem.

    Raises
    ------
    TensOcpError
        If the solution is not ok, has no problem attached, or its time grid is not
        strictly increasing (a solver bug, reported rather than interpolated).
    """
    if not solution.ok:
        raise TensOcpError(f"cannot track a solution with status {solution.status}: {solution.message}")
    if solution.source is None:
        raise TensOcpError("the solution does not carry its problem; solve it with tens_ocp.solve")
    t = np.asarray(solution.t, float)
    if t.size < 2 or np.any(np.diff(t) <= 0.0):
        raise TensOcpError(f"{solution.problem}: the solution's time grid is not strictly increasing")
    data = np.column_stack([solution.s, solution.sd, solution.sdd])
    s_of_t = PPoly.from_bernstein_basis(BPoly.from_derivatives(t, list(data)))
    return Reference(path=solution.source.path, s_of_t=s_of_t, T=float(t[-1]),
                     end_speed=float(solution.sd[-1]))
