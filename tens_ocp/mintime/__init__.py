"""Minimum-time methods. Each module exposes ``solve(problem, options) -> Solution``;
:func:`solve` looks the method up in :data:`METHODS`."""

from __future__ import annotations

import importlib
import time
from dataclasses import fields
from typing import Any

import numpy as np

from ..problem import MIN_GRID, Problem
from ..solution import Solution, Status
from .common import boundary_diagnosis, interior_rest, rank_loss

__all__ = ["METHODS", "solve"]

# method name -> (module, options class name)
METHODS: dict[str, tuple[str, str]] = {
    "phase-plane": ("tens_ocp.mintime.phase_plane", "PhasePlaneOptions"),
    "toppra": ("tens_ocp.mintime.toppra_method", "ToppraOptions"),
    "collocation": ("tens_ocp.mintime.collocation", "CollocationOptions"),
    "convex": ("tens_ocp.mintime.convex", "ConvexOptions"),
}


def solve(problem: Problem | str, method: str = "phase-plane", **options: Any) -> Solution:
    """Solve the minimum-time problem with ``method``.

    Parameters
    ----------
    problem : Problem or str
        A problem, or the name or file of one (:func:`tens_ocp.load_problem`).
    method : str
        One of :data:`METHODS`.
    **options
        Fields of the method's options dataclass (e.g. ``grid=1000``, an integer >= 3);
        unknown names raise ``TypeError`` (the limits and the allocation belong to the
        problem: ``problem.with_limits(allocation="2")``).

    Returns
    -------
    Solution
        Infeasible, for every method alike and before it runs, when G(s) loses rank
        anywhere on the continuous path (:func:`~tens_ocp.mintime.common.rank_loss`: the
        seed's allocation needs G of full row rank) or an end state cannot exist
        (:func:`~tens_ocp.mintime.common.boundary_diagnosis`), with the path point.
        Failed, likewise, where the path is at rest in the coordinates strictly inside it
        (``q′ = 0``, :func:`~tens_ocp.mintime.common.interior_rest`), with that point.

    Raises
    ------
    ValueError
        Unknown method (the message lists the valid ones).
    """
    if isinstance(problem, str):
        from ..problem import load_problem

        problem = load_problem(problem)
    if not isinstance(problem, Problem):
        raise TypeError(f"problem must be a Problem or a problem name/file, got {type(problem).__name__}")
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; methods: {', '.join(METHODS)}")
    grid = options.get("grid")
    if grid is not None and (isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < MIN_GRID):
        raise ValueError(f"grid must be an integer >= {MIN_GRID}, got {grid!r}")
    mod_name, opt_name = METHODS[method]
    mod = importlib.import_module(mod_name)
    opt_cls = getattr(mod, opt_name)
    try:
        opts = opt_cls(**options)
    except TypeError:
        known = ", ".join(f.name for f in fields(opt_cls))
        unknown = sorted(set(options) - {f.name for f in fields(opt_cls)})
        hint = " (limits and allocation are set on the problem: problem.with_limits(...))" if set(unknown) & {
            "allocation", "delta", "min_tension_n"} else ""
        raise TypeError(f"unknown option(s) {unknown} for method {method!r}; its options: {known}{hint}") from None
    t0 = time.perf_counter()
    loss = rank_loss(problem)
    found = (loss.s, loss.message) if loss is not None else boundary_diagnosis(problem)
    status = Status.INFEASIBLE
    if found is None:
        rest = interior_rest(problem)
        if rest is not None:
            status, found = Status.FAILED, (rest, (
                f"the path is at rest in the coordinates at s = {rest:.6g}, inside it (q′ = 0, e.g. where it "
                "reverses): the structure must stop there whatever the path speed, which no path-speed "
                "profile imposes between its points (it would pass at a finite speed, an unbounded "
                f"force, and a time below the minimum). Split the path at s = {rest:.6g} into two problems "
                "(q′ = 0 at a path end is supported) and add their minimum times"))
    if found is not None:  # the same verdict, path point and reason for every method
        lo, hi = problem.tension_bounds()
        N = requested_grid(problem, method, opts)
        # a method whose samples are not its grid points says where they are (convex: the
        # ends and the interval midpoints)
        samples = getattr(mod, "sample_points", lambda n: np.linspace(0.0, 1.0, n))(N)
        return Solution(problem=problem.name, method=method, status=status, message=found[1],
                        infeasible_at=found[0], tension_lower=lo, tension_upper=hi, s=samples,
                        allocation=problem.limits.allocation, stats={"wall_s": time.perf_counter() - t0})
    sol = mod.solve(problem, opts)
    if not sol.ok and sol.infeasible_at is None and method != "phase-plane":
        sol = _explained(problem, method, sol)
    sol.stats.setdefault("wall_s", time.perf_counter() - t0)
    return sol


def requested_grid(problem: Problem, method: str, opts: Any) -> int:
    """The grid ``method`` runs on with ``opts``: its ``grid`` option, else its default.

    The default is the problem's ``[solver] grid`` (path points), except for collocation,
    whose ``grid`` counts intervals and defaults to
    :data:`~tens_ocp.mintime.collocation.DEFAULT_INTERVALS`. A Solution refused before the
    method runs reports this number as its ``grid``, as the method itself would when it
    refuses (convex: N + 1, its check points on the N-point grid).
    """
    grid = getattr(opts, "grid", None)
    if grid:
        return int(grid)
    if method == "collocation":
        from .collocation import DEFAULT_INTERVALS

        return DEFAULT_INTERVALS
    return problem.solver.grid


def _explained(problem: Problem, method: str, sol: Solution) -> Solution:
    """A grid method's failure with the phase-plane verdict attached.

    The NLP and LP methods say that they found no profile, not where or why (and a local
    NLP solver's "infeasible" is no proof). The phase-plane solver, run on the failure
    path only, either locates the obstruction (e.g. a start speed from which the end
    cannot be reached: status infeasible, with its path point) or finds a maneuver, which
    the message then reports: the method failed, the problem did not.
    """
    from dataclasses import replace

    from .phase_plane import solve as phase_plane

    ref = phase_plane(problem)
    if ref.status is Status.INFEASIBLE:
        return replace(sol, status=Status.INFEASIBLE, infeasible_at=ref.infeasible_at,
                       message=f"{ref.message} (phase-plane check; {method}: {sol.message})")
    if ref.ok:
        return replace(sol, message=f"{sol.message}; a maneuver exists: the phase-plane method finds "
                                    f"T = {ref.T:.6g} s")
    return sol
