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


def make_figure(name: str, out_dir: Path | str = "results", *, progress: bool = True) -> FigureOutput:
    """Make figure ``name`` into ``out_dir``.

    Raises
    ------
    ValueError
        If ``name`` is not a known figure (the message lists them).
    """
    if name not in FIGURES:
        raise ValueError(f"unknown figure {name!r}; figures: {', '.join(sorted(FIGURES))}")
    module = importlib.import_module(FIGURES[name][0])
    maker = getattr(module, "make_" + name, None) or getattr(module, "make")
    return maker(Path(out_dir), progress=progress)
