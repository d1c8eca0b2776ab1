"""Pieces every minimum-time method shares: the region of a problem and the final checks."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import brentq

from ..dips import refined_zeros
from ..dynamics import PathDynamics, PathDynamicsGrid
from ..problem import Problem
from ..region import _GEOM_TOL, AdmissibleRegion, HalfPlanes, PolygonStack, top_of
from ..solution import AccelJumps, Solution, Status, SwitchingPoint

__all__ = ["path_dynamics", "region_of", "make_region", "make_region_stack", "region_on_grid", "allocate_profile",
           "finish_solution", "violation_tolerance", "rank_loss", "RankLoss", "free_ends", "end_speed_band",
           "boundary_diagnosis", "grid_rank_loss", "interior_rest", "rank_scale", "RANK_RTOL"]

RANK_RTOL = 1e-9
"""G has lost rank where its smallest singular value is at most this times the largest
singular value of G along the whole path (a G that vanishes uniformly, tendons aligned
with the bars, keeps full rank relative to itself)."""

_RANK_SAMPLES = 401  # uniform samples of the continuous rank check (ends included)
_DIP = 0.05  # sampled local minima of σ_min/scale below this are refined on the path
_ZERO_VELOCITY_RTOL = 1e-9  # |q′| at an end below this times max |q′|: a zero-inertia end


def region_of(problem: Problem) -> AdmissibleRegion:
    """The admissible region of ``problem`` with its limits and allocation (centre t_d)."""
    lo, hi = problem.tension_bounds()
    return AdmissibleRegion(path_dynamics(problem), lo, hi, problem.limits.allocation,
                            center=(lo + hi) / 2.0)


@dataclass(frozen=True)
class RankLoss:
    """Where G loses rank along the path (see :func:`rank_loss`).

    Attributes
    ----------
    s : float
        Path point of the smallest ``σ_min(G(s))``.
    sigma_min, scale : float
        That singular value and the largest singular value of G along the path.
    """

    s: float
    sigma_min: float
    scale: float
    too_few_tendons: tuple[int, int] | None = None
    """``(m, n)`` when the network has fewer tendons than coordinates (rank lost everywhere)."""
    mass_singular: bool = False
    """M(q) is singular there too (relative to its largest eigenvalue along the path, as
    G's rule): the coordinates are."""

    @property
    def message(self) -> str:
        """``no admissible tensions at s = …: <reason>``, the verdict every method reports."""
        return f"no admissible tensions at s = {self.s:.6g}: {self.reason}"

    @property
    def reason(self) -> str:
        if self.too_few_tendons is not None:
            m, n = self.too_few_tendons
            return (f"G loses rank everywhere: {m} tendon{'s' if m != 1 else ''} for {n} coordinates "
                    "(at least n tendons, and more for a self-stress, are needed to produce every "
                    "generalized force)")
        text = (f"G loses rank (smallest singular value {self.sigma_min:.3g} vs {self.scale:.3g} along "
                "the path): the tendons cannot produce every generalized force there")
        if self.mass_singular:
            text += ("; so does the mass matrix M(q): the coordinates are singular there, not the tendon "
                     "network (a 3-D bar's θ has no effect at φ = ±90°, where its direction "
                     "[cθ cφ, sθ cφ, −sφ] is vertical): choose a path or bar angles that avoid it")
        return text


def rank_loss(problem: Problem) -> RankLoss | None:
    """The first path point where G(s) loses rank, on the continuous path, or None.

    Every method and ``tens-ocp show`` use this one verdict, so that it does not depend on
    which grid a method samples. σ_min(G(s)) is sampled at 401 uniform points; each
    sampled local minimum below 5 % of the scale, or at most twice its change to a
    neighbouring sample (:func:`tens_ocp.dips.refined_zeros`), is refined by golden-section
    search in the bracket of its two neighbouring samples (to ~1e-16 in s), so that a
    singular configuration between samples (σ_min ∝ |s − s*|, a V-shaped dip) is found. Rank is lost where
    ``σ_min ≤ RANK_RTOL · scale``. Cached on the problem.
    """
    return problem.cached("rank_loss", lambda: _rank_loss(problem))


def rank_scale(problem: Problem) -> float:
    """The scale of the rank rule: the largest singular value of G(s) on the 401 samples
    of :func:`rank_loss` (G has lost rank where ``σ_min ≤ RANK_RTOL · rank_scale``).
    ``tens-ocp show`` counts the rank of its samples with the same threshold."""
    return float(_rank_samples(problem)[1][:, 0].max())


def _rank_samples(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """``(s, σ(G(s)))`` on the 401 uniform samples of the rank check, the n singular values
    of each descending (cached on the problem)."""
    def sample() -> tuple[np.ndarray, np.ndarray]:
        grid = np.linspace(0.0, 1.0, _RANK_SAMPLES)
        return grid, _singular_values(path_dynamics(problem).evaluate(grid).G)

    return problem.cached("rank_samples", sample)


def _rank_loss(problem: Problem) -> RankLoss | None:
    dyn = path_dynamics(problem)
    if problem.model.m < problem.model.n:
        return RankLoss(0.0, 0.0, 0.0, (problem.model.m, problem.model.n))
    grid, sv = _rank_samples(problem)  # (K, n), descending, zeros when m < n
    scale = float(sv[:, 0].max())
    smin = sv[:, -1]
    found: list[RankLoss] = []
    if not scale > 0 or not np.all(np.isfinite(sv)):
        bad = int(np.argmax(~np.isfinite(smin) | (smin <= 0))) if scale > 0 else 0
        found.append(RankLoss(float(grid[bad]), float(smin[bad]) if np.isfinite(smin[bad]) else 0.0,
                              scale if np.isfinite(scale) else 0.0))
    else:
        def sigma_min(s: float) -> float:
            return float(_singular_values(dyn.at(s)[3][None])[0, -1])

        found += [RankLoss(x, v, scale)
                  for x, v in refined_zeros(grid, smin, sigma_min, RANK_RTOL * scale, dip=_DIP * scale)]
    if not found:
        return None
    first = min(found, key=lambda r: r.s)
    return replace(first, mass_singular=_mass_singular(problem, first.s))


def _mass_singular(problem: Problem, s: float) -> bool:
    """Is M(q(s)) singular by the rank rule of G: ``λ_min ≤ RANK_RTOL ·`` the largest
    eigenvalue of M along the path (on the rank check's samples; a path-wide scale, as
    G's, so that one coordinate whose inertia vanishes counts too)?"""
    from ..gridmap import map_eval

    grid = np.append(np.linspace(0.0, 1.0, _RANK_SAMPLES), min(max(s, 0.0), 1.0))
    M = map_eval(problem.model.M, problem.path.evaluate(grid)[0])[0]
    lam = np.linalg.eigvalsh(0.5 * (M + np.swapaxes(M, 1, 2)))
    scale = float(lam[:, -1].max())
    return bool(np.all(np.isfinite(lam)) and scale > 0 and lam[-1, 0] <= RANK_RTOL * scale)


def interior_rest(problem: Problem) -> float | None:
    """The first path point strictly inside the path where it is at rest in the coordinates
    (``q′ = 0``, e.g. where it reverses), or None.

    There q̇ = q′ṡ = 0 whatever ṡ: the structure must stop, but nothing in the path-speed
    profile makes it. Between grid points (or integration stages) a profile passes such a
    point at any speed, and near it ``b ∝ (s − s*)⁻²`` keeps q̈ bounded: the structure
    arrives with a finite velocity and leaves with the opposite one, a jump that only an
    unbounded force can make, and T comes out below the true minimum (measured 7 % on a
    retraced two-link-arm line). |q′| is sampled and refined as in :func:`rank_loss`;
    ``|q′| ≤ 1e-9 · max |q′|`` counts as zero (as at the ends, :func:`free_ends`), more than
    1e-9 from either end. Cached on the problem.
    """
    return problem.cached("interior_rest", lambda: _interior_rest(problem))


def _interior_rest(problem: Problem) -> float | None:
    grid, dq = _path_speeds(problem)
    scale = float(dq.max(initial=0.0))

    def speed(s: float) -> float:
        return float(np.linalg.norm(problem.path.evaluate(np.array([min(max(s, 0.0), 1.0)]))[1]))

    dips = refined_zeros(grid, dq, speed, _ZERO_VELOCITY_RTOL * scale, dip=_DIP * scale)
    inside = [x for x, _ in dips if 1e-9 < x < 1.0 - 1e-9]
    if scale > 0:
        inside += _rest_beside_end(problem, grid, dq, scale)
    return min(inside) if scale > 0 and inside else None


def _rest_beside_end(problem: Problem, grid: np.ndarray, dq: np.ndarray, scale: float) -> list[float]:
    """Rest points inside the first or last sample interval of a path at rest at that end.

    The end's zero of |q′| hides one beside it from :func:`~tens_ocp.dips.refined_zeros`
    (one sampled minimum, at the end): a clamped spline that overshoots its first waypoint
    reverses 0.0019 from the start, |q′| 1.4e-8 of its largest between (found by a stress
    round; the solvers then crashed or took a minute). The coordinate moving fastest at
    the interval's inner sample changes sign inside it there: its root is refined (Brent)
    and counts if the whole q′ vanishes there (the rule of the other rest points)."""
    found = []
    tol = _ZERO_VELOCITY_RTOL * scale
    for end, inner in ((0, 1), (grid.size - 1, grid.size - 2)):
        if dq[end] > tol:
            continue
        a, c = float(grid[end]), float(grid[inner])
        j = int(np.argmax(np.abs(problem.path(c, 1))))

        def comp(x: float) -> float:
            return float(problem.path(x, 1)[j])

        near = a + 1e-6 * (c - a)  # beside the end's own zero
        f_near, f_inner = comp(near), comp(c)
        if f_near == 0.0 or np.sign(f_near) == np.sign(f_inner):
            continue
        x = float(brentq(comp, near, c, xtol=1e-16, rtol=4 * np.finfo(float).eps))
        if float(np.linalg.norm(problem.path(x, 1))) <= tol and 1e-9 < x < 1.0 - 1e-9:
            found.append(x)
    return found


def _singular_values(G: np.ndarray) -> np.ndarray:
    """The n singular values of each (n, m) matrix of the stack G, descending: the SVD gives
    min(n, m) of them, so with fewer tendons than coordinates (m < n) the missing ones are
    the zeros of the rank deficit."""
    sv = np.linalg.svd(G, compute_uv=False)
    n = G.shape[1]
    if sv.shape[1] < n:
        sv = np.concatenate([sv, np.zeros((sv.shape[0], n - sv.shape[1]))], axis=1)
    return sv


def free_ends(problem: Problem) -> tuple[bool, bool]:
    """Is the path at rest in the coordinates at its start and at its end (``q′ = 0``)?

    There u = M q′ = 0 (a zero-inertia point): the path acceleration does not act on the
    structure, the tendons bound ṡ² alone, and q̇ = q′ ṡ = 0 whatever ṡ. A boundary path
    speed there is no condition on the motion, so the methods leave it free (up to the
    velocity limit). ``|q′| ≤ 1e-9 · max |q′|`` on 401 samples counts as zero.
    """
    dq = _path_speeds(problem)[1]
    tol = _ZERO_VELOCITY_RTOL * float(dq.max(initial=0.0))
    return bool(dq[0] <= tol), bool(dq[-1] <= tol)


def _path_speeds(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """``|q′(s)|`` on 401 uniform samples, ``(s, |q′|)`` (cached on the problem: the
    checks of :func:`free_ends` and :func:`interior_rest` share it)."""
    def sample() -> tuple[np.ndarray, np.ndarray]:
        grid = np.linspace(0.0, 1.0, _RANK_SAMPLES)
        return grid, np.linalg.norm(problem.path.evaluate(grid)[1], axis=1)

    return problem.cached("path_speeds", sample)


def end_speed_band(problem: Problem, s: float) -> tuple[float, float]:
    """``(b_lo, b_hi)``: the admissible speeds² at a zero-inertia end ``s`` (0 or 1).

    There u = 0 and the polygon's rows bound b alone (``β b ≤ γ``); ``b_lo > b_hi`` if no
    speed is admissible. Used by the grid methods, whose transcriptions have no tendon
    constraint at the end node itself.
    """
    hp = region_of(problem).halfplanes_from(*path_dynamics(problem).at(s))
    return hp.speed_band() if hp.feasible else (0.0, -1.0)


def boundary_diagnosis(problem: Problem) -> tuple[float, str] | None:
    """Why no maneuver can exist, judged at the path's two ends alone, or None.

    Checks, on the exact polygons at s = 0 and s = 1: that tensions exist there at all; that
    the given start and end states (s, ṡ) are admissible (skipped at a zero-inertia end,
    where ṡ is free, :func:`free_ends`); that a start from rest can move forward and an end
    at rest can be held. Returns ``(s, reason)`` for the first failing check.
    :func:`tens_ocp.solve` runs it before any method, and the phase-plane solver again for
    direct calls of its module. Cached on the problem per limits and boundary speeds (the
    cache is shared with :meth:`Problem.with_limits` variants).
    """
    return problem.cached(("boundary_diagnosis", problem.limits, problem.boundary),
                          lambda: _boundary_diagnosis(problem))


def first_inadmissible(region: AdmissibleRegion, lo: float, hi: float, why: str,
                        tol: float = 1e-12) -> tuple[float, str]:
    """Where a stretch without admissible tensions begins, to ``tol``, between ``lo`` (a
    point with admissible tensions, or ``hi`` itself at the path's start) and ``hi`` (one
    without, whose polygon's reason is ``why``), with the polygon's reason there.

    Bisected on the exact polygons (nonempty or not), so that the point the methods
    report does not move with their grid (it did: 0.44898, 0.44221, 0.44144 at grids 50,
    200, 1000 on a two-link arm, against 0.440989), as the rank check's point does not
    either (:func:`rank_loss`).
    """
    lo, hi = float(lo), float(hi)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        hp = region.halfplanes(mid)
        if hp.feasible:
            lo = mid
        else:
            hi, why = mid, hp.reason or why
    return hi, why


def _boundary_diagnosis(problem: Problem) -> tuple[float, str] | None:
    region = region_of(problem)
    dyn = path_dynamics(problem)
    free = free_ends(problem)
    speeds = (problem.boundary.start_speed_per_s, problem.boundary.end_speed_per_s)
    polys = {s: region.halfplanes_from(*dyn.at(s)) for s in (0.0, 1.0)}
    for s, v, label, is_free in ((0.0, speeds[0], "start", free[0]), (1.0, speeds[1], "end", free[1])):
        hp = polys[s]
        if not hp.feasible:
            where, why = (s, hp.reason) if s == 0.0 else _first_without_tensions(problem, region, hp.reason)
            return where, f"no admissible tensions at s = {where:.6g}: {why}"
        if is_free:
            continue
        b = v ** 2
        lo, hi = hp.accel_bounds(b)
        if lo - hi > _section_slack(lo, hi, b):
            top = top_of(hp).b_max
            hint = (f"the largest admissible speed there is {np.sqrt(top):.6g} 1/s" if b > top else
                    f"no tensions within the limits hold the structure there at that speed with "
                    f"allocation '{region.allocation}'")
            return s, f"the {label} state (s = {s:g}, ṡ = {v:.6g} 1/s) is not admissible: {hint}"
    gravity = any(problem.model_spec.gravity_m_per_s2)
    if speeds[0] == 0.0 and not free[0]:
        lo, hi = polys[0.0].accel_bounds(0.0)
        if hi <= _round_off(lo, hi):
            why = "against gravity" if gravity else "the tendons' forces at rest push it backwards or not at all"
            return 0.0, ("the structure cannot start from rest: the largest path acceleration at s = 0 is "
                         f"{hi + 0.0:.6g}{_ZERO if hi > 0 else ''} <= 0 (the tendons cannot move it forward: {why})")
    if speeds[1] == 0.0 and not free[1]:
        lo, hi = polys[1.0].accel_bounds(0.0)
        if lo >= -_round_off(lo, hi):
            return 1.0, ("the structure cannot come to rest at s = 1: the smallest path acceleration there "
                         f"is {lo + 0.0:.6g}{_ZERO if lo < 0 else ''} >= 0 (the end configuration cannot be held, "
                         "or the tendons cannot decelerate the motion into it)")
    return None


_ZERO = " (zero to round-off)"


def _first_without_tensions(problem: Problem, region: AdmissibleRegion, why: str) -> tuple[float, str]:
    """Where the first stretch without admissible tensions begins, for a path whose end
    has none (the start has): its first sample of the rank check's 401 without any
    (s̈, ṡ² ≥ 0), located to 1e-12 by :func:`first_inadmissible`; the end itself if no
    sample before it lacks tensions (a stretch between samples, or the end alone).

    Each sample is one feasibility LP of ``G t = u s̈ + v₂ ṡ² + v₀`` with t in the box
    (allocation "inf", :meth:`~tens_ocp.region.AdmissibleRegion.has_tensions`; the
    samples from the start up to the first without, and the bisection on the same LP),
    or the closed-form polygons (allocation "2"), not a whole polygon. Measured on
    tube-mcmp stress files (round 14): all methods had reported "no admissible tensions
    at s = 1" where LPs find none from s = 0.0195, 0.0738 (and again tensions on
    [0.28, 0.88]) and 0.4633.
    """
    grid = np.linspace(0.0, 1.0, _RANK_SAMPLES)
    pd = path_dynamics(problem)
    dyn = pd.evaluate(grid)
    if region.allocation == "2":
        empty = ~region.polygons_from(dyn.u, dyn.v2, dyn.v0, dyn.G).feasible
        k = int(np.argmax(empty[:-1])) if empty[:-1].any() else None
    else:  # from the start, up to the first sample without (an LP each, ~5 ms)
        k = next((j for j in range(grid.size - 1)
                  if not region.has_tensions(dyn.u[j], dyn.v2[j], dyn.v0[j], dyn.G[j])), None)
    if k is None or k == 0:
        return (1.0, why) if k is None else (0.0, why)
    if region.allocation == "2":
        return first_inadmissible(region, grid[k - 1], grid[k], why)
    lo, hi = float(grid[k - 1]), float(grid[k])  # bisected on the LP, as first_inadmissible on polygons
    while hi - lo > 1e-12:
        mid = 0.5 * (lo + hi)
        if region.has_tensions(*pd.at(mid)):
            lo = mid
        else:
            hi = mid
    hp = region.halfplanes(hi)
    return hi, (hp.reason if not hp.feasible and hp.reason else why)


def _section_slack(lo: float, hi: float, b: float) -> float:
    """How far the bounds of a polygon's section at speed² ``b`` may cross (lo > hi) and
    still be one admissible point: the region's slack on its normalized rows,
    ``_GEOM_TOL`` (1 + |b| + |a|). A section that is a single point, such as s̈ = 0 at rest
    where no tendon can accelerate or brake (t = 0 only), comes out crossed by round-off
    (2.6e-12 > -1.0e-12 on a tube-mcmp's end, which was then called a state that no
    tensions hold)."""
    size = max([abs(x) for x in (lo, hi) if np.isfinite(x)], default=0.0)
    return _GEOM_TOL * (1.0 + abs(b) + size) if np.isfinite(lo) and np.isfinite(hi) else 0.0


def _round_off(lo: float, hi: float) -> float:
    """What counts as zero in an acceleration bound at rest: 1e-12 of the larger finite
    bound's size. A bound that is zero in exact arithmetic (e.g. tendons that can only
    accelerate: the deceleration at rest is 0, computed as ~1e-16) must not pass for a
    strict one: from rest, a curve with ``a_lo(s, b) = O(b)`` never leaves ``b = 0``
    (the end is approached in infinite time; measured T ~ 1e149 s before this test)."""
    size = max([abs(x) for x in (lo, hi) if np.isfinite(x)], default=0.0)
    return 1e-12 * max(size, 1e-300)


def path_dynamics(problem: Problem) -> PathDynamics:
    """The problem's :class:`PathDynamics`, built once and cached on the problem."""
    return problem.cached("dynamics", lambda: PathDynamics(problem.model, problem.path))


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
    lost = {k: HalfPlanes(np.zeros(0), np.zeros(0), np.zeros(0), False, loss.reason)
            for k, loss in grid_rank_loss(g)}
    return region, g, lost


def grid_rank_loss(g: PathDynamicsGrid) -> list[tuple[int, RankLoss]]:
    """The grid points where G loses rank (``σ_min ≤ RANK_RTOL ·`` the largest singular
    value along the grid; every point if G vanishes), with their :class:`RankLoss`.

    The methods' own check on their grid, for direct calls of a method module;
    :func:`tens_ocp.solve` first applies :func:`rank_loss` on the continuous path.
    """
    sv = _singular_values(g.G)  # (N, n), descending
    scale = float(sv[:, 0].max(initial=0.0))
    return [(int(k), RankLoss(float(g.s[k]), float(sv[k, -1]), scale))
            for k in np.nonzero(sv[:, -1] <= RANK_RTOL * scale)[0]]


def end_acceleration(region: AdmissibleRegion, s_end: float, b_end: float, a_left: float,
                     fallback: float | None = None) -> float:
    """The path acceleration reported at an end point of a piecewise-constant profile.

    A grid method's s̈ is constant on each interval; an end point's value is the adjacent
    interval's (``a_left``), which the method may constrain elsewhere on that interval
    (the convex transcription at its midpoint). At the end state
    (s_end, b_end) that value can lie outside the admissible range (gravity changes along
    the interval), which would report tensions outside the limits there. The point value
    is a convention of the profile (it changes neither T nor the motion), so the
    admissible s̈ at the end state nearest to ``a_left`` is reported; where the end state
    admits none, ``fallback`` (default ``a_left``; the check then says so).
    """
    if region.point_certified:  # n ≥ 3, "inf": one allocation tells whether a_left is admissible
        if region.certify(*region.dynamics.at(float(s_end)), np.array([[float(a_left), float(b_end)]])):
            return float(a_left)  # (the exact polygon costs LPs: 0.15 s on the 12-coordinate helix)
    lo, hi = region.accel_bounds(float(s_end), float(b_end))
    if not lo <= hi:
        return float(a_left if fallback is None else fallback)
    return float(min(max(a_left, lo), hi))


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
    jumps: AccelJumps | None = None,
) -> Solution:
    """Allocate tensions along the profile, check the limits and build the Solution.

    ``checked`` masks the grid points where the method enforces the limits (all by default);
    ``jumps``: the jumps of s̈ between the grid points, if the method knows them.
    """
    alloc = problem.limits.allocation
    tensions, viol = allocate_profile(problem, g, sd, sdd, alloc, checked)
    tol = violation_tolerance(region.upper)
    ok = np.isfinite(T) and viol <= tol
    if ok:
        msg = f"minimum time {T:.6g} s"
    elif not np.isfinite(T):
        msg = f"the profile's time is not finite (T = {T}): it does not reach the end"
    else:
        msg = f"profile violates the tendon limits by {viol:.3g} N (> {tol:.3g} N): not admissible"
    return Solution(
        problem=problem.name, method=method, status=Status.OK if ok else Status.FAILED, message=msg,
        T=float(T) if ok else float("nan"), s=grid, t=t_grid, sd=sd, sdd=sdd, q=g.q,
        tensions=tensions, tension_lower=region.lower, tension_upper=region.upper, max_violation=viol,
        mvc=mvc, switching_points=switches, allocation=alloc, stats=stats, source=problem,
        accel_jumps=jumps if ok else None,
    )
