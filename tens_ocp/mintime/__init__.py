"""Minimum-time methods. Each module exposes ``solve(problem, options) -> Solution``;
:func:`solve` looks the method up in :data:`METHODS`."""

from __future__ import annotations

import importlib
import time
from typing import Any

from ..problem import Problem
from ..solution import Solution

__all__ = ["METHODS", "solve"]

# method name -> (module, options class name)
METHODS: dict[str, tuple[str, str]] = {
    "phase-plane": ("tens_ocp.mintime.phase_plane", "PhasePlaneOptions"),
    "toppra": ("tens_ocp.mintime.toppra_method", "ToppraOptions"),
    "collocation": ("tens_ocp.mintime.collocation", "CollocationOptions"),
    "convex": ("tens_ocp.mintime.convex", "ConvexOptions"),
}


def solve(problem: Problem, method: str = "phase-plane", **options: Any) -> Solution:
    """Solve the minimum-time problem with ``method``.

    Parameters
    ----------
    problem : Problem
    method : str
        One of :data:`METHODS`.
    **options
        Fields of the method's options dataclass (e.g. ``grid=1000``); unknown names raise
        ``TypeError``.

    Raises
    ------
    ValueError
        Unknown method (the message lists the valid ones).
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; methods: {', '.join(METHODS)}")
    mod_name, opt_name = METHODS[method]
    mod = importlib.import_module(mod_name)
    opts = getattr(mod, opt_name)(**options)
    t0 = time.perf_counter()
    sol = mod.solve(problem, opts)
    sol.stats.setdefault("wall_s", time.perf_counter() - t0)
    return sol
