"""Physical re-check of a solution: forward dynamics driven by its tension history.

``M(q) q̈ + V(q, q̇) q̇ + g(q) = G(q) t(t)`` is integrated open loop from the path's start
state with the solution's tensions (piecewise linear in time between grid points) by
scipy's DOP853 at tight tolerances. A correct minimum-time solution ends at the path's
end state and stays on the path; the errors measure the whole chain (model, path
dynamics, region, solver, allocation) at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .errors import TensOcpError
from .solution import Solution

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

    ts_arr, X, message = _integrate(model.dynamics_parts, t_grid, tens, planned(0), 0, t_grid.size - 1,
                                    rtol, atol)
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
        segment = _segment_deviation(model.dynamics_parts, t_grid, tens, planned, n, rtol, atol)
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


def _integrate(fd, t_grid: np.ndarray, tens: np.ndarray, x0: np.ndarray, k0: int, k1: int,
               rtol: float, atol: float) -> tuple[np.ndarray, np.ndarray, str]:
    """The forward dynamics from state ``x0`` at grid point ``k0`` to ``k1`` with the
    tensions linear in time on each grid interval, integrated interval by interval so that
    the integrator never steps across a kink of the input. Returns the times and states at
    the grid points reached, and "" or the integrator's failure."""
    n = x0.size // 2
    x = np.asarray(x0, float)
    ts, xs = [float(t_grid[k0])], [x]
    for k in range(k0, k1):
        ta, tb = float(t_grid[k]), float(t_grid[k + 1])
        if tb <= ta:
            continue
        t_a, t_b = tens[k], tens[k + 1]

        def rhs(t, y, ta=ta, tb=tb, t_a=t_a, t_b=t_b):
            w = (t - ta) / (tb - ta)
            Mv, f = fd(y[:n], y[n:], (1 - w) * t_a + w * t_b)
            return np.concatenate([y[n:], np.linalg.solve(np.array(Mv), np.array(f).ravel())])

        seg = solve_ivp(rhs, (ta, tb), x, method="DOP853", rtol=rtol, atol=atol, first_step=tb - ta)
        if not seg.success:
            return np.array(ts), np.array(xs), f"integration failed at t = {ta:.6g} s: {seg.message}"
        x = seg.y[:, -1]
        ts.append(tb)
        xs.append(x)
    return np.array(ts), np.array(xs), ""


def _segment_deviation(fd, t_grid: np.ndarray, tens: np.ndarray, planned, n: int, rtol: float,
                       atol: float) -> float:
    """Largest deviation of q from the plan at the ends of :data:`SEGMENTS` stretches of
    grid intervals, each re-simulated from the plan's state at its start (nan if one
    fails)."""
    cuts = np.unique(np.linspace(0, t_grid.size - 1, SEGMENTS + 1).round().astype(int))
    worst = 0.0
    for k0, k1 in zip(cuts[:-1], cuts[1:]):
        _, X, message = _integrate(fd, t_grid, tens, planned(int(k0)), int(k0), int(k1), rtol, atol)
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
