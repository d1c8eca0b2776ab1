"""Plots of minimum-time solutions (matplotlib is imported only here, lazily).

``tens-ocp solve NAME --plot`` writes, into ``results/NAME/``:

- ``METHOD-phase.png``: the phase plane (ṡ against s) with the maximum velocity curve,
  the optimal profile and its switching points;
- ``METHOD-tensions.png``: tendon tensions against time with the limits drawn.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from .solution import Solution

__all__ = ["plot_phase_plane", "plot_tensions", "plot_solution"]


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
        ax.plot(ref.s, np.where(np.isfinite(mvc), mvc, np.nan), "k-", lw=1.2, label="maximum velocity curve")
        ax.fill_between(ref.s, np.where(np.isfinite(mvc), mvc, 10 * top), 10 * top, color="0.9", lw=0)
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
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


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
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def plot_solution(sol: Solution, out_dir: Path, tendon_names: Sequence[str] | None = None) -> list[Path]:
    """Phase plane and tensions of one solution into ``out_dir``; returns the files."""
    out_dir = Path(out_dir)
    files = [plot_phase_plane([sol], out_dir / f"{sol.method}-phase.png")]
    if sol.tensions.size:
        files.append(plot_tensions(sol, out_dir / f"{sol.method}-tensions.png", tendon_names))
    return files
