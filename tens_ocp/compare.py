"""Solve one problem with every minimum-time method and compare (the README's main job).

For each method: status, T, the difference to the phase-plane T (the accuracy
reference), wall time, iterations, the largest tension-limit violation and the
re-simulated end-state error. ``write_compare`` stores the table as JSON and a figure
overlaying the ṡ(s) profiles on the maximum velocity curve.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .errors import TensOcpError
from .problem import Problem
from .resimulate import DIVERGED, SEGMENTS
from .solution import Solution

__all__ = ["CompareEntry", "CompareResult", "compare", "write_compare", "REFERENCE_METHOD"]

log = logging.getLogger(__name__)

REFERENCE_METHOD = "phase-plane"


@dataclass
class CompareEntry:
    """One method's row of the comparison.

    Attributes
    ----------
    solution : Solution
    diff_pct : float or None
        ``100 (T − T_phase-plane) / T_phase-plane``.
    resim : dict or None
        :meth:`tens_ocp.resimulate.Resimulation.summary` of the solution, or None if
        the re-simulation was skipped or the solution is not ok.
    """

    solution: Solution
    diff_pct: float | None = None
    resim: dict[str, Any] | None = None

    def row(self) -> dict[str, Any]:
        """JSON row: every field of ``solve --json`` plus the comparison columns."""
        d = self.solution.summary()
        d["diff_pct"] = self.diff_pct
        d["iterations"] = self.solution.stats.get("iterations")
        d["resim"] = self.resim
        return d


@dataclass
class CompareResult:
    """All methods on one problem."""

    problem: str
    grid: int | None
    entries: list[CompareEntry] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """``problem``, ``grid_option`` (the grid asked for; null: each method's default)
        and one row per method (each with the ``grid`` of samples it returned)."""
        return {"problem": self.problem, "grid_option": self.grid, "results": [e.row() for e in self.entries]}

    def table(self) -> str:
        """A fixed-width table for people."""
        head = (f"{'method':<13}{'status':<11}{'T (s)':>13}{'vs pp (%)':>11}{'wall (s)':>10}{'iter':>10}"
                f"{'viol (N)':>10}{'resim end err':>15}")
        lines = [head, "-" * len(head)]
        for e in self.entries:
            s = e.solution
            T = f"{s.T:.9g}" if s.ok else "-"
            dp = f"{e.diff_pct:+.4f}" if e.diff_pct is not None else "-"
            levels = s.stats.get("levels")  # convex's coarse start: each grid's iterations, coarsest first
            it = "+".join(str(lv["iterations"]) for lv in levels) if levels else s.stats.get("iterations")
            viol = f"{s.max_violation:.1e}" if np.isfinite(s.max_violation) else "-"
            rs = "-"
            if e.resim:
                rs = f"{max(e.resim['end_position_error'], e.resim['end_velocity_error']):.1e}"
            lines.append(f"{s.method:<13}{s.status.value:<11}{T:>13}{dp:>11}{s.stats.get('wall_s', float('nan')):>10.3f}"
                         f"{(str(it) if it is not None else '-'):>10}{viol:>10}{rs:>15}")
        anchored = [(e.solution.method, e.resim["segment_deviation"]) for e in self.entries
                    if e.resim and np.isfinite(e.resim.get("segment_deviation", np.nan))]
        if anchored:  # the open loop diverged: say so, with the re-anchored check
            lines.append(f"resim: the open loop went more than {100 * DIVERGED:g} % of the motion off the plan "
                         "(an unstable open loop amplifies every small error).")
            lines.append(f"       Re-simulated in {SEGMENTS} stretches of the grid, each from the plan's state at its "
                         "start, the largest deviation (rad or m) at a stretch's end: "
                         + ", ".join(f"{m} {d:.1e}" for m, d in anchored))
        return "\n".join(lines)


def compare(
    problem: Problem,
    methods: Sequence[str] | None = None,
    grid: int | None = None,
    *,
    resimulate_solutions: bool = True,
) -> CompareResult:
    """Solve ``problem`` with each method (default: all registered) and compare.

    Parameters
    ----------
    problem : Problem
    methods : sequence of str, optional
        Method names from :data:`tens_ocp.mintime.METHODS`; the phase-plane reference is
        always solved first when the list contains it.
    grid : int, optional
        Grid for every method (default: each problem's ``[solver] grid``).
    resimulate_solutions : bool
        Re-simulate every ok solution (:func:`tens_ocp.resimulate`).
    """
    from .mintime import METHODS, solve
    from .resimulate import resimulate

    if isinstance(methods, str):  # one method name, not its letters
        methods = [methods]
    chosen = list(methods) if methods else list(problem.solver.methods or METHODS)
    unknown = [m for m in chosen if m not in METHODS]
    if unknown:
        raise ValueError(f"unknown method(s) {unknown}; methods: {', '.join(METHODS)}")
    chosen.sort(key=lambda m: m != REFERENCE_METHOD)
    result = CompareResult(problem.name, grid)
    ref_T = None
    for m in chosen:
        opts = {"grid": grid} if grid is not None else {}
        log.info("%s: solving with %s", problem.name, m)
        sol = solve(problem, method=m, **opts)
        entry = CompareEntry(sol)
        if m == REFERENCE_METHOD and sol.ok:
            ref_T = sol.T
        if sol.ok and ref_T is not None:
            entry.diff_pct = 100.0 * (sol.T - ref_T) / ref_T
        if sol.ok and resimulate_solutions:
            try:
                entry.resim = resimulate(sol).summary()
            except TensOcpError as exc:  # pragma: no cover - defensive
                log.warning("re-simulation of %s failed: %s", m, exc)
        result.entries.append(entry)
    return result


def write_compare(result: CompareResult, out_dir: Path | str) -> list[Path]:
    """Write ``compare.json`` and ``compare.png`` (profiles over the MVC) into ``out_dir``."""
    from .plots import plot_phase_plane

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "compare.json"]
    files[0].write_text(json.dumps(_clean(result.to_dict()), indent=2) + "\n")
    ok = [e.solution for e in result.entries if e.solution.ok]
    if ok:
        files.append(plot_phase_plane(ok, out / "compare.png", title=f"{result.problem}: all methods"))
    return files


def _clean(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x
