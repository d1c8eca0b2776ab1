"""The tension-reserve trade-off: min-time plans with δ < 1 leave room for feedback.

A minimum-time maneuver planned with the full tension range (δ = 1) uses every newton of
it, so any feedback correction saturates some tendon. Planning with δ < 1 keeps the
reserve ``(1 − δ) f_y/2`` on every tendon for the controller, at the price of a slower
maneuver. :func:`delta_sweep` measures both sides: for each δ, the minimum time (phase
plane) and the closed-loop tracking error and saturation under the given model errors and
disturbance.

Each δ is tracked with the defaults of :func:`~tens_ocp.control.tracking.track` relative
to its own plan: bandwidth ω = 20/T, and a relative disturbance of the given fraction of
that plan's peak generalized force at 4/T Hz (faster plans get higher gains and larger,
faster disturbances). Pass a law with ``bandwidth_rad_s`` and a
:class:`~tens_ocp.control.uncertainty.Disturbance` with ``amplitude`` and
``frequency_hz`` to hold them fixed across δ.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from ..errors import OptionError, TensOcpError
from ..problem import Problem, load_problem
from ..progress import progress as show_progress
from .tracking import TrackingResult, track
from .uncertainty import Disturbance, Uncertainty

__all__ = ["DeltaSweep", "DeltaSweepRow", "delta_sweep", "DEFAULT_DELTAS"]

#: δ values of ``tens-ocp track NAME --delta-sweep`` without a list.
DEFAULT_DELTAS = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0)


@dataclass(frozen=True)
class DeltaSweepRow:
    """One δ of the sweep.

    Attributes
    ----------
    delta : float
    T_s : float
        Minimum time of the maneuver planned with this δ (``nan`` if infeasible).
    status : str
        ``"ok"``, ``"infeasible"`` (no plan with this δ) or ``"failed"`` (the run failed).
    max_error, rms_error, final_error : float
        Tracking errors (coordinate units), ``nan`` without a run.
    saturated_s, saturated_fraction : float
        Time (and fraction of the run) with a commanded tension outside ``[0, f_y]``.
    max_tension_n, min_tension_n : float
        Extremes of the commanded tensions.
    message : str
    """

    delta: float
    T_s: float
    status: str
    max_error: float
    rms_error: float
    final_error: float
    saturated_s: float
    saturated_fraction: float
    max_tension_n: float
    min_tension_n: float
    message: str


@dataclass
class DeltaSweep:
    """Result of :func:`delta_sweep`.

    Attributes
    ----------
    problem, controller : str
    uncertainty : str
        Description of the model errors used.
    disturbance : float
        Relative disturbance amplitude used.
    rows : list of DeltaSweepRow
    runs : list of TrackingResult or None
        The closed-loop runs (``None`` where δ was infeasible).
    """

    problem: str
    controller: str
    uncertainty: str
    disturbance: float
    rows: list[DeltaSweepRow] = field(default_factory=list)
    runs: list[TrackingResult | None] = field(default_factory=list, repr=False)

    def best_delta(self) -> float | None:
        """The δ of the fastest plan whose closed loop never saturated (``None`` if none)."""
        ok = [r for r in self.rows if r.status == "ok" and r.saturated_s == 0.0 and np.isfinite(r.T_s)]
        return min(ok, key=lambda r: r.T_s).delta if ok else None

    def to_dict(self) -> dict[str, Any]:
        return {"problem": self.problem, "controller": self.controller,
                "uncertainty": self.uncertainty, "disturbance": self.disturbance,
                "best_delta": self.best_delta(),
                "rows": [dict(r.__dict__) for r in self.rows]}

    def table(self) -> str:
        """A plain-text table, one line per δ."""
        head = (f"{'delta':>6} {'T (s)':>10} {'status':>10} {'max err':>10} {'rms err':>10} "
                f"{'saturated':>10} {'t_min (N)':>10} {'t_max (N)':>10}")
        lines = [head]
        for r in self.rows:
            if r.status == "infeasible":
                lines.append(f"{r.delta:>6.3g} {'-':>10} {r.status:>10}")
                continue
            lines.append(f"{r.delta:>6.3g} {r.T_s:>10.5g} {r.status:>10} {r.max_error:>10.3g} "
                         f"{r.rms_error:>10.3g} {100 * r.saturated_fraction:>9.3g}% "
                         f"{r.min_tension_n:>10.4g} {r.max_tension_n:>10.4g}")
        return "\n".join(lines)


def delta_sweep(
    problem: Problem | str,
    deltas: Sequence[float] = DEFAULT_DELTAS,
    controller: Any = "computed-torque",
    *,
    grid: int | None = None,
    progress: bool = False,
    **track_options: Any,
) -> DeltaSweep:
    """Plan the min-time maneuver with each δ and track it.

    Parameters
    ----------
    problem : Problem or str
    deltas : sequence of float
        Values in (0, 1] (the ``[limits] delta`` of the plan).
    controller : str or law
        As in :func:`~tens_ocp.control.tracking.track`.
    grid : int, optional
        Path grid of the phase-plane plans (default: the problem's).
    progress : bool
        A progress bar on stderr.
    **track_options
        Passed to :func:`~tens_ocp.control.tracking.track` (``uncertainty``,
        ``disturbance``, ``rate_hz``, ...).

    Raises
    ------
    ValueError
        An empty list or a δ outside (0, 1] (the problem's own check names the key).
    OptionError
        An option one of the plans cannot take (e.g. a control period longer than its run).
    """
    from ..mintime import solve

    prob = load_problem(problem) if isinstance(problem, str) else problem
    deltas = [float(d) for d in deltas]
    if not deltas:
        raise ValueError("delta_sweep needs at least one delta")
    planned = [prob.with_limits(delta=d) for d in deltas]  # validates every δ first
    out = DeltaSweep(problem=prob.name, controller=getattr(controller, "name", str(controller)),
                     uncertainty=Uncertainty.coerce(track_options.get("uncertainty")).describe(),
                     disturbance=Disturbance.coerce(track_options.get("disturbance")).fraction)
    nan = float("nan")
    for d, pd in show_progress(list(zip(deltas, planned)), "delta sweep", progress):
        opts = {} if grid is None else {"grid": grid}
        sol = solve(pd, method="phase-plane", **opts)
        if not sol.ok:
            out.rows.append(DeltaSweepRow(d, nan, "infeasible", nan, nan, nan, nan, nan, nan, nan, sol.message))
            out.runs.append(None)
            continue
        try:
            run = track(pd, controller, reference=sol, **track_options)
        except OptionError:  # an option this plan cannot take is the caller's error, not a row
            raise
        except TensOcpError as exc:
            out.rows.append(DeltaSweepRow(d, float(sol.T), "failed", nan, nan, nan, nan, nan, nan, nan, str(exc)))
            out.runs.append(None)
            continue
        m = run.metrics
        out.rows.append(DeltaSweepRow(
            d, float(sol.T), run.status, m.max_error, m.rms_error, m.final_error, m.saturated_s,
            m.saturated_fraction, m.max_tension_n, m.min_tension_n, run.message))
        out.runs.append(run)
    return out
