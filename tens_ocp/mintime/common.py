"""Pieces every minimum-time method shares: the region of a problem and the final checks."""

from __future__ import annotations

import numpy as np

from ..dynamics import PathDynamics, PathDynamicsGrid
from ..problem import Problem
from ..region import AdmissibleRegion, HalfPlanes, PolygonStack
from ..solution import Solution, Status, SwitchingPoint

__all__ = ["path_dynamics", "region_of", "make_region", "make_region_stack", "region_on_grid", "allocate_profile", "finish_solution", "violation_tolerance"]


def region_of(problem: Problem) -> AdmissibleRegion:
    """The admissible region of ``problem`` with its limits and allocation (centre t_d)."""
    lo, hi = problem.tension_bounds()
    return AdmissibleRegion(path_dynamics(problem), lo, hi, problem.limits.allocation,
                            center=(lo + hi) / 2.0)


def path_dynamics(problem: Problem) -> PathDynamics:
    """The problem's :class:`PathDynamics`, built once and cached on the problem."""
    cache = problem.__dict__.setdefault("_cache", {})
    if "dynamics" not in cache:
        cache["dynamics"] = PathDynamics(problem.model, problem.path)
    return cache["dynamics"]


def make_region(problem: Problem, grid: np.ndarray) -> tuple[AdmissibleRegion, PathDynamicsGrid, list[HalfPlanes]]:
    """Admissible region of ``problem``, the path dynamics on ``grid`` and its polygons."""
    region, g, polys, _stack = make_region_stack(problem, grid)
    return region, g, polys


def make_region_stack(problem: Problem, grid: np.ndarray) -> tuple[
        AdmissibleRegion, PathDynamicsGrid, list[HalfPlanes], PolygonStack]:
    """:func:`make_region` and the polygons also as one :class:`PolygonStack` (built first,
    over the whole grid at once; the stack does not carry the rank-loss verdicts below,
    which only a feasible-everywhere caller can ignore)."""
    region, g, lost = region_on_grid(problem, grid)
    stack = region.polygons_from(g.u, g.v2, g.v0, g.G)
    polys = stack.halfplanes()
    for k, hp in lost.items():
        polys[k] = hp
    return region, g, polys, stack


def region_on_grid(problem: Problem, grid: np.ndarray) -> tuple[
        AdmissibleRegion, PathDynamicsGrid, dict[int, HalfPlanes]]:
    """The region of ``problem`` (no polygon built yet), its path dynamics on ``grid`` and
    the grid points where G loses rank (empty infeasible polygons with the reason)."""
    dyn = path_dynamics(problem)
    region = region_of(problem)
    g = dyn.evaluate(grid)
    # Rank loss is judged against the scale of G along the whole path: a G that vanishes
    # uniformly (tendons aligned with the bars) has full rank relative to itself.
    sv = np.linalg.svd(g.G, compute_uv=False)  # (N, n), descending
    scale = float(sv[:, 0].max())
    lost = {int(k): HalfPlanes(np.zeros(0), np.zeros(0), np.zeros(0), False,
                               f"G loses rank (smallest singular value {sv[k, -1]:.3g} vs "
                               f"{scale:.3g} along the path)")
            for k in np.nonzero(sv[:, -1] <= 1e-9 * scale)[0]}
    return region, g, lost


def violation_tolerance(upper: np.ndarray) -> float:
    """Tension-limit violation (N) below which a profile counts as admissible.

    The profiles are integrated to a relative tolerance of about 1e-10; tensions inherit
    that relative error, so 1e-7 of the largest limit leaves three orders of margin.
    """
    return 1e-7 * float(np.max(upper)) + 1e-9


def allocate_profile(
    problem: Problem, g: PathDynamicsGrid, sd: np.ndarray, sdd: np.ndarray, allocation: str,
    checked: np.ndarray | None = None,
) -> tuple[np.ndarray, float]:
    """Tensions along a profile and the largest limit violation (N).

    The box ``[lo, hi]`` is shifted to ``[0, hi − lo]`` so that the allocation's
    min-max (``"inf"``) or least-squares (``"2"``) objective is centred on the box centre,
    which is ``f_y/2`` (seed §4) unless ``min_tension_n`` raises the lower limit.
    """
    from ..allocation import allocate_batch

    lo, hi = problem.tension_bounds()
    tau = g.tau(sdd, sd)
    shifted = tau - np.einsum("knm,m->kn", g.G, lo)
    res = allocate_batch(g.G, shifted, hi - lo, method=allocation)
    t = res.tensions + lo
    excess = np.maximum(lo - t, t - hi)
    if checked is not None:
        excess = excess[checked]
    viol = float(np.max(excess, initial=0.0))
    return t, max(viol, 0.0)


def finish_solution(
    problem: Problem,
    method: str,
    grid: np.ndarray,
    g: PathDynamicsGrid,
    t_grid: np.ndarray,
    sd: np.ndarray,
    sdd: np.ndarray,
    T: float,
    mvc: np.ndarray,
    switches: list[SwitchingPoint],
    stats: dict,
    region: AdmissibleRegion,
    checked: np.ndarray | None = None,
) -> Solution:
    """Allocate tensions along the profile, check the limits and build the Solution.

    ``checked`` masks the grid points where the method enforces the limits (all by default).
    """
    alloc = problem.limits.allocation
    tensions, viol = allocate_profile(problem, g, sd, sdd, alloc, checked)
    tol = violation_tolerance(region.upper)
    ok = np.isfinite(T) and viol <= tol
    msg = (f"minimum time {T:.6g} s" if ok else
           f"profile violates the tendon limits by {viol:.3g} N (> {tol:.3g} N): not admissible")
    return Solution(
        problem=problem.name, method=method, status=Status.OK if ok else Status.FAILED, message=msg,
        T=float(T) if ok else float("nan"), s=grid, t=t_grid, sd=sd, sdd=sdd, q=g.q,
        tensions=tensions, tension_lower=region.lower, tension_upper=region.upper, max_violation=viol,
        mvc=mvc, switching_points=switches, allocation=alloc, stats=stats, source=problem,
    )
