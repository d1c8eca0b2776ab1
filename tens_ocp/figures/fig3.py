"""Seed Fig. 3: level curves of percent saturation S(η_p*) over torque τ and angle θ.

Panels: (a) system 1 (pulley link, ``G₁ = r[1, −1]``) with p = ∞, (b) system 2 (tensegrity
link, ``G₂ = a e sin θ [c₁^(−1/2), −c₂^(−1/2)]``) with p = ∞, (c) system 2 with p = 2.
``S(η) = ‖D t(η) − e‖∞`` is eq. (3) of the seed; η∞* and η₂* are the minimizers of §4,
computed by :func:`tens_ocp.allocation.allocate_batch` over the whole (θ, τ) grid with the
coupling matrices of the symbolic models (``TendonModel(spec).G.map(N)``), not with the
closed forms.

The summary checks the seed's two claims from the data: the least-squares minimizer is
slightly inferior (``S₂ ≥ S∞`` everywhere) and system 2 sustains greater torque than
system 1. The sustainable torque at θ is where ``S = 1`` along τ; it is found by bisection
on the allocation itself (S is monotone in |τ − τ₀(θ)|), separately for positive and
negative torques.

Regenerate with ``tens-ocp figure fig3`` (writes ``results/fig3.png`` and
``results/fig3.json``).
"""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

import numpy as np

from ..allocation import allocate_batch
from . import FigureOutput

__all__ = ["make", "compute", "THETA_DEG", "TAU_NM"]

logger = logging.getLogger(__name__)

#: θ grid, degrees: 1°…179° (G₂ vanishes at 0° and 180°, where no torque is possible).
THETA_DEG = np.linspace(1.0, 179.0, 179)
#: τ grid, N·m: wide enough for system 2's largest sustainable torque (b f_y = 5 N·m).
TAU_NM = np.linspace(-6.0, 6.0, 121)
#: Contour levels of S drawn as labelled white lines; S = 1 (the saturation boundary) is red.
LINE_LEVELS = [0.25, 0.5, 0.75, 1.5, 2.0, 3.0]


def _coupling(model, theta_rad: np.ndarray) -> np.ndarray:
    """G(θ) of a one-bar model on a grid: shape (Nθ, 1, m), from ``G.map(N)``."""
    N = theta_rad.size
    out = np.array(model.G.map(N)(theta_rad.reshape(1, N)))  # (1, m·N): [G(θ₁) | G(θ₂) | …]
    return out.reshape(N, model.m)[:, None, :]


def _saturation_map(G_theta: np.ndarray, tau: np.ndarray, fy: np.ndarray, method: str):
    """S(η_p*) on the (θ, τ) grid: shape (Nθ, Nτ), and the status counts."""
    Nt, Nq = G_theta.shape[0], tau.size
    G_stack = np.repeat(G_theta, Nq, axis=0)
    tau_stack = np.tile(tau, Nt)[:, None]
    res = allocate_batch(G_stack, tau_stack, fy, method)
    return res.saturation.reshape(Nt, Nq), res.status_counts()


def _sustainable_torque(G_theta: np.ndarray, fy: np.ndarray, sign: float, method: str = "inf",
                        iters: int = 60) -> np.ndarray:
    """Largest |τ| of the given sign with S(η_p*) ≤ 1 at each θ, by bisection on the allocation.

    S(η_p*(τ)) is convex in τ (a norm of an affine function of τ) and ≤ 1 at τ = 0, so
    ``{τ ≥ 0 : S ≤ 1}`` is an interval ``[0, τ_max]`` and bisection finds its end.
    """
    Nt = G_theta.shape[0]
    lo = np.zeros(Nt)
    # an upper bound: ‖G‖₁ max f_y is the largest torque any t ∈ [0, f_y] can produce
    hi = np.abs(G_theta[:, 0, :]).sum(axis=1) * fy.max() * 1.01 + 1e-9
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        S = allocate_batch(G_theta, (sign * mid)[:, None], fy, method).saturation
        ok = S <= 1.0
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    return 0.5 * (lo + hi)


def _intervals(theta: np.ndarray, mask: np.ndarray, diff: np.ndarray) -> list[tuple[float, float]]:
    """θ intervals where ``mask`` holds, ends refined by linear interpolation of ``diff``."""
    out = []
    i = 0
    n = mask.size
    while i < n:
        if not mask[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and mask[j + 1]:
            j += 1
        a = theta[i]
        if i > 0:  # diff changes sign between i−1 and i
            a = theta[i - 1] + (theta[i] - theta[i - 1]) * (-diff[i - 1]) / (diff[i] - diff[i - 1])
        b = theta[j]
        if j < n - 1:
            b = theta[j] + (theta[j + 1] - theta[j]) * diff[j] / (diff[j] - diff[j + 1])
        out.append((float(a), float(b)))
        i = j + 1
    return out


def _fmt_intervals(iv: list[tuple[float, float]]) -> str:
    if not iv:
        return "nowhere on the grid"
    return ", ".join(f"[{a:.1f}°, {b:.1f}°]" for a, b in iv)


def compute(theta_deg: np.ndarray = THETA_DEG, tau_nm: np.ndarray = TAU_NM) -> dict:
    """The data of Fig. 3 (JSON-serializable).

    Returns
    -------
    dict
        ``theta_deg`` (Nθ,), ``tau_Nm`` (Nτ,), ``S`` with ``system1_inf``, ``system2_inf``,
        ``system2_2`` (Nθ × Nτ nested lists), ``sustainable_torque_Nm`` per system and sign
        (Nθ,), the model parameters, status counts and the derived checks.
    """
    from ..model import TendonModel, pulley_link, tensegrity_link

    theta_deg = np.asarray(theta_deg, float)
    tau_nm = np.asarray(tau_nm, float)
    theta = np.deg2rad(theta_deg)
    sys1 = TendonModel(pulley_link())
    sys2 = TendonModel(tensegrity_link())
    G1 = _coupling(sys1, theta)
    G2 = _coupling(sys2, theta)
    fy1, fy2 = sys1.yield_forces, sys2.yield_forces

    S1, st1 = _saturation_map(G1, tau_nm, fy1, "inf")
    S2inf, st2 = _saturation_map(G2, tau_nm, fy2, "inf")
    S2ls, st3 = _saturation_map(G2, tau_nm, fy2, "2")

    tq = {
        "system1_positive": _sustainable_torque(G1, fy1, +1.0),
        "system1_negative": _sustainable_torque(G1, fy1, -1.0),
        "system2_positive": _sustainable_torque(G2, fy2, +1.0),
        "system2_negative": _sustainable_torque(G2, fy2, -1.0),
    }
    tq["system1_both"] = np.minimum(tq["system1_positive"], tq["system1_negative"])
    tq["system2_both"] = np.minimum(tq["system2_positive"], tq["system2_negative"])
    tq["system2_ls_positive"] = _sustainable_torque(G2, fy2, +1.0, "2")
    tq["system2_ls_negative"] = _sustainable_torque(G2, fy2, -1.0, "2")

    gap = S2ls - S2inf  # ≥ 0 if η₂* is never better than η∞*
    admissible = S2inf <= 1.0  # where η∞* keeps every tension in [0, f_y]
    gap_adm = np.where(admissible, gap, -np.inf)
    i_gap, j_gap = np.unravel_index(int(np.argmax(gap_adm)), gap.shape)
    iv = {}
    for key in ("positive", "negative", "both"):
        diff = tq[f"system2_{key}"] - tq[f"system1_{key}"]
        iv[key] = _intervals(theta_deg, diff > 0, diff)
    r_pulley = float(abs(G1[0, 0, 0]))
    checks = {
        "max_S_inf_minus_S_2": float(np.max(S2inf - S2ls)),
        "mean_S_2_minus_S_inf": float(gap.mean()),
        "max_S_2_minus_S_inf": float(gap.max()),
        "admissible_points": int(admissible.sum()),
        "mean_S_2_minus_S_inf_admissible": float(gap[admissible].mean()),
        "max_S_2_minus_S_inf_admissible": float(gap[admissible].max()),
        "max_gap_admissible_at": {"theta_deg": float(theta_deg[i_gap]), "tau_Nm": float(tau_nm[j_gap])},
        "system2_ls_peak_torque_Nm": float(tq["system2_ls_positive"].max()),
        "system1_torque_Nm": r_pulley * float(fy1[0]),
        "system1_torque_max_deviation_Nm": float(np.abs(tq["system1_both"] - r_pulley * fy1[0]).max()),
        "system2_peak_torque_Nm": float(tq["system2_positive"].max()),
        "system2_peak_theta_deg": float(theta_deg[int(np.argmax(tq["system2_positive"]))]),
        "system2_exceeds_system1_theta_deg": {k2: [list(p) for p in v] for k2, v in iv.items()},
    }
    return {
        "figure": "seed Fig. 3: percent saturation S(η_p*) = ‖D t − e‖∞ (eq. 3)",
        "theta_deg": theta_deg.tolist(),
        "tau_Nm": tau_nm.tolist(),
        "yield_force_N": float(fy1[0]),
        "models": {"system1": "pulley_link()", "system2": "tensegrity_link()"},
        "S": {"system1_inf": S1.tolist(), "system2_inf": S2inf.tolist(), "system2_2": S2ls.tolist()},
        "status_counts": {"system1_inf": st1, "system2_inf": st2, "system2_2": st3},
        "sustainable_torque_Nm": {key: v.tolist() for key, v in tq.items()},
        "checks": checks,
    }


def _summary(data: dict) -> list[str]:
    c = data["checks"]
    iv = c["system2_exceeds_system1_theta_deg"]
    counts = {k: v for k, v in data["status_counts"].items()}
    bad = sum(n for st in counts.values() for s, n in st.items() if s == "out_of_range")
    return [
        f"least squares vs min-max (system 2): max(S∞ − S₂) = {c['max_S_inf_minus_S_2']:.2e} over the grid "
        f"(≤ 0 up to round-off: S₂ ≥ S∞ everywhere); where S∞ ≤ 1 ({c['admissible_points']} points) "
        f"S₂ − S∞ has mean {c['mean_S_2_minus_S_inf_admissible']:.4f} and max "
        f"{c['max_S_2_minus_S_inf_admissible']:.4f} (at θ = {c['max_gap_admissible_at']['theta_deg']:.0f}°, "
        f"τ = {c['max_gap_admissible_at']['tau_Nm']:+.2f} N·m); over the whole grid mean "
        f"{c['mean_S_2_minus_S_inf']:.4f}, max {c['max_S_2_minus_S_inf']:.4f}",
        f"η₂* is slightly inferior: system 2's sustainable torque peaks at {c['system2_ls_peak_torque_Nm']:.3f} N·m "
        f"with η₂* against {c['system2_peak_torque_Nm']:.3f} N·m with η∞*",
        f"system 1: sustainable torque |τ|max = {c['system1_torque_Nm']:.4f} N·m = r f_y for every θ "
        f"(max deviation {c['system1_torque_max_deviation_Nm']:.1e} N·m)",
        f"system 2 (η∞*): sustainable torque peaks at {c['system2_peak_torque_Nm']:.3f} N·m "
        f"(θ = {c['system2_peak_theta_deg']:.0f}° for τ > 0; mirrored at 180° − θ for τ < 0)",
        f"system 2 sustains more torque than system 1 for both signs for θ in {_fmt_intervals(iv['both'])}; "
        f"τ > 0: {_fmt_intervals(iv['positive'])}; τ < 0: {_fmt_intervals(iv['negative'])}",
        f"grid {len(data['theta_deg'])} θ × {len(data['tau_Nm'])} τ per panel, "
        f"τ ∈ [{data['tau_Nm'][0]:g}, {data['tau_Nm'][-1]:g}] N·m; out-of-range points: {bad}",
    ]


def _plot(data: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    theta = np.array(data["theta_deg"])
    tau = np.array(data["tau_Nm"])
    panels = [
        ("system1_inf", r"(a) system 1 (pulley), $p = \infty$"),
        ("system2_inf", r"(b) system 2 (tensegrity), $p = \infty$"),
        ("system2_2", r"(c) system 2 (tensegrity), $p = 2$"),
    ]
    fill_levels = np.linspace(0.0, 3.0, 31)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), sharey=True, constrained_layout=True)
    cf = None
    for ax, (key, title) in zip(axes, panels):
        S = np.array(data["S"][key]).T  # (Nτ, Nθ)
        cf = ax.contourf(theta, tau, np.minimum(S, 3.0), levels=fill_levels, cmap="viridis", extend="max")
        cs = ax.contour(theta, tau, S, levels=LINE_LEVELS, colors="white", linewidths=0.8)
        ax.clabel(cs, fmt="%.2g", fontsize=7)
        one = ax.contour(theta, tau, S, levels=[1.0], colors="red", linewidths=1.8)
        ax.clabel(one, fmt="S = 1", fontsize=9, inline_spacing=8)
        ax.set_title(title)
        ax.set_xlabel(r"bar angle $\theta$ (deg)")
        ax.set_xticks([0, 30, 60, 90, 120, 150, 180])
    axes[0].set_ylabel(r"torque $\tau$ (N$\cdot$m)")
    fig.colorbar(cf, ax=axes, label=r"percent saturation $S(\eta_p^*) = \|Dt - e\|_\infty$", shrink=0.9)
    fig.suptitle("Seed Fig. 3: level curves of percent saturation (S = 1: a tendon slack or at yield)")
    fig.savefig(path, dpi=130)
    plt.close(fig)


def make(out_dir: Path, *, progress: bool = True) -> FigureOutput:
    """Compute the Fig. 3 maps, write ``out_dir/fig3.png`` and ``out_dir/fig3.json``.

    Parameters
    ----------
    out_dir : Path
        Created if missing.
    progress : bool
        Print a line per stage on stderr.

    Returns
    -------
    FigureOutput
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if progress:
        print(f"fig3: allocating {THETA_DEG.size} × {TAU_NM.size} grid points per panel", file=sys.stderr)
    data = compute()
    summary = _summary(data)
    data["summary"] = summary
    json_path = out_dir / "fig3.json"
    png_path = out_dir / "fig3.png"
    json_path.write_text(json.dumps(data))
    if progress:
        print(f"fig3: plotting {png_path}", file=sys.stderr)
    _plot(data, png_path)
    for line in summary:
        logger.info("%s", line)
    return FigureOutput(name="fig3", data=data, files=[png_path, json_path], summary=summary)
