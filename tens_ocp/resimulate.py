"""Physical re-check of a solution: forward dynamics driven by its tension history.

``M(q) q̈ + V(q, q̇) q̇ + g(q) = G(q) t(t)`` is integrated open loop from the path's start
state with the solution's tensions (piecewise linear in time between grid points, and
through the jumps of s̈ the solution knows of, :class:`~tens_ocp.solution.AccelJumps`) by
scipy's DOP853 at tight tolerances. A correct minimum-time solution ends at the path's
end state and stays on the path; the errors measure the whole chain (model, path
dynamics, region, solver, allocation) at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .errors import TensOcpError
from .solution import AccelJumps, Solution

__all__ = ["Resimulation", "resimulate"]


@dataclass(frozen=True)
class Resimulation:
    """Result of :func:`resimulate`.

    Attributes
    ----------
    t : ndarray, shape (K,)
        Simulation times (the solution's grid times), seconds.
    q, qd : ndarray, shape (K, n)
        Simulated configuration and velocity.
    end_position_error : float
        ``max |q(T) − q(s=1)|`` over coordinates (rad for angles, m for positions).
    end_velocity_error : float
        ``max |q̇(T) − q′(1) ṡ_end|`` (rad/s, m/s).
    max_trajectory_deviation : float
        ``max_t max |q(t) − q_plan(t)|``: deviation from the planned motion.
    max_path_distance : float
        Largest distance (2-norm in coordinates) of q(t) from the path q(s).
    success : bool
        The integrator reached T.
    message : str
    segment_deviation : float
        Where the open loop went further than :data:`DIVERGED` (1 %) of the motion from
        the plan: the largest deviation of q from the plan at the ends of
        :data:`SEGMENTS` (20) stretches, each re-simulated from the plan's state at its
        start (rad or m); nan otherwise. An unstable open loop amplifies every small
        error of the tensions' interpolation, whatever the solution's accuracy (a six-link
        arm: ~100 times every 0.05 s, 92 rad off at the end of a 0.41 s maneuver, alike for
        all four methods; re-anchored, 3.5e-4 rad with the phase plane's tensions at
        N = 1000): re-anchored, the re-simulation measures the solution again.
        ``tens-ocp track`` follows the plan in closed loop.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    end_position_error: float
    end_velocity_error: float
    max_trajectory_deviation: float
    max_path_distance: float
    success: bool
    message: str
    segment_deviation: float = float("nan")

    def summary(self) -> dict[str, float | bool | str]:
        """JSON-friendly scalars."""
        return {
            "end_position_error": self.end_position_error,
            "end_velocity_error": self.end_velocity_error,
            "max_trajectory_deviation": self.max_trajectory_deviation,
            "max_path_distance": self.max_path_distance,
            "segment_deviation": self.segment_deviation,
            "success": self.success,
        }


def resimulate(solution: Solution, *, rtol: float = 1e-10, atol: float = 1e-12) -> Resimulation:
    """Integrate the forward dynamics with the tension history of ``solution``.

    Parameters
    ----------
    solution : Solution
        An ``ok`` solution that carries its problem (every solver's does).
    rtol, atol : float
        DOP853 tolerances.

    Raises
    ------
    TensOcpError
        If the solution is not ok or does not carry its problem.
    """
    if not isinstance(solution, Solution):
        raise TypeError(f"resimulate needs a Solution (from tens_ocp.solve), got {type(solution).__name__}")
    if not solution.ok:
        raise TensOcpError(f"cannot re-simulate a solution with status {solution.status}: {solution.message}")
    prob = solution.source
    if prob is None:
        raise TensOcpError("the solution does not carry its problem; solve it with tens_ocp.solve")
    model, path = prob.model, prob.path
    t_grid, tens = solution.t, solution.tensions
    n = model.n

    def planned(k: int) -> np.ndarray:  # the plan's state at grid point k
        return np.concatenate([path(float(solution.s[k])), path(float(solution.s[k]), 1) * solution.sd[k]])

    jumps = _jumps_by_interval(t_grid, *_tension_jumps(prob, solution.accel_jumps))
    ts_arr, X, message = _integrate(model.dynamics_parts, t_grid, tens, planned(0), 0, t_grid.size - 1,
                                    rtol, atol, jumps)
    q, qd = X[:, :n], X[:, n:]
    if message:
        inf = float("inf")
        return Resimulation(ts_arr, q, qd, inf, inf, inf, inf, False, message)
    q_end, qd_end = path(1.0), path(1.0, 1) * solution.sd[-1]
    # planned motion at the same times: q(s(t)) with s(t) from the solution's t(s)
    s_plan = np.interp(ts_arr, t_grid, solution.s)
    q_plan = path.evaluate(s_plan)[0]
    worst = float(np.abs(q - q_plan).max())
    motion = float(np.ptp(path.evaluate(np.linspace(0.0, 1.0, 201))[0], axis=0).max())
    segment = float("nan")
    if worst > DIVERGED * max(motion, 1e-300):
        segment = _segment_deviation(model.dynamics_parts, t_grid, tens, planned, n, rtol, atol, jumps)
    return Resimulation(
        t=ts_arr, q=q, qd=qd,
        end_position_error=float(np.abs(q[-1] - q_end).max()),
        end_velocity_error=float(np.abs(qd[-1] - qd_end).max()),
        max_trajectory_deviation=worst,
        max_path_distance=_path_distance(q, path),
        success=True, message="reached T", segment_deviation=segment,
    )


#: Open-loop deviation, as a fraction of the motion (the largest range of a coordinate along
#: the path), beyond which :func:`resimulate` also re-simulates in re-anchored segments.
DIVERGED = 0.01
#: Segments of the re-anchored re-simulation (:attr:`Resimulation.segment_deviation`).
SEGMENTS = 20


def _tension_jumps(problem, jumps: AccelJumps | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times of the jumps of s̈ and the tensions just before and after each, allocated as
    the solution's samples are (:func:`~tens_ocp.mintime.common.allocate_profile`, on the
    path dynamics there): shapes (K,), (K, m), (K, m); empty without jumps."""
    from .mintime.common import allocate_profile, path_dynamics

    if jumps is None or not jumps.t.size:
        return np.zeros(0), np.zeros((0, 0)), np.zeros((0, 0))
    K = jumps.t.size
    dyn = path_dynamics(problem).evaluate(np.concatenate([jumps.s, jumps.s]))
    tensions, _ = allocate_profile(problem, dyn, np.concatenate([jumps.sd, jumps.sd]),
                                   np.concatenate([jumps.before, jumps.after]), problem.limits.allocation)
    return jumps.t, tensions[:K], tensions[K:]


def _jumps_by_interval(t_grid: np.ndarray, t_jump: np.ndarray, before: np.ndarray,
                       after: np.ndarray) -> dict[int, list[tuple[float, np.ndarray, np.ndarray]]]:
    """Tension jumps (times, tensions before and after, :func:`_tension_jumps`) by the grid
    interval they fall in: ``{k: [(t, before, after), ...]}`` for ``t_grid[k] ≤ t <
    t_grid[k + 1]`` (the last interval up to its end). A jump at a grid time (to 1e-12
    of the interval) ends the interval before it with ``before`` and starts the one
    after it with ``after`` (:func:`_integrate`)."""
    out: dict[int, list] = {}
    last = t_grid.size - 2
    for t, b, a in zip(t_jump, before, after):
        k = min(max(int(np.searchsorted(t_grid, t, side="right")) - 1, 0), last)
        jump = (float(t), np.asarray(b, float), np.asarray(a, float))
        out.setdefault(k, []).append(jump)
        for j, end in ((k - 1, t_grid[k]), (k + 1, t_grid[min(k + 1, last + 1)])):  # on a grid time: both sides
            if 0 <= j <= last and abs(t - end) <= 1e-12 * (t_grid[j + 1] - t_grid[j]):
                out.setdefault(j, []).append(jump)
    return {k: sorted(v, key=lambda x: x[0]) for k, v in out.items()}


def _integrate(fd, t_grid: np.ndarray, tens: np.ndarray, x0: np.ndarray, k0: int, k1: int,
               rtol: float, atol: float, jumps: dict | None = None) -> tuple[np.ndarray, np.ndarray, str]:
    """The forward dynamics from state ``x0`` at grid point ``k0`` to ``k1`` with the
    tensions linear in time between the grid points and the jumps inside their intervals
    (``jumps``, :func:`_jumps_by_interval`: from the grid tension to the one before the
    jump, then from the one after it to the next grid tension), integrated piece by
    piece so that the integrator never steps across a kink or jump of the input.
    Returns the times and states at the grid points reached, and "" or the integrator's
    failure."""
    n = x0.size // 2
    x = np.asarray(x0, float)
    ts, xs = [float(t_grid[k0])], [x]
    for k in range(k0, k1):
        ta, tb = float(t_grid[k]), float(t_grid[k + 1])
        if tb <= ta:
            continue
        # nodes (time, tension from the left, tension to the right); linear between them
        nodes = [(ta, tens[k], tens[k])]
        for tj, before, after in (jumps or {}).get(k, []):
            tj = min(max(tj, ta), tb)
            nodes.append((tj, before, after))
        nodes.append((tb, tens[k + 1], tens[k + 1]))
        if len(nodes) > 2 and nodes[1][0] - ta <= 1e-12 * (tb - ta):  # a jump at ta: start with its after
            nodes = [(ta, tens[k], nodes[1][2])] + nodes[2:]
        if len(nodes) > 2 and tb - nodes[-2][0] <= 1e-12 * (tb - ta):  # at tb: end with its before
            nodes = nodes[:-2] + [(tb, nodes[-2][1], tens[k + 1])]
        for (t0, _, f0), (t1, f1, _) in zip(nodes[:-1], nodes[1:]):
            if t1 <= t0:
                continue

            def rhs(t, y, t0=t0, t1=t1, f0=f0, f1=f1):
                w = (t - t0) / (t1 - t0)
                Mv, f = fd(y[:n], y[n:], (1 - w) * f0 + w * f1)
                return np.concatenate([y[n:], np.linalg.solve(np.array(Mv), np.array(f).ravel())])

            seg = solve_ivp(rhs, (t0, t1), x, method="DOP853", rtol=rtol, atol=atol, first_step=t1 - t0)
            if not seg.success:
                return np.array(ts), np.array(xs), f"integration failed at t = {t0:.6g} s: {seg.message}"
            x = seg.y[:, -1]
        ts.append(tb)
        xs.append(x)
    return np.array(ts), np.array(xs), ""


def _segment_deviation(fd, t_grid: np.ndarray, tens: np.ndarray, planned, n: int, rtol: float,
                       atol: float, jumps: dict | None = None) -> float:
    """Largest deviation of q from the plan at the ends of :data:`SEGMENTS` stretches of
    grid intervals, each re-simulated from the plan's state at its start (nan if one
    fails)."""
    cuts = np.unique(np.linspace(0, t_grid.size - 1, SEGMENTS + 1).round().astype(int))
    worst = 0.0
    for k0, k1 in zip(cuts[:-1], cuts[1:]):
        _, X, message = _integrate(fd, t_grid, tens, planned(int(k0)), int(k0), int(k1), rtol, atol, jumps)
        if message:
            return float("nan")
        worst = max(worst, float(np.abs(X[-1, :n] - planned(int(k1))[:n]).max()))
    return worst


def _path_distance(q: np.ndarray, path, samples: int = 2001) -> float:
    """Largest distance from the points ``q`` to the path (polyline of ``samples`` points,
    exact point-to-segment distance; the polyline's chord error is below 1e-7 of the
    path length squared for smooth paths at this resolution)."""
    P = path.evaluate(np.linspace(0.0, 1.0, samples))[0]
    A, B = P[:-1], P[1:]
    AB = B - A
    L2 = np.maximum((AB**2).sum(axis=1), 1e-300)
    worst = 0.0
    for x in q:
        w = np.clip(((x - A) * AB).sum(axis=1) / L2, 0.0, 1.0)
        d = np.sqrt((((A + w[:, None] * AB) - x) ** 2).sum(axis=1)).min()
        worst = max(worst, float(d))
    return worst
