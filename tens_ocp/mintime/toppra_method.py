"""toppra as an external reference method (Pham & Pham, TOPP-RA), through a thin adapter.

toppra's solvers see only (u, x) = (s̈, ṡ²), so η is eliminated before toppra sees the
constraint: the admissible polygon of :mod:`tens_ocp.region` (exact for both
allocations) is handed over per grid point as a canonical linear constraint

.. math::  a_i u + b_i x + c_i = v, \\qquad F v \\le 0

with ``a_i = α``, ``b_i = β``, ``c_i = −γ`` (rows padded to a common count; a polygon
of more than :data:`PRUNE_ROWS` rows without its redundant ones, :func:`_essential_rows`)
and ``F = I``. toppra's TOPPRA algorithm with the seidel solver computes the profile on the
grid; its duration (constant-acceleration parametrizer) is the reported T.

toppra's solvers work with absolute tolerances (1e-10 … 1e-5 on ṡ² and s̈), so the
problem is handed over in units where a typical speed² is ~10³: ``x = σ x'``,
``u = σ u'`` with σ the median over (up to 16 points of) the grid of the largest |s̈| at
rest divided by 10³
(the rows become ``α u' + β x' ≤ γ/σ``), and the profile is scaled back. Without it T
depended on the units: with the tensegrity link's mass 10⁴ kg toppra's T was 0.11 % off
at N = 1000 and 1.2 % at N = 10000, against 4e-5 and 2e-6 at 1 kg. Measured at
N = 10000 on the named problems, speeds² of ~10³ are as accurate as the best of the SI
units (−1.2e-6, +6.0e-5, −1.6e-8 relative on tensegrity-link, two-link-arm and
two-link-pulley-arm), where speeds² of ~1 were 3–15x less accurate.
"""

from __future__ import annotations

import logging
import time
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from ..problem import Problem
from ..region import HalfPlanes
from ..solution import Solution, Status
from .common import end_acceleration, end_speed_band, finish_solution, first_inadmissible, free_ends, make_region

__all__ = ["ToppraOptions", "solve", "polygon_constraint"]

log = logging.getLogger(__name__)

DISCRETIZATIONS = ("interpolation", "collocation")


@dataclass(frozen=True)
class ToppraOptions:
    """Options of the toppra method.

    Attributes
    ----------
    grid : int or None
        Grid points (the problem's default if None).
    discretization : {"interpolation", "collocation"}
        toppra's constraint discretization. Collocation is the default: on the named
        problems it is measured 10-100x closer to the phase-plane T than interpolation
        (e.g. 4e-5 vs 7e-4 relative on tensegrity-link at N = 1000), and both converge.
    """

    grid: int | None = None
    discretization: str = "collocation"

    def __post_init__(self) -> None:
        if self.grid is not None and self.grid < 2:
            raise ValueError(f"grid must be >= 2, got {self.grid}")
        if self.discretization not in DISCRETIZATIONS:
            raise ValueError(f"discretization must be one of {DISCRETIZATIONS}, got {self.discretization!r}")


def polygon_constraint(polys: Sequence[HalfPlanes], discretization: str = "interpolation",
                       speed2_scale: float = 1.0, mvc: Sequence[float] | None = None):
    """A toppra ``LinearConstraint`` from per-grid-point half-planes (see module doc), in
    units of ``speed2_scale`` for both ṡ² and s̈ (σ of the module doc); ``mvc``: the
    polygons' largest speeds² if known (:func:`~tens_ocp.region.top_of`), for
    :func:`_essential_rows`."""
    import toppra.constraint as tc

    if mvc is None:
        mvc = [None] * len(polys)
    rows = [_essential_rows(hp, b_max) if len(hp.alpha) > PRUNE_ROWS else (hp.alpha, hp.beta, hp.gamma)
            for hp, b_max in zip(polys, mvc)]
    K = max(len(al) for al, _, _ in rows)
    N = len(polys)
    A = np.zeros((N, K))
    B = np.zeros((N, K))
    C = -np.ones((N, K))  # padding rows: 0·u + 0·x − 1 ≤ 0
    for k, (al, be, ga) in enumerate(rows):
        r = len(al)
        A[k, :r], B[k, :r], C[k, :r] = al, be, -ga / speed2_scale

    class _Polygon(tc.LinearConstraint):
        def __init__(self) -> None:
            super().__init__()
            self.identical = True
            self.discretization_type = (tc.DiscretizationType.Interpolation if discretization == "interpolation"
                                        else tc.DiscretizationType.Collocation)

        def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
            if len(gridpoints) != N:
                raise ValueError(f"constraint built for {N} grid points, toppra asked for {len(gridpoints)}")
            if discretization == "interpolation":
                # toppra's own conversion: also impose row k+1 at (u_k, x_k + 2Δ u_k)
                return tc.linear_constraint.canlinear_colloc_to_interpolate(
                    A, B, C, np.eye(K), np.zeros(K), None, None, gridpoints, identical=True)
            return A, B, C, np.eye(K), np.zeros(K), None, None

    return _Polygon()


#: Polygons with more rows than this are handed to toppra without their redundant rows
#: (:func:`_essential_rows`); n ≤ 2 polygons have at most 2m + 1 rows, n ≥ 3 ones up to
#: hundreds (the zonotope's facets, most not touching the section).
PRUNE_ROWS = 16


def _essential_rows(hp: HalfPlanes, b_max: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rows of ``hp`` that touch it: those tight (to 1e-9 relative) at one of its
    vertices, the others being redundant; all of them where the vertices are not found
    (an unbounded polygon, no point strictly inside at the speeds² tried, Qhull failing).

    The same polygon, so the same toppra problem, except for toppra's own numerics: its
    seidel 2-D LPs found a five-coordinate arm's controllable set empty at s ≈ 0.2525
    at N = 500, 999, 1000 and 2000 (polygons of 37–229 rows, most redundant), and solve it
    on the essential rows (5–15), T within 1e-3 of the phase plane's at N = 1000.
    Qhull's half-space intersection gives the vertices (from a point inside, half-way up
    from the least to the top speed² ``b_max``, or further up where that is outside;
    ``b_max`` computed here if not given), ~0.2 ms a polygon of 229 rows.
    """
    from scipy.spatial import HalfspaceIntersection, QhullError

    from ..region import top_of

    every = (hp.alpha, hp.beta, hp.gamma)
    top = top_of(hp).b_max if b_max is None else b_max
    if not (np.isfinite(top) and top > 0.0):
        return every
    # a point strictly inside: at a speed² between the least and the top (a least speed
    # set by tilted rows is not known here: the speeds² tried move up towards the top)
    least = hp.speed_band()[0]
    for x in (0.5, 0.75, 0.9, 0.99):
        b = least + x * (top - least)
        lo, hi = hp.accel_bounds(b)
        if lo < hi:
            break
    else:
        return every
    try:
        V = HalfspaceIntersection(np.column_stack([hp.alpha, hp.beta, -hp.gamma]),
                                  np.array([0.5 * (lo + hi), b])).intersections
    except (QhullError, ValueError):
        return every
    if not np.all(np.isfinite(V)):
        return every
    slack = hp.gamma[:, None] - (np.outer(hp.alpha, V[:, 0]) + np.outer(hp.beta, V[:, 1]))
    keep = slack.min(axis=1) <= 1e-9 * (1.0 + np.abs(hp.gamma) + np.abs(V).max())
    return hp.alpha[keep], hp.beta[keep], hp.gamma[keep]


def _toppra_path(path):
    import toppra.interpolator as ti

    class _Path(ti.AbstractGeometricPath):
        def __call__(self, s, order=0):
            return path(s, order)

        @property
        def dof(self):
            return path.dof

        @property
        def path_interval(self):
            return np.array(path.path_interval, float)

    return _Path()


@contextmanager
def _quiet_toppra() -> Iterator[None]:
    """toppra's log below errors, and the deprecation warning of its ``logger.warn``."""
    quiet = logging.getLogger("toppra")
    level = quiet.level
    quiet.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            yield
    finally:
        quiet.setLevel(level)


def _stall(inst, grid: np.ndarray, sd0: float, root: float, sigma: float) -> tuple[float, str]:
    """Where a motion that starts too slowly to reach the end stops: the first grid point
    whose reachable set (toppra's forward pass from the start speed) is empty, and the
    message part naming it; the end (s = 1) where every set is reachable but the end
    speed is not."""
    with _quiet_toppra():  # it warns of the empty set the message names
        X = sigma * np.asarray(inst.compute_reachable_sets(sd0 / root, sd0 / root), float)
    empty = np.nonzero(~np.all(np.isfinite(X), axis=1) | (X[:, 0] > X[:, 1] + 1e-12))[0]
    if empty.size and empty[0] > 0:
        k = int(empty[0]) - 1  # the last reachable point: the motion cannot go on from it
        return float(grid[k]), (f": from the start speed² {sd0 ** 2:.6g} no admissible motion gets past "
                                f"s = {grid[k]:.6g} (it cannot keep moving there)")
    return 1.0, ": the end speed cannot be reached from the start speed"


def solve(problem: Problem, options: ToppraOptions | None = None) -> Solution:
    """Minimum-time profile of ``problem`` computed by toppra on the grid.

    Returns
    -------
    Solution
        With ``stats["discretization"]``; T from toppra's constant-acceleration duration.
        Infeasible where a grid point admits no tensions (exact); failed where toppra's
        controllable sets are empty (a property of its discretization), with the point in
        the message and ``stats["toppra_infeasible_at"]``.
    """
    import toppra
    import toppra.algorithm as ta

    opts = options or ToppraOptions()
    t0 = time.perf_counter()
    N = opts.grid or problem.solver.grid
    grid = np.linspace(0.0, 1.0, N)
    region, g, polys = make_region(problem, grid)
    base = dict(problem=problem.name, method="toppra", allocation=problem.limits.allocation,
                tension_lower=region.lower, tension_upper=region.upper, s=grid)
    bad = [k for k, hp in enumerate(polys) if not hp.feasible]
    if bad:
        k = bad[0]
        s_bad, why = first_inadmissible(region, grid[max(k - 1, 0)], grid[k], polys[k].reason)
        return Solution(status=Status.INFEASIBLE, infeasible_at=s_bad,
                        message=f"no admissible tensions at s = {s_bad:.6g}: {why}",
                        stats={"wall_s": time.perf_counter() - t0}, **base)
    t_region = time.perf_counter() - t0
    mvc = np.array([_top(hp) for hp in polys])
    sigma = _speed2_unit(polys)
    root = np.sqrt(sigma)
    constraint = polygon_constraint(polys, opts.discretization, sigma, mvc)
    inst = ta.TOPPRA([constraint], _toppra_path(problem.path), gridpoints=grid, solver_wrapper="seidel",
                     parametrizer="ParametrizeConstAccel")
    sd0, sd1 = problem.boundary.start_speed_per_s, problem.boundary.end_speed_per_s
    t1 = time.perf_counter()
    free0, free1 = free_ends(problem)
    with _quiet_toppra():  # its warnings repeat what the Solution's message says
        # zero-inertia ends (q′ = 0): the path speed there is free; the fastest profile arrives
        # at (and leaves from) the velocity limit of the end, within toppra's controllable set
        shrink = 1.0 - 1e-9  # stay inside the sets against round-off
        if free1:
            sd1 = np.sqrt(max(end_speed_band(problem, 1.0)[1], 0.0)) * shrink
        if free0:
            K = sigma * inst.compute_controllable_sets(sd1 / root, sd1 / root)
            top0 = min(end_speed_band(problem, 0.0)[1], float(K[0, 1])) if np.all(np.isfinite(K[0])) else 0.0
            sd0 = np.sqrt(max(top0, 0.0)) * shrink
        sdd_vec, sd_vec, _v, _K = inst.compute_parameterization(sd0 / root, sd1 / root, return_data=True)
    t_solve = time.perf_counter() - t1
    code = inst.problem_data.return_code
    stats = {"wall_s": time.perf_counter() - t0, "region_s": t_region, "toppra_s": t_solve,
             "discretization": opts.discretization, "return_code": str(code), "speed2_unit": sigma}
    if sd_vec is None or code != ta.ParameterizationReturnCode.Ok or not np.all(np.isfinite(sd_vec)):
        where, at = "", None
        if _K is not None:  # controllable sets of the backward pass: the first empty one
            K = sigma * np.asarray(_K, float)  # speeds² in 1/s²
            empty = np.nonzero(~np.all(np.isfinite(K), axis=1) | (K[:, 0] > K[:, 1] + 1e-12))[0]
            if empty.size:
                at = float(grid[empty.max()])
                where = f": no state at s = {at:.6g} can reach the end"
            elif sd0 ** 2 > K[0, 1] + 1e-12:  # too fast to stop in time: the obstruction is at the start
                at = 0.0
                where = (f": the start speed² {sd0 ** 2:.6g} is above the controllable set "
                         f"[{K[0, 0]:.6g}, {K[0, 1]:.6g}] at s = 0 (the end cannot be reached from it)")
            elif sd0 ** 2 < K[0, 0] - 1e-12:  # too slow: where the motion stalls (the forward pass)
                at, where = _stall(inst, grid, sd0, root, sigma)
                where += (f" (the controllable set at s = 0, [{K[0, 0]:.6g}, {K[0, 1]:.6g}], lies above the "
                          f"start speed² {sd0 ** 2:.6g})")
        # toppra's controllable sets are those of its discretization, not a proof for the
        # path: on a stress path it found "no state at s = 0.586587" where the phase
        # plane (exact) and convex find a maneuver. So failed, with toppra's point in the
        # message; tens_ocp.solve adds the phase plane's verdict (and its point).
        stats["toppra_infeasible_at"] = at
        return Solution(status=Status.FAILED, infeasible_at=None,
                        message=f"toppra found no admissible profile on its grid "
                                f"({code.value if hasattr(code, 'value') else code}){where}",
                        stats=stats, **base)
    sd = root * np.asarray(sd_vec, float)
    traj = toppra.parametrizer.ParametrizeConstAccel(_toppra_path(problem.path), grid, sd)
    T = float(traj.path_interval[1] - traj.path_interval[0])
    sdd = sigma * np.append(np.asarray(sdd_vec, float), sdd_vec[-1] if len(sdd_vec) else 0.0)
    dt = 2.0 * np.diff(grid) / np.maximum(sd[:-1] + sd[1:], 1e-300)
    t_grid = np.concatenate([[0.0], np.cumsum(dt)])
    # toppra's s̈ is constant on each interval; at grid point k it is the interval k's.
    # The last point has none: its left limit is not constrained there by collocation, so
    # the admissible s̈ nearest to it is reported (end_acceleration) and every returned
    # tension, the last point's too, is checked against the limits.
    if len(sdd_vec) and not free1:
        sdd[-1] = end_acceleration(region, grid[-1], sd[-1] ** 2, sdd[-1])
    return finish_solution(problem, "toppra", grid, g, t_grid, sd, sdd, T, mvc, [], stats, region)


#: toppra's speeds² in units where a typical one is this large (module doc)
TOPPRA_SPEED2 = 1e3


def _speed2_unit(polys) -> float:
    """σ of the module doc: the median, over up to 16 grid points, of the largest |s̈|
    admissible at rest (a profile from rest reaches ṡ² ~ 2|s̈| over the path) over
    :data:`TOPPRA_SPEED2`; 1 where none is finite."""
    pick = np.unique(np.linspace(0, len(polys) - 1, min(len(polys), 16)).astype(int))
    acc = np.array([max(abs(x) for x in polys[k].accel_bounds(0.0)) for k in pick])
    acc = acc[np.isfinite(acc) & (acc > 0)]
    return float(np.median(acc)) / TOPPRA_SPEED2 if acc.size else 1.0


def _top(hp) -> float:
    from ..region import top_of

    return top_of(hp).b_max
