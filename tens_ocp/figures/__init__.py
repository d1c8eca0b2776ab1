"""Figures that reproduce or extend the seed's plots.

Every figure module exposes ``make(out_dir, *, progress=True) -> FigureOutput`` and is
listed in :data:`FIGURES`; ``tens-ocp figure NAME`` calls it. Modules are imported only
when their figure is asked for, so matplotlib and the solvers load lazily.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["FigureOutput", "FIGURES", "make_figure"]


@dataclass
class FigureOutput:
    """What a figure command produced.

    Attributes
    ----------
    name : str
        Figure name (``"fig3"``...).
    data : dict
        JSON-serializable data behind the figure (also written beside it).
    files : list of Path
        Files written (the PNG first, then the data files).
    summary : list of str
        Lines that the command prints for a person (findings, not the data).
    """

    name: str
    data: dict[str, Any]
    files: list[Path] = field(default_factory=list)
    summary: list[str] = field(default_factory=list)


# figure name -> (module, one-line description)
FIGURES: dict[str, tuple[str, str]] = {
    "fig3": ("tens_ocp.figures.fig3", "percent saturation S(η_p*) over torque and angle (seed Fig. 3)"),
    "fig7a": ("tens_ocp.figures.fig7", "minimal mass vs number of stages (seed Fig. 7a)"),
    "fig7b": ("tens_ocp.figures.fig7", "minimal control energy vs number of stages (seed Fig. 7b)"),
}


def make_figure(name: str, out_dir: Path | str = "results", *, progress: bool = True,
                max_stages: int | None = None) -> FigureOutput:
    """Make figure ``name`` into ``out_dir``.

    ``max_stages`` (fig7b only) limits the stage sweep to n = 1 … max_stages (and the SDP
    cross-check to the same range): the full sweep to 20 stages takes about half an hour.

    Raises
    ------
    ValueError
        If ``name`` is not a known figure (the message lists them), or ``max_stages`` is
        given for another figure or is not an integer >= 1.
    """
    if name not in FIGURES:
        raise ValueError(f"unknown figure {name!r}; figures: {', '.join(sorted(FIGURES))}")
    module = importlib.import_module(FIGURES[name][0])
    maker = getattr(module, "make_" + name, None) or getattr(module, "make")
    if max_stages is None:
        return maker(Path(out_dir), progress=progress)
    if name != "fig7b":
        raise ValueError(f"max_stages applies to fig7b only, not {name}")
    if isinstance(max_stages, bool) or not isinstance(max_stages, int) or max_stages < 1:
        raise ValueError(f"max_stages must be an integer >= 1, got {max_stages!r}")
    from ..design.energy import EnergyStudy

    study = EnergyStudy(stages=tuple(range(1, max_stages + 1)), sdp_max_stages=min(max_stages, 20))
    return maker(Path(out_dir), progress=progress, study=study)
