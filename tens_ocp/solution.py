"""The one result type every minimum-time method returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

__all__ = ["AccelJumps", "Status", "Solution", "SwitchingPoint"]


class Status(str, Enum):
    """Outcome of a minimum-time solve.

    ``ok``: an admissible minimum-time maneuver was found. ``infeasible``: no admissible
    maneuver exists (the message says where and why). ``failed``: the solver did not
    converge or its answer did not pass the checks; its number is not to be trusted.
    """

    OK = "ok"
    INFEASIBLE = "infeasible"
    FAILED = "failed"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class SwitchingPoint:
    """A point where the optimal profile switches (phase plane, seed Theorem 2).

    Attributes
    ----------
    s : float
    b : float
        ṡ² at the switch.
    kind : str
        ``"accel-to-decel"`` (the forward maximum-acceleration curve meets a deceleration
        curve), ``"tangent"``, ``"discontinuity"`` or ``"singular"`` (on the maximum
        velocity curve, where the profile leaves it or a deceleration curve starts), or
        ``"mvc-arc"`` (the profile rides the maximum velocity curve from here).
    """

    s: float
    b: float
    kind: str


@dataclass(frozen=True)
class AccelJumps:
    """Where a profile's path acceleration s̈ jumps between samples: its switches (seed
    Theorem 2: bang-bang), across which the tensions jump by up to their whole range,
    which no interpolation of the samples represents.

    Attributes
    ----------
    t : ndarray, shape (K,)
        Times of the jumps, seconds, increasing.
    s : ndarray, shape (K,)
        Their path points.
    sd : ndarray, shape (K,)
        ṡ there, 1/s (continuous).
    before, after : ndarray, shape (K,)
        s̈ just before and just after each jump, 1/s² (the limits from the left and from
        the right).
    """

    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    before: np.ndarray
    after: np.ndarray


@dataclass
class Solution:
    """Minimum-time maneuver along a path, whatever method produced it.

    Arrays are on the solution's N samples along the path (see :attr:`grid`).

    Attributes
    ----------
    problem, method : str
    status : Status
    message : str
    T : float
        Minimum time in seconds (``nan`` unless status is ok).
    s : ndarray, shape (N,)
        Path points of the samples, increasing from 0 to 1.
    t : ndarray, shape (N,)
        Time at each sample, seconds (t[0] = 0, t[-1] = T).
    sd, sdd : ndarray, shape (N,)
        Path speed ṡ (1/s) and acceleration s̈ (1/s²).
    q : ndarray, shape (N, n)
        Configuration along the path.
    tensions : ndarray, shape (N, m)
        Tendon tensions in newtons from the allocation.
    tension_lower, tension_upper : ndarray, shape (m,)
        The limits the solve used.
    max_violation : float
        Largest tension-limit violation at the samples where the method imposes the
        limits (all but collocation's interval ends), newtons (0 when all within limits).
    mvc : ndarray, shape (N,)
        Maximum velocity curve ``max ṡ²`` on the grid (``inf`` where unbounded).
    switching_points : list of SwitchingPoint
    allocation : str
    stats : dict
        Method-specific solver statistics (``wall_s`` always; iterations, LP counts...).
    infeasible_at : float or None
        Path point where infeasibility was detected.
    accel_jumps : AccelJumps or None
        The jumps of s̈ between samples, where the method knows them (the phase plane: the
        joints of its switching curves); :func:`~tens_ocp.resimulate.resimulate` drives
        the forward dynamics through the tensions allocated on both sides of each.
    source : Problem or None
        The problem that was solved (for re-simulation and plots).
    """

    problem: str
    method: str
    status: Status
    message: str
    T: float = float("nan")
    s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sd: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sdd: np.ndarray = field(default_factory=lambda: np.zeros(0))
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    tensions: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    tension_lower: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tension_upper: np.ndarray = field(default_factory=lambda: np.zeros(0))
    max_violation: float = float("nan")
    mvc: np.ndarray = field(default_factory=lambda: np.zeros(0))
    switching_points: list[SwitchingPoint] = field(default_factory=list)
    allocation: str = "inf"
    stats: dict[str, Any] = field(default_factory=dict)
    infeasible_at: float | None = None
    accel_jumps: AccelJumps | None = field(default=None, repr=False, compare=False)
    source: Any = field(default=None, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        """True when an admissible minimum-time maneuver was found."""
        return self.status is Status.OK

    @property
    def grid(self) -> int:
        """Number of samples along the path: the grid points, or the points where the
        method imposes the limits (convex: the N + 1 ends and interval midpoints of its
        N-point grid; collocation: the start and the collocation points, and the interval
        ends for the Legendre scheme)."""
        return int(self.s.size)

    def summary(self) -> dict[str, Any]:
        """The fields ``tens-ocp solve --json`` prints (JSON-serializable)."""
        T = float(self.T) if np.isfinite(self.T) else None
        mv = float(self.max_violation) if np.isfinite(self.max_violation) else None
        return {
            "problem": self.problem,
            "method": self.method,
            "status": self.status.value,
            "T": T,
            "grid": self.grid,
            "wall_s": float(self.stats.get("wall_s", float("nan"))),
            "max_violation": mv,
            "message": self.message,
            "allocation": self.allocation,
            "infeasible_at": self.infeasible_at,
            "switching_points": [{"s": p.s, "b": p.b, "kind": p.kind} for p in self.switching_points],
            "stats": {k: v for k, v in self.stats.items() if isinstance(v, (int, float, str, bool))},
        }
