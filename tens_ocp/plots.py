"""Plots of minimum-time solutions (matplotlib is imported only here, lazily).

``tens-ocp solve NAME --plot`` writes, into ``results/NAME/``:

- ``METHOD-phase.png``: the phase plane (ṡ against s) with the maximum velocity curve,
  the optimal profile and its switching points;
- ``METHOD-tensions.png``: tendon tensions against time with the limits drawn.

``tens-ocp track NAME --plot`` writes ``track-CONTROLLER-error.png`` (tracking errors, and
V₁ for the robust law) and ``track-CONTROLLER-tensions.png`` (commanded tensions with the
physical limits [0, f_y] and the plan's δ band, saturated intervals shaded);
``--delta-sweep --plot`` writes ``track-delta-sweep.png``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .solution import Solution

if TYPE_CHECKING:  # pragma: no cover
    from .control.sweep import DeltaSweep
    from .control.tracking import TrackingResult

__all__ = ["plot_phase_plane", "plot_tensions", "plot_solution", "plot_tracking", "plot_delta_sweep"]


def _mpl():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def plot_phase_plane(solutions: Sequence[Solution], path: Path, title: str = "") -> Path:
    """ṡ(s) of one or more solutions over the maximum velocity curve; saves ``path``."""
    plt = _mpl()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ref = solutions[0]
    mvc = np.sqrt(np.clip(ref.mvc, 0, None)) if ref.mvc.size else np.zeros(0)
    top = max((float(np.nanmax(s.sd)) for s in solutions if s.sd.size), default=1.0)
    if mvc.size and np.any(np.isfinite(mvc)):
        fin = np.isfinite(mvc)
        if np.any(fin[1:] & fin[:-1]):  # a drawable piece
            ax.plot(ref.s, np.where(fin, mvc, np.nan), "k-", lw=1.2, label="maximum velocity curve")
        ax.fill_between(ref.s, np.where(fin, mvc, 10 * top), 10 * top, color="0.9", lw=0)
        # finite points between unbounded neighbours (e.g. the velocity limit of a zero-inertia
        # end, where the MVC is infinite just inside the path) draw no line: mark them
        lone = fin & ~np.r_[False, fin[:-1]] & ~np.r_[fin[1:], False]
        if np.any(lone):
            ax.plot(ref.s[lone], mvc[lone], "k_", ms=14, mew=2, label="velocity limit (isolated)")
    styles = ["-", "--", ":", "-."]
    for i, sol in enumerate(solutions):
        if sol.sd.size:
            ax.plot(sol.s, sol.sd, styles[i % 4], lw=1.6, label=f"{sol.method} (T = {sol.T:.5g} s)")
        for p in sol.switching_points:
            ax.plot(p.s, np.sqrt(max(p.b, 0)), "o", ms=5, mfc="none", color="C3")
    if any(s.switching_points for s in solutions):
        ax.plot([], [], "o", mfc="none", color="C3", label="switching points")
    ax.set_xlim(0, 1)
    ymax = 1.15 * top if np.isfinite(top) and top > 0 else 1.0
    if mvc.size and np.any(np.isfinite(mvc)):  # show the MVC where it is within reach
        ymax = max(ymax, min(1.1 * float(np.nanmin(np.where(np.isfinite(mvc), mvc, np.nan))), 3.0 * ymax))
    ax.set_ylim(0, ymax)
    ax.set_xlabel("path parameter s (–)")
    ax.set_ylabel("path speed ṡ (1/s)")
    ax.set_title(title or f"{ref.problem}: phase plane")
    ax.legend(loc="best", fontsize=8)
    return _save(fig, path)


def plot_tensions(sol: Solution, path: Path, tendon_names: Sequence[str] | None = None) -> Path:
    """Tendon tensions against time with the lower and upper limits; saves ``path``."""
    plt = _mpl()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    m = sol.tensions.shape[1]
    names = list(tendon_names) if tendon_names is not None else [f"t{i + 1}" for i in range(m)]
    for i in range(m):
        ax.plot(sol.t, sol.tensions[:, i], lw=1.2, label=names[i] if m <= 12 else None)
    for lim, lab in ((sol.tension_lower, "limits"), (sol.tension_upper, None)):
        for j, v in enumerate(np.unique(lim)):
            ax.axhline(v, color="k", ls="--", lw=0.8, label=lab if j == 0 else None)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("tendon tension (N)")
    ax.set_title(f"{sol.problem}: tensions, {sol.method}, allocation '{sol.allocation}'")
    ax.legend(loc="best", fontsize=7, ncol=2)
    return _save(fig, path)


def plot_solution(sol: Solution, out_dir: Path, tendon_names: Sequence[str] | None = None) -> list[Path]:
    """Phase plane and tensions of one solution into ``out_dir``; returns the files."""
    out_dir = Path(out_dir)
    files = [plot_phase_plane([sol], out_dir / f"{sol.method}-phase.png")]
    if sol.tensions.size:
        files.append(plot_tensions(sol, out_dir / f"{sol.method}-tensions.png", tendon_names))
    return files


def _save(fig, path: Path) -> Path:
    plt = _mpl()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def plot_tracking(res: "TrackingResult", out_dir: Path) -> list[Path]:
    """Tracking error and tension plots of one closed-loop run into ``out_dir``."""
    plt = _mpl()
    out_dir = Path(out_dir)
    rows = 2 if res.lyapunov.size else 1
    fig, axes = plt.subplots(rows, 1, figsize=(7, 3.2 * rows + 0.6), sharex=True, squeeze=False)
    ax = axes[0, 0]
    n = res.error.shape[1]
    for i in range(n):
        ax.plot(res.t, res.error[:, i], lw=1.1, label=res.coordinate_names[i] if n <= 12 else None)
    ax.axvline(res.T_reference_s, color="0.5", ls=":", lw=0.9, label="end of the maneuver")
    ax.set_ylabel("error z = q − q_d (rad or m)")
    ax.set_title(f"{res.problem}: {res.controller}, {res.mode}; {res.uncertainty.describe()}")
    ax.legend(loc="best", fontsize=7, ncol=2)
    if rows == 2:
        ax2 = axes[1, 0]
        floor = max(float(res.lyapunov.max()), 1e-300) * 1e-12  # V₁ = 0 at a zero start error
        ax2.semilogy(res.t, np.maximum(res.lyapunov, floor), lw=1.2, label="V₁ = ½ rᵀ M r")
        if res.gain is not None:
            bad = ~res.gain_holds
            if bad.any():
                ax2.plot(res.t[bad], np.maximum(res.lyapunov[bad], floor), "x", ms=3, color="C3",
                         label="gain condition (5) violated")
        ax2.set_ylabel("V₁ (J)")
        ax2.legend(loc="best", fontsize=7)
    axes[-1, 0].set_xlabel("time t (s)")
    files = [_save(fig, out_dir / f"track-{res.controller}-error.png")]

    fig, ax = plt.subplots(figsize=(7, 4.2))
    m = res.tensions_cmd.shape[1]
    for i in range(m):
        ax.plot(res.t, res.tensions_cmd[:, i], lw=1.0, label=res.tendon_names[i] if m <= 12 else None)
    from .control.tracking import saturated

    sat = saturated(res.tensions_cmd, res.yield_forces)
    if sat.any():
        ax.fill_between(res.t, 0, 1, where=sat, transform=ax.get_xaxis_transform(), color="C3",
                        alpha=0.15, lw=0, label="saturated (clipped)")
    fy = np.unique(res.yield_forces)
    for j, v in enumerate(fy):
        ax.axhline(v, color="k", lw=0.9, label="physical limits 0, f_y" if j == 0 else None)
        for k, b in enumerate(((1 - res.delta) * v / 2, (1 + res.delta) * v / 2)):
            if res.delta < 1:
                ax.axhline(b, color="k", ls="--", lw=0.7, label=f"plan's band (δ = {res.delta:g})" if j == k == 0 else None)
    ax.axhline(0.0, color="k", lw=0.9)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("commanded tension (N)")
    ax.set_title(f"{res.problem}: tensions, {res.controller}, allocation '{res.allocation}'")
    ax.legend(loc="best", fontsize=7, ncol=2)
    files.append(_save(fig, out_dir / f"track-{res.controller}-tensions.png"))
    return files


def plot_delta_sweep(sweep: "DeltaSweep", out_dir: Path) -> Path:
    """Min time, tracking error and saturation against δ; saves ``track-delta-sweep.png``."""
    plt = _mpl()
    rows = [r for r in sweep.rows if np.isfinite(r.T_s)]
    d = np.array([r.delta for r in rows])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    a1.plot(d, [r.T_s for r in rows], "o-", label="minimum time T (s)")
    a1.set_ylabel("minimum time T (s)")
    a1.set_title(f"{sweep.problem}: tension reserve of the plan, {sweep.controller}\n"
                 f"{sweep.uncertainty}, disturbance {sweep.disturbance:g} of the peak force")
    a2.semilogy(d, [max(r.max_error, 1e-300) for r in rows], "o-", label="max tracking error (rad or m)")
    a2.set_ylabel("max tracking error")
    a3 = a2.twinx()
    a3.plot(d, [100 * r.saturated_fraction for r in rows], "s--", color="C3", label="time saturated (%)")
    a3.set_ylabel("time saturated (%)", color="C3")
    a2.set_xlabel("δ of the plan (tension band (1 ± δ) f_y/2)")
    h1, l1 = a2.get_legend_handles_labels()
    h2, l2 = a3.get_legend_handles_labels()
    a2.legend(h1 + h2, l1 + l2, loc="best", fontsize=8)
    return _save(fig, Path(out_dir) / "track-delta-sweep.png")
