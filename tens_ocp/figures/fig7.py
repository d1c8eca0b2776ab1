"""Seed Fig. 7: mass (a) and minimal control energy (b) of the self-similar beam vs stages.

``make_fig7a`` evaluates eqs. (8)–(10) (:mod:`tens_ocp.design.mass`); ``make_fig7b`` runs
the control-energy study of :mod:`tens_ocp.design.energy` (the LQG dual and the SDP of
seed §7 for every n; about half an hour on 2 cores, dominated by the SDP at large n — pass
``study=EnergyStudy(sdp_max_stages=10)`` for a one-minute version with the same curve).
Regenerate with ``tens-ocp figure fig7a`` / ``fig7b`` (``MPLBACKEND=Agg``).
"""

from __future__ import annotations

import json
import logging
import math
import sys
from pathlib import Path
from typing import Any, Callable

from ..design.energy import EnergyPoint, EnergyStudy, sweep
from ..design.mass import SEED_BEAM, SelfSimilarBeam, analytic_optimum, eq10_masses, integer_optimum, mass_breakdown
from . import FigureOutput

__all__ = ["make_fig7a", "make_fig7b"]

logger = logging.getLogger(__name__)


def _progress(total: int, desc: str, enabled: bool) -> tuple[Callable[[str], None], Callable[[], None]]:
    """A progress reporter: tqdm if installed, else one stderr line per step."""
    if not enabled:
        return (lambda _msg: None), (lambda: None)
    try:
        from tqdm import tqdm  # type: ignore[import-untyped]
    except ImportError:
        count = [0]

        def step(msg: str) -> None:
            count[0] += 1
            print(f"{desc} [{count[0]}/{total}] {msg}", file=sys.stderr, flush=True)

        return step, (lambda: None)
    bar = tqdm(total=total, desc=desc, file=sys.stderr)

    def tstep(msg: str) -> None:
        bar.set_postfix_str(msg)
        bar.update(1)

    return tstep, bar.close


def _write_json(path: Path, data: dict[str, Any]) -> None:
    path.write_text(json.dumps(data, indent=2, allow_nan=True) + "\n")


def make_fig7a(
    out_dir: Path,
    *,
    progress: bool = True,
    beam: SelfSimilarBeam = SEED_BEAM,
    max_stages: int = 20,
) -> FigureOutput:
    """Fig. 7a: total, bar and tendon mass vs the number of stages (eqs. 8–10).

    Writes ``fig7a.png`` and ``fig7a.json`` (keys ``n``, ``mass_total_kg``,
    ``mass_bars_kg``, ``mass_tendons_kg``, ``tendon_share``, ``n_star``, ``n_opt``, …).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ns = list(range(1, max_stages + 1))
    step, close = _progress(len(ns), "fig7a", progress)
    rows = []
    for n in ns:
        mb = mass_breakdown(beam, n)
        m_bars_10, m_tendons_10 = eq10_masses(beam, n)
        rows.append((mb, m_bars_10, m_tendons_10))
        step(f"n={n}")
    close()
    n_star = analytic_optimum(beam)
    n_opt = integer_optimum(beam)
    share_last = rows[-1][0].tendon_share
    beta_sensitivity = {
        str(b): mass_breakdown(SelfSimilarBeam(beam.length_m, beam.height_m, beam.pretension_n, beam.bar, beam.tendon, b),
                               max_stages).tendon_share
        for b in sorted({0.0, beam.beta})
    }
    eq10_dev = max(
        max(abs(mb.mass_bars_kg - b10) / b10, abs(mb.mass_tendons_kg - t10) / t10) for mb, b10, t10 in rows
    )
    data: dict[str, Any] = {
        "n": ns,
        "mass_total_kg": [r[0].mass_total_kg for r in rows],
        "mass_bars_kg": [r[0].mass_bars_kg for r in rows],
        "mass_tendons_kg": [r[0].mass_tendons_kg for r in rows],
        "tendon_share": [r[0].tendon_share for r in rows],
        "n_star": n_star,
        "n_opt": n_opt,
        "mass_at_n_opt_kg": mass_breakdown(beam, n_opt).mass_total_kg,
        "beta": beam.beta,
        "tendon_share_at_max_stages": share_last,
        "tendon_share_at_max_stages_by_beta": beta_sensitivity,
        "max_relative_deviation_from_eq10": eq10_dev,
        "parameters": {
            "length_m": beam.length_m, "height_m": beam.height_m, "pretension_n": beam.pretension_n,
            "bar_E_pa": beam.bar.youngs_modulus_pa, "bar_rho": beam.bar.density_kg_per_m3,
            "tendon_E_pa": beam.tendon.youngs_modulus_pa, "tendon_rho": beam.tendon.density_kg_per_m3,
            "tendon_yield_pa": beam.tendon.yield_stress_pa,
        },
    }
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.semilogy(ns, data["mass_total_kg"], "o-", label="total")
    ax.semilogy(ns, data["mass_bars_kg"], "s--", ms=3, label="bars")
    ax.semilogy(ns, data["mass_tendons_kg"], "^:", ms=3, label="tendons")
    ax.axvline(n_star, color="0.6", lw=0.8, ls="--", label=f"n* = (L/H)√(2/3) = {n_star:.3f}")
    ax.plot([n_opt], [data["mass_at_n_opt_kg"]], "r*", ms=12, label=f"integer optimum n = {n_opt}")
    ax.set_xlabel("number of stages n [-]")
    ax.set_ylabel("mass [kg] (log scale)")
    ax.set_title(f"Fig. 7a: minimal mass (β = {beam.beta:g}, F = {beam.pretension_n:g} N)")
    ax.set_xticks(ns[:: max(1, len(ns) // 10)])
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    png = out_dir / "fig7a.png"
    fig.savefig(png, dpi=150)
    plt.close(fig)
    js = out_dir / "fig7a.json"
    _write_json(js, data)
    summary = [
        f"analytic n* = (L/H)√(2/3) = {n_star:.4f}; integer minimum of M_total at n = {n_opt} "
        f"({data['mass_at_n_opt_kg']:.4f} kg)",
        f"tendon share of the mass at n = {max_stages}: {100 * share_last:.3f} % for β = {beam.beta:g} "
        + ", ".join(f"({100 * v:.3f} % for β = {k})" for k, v in beta_sensitivity.items() if float(k) != beam.beta),
        f"member-by-member masses agree with the printed eq. (10) to {eq10_dev:.1e} (relative)",
    ]
    return FigureOutput(name="fig7a", data=data, files=[png, js], summary=summary)


def _optimum_range(stages: list[int], n: int) -> tuple[int, float]:
    """The numbers of stages where a curve's minimum can lie when its sampled minimum is at
    ``n``, a curve with one minimum (seed remark (i)) assumed: up to the neighbouring
    samples, and unbounded above at the end of the sweep (n is then only a lower bound).

    Returns
    -------
    (low, high) : the bounds, ``high = inf`` at the end of the range.
    """
    k = stages.index(n)
    low = stages[k - 1] + 1 if k > 0 else 1
    high = stages[k + 1] - 1 if k + 1 < len(stages) else math.inf
    return low, high


def _range_text(r: tuple[int, float]) -> str:
    """``n = 3``, ``n ≥ 20`` or ``n in 2..4`` for a range of :func:`_optimum_range`."""
    low, high = r
    if high == low:
        return f"n = {low}"
    return f"n ≥ {low}" if math.isinf(high) else f"n in {low}..{int(high)}"


def _remark_ii(stages: list[int], levels: list[float], opts: list[int | None]) -> str:
    """The verdict on seed remark (ii), 'less noisy actuators lead to more stages': the
    optimal n does not increase with the noise, pair by pair of neighbouring levels.

    "holds" if every pair is ordered so by the data, "does not hold" if some pair is
    ordered the other way, else "not judged (reason)": a pair whose ranges of possible
    optima (:func:`_optimum_range`) overlap, e.g. both minima at the end of a short sweep,
    or a level without a minimum.
    """
    if len(levels) < 2:
        return "not judged (one noise level: nothing to compare)"
    missing = [f"{v:g}" for v, o in zip(levels, opts) if o is None]
    if missing:
        return f"not judged (no minimum for σa² = {', '.join(missing)} m²: infeasible for every n)"
    ranges = [_optimum_range(stages, o) for o in opts]
    against, open_pairs = [], []
    for (a, ra), (b, rb) in zip(zip(levels, ranges), zip(levels[1:], ranges[1:])):
        pair = f"σa² = {a:g} ({_range_text(ra)}) vs {b:g} m² ({_range_text(rb)})"
        if ra[1] < rb[0]:
            against.append(pair)
        elif not ra[0] >= rb[1]:
            open_pairs.append(pair)
    if against:
        return f"does not hold ({'; '.join(against)})"
    if open_pairs:
        return (f"not judged (the sweep n ≤ {max(stages)} cannot order {'; '.join(open_pairs)}: "
                "extend or refine it)")
    return "holds"


def _curve_remarks(study: EnergyStudy, curves: dict[float, list[EnergyPoint]]) -> tuple[dict[str, int | None], list[str]]:
    n_opt: dict[str, int | None] = {}
    lines = []
    n_max = max(study.stages)
    for noise, pts in curves.items():
        finite = [p for p in pts if math.isfinite(p.energy_m2)]
        best = min(finite, key=lambda p: p.energy_m2) if finite else None
        n_opt[f"{noise:g}"] = best.n if best else None
        if best is None:
            lines.append(f"σa² = {noise:g} m²: infeasible for every n")
            continue
        where = "interior optimum" if min(study.stages) < best.n < n_max else (
            f"no interior optimum up to n = {n_max} (minimum at the end of the range)"
        )
        lines.append(f"σa² = {noise:g} m²: minimal E(uᵀu) = {best.energy_m2:.4g} m² at n = {best.n} ({where})")
    levels = sorted(curves)
    opts = [n_opt[f"{v:g}"] for v in levels]
    interior = [o is not None and min(study.stages) < o < n_max for o in opts]
    lines.append(
        "seed remark (i) 'an optimal number of stages exists': "
        + ("holds for every noise level" if all(interior) else
           f"holds for {sum(interior)} of {len(levels)} noise levels within n ≤ {n_max}")
    )
    lines.append(
        "seed remark (ii) 'less noisy actuators lead to more stages': "
        + _remark_ii(sorted(study.stages), levels, opts)
        + f" (optimal n by increasing noise: {opts}; a minimum at n = {n_max} means ≥ {n_max})"
    )
    return n_opt, lines


def make_fig7b(
    out_dir: Path,
    *,
    progress: bool = True,
    study: EnergyStudy | None = None,
) -> FigureOutput:
    """Fig. 7b: minimal control energy vs the number of stages for three actuator noises.

    Writes ``fig7b.png`` and ``fig7b.json`` (``curves``: per noise level the energies by
    ``n``; ``n_opt`` per noise level; ``points``: every point with LQG and SDP status,
    times and verification).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    study = EnergyStudy() if study is None else study
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    total = len(study.stages) * len(study.actuator_noise_m2)
    step, close = _progress(total, "fig7b", progress)

    def report(n: int, noise: float, p: EnergyPoint) -> None:
        sdp = f", SDP {p.sdp_status}" if p.sdp_status else ""
        step(f"σa²={noise:g} n={n}: {p.energy_m2:.4g} m²{sdp}")

    try:
        result = sweep(study, progress=report)
    finally:
        close()
    curves = {noise: result.curve(noise) for noise in study.actuator_noise_m2}
    n_opt, remark_lines = _curve_remarks(study, curves)
    sdp_pts = [p for p in result.points if p.sdp_status is not None]
    sdp_diffs = [abs(p.sdp_relative_difference) for p in sdp_pts if p.sdp_relative_difference is not None]
    data: dict[str, Any] = {
        "study": {
            "stages": list(study.stages),
            "actuator_noise_m2": list(study.actuator_noise_m2),
            "sensor_noise_m2": study.sensor_noise_m2,
            "tip_force_intensity_n2": study.tip_force_intensity_n2,
            "tip_std_bound_m": study.tip_std_bound_m,
            "omega_m2": study.omega_m2,
            "sdp_max_stages": study.sdp_max_stages,
            "sdp_method": study.sdp_method,
            "beta": study.beam.beta,
        },
        "curves": {
            f"{noise:g}": {"n": [p.n for p in pts], "energy_m2": [p.energy_m2 for p in pts],
                           "sdp_energy_m2": [p.sdp_energy_m2 for p in pts]}
            for noise, pts in curves.items()
        },
        "n_opt": n_opt,
        "sdp_max_relative_difference": max(sdp_diffs) if sdp_diffs else None,
        "sdp_statuses": sorted({str(p.sdp_status) for p in sdp_pts}),
        "points": [p.as_dict() for p in result.points],
    }
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for noise, pts in curves.items():
        ns = [p.n for p in pts]
        line, = ax.semilogy(ns, [p.energy_m2 for p in pts], "o-", ms=3, label=f"σa² = {noise:g} m²")
        sd = [(p.n, p.sdp_energy_m2) for p in pts if p.sdp_energy_m2 is not None]
        if sd:
            ax.semilogy(*zip(*sd), "x", color=line.get_color(), ms=7)
        k = n_opt[f"{noise:g}"]
        if k is not None:
            e = next(p.energy_m2 for p in pts if p.n == k)
            ax.semilogy([k], [e], "*", color=line.get_color(), ms=13, mec="k")
    ax.plot([], [], "kx", label="SDP (seed §7)")
    ax.plot([], [], "k*", ms=10, label="minimum")
    ax.set_xlabel("number of stages n [-]")
    ax.set_ylabel("minimal control energy E(uᵀu) [m²]")
    stages = sorted(study.stages)
    ax.set_xticks(stages[:: max(1, len(stages) // 10)])
    ax.set_title(f"Fig. 7b: tip std ≤ {study.tip_std_bound_m:g} m, sensor noise {study.sensor_noise_m2:g} m²")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    png = out_dir / "fig7b.png"
    fig.savefig(png, dpi=150)
    plt.close(fig)
    js = out_dir / "fig7b.json"
    _write_json(js, data)
    summary = list(remark_lines)
    if sdp_pts:
        bad = [p for p in sdp_pts if p.sdp_status not in ("optimal", "inaccurate")]
        summary.append(
            f"SDP solved for {len(sdp_pts)} points (n ≤ {study.sdp_max_stages}); max |tr U − E_LQG|/E_LQG = "
            f"{data['sdp_max_relative_difference']:.2e}; statuses {data['sdp_statuses']}"
            + (f"; not verified: {[(p.actuator_noise_m2, p.n) for p in bad]}" if bad else "")
        )
    return FigureOutput(name="fig7b", data=data, files=[png, js], summary=summary)
