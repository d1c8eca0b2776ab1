"""Reference trajectories q_d(t) for tracking control, built from a min-time solution.

A :class:`~tens_ocp.solution.Solution` gives the phase-plane profile on a path grid:
``b_k = ṡ_k²`` and ``b′_k = 2 s̈_k`` at ``s_k``. The reference interpolates the profile
``b(s)`` by cubic Hermite pieces (value and slope at every grid point), with the solution's
switching points as extra knots where the slope jumps (one-sided ``s̈``), and integrates

.. math::  \\ddot s = \\tfrac12\\, b′(s), \\qquad s(0) = 0,\\; \\dot s(0) = \\dot s_0

(the phase-plane profile equation: along it ``ṡ² = b(s)`` exactly) with DOP853 at tight
tolerance, one switch-free piece at a time. ``s(t)``, ``ṡ(t)`` come from the integrator's
dense output and ``s̈ = b′(s)/2``, so they are derivatives of one trajectory to integrator
tolerance, and the joint reference

.. math::  q_d = q(s), \\quad \\dot q_d = q′(s)\\,\\dot s, \\quad
           \\ddot q_d = q′(s)\\,\\ddot s + q″(s)\\,\\dot s^2

(seed §5, ERRATA) is consistent: a loop that realises ``q̈ = q̈_d`` exactly reproduces
``q_d(t)`` to integrator tolerance. Interpolating ``s(t)`` in time instead would be
ill-conditioned at the switches: a time error ε at a knot changes ``s̈`` by about
``60 ṡ ε / Δt²`` over a grid interval Δt. After the maneuver the reference rests at the
path's end (rest-to-rest) so that settling can be observed.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicHermiteSpline

from ..errors import TensOcpError
from ..path import GeometricPath
from ..solution import Solution

__all__ = ["Reference", "reference_from_solution"]

#: Tolerances of the reference integration (the reference must be far more accurate than
#: the closed loop it is compared with, which runs at rtol 1e-10 by default).
_RTOL, _ATOL = 1e-12, 1e-14


@dataclass(frozen=True)
class _Piece:
    t0: float
    t1: float
    dense: object  # OdeSolution: t -> (s, ṡ)
    profile: CubicHermiteSpline  # b(s) on this piece


@dataclass(frozen=True)
class Reference:
    """A reference ``q_d(t)`` along a geometric path.

    Attributes
    ----------
    path : GeometricPath
    T : float
        Duration of the reference maneuver, seconds (the profile integrated again; it
        differs from the solution's T by the profile interpolation, reported as
        ``T_mismatch_s``).
    end_speed : float
        ``ṡ(T)`` (1/s); zero for rest-to-rest maneuvers.
    end_at_rest : bool
        The structure is at rest at T (``q̇ = q′ṡ = 0``): ``ṡ(T) = 0``, or q′ = 0 at a
        zero-inertia end (a clamped spline), where ṡ(T) > 0 is only the parametrization's.
        After T the reference then holds q(end) with zero velocity and acceleration.
    switch_times : tuple of float
        Times of the switching points, where ``s̈`` (and so ``q̈_d``) jumps; an
        integrator should not step across them.
    T_mismatch_s : float
        ``T − T_solution``.
    """

    path: GeometricPath
    pieces: tuple[_Piece, ...]
    T: float
    end_speed: float
    end_s: float
    switch_times: tuple[float, ...] = ()
    T_mismatch_s: float = 0.0
    end_at_rest: bool = True
    _starts: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_starts", tuple(p.t0 for p in self.pieces))  # for bisect

    def path_state(self, t: float) -> tuple[float, float, float]:
        """``(s, ṡ, s̈)`` at time ``t`` (seconds); held at the end after ``T``."""
        if t > self.T:  # at T itself: the left limit of the last piece
            return self.end_s, 0.0 if self.end_at_rest else self.end_speed, 0.0
        if t <= 0.0:
            t = 0.0
        p = self.pieces[max(bisect.bisect_right(self._starts, t) - 1, 0)]
        s, sd = p.dense(t)
        return float(s), float(sd), 0.5 * float(p.profile(s, 1))

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q_d, q̇_d, q̈_d`` at time ``t`` (coordinate units: rad or m, per s, per s²)."""
        s, sd, sdd = self.path_state(t)
        q, dq, ddq = (np.asarray(o, float).ravel() for o in self.path.function(s))
        return (q, *joint_rates(dq, ddq, sd, sdd))

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`at` on an array of times; arrays of shape ``(K, n)``."""
        st = np.array([self.path_state(float(t)) for t in np.asarray(times, float)])
        q, dq, ddq = self.path.evaluate(st[:, 0])
        return (q, *joint_rates(dq, ddq, st[:, 1:2], st[:, 2:3]))


def joint_rates(dq, ddq, sd, sdd):
    """``q̇ = q′ṡ`` and ``q̈ = q′s̈ + q″ṡ²`` from the path derivatives and the path state
    (arrays broadcast: one point or a stack)."""
    return dq * sd, dq * sdd + ddq * (sd * sd)


def reference_from_solution(solution: Solution) -> Reference:
    """The reference of an ``ok`` min-time solution that carries its problem.

    At an ``accel-to-decel`` switch the one-sided slopes of ``b(s)`` are the exact bounds
    of the admissible region at ``(s, ṡ²)`` (maximum acceleration before, maximum
    deceleration after, Theorem 2); at the other kinds they are extrapolated linearly in
    ``s`` from the two nearest grid points of the same arc and clipped into the
    admissible interval.

    Raises
    ------
    TensOcpError
        If the solution is not ok, has no problem attached, or its profile cannot be
        followed from rest (``s̈(0) ≤ 0`` with ``ṡ(0) = 0``).
    """
    if not solution.ok:
        raise TensOcpError(f"cannot track a solution with status {solution.status}: {solution.message}")
    if solution.source is None:
        raise TensOcpError("the solution does not carry its problem; solve it with tens_ocp.solve")
    s, sd, sdd = (np.asarray(a, float) for a in (solution.s, solution.sd, solution.sdd))
    if s.size < 2 or np.any(np.diff(s) <= 0.0):
        raise TensOcpError(f"{solution.problem}: the solution's path grid is not strictly increasing")
    if sd[0] <= 0.0 and sdd[0] <= 0.0:
        raise TensOcpError(f"{solution.problem}: the profile starts at rest with s̈ = {sdd[0]:.3g} ≤ 0")
    profiles = _profile_pieces(solution)
    pieces, switches = [], []
    t0, x = 0.0, np.array([s[0], sd[0]])
    end_s = float(s[-1])
    for i, prof in enumerate(profiles):
        s_end = float(prof.x[-1])
        last = i == len(profiles) - 1
        piece, x = _integrate_piece(prof, t0, x, s_end, last)
        pieces.append(piece)
        if not last:
            switches.append(piece.t1)
        t0 = piece.t1
    T = pieces[-1].t1
    end_speed = float(sd[-1]) if sd[-1] > 0 else 0.0
    end_s = float(x[0]) if end_speed == 0.0 else end_s
    from ..mintime.common import free_ends

    return Reference(path=solution.source.path, pieces=tuple(pieces), T=T, end_speed=end_speed,
                     end_s=end_s, switch_times=tuple(switches),
                     T_mismatch_s=T - float(solution.T),
                     end_at_rest=end_speed == 0.0 or free_ends(solution.source)[1])


def _integrate_piece(prof: CubicHermiteSpline, t0: float, x0: np.ndarray, s_end: float, last: bool):
    """Integrate s̈ = b′(s)/2 from ``x0 = (s, ṡ)`` until s reaches ``s_end`` (or ṡ = 0)."""

    def rhs(_t, x):
        return [x[1], 0.5 * float(prof(min(max(x[0], prof.x[0]), prof.x[-1]), 1))]

    def reach(_t, x):
        return x[0] - s_end

    reach.terminal, reach.direction = True, 1

    def stop(_t, x):
        return x[1]

    stop.terminal, stop.direction = True, -1
    # generous horizon: the piece's duration is about ∫ ds/ṡ; bound it by the slowest speed
    b_min = max(float(np.min(prof(prof.x))), 0.0)
    span = float(prof.x[-1] - prof.x[0])
    horizon = 10.0 * span / max(np.sqrt(b_min), 1e-6) + 10.0
    sol = solve_ivp(rhs, (t0, t0 + horizon), x0, method="DOP853", rtol=_RTOL, atol=_ATOL,
                    dense_output=True, events=[reach, stop])
    if sol.status != 1:
        raise TensOcpError(f"the reference profile could not be integrated over s in "
                           f"[{prof.x[0]:.6g}, {s_end:.6g}]: {sol.message}")
    hit_end = sol.t_events[0].size > 0
    t1 = float(sol.t[-1])
    if not hit_end and not last:
        raise TensOcpError(f"the reference profile stops (ṡ = 0) at s = {sol.y[0, -1]:.6g} before "
                           f"the switching point at s = {s_end:.6g}")
    x1 = sol.y[:, -1].copy()
    if not hit_end:
        x1[1] = 0.0
    return _Piece(t0, t1, sol.sol, prof), x1


def _extrapolate(s: np.ndarray, y: np.ndarray, idx: list[int], at: float) -> float:
    """Value at ``at`` of the line through the points ``idx`` (one point: constant)."""
    idx = [i for i in idx if 0 <= i < s.size]
    if len(idx) == 1 or s[idx[0]] == s[idx[-1]]:
        return float(y[idx[0]])
    a, b = idx[0], idx[-1]
    return float(y[a] + (y[b] - y[a]) * (at - s[a]) / (s[b] - s[a]))


def _accel_bounds(sol: Solution):
    """``(s, b) -> (min s̈, max s̈)`` of the solution's problem and limits, or None."""
    if not sol.switching_points:
        return None
    from ..mintime.common import region_of

    prob = sol.source
    if prob.limits.allocation != sol.allocation:
        prob = prob.with_limits(allocation=sol.allocation)
    return region_of(prob).accel_bounds


def _profile_pieces(sol: Solution) -> list[CubicHermiteSpline]:
    """Cubic Hermite ``b(s)`` pieces between the switching points (slope ``2 s̈``)."""
    s, sd, sdd = (np.asarray(a, float) for a in (sol.s, sol.sd, sol.sdd))
    b, db = sd * sd, 2.0 * sdd
    N = s.size
    bounds = _accel_bounds(sol)
    tol = 1e-12 * max(1.0, abs(s[-1] - s[0]))
    # knots: (s, b, slope on the left, slope on the right, is a split)
    knots = {float(s[k]): [float(b[k]), float(db[k]), float(db[k]), False] for k in range(N)}
    for p in sorted(sol.switching_points, key=lambda p: p.s):
        if not s[0] + tol < p.s < s[-1] - tol:
            continue
        k = int(np.searchsorted(s, p.s, side="right") - 1)
        on_node = None
        if abs(p.s - s[k]) <= tol:
            on_node = k
        elif abs(s[k + 1] - p.s) <= tol:
            on_node = k + 1
        if on_node is not None:
            j = on_node
            at, lft, rgt = float(s[j]), [j - 2, j - 1], [j + 1, j + 2]
            val = float(b[j])
        else:
            at, lft, rgt = float(p.s), [k - 1, k], [k + 1, k + 2]
            val = float(max(p.b, 0.0))
        left = _extrapolate(s, sdd, lft, at)
        right = _extrapolate(s, sdd, rgt, at)
        if bounds is not None:
            a_lo, a_hi = bounds(at, val)
            if p.kind == "accel-to-decel" and np.isfinite(a_lo) and np.isfinite(a_hi):
                left, right = a_hi, a_lo
            else:
                left, right = (float(np.clip(x, a_lo, a_hi)) for x in (left, right))
        knots[at] = [val, 2.0 * left, 2.0 * right, True]
    xs = sorted(knots)
    pieces, start = [], 0
    for i in range(1, len(xs)):
        if knots[xs[i]][3] or i == len(xs) - 1:
            seg = xs[start:i + 1]
            ys = np.array([knots[x][0] for x in seg])
            dys = np.array([knots[x][2] if j == 0 else knots[x][1] for j, x in enumerate(seg)])
            pieces.append(CubicHermiteSpline(np.array(seg), ys, dys))
            start = i
    return pieces
