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

    def summary(self) -> dict[str, float | bool | str]:
        """JSON-friendly scalars."""
        return {
            "end_position_error": self.end_position_error,
            "end_velocity_error": self.end_velocity_error,
            "max_trajectory_deviation": self.max_trajectory_deviation,
            "max_path_distance": self.max_path_distance,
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
    q0 = path(0.0)
    qd0 = path(0.0, 1) * solution.sd[0]

    n = model.n
    fd = model.dynamics_parts
    # Tensions are linear in time on each grid interval: integrate interval by interval so
    # that the integrator never steps across a kink of the input.
    x = np.concatenate([q0, qd0])
    ts, xs = [0.0], [x]
    ok, message = True, "reached T"
    for k in range(t_grid.size - 1):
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
            ok, message = False, f"integration failed at t = {ta:.6g} s: {seg.message}"
            break
        x = seg.y[:, -1]
        ts.append(tb)
        xs.append(x)
    ts_arr, X = np.array(ts), np.array(xs)
    q, qd = X[:, :n], X[:, n:]
    q_end, qd_end = path(1.0), path(1.0, 1) * solution.sd[-1]
    if not ok:
        inf = float("inf")
        return Resimulation(ts_arr, q, qd, inf, inf, inf, inf, False, message)
    # planned motion at the same times: q(s(t)) with s(t) from the solution's t(s)
    s_plan = np.interp(ts_arr, t_grid, solution.s)
    q_plan = path.evaluate(s_plan)[0]
    return Resimulation(
        t=ts_arr, q=q, qd=qd,
        end_position_error=float(np.abs(q[-1] - q_end).max()),
        end_velocity_error=float(np.abs(qd[-1] - qd_end).max()),
        max_trajectory_deviation=float(np.abs(q - q_plan).max()),
        max_path_distance=_path_distance(q, path),
        success=True, message=message,
    )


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
