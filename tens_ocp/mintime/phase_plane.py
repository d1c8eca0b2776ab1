"""Phase-plane switching-point minimum-time solver (seed §5, Theorem 2, Corollary 2).

The profile ``b(s) = ṡ²`` is built in the (s, b) plane from curves of maximum
acceleration ``b′ = 2 a_max(s, b)`` and maximum deceleration ``b′ = 2 a_min(s, b)``
(Bobrow et al. 1985; Shin & McKay 1985), integrated by an adaptive Runge–Kutta method
(DOP853) on the continuous path, with the admissible region evaluated exactly at every
stage point:

1. **Backward pass.** From the end state, integrate ``a_min`` backwards. Where the curve
   reaches the maximum velocity curve (MVC), follow the MVC backwards while it is
   controllable (``2 a_lo(s) ≤ MVC′(s)`` at the top of the polygon) and start a new
   deceleration curve at the first point where it is not: a tangent, discontinuity or
   singular (zero-inertia) switching point (Slotine & Yang 1989; Pfeiffer & Johanni 1987).
   The result is the upper boundary B(s) of the states from which the end is reachable.
2. **Forward pass.** From the start state, integrate ``a_max`` until the curve meets B,
   follow B (deceleration curves and MVC arcs) to its next switching point and accelerate
   again. The lower envelope of these curves is the minimum-time profile.

The time is ``T = ∫ ds / √b``, integrated by Gauss–Legendre quadrature on the dense
outputs, with the substitution ``s = s₀ + w²`` at rest points where ``b = 0``.

Where the polygon has a closed form (allocation "inf" with n ≤ 2, or "2" with n ≤ 6)
each DOP853 try is one call of a compiled CasADi Function (:mod:`.compiled_bounds`), and
the steps whose stage points come near a special case are taken on the exact polygons.
Where the polygon row that bounds s̈ changes inside a try, or the try leaves the polygon
(a kink of the right-hand side, which DOP853's error estimate does not see and its step
control passes only by many rejections), the try is retried up to the kink.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.integrate import DOP853
from scipy.optimize import brentq, minimize_scalar
# DOP853's dense output and step size control, for the compiled steps (scipy internals)
from scipy.integrate._ivp.rk import MAX_FACTOR as _MAX_FACTOR
from scipy.integrate._ivp.rk import MIN_FACTOR as _MIN_FACTOR
from scipy.integrate._ivp.rk import SAFETY as _SAFETY
from scipy.integrate._ivp.rk import Dop853DenseOutput, rk_step

from ..problem import Problem
from ..region import _ALPHA_ZERO, RANK1_RTOL, AdmissibleRegion, HalfPlanes, Top, strip_section, top_of
from ..solution import AccelJumps, Solution, Status, SwitchingPoint
from .arcs import ArcResult, integrate_arc
from .compiled_bounds import ROW_C, CompiledBounds
from .common import (boundary_diagnosis, end_speed_band, finish_solution, first_inadmissible, free_ends,
                     region_on_grid)

__all__ = ["PhasePlaneOptions", "solve"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PhasePlaneOptions:
    """Options of the phase-plane solver.

    Attributes
    ----------
    grid : int or None
        Output grid points (and MVC scan resolution); the problem's default if None.
    rtol, atol : float
        Tolerances of the DOP853 integration of the switching curves.
    max_arcs : int
        Safety limit on the number of switching curves.
    compiled : bool
        Take the integration steps with compiled CasADi Functions where the polygon has a
        closed form (allocation "inf" with n ≤ 2, or "2" with n ≤ 6; :mod:`.compiled_bounds`).
        False takes every step on the exact polygons built by numpy: the same numbers to
        round-off, slower.
    """

    grid: int | None = None
    rtol: float = 1e-10
    atol: float = 1e-12
    max_arcs: int = 200
    compiled: bool = True

    def __post_init__(self) -> None:
        if self.grid is not None and self.grid < 2:
            raise ValueError(f"grid must be >= 2, got {self.grid}")
        if not (0 < self.rtol < 1e-2 and 0 < self.atol < 1e-2):
            raise ValueError(f"rtol and atol must lie in (0, 1e-2), got {self.rtol}, {self.atol}")
        if self.max_arcs < 1:
            raise ValueError(f"max_arcs must be >= 1, got {self.max_arcs}")


_NO_POINTS = np.zeros(0)
# Deferred certification (allocation "inf", n ≥ 3): the first batch of a switching curve is
# certified after this many queries, each later one after twice as many while they hold.
# Small enough that a curve started with the wrong facets goes back only a few steps
# (after a wrong answer the batches start small again), large enough that the fixed cost
# of a batched allocation (~1.5 ms) is shared by many queries.
_FIRST_BATCH = 32
_MAX_REWINDS = 50  # then every query of the curve is certified as it is made
# A retried step's points are predicted from its first stage t + c₁h to |Δs| ≲ ulp/c₁ ≈ 2e-15;
# answering a query within 1e-14 of one changes the right-hand side by ~1e-14 · |∂ₛ log a|,
# orders below the integration tolerance (rtol 1e-10).
_NEAR = 1e-14


class _Oracle:
    """Exact region queries at arbitrary s, with small caches (ODE stages repeat s).

    For allocation "inf" with n ≥ 3 a query does not build the whole polygon: the bounds
    come from the remembered zonotope facets (an outer polygon) and are certified by
    allocating at the one or two points that answer the query (exact when admissible;
    otherwise the cutting facet is learnt and the query repeated).
    """

    def __init__(self, region: AdmissibleRegion, compiled: bool = True) -> None:
        self.region = region
        self._cache: dict[float, HalfPlanes] = {}
        self._cand: dict[float, tuple[int, HalfPlanes | None, tuple]] = {}
        self.evaluations = 0
        self.certified_queries = 0
        self.tries = 0  # Runge–Kutta tries of _PredictingDOP853._certified_step
        self.kink_retries = 0  # tries retried up to a kink (:meth:`kinks`, :func:`_row_switches`)
        self.deferred = False  # record the points to certify instead of certifying each query
        # (step mark, path dynamics, points, the candidate's facet normals)
        self._pending: list[tuple[int, tuple, np.ndarray, np.ndarray | None]] = []
        self._try_start = 0  # where the current Runge–Kutta try's queries begin in _pending
        self._log: list[tuple[float, float, HalfPlanes]] = []  # the try's (s, b, candidate), for kinks()
        self._grid_cands: tuple = (None, {})  # (grid, candidate polygon per grid point) of certified_on_grid
        self._mark = 0
        self._batch = _FIRST_BATCH
        self._arc_rewinds = 0
        self.rewinds = 0
        self._near = _NO_POINTS
        self._fast: CompiledBounds | None | bool = False if compiled else None  # built on first use
        self.end_margin: tuple[float, float, float] = (np.nan, np.nan, np.nan)  # (s, b, margin)

    @property
    def fast(self) -> CompiledBounds | None:
        """The region's compiled bounds and steps (allocation "inf" with n ≤ 2, or "2" with
        n ≤ 6), else None."""
        if self._fast is False:
            self._fast = CompiledBounds.for_region(self.region)
        return self._fast

    def hp(self, s: float) -> HalfPlanes:
        """The exact polygon at ``s`` (or a predicted point's within ``_NEAR``); raises
        :class:`_NoTensions` where the polygon at ``s`` itself is empty."""
        s = float(min(max(s, 0.0), 1.0))
        hp = self._cache.get(s)
        if hp is None:
            hp = self._near_hp(s)
            if hp is not None:
                return hp
            hp = self._keep(s, self.region.halfplanes(s))
        if not hp.feasible:  # no tensions at any speed here: no maneuver along the path
            raise _NoTensions(s, hp.reason)
        return hp

    def _keep(self, s: float, hp: HalfPlanes) -> HalfPlanes:
        """Remember the exact polygon ``hp`` built at ``s`` (counted in ``evaluations``)."""
        self.evaluations += 1
        if len(self._cache) > 4096:
            self._cache.clear()
        self._cache[s] = hp
        return hp

    def _near_point(self, s: float) -> float | None:
        """The approximately predicted point within ``_NEAR`` of ``s``, if any."""
        near = self._near
        if near.size == 0:
            return None
        j = int(np.argmin(np.abs(near - s)))
        return float(near[j]) if abs(near[j] - s) <= _NEAR else None

    def _near_hp(self, s: float) -> HalfPlanes | None:
        """The polygon of an approximately predicted point within ``_NEAR`` of ``s``."""
        x = self._near_point(s)
        return None if x is None else self._cache.get(x)

    def _dynamics_many(self, s: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(u, v2, v0, G)`` at the points ``s`` (one mapped evaluation, :func:`map_eval`)."""
        g = self.region.dynamics.evaluate(s)
        return g.u, g.v2, g.v0, g.G

    def cached(self, s: float) -> bool:
        """Is the polygon at ``s`` already built?"""
        return float(min(max(s, 0.0), 1.0)) in self._cache

    def prefetch(self, s: np.ndarray, approximate: bool = False, b: np.ndarray | None = None,
                 start: float | None = None) -> None:
        """Build the polygons at points about to be queried in one batch (the stage
        abscissae of the next Runge–Kutta step): one mapped evaluation of the path dynamics
        and one stacked polygon build instead of one of each per point.

        ``approximate`` points (a retried step, known to ~1e-15) also serve queries within
        ``_NEAR`` of them until the next prefetch. With certified queries (allocation
        "inf", n ≥ 3; their steps announce every try exactly) the candidate polygons are
        prefetched instead; ``b``, speeds² spanning the step's queries, lets the points
        inside the step get only the facets that may bind there (``screen`` of
        :meth:`~tens_ocp.region.AdmissibleRegion.candidate_halfplanes_many`), with the
        polygon at the step's ``start`` as the screen's near end where it has them all.
        """
        pts = np.clip(np.asarray(s, float), 0.0, 1.0)
        self._near = pts if approximate else _NO_POINTS
        if self.region.point_certified:
            self._prefetch_candidates(pts, b, start)
            return
        new = sorted(set(pts.tolist()) - self._cache.keys())
        if len(new) < 2:
            return
        u, v2, v0, G = self._dynamics_many(np.array(new))
        hps = self.region.polygons_from(u, v2, v0, G).halfplanes(with_tops=False, with_floats=True)
        if len(self._cache) > 4096:
            self._cache.clear()
        self._cache.update(zip(new, hps))
        self.evaluations += len(new)

    def _prefetch_candidates(self, pts: np.ndarray, b: np.ndarray | None = None, start: float | None = None) -> None:
        """Candidate polygons (remembered facets) at the points, built in one batch (the
        new points screened by the speeds² ``b``, see :meth:`prefetch`)."""
        version = self.region.facet_version
        todo = sorted(x for x in set(pts.tolist()) if self._cand.get(x, (None,))[0] != version)
        if len(todo) < 2 or not self.region.knows_facets:
            return
        # points seen before (facets learnt since, a step asked again after a rewind): their
        # path dynamics are kept; all the points are screened together (or, without
        # screening, the stale ones reuse their earlier facet normals)
        stale = [x for x in todo if x in self._cand]
        new = [x for x in todo if x not in self._cand]
        data = {x: self._cand[x][2] for x in stale}
        if new:
            u, v2, v0, G = self._dynamics_many(np.array(new))
            data.update((x, (u[k], v2[k], v0[k], G[k])) for k, x in enumerate(new))
        if start is not None:  # the screen's ends: the points nearest to and farthest from the step's start
            todo.sort(key=lambda x: abs(x - start))
        groups = [(todo, None)] if b is not None else [(new, None), (stale, [self._cand[x][1] for x in stale])]
        at_start = None if start is None else self._at_step_start(start, version)
        built = []
        for xs, previous in groups:
            if not xs:
                continue
            u, v2, v0, G = (np.stack(a) for a in zip(*(data[x] for x in xs)))
            hps = self.region.candidate_halfplanes_many(u, v2, v0, G, previous=previous, screen=b, start=at_start)
            built += [(x, hp, data[x]) for x, hp in zip(xs, hps)]
        if len(self._cand) > 4096:
            self._cand.clear()
        for x, hp, data in built:
            self._cand[x] = (version, hp, data)

    def _at_step_start(self, start: float, version: int) -> HalfPlanes | None:
        """The current candidate polygon at a step's start (its key: see
        :meth:`_PredictingDOP853._start_key`)."""
        got = self._cand.get(start)
        return got[1] if got is not None and got[0] == version else None

    def _candidate(self, s: float, full: bool = False) -> tuple[HalfPlanes | None, tuple]:
        """The candidate polygon at ``s`` and the path dynamics there; ``full``: with every
        remembered facet (not a step's screened subset, for queries other than the
        acceleration bounds at the step's speeds²)."""
        s = float(min(max(s, 0.0), 1.0))
        got = self._cand.get(s)
        if got is not None and got[0] == self.region.facet_version and not (
                full and got[1] is not None and got[1].__dict__.get("_partial")):
            return got[1], got[2]
        data = got[2] if got is not None else self.region.dynamics.at(s)
        # an earlier polygon here (a screened one too) lends the normals of its facets
        hp = self.region.candidate_halfplanes(*data, previous=None if got is None else got[1])
        if len(self._cand) > 4096:
            self._cand.clear()
        self._cand[s] = (self.region.facet_version, hp, data)
        return hp, data

    def _certified(self, s: float, query, full: bool = False):
        """Run ``query(hp) -> (answer, points)`` on certified candidates, else on the exact
        hp (``full``: see :meth:`_candidate`)."""
        if self.region.point_certified and s not in self._cache:
            for attempt in range(6):
                # a failed certification with nothing new learnt: every facet, not a screen's
                hp, data = self._candidate(s, full or attempt > 0)
                if hp is None or not hp.feasible:
                    break
                answer, points = query(hp)
                if points is None:  # nothing to certify (e.g. outside the outer polygon)
                    return answer
                if points.size == 0 and query is _top_query:  # unbounded: exact for a strip
                    points = strip_section(hp, data[0], data[1])
                if points is None or points.size == 0:  # unbounded: the exact polygon decides
                    break
                if self.deferred:
                    self._pending.append((self._mark, data, points, hp.__dict__.get("_normals")))
                    return answer
                version = self.region.facet_version
                if self.region.certify(*data, points):
                    self.certified_queries += 1
                    return answer
                if self.region.facet_version == version and not hp.__dict__.get("_partial"):
                    # nothing learnt, every facet asked: the same candidate would fail again
                    # (points next to a zero-inertia end, whose rows' round-off ~ε/|u| exceeds
                    # the certification's 1e-9: a free bar on a clamped spline had tried its
                    # 926 such queries six times each, 2.4 s of its 5 s solve)
                    break
        return query(self.hp(s))[0]

    def defer(self, on: bool) -> None:
        """Start (or end) deferring the certification of the queries of one switching curve
        to :meth:`check` (the :class:`~.arcs.Checkpoints` of :func:`.arcs.integrate_arc`)."""
        self.deferred, self._pending = on, []
        self._batch, self._arc_rewinds = _FIRST_BATCH, 0

    def mark(self, steps: int) -> None:
        """The queries from now on belong to the step after ``steps`` accepted ones."""
        self._mark = steps

    def kinks(self, start: float, b0: float, which: str) -> list[tuple[float, float]]:
        """Where the polygon row that bounds s̈ (the upper one for ``which`` = "max")
        changes along the last try from ``(start, b0)``, each with the jump of the slope
        ds̈/ds of the bound there; the try's log is consumed.

        The try's stage queries, in the order of their distance from the start: at each
        change of the bounding row, the last point bounded by the old row and the first
        bounded by the new one, each with both rows' bounds; the switch is where their
        difference, interpolated linearly between the two points, vanishes, and the jump
        is the difference of the two rows' slopes between the points. Only step-size
        hints: nothing here is certified, and a wrong hint costs a try. The list stops
        at a point where a row cannot be told.
        """
        log, self._log = self._log, []
        hp0 = self._at_step_start(start, self.region.facet_version)
        if hp0 is None or not log:
            return []
        key0 = _binding_row(hp0, b0, which)
        if key0 is None:
            return []
        found: list[tuple[float, float]] = []
        last = (start, b0, hp0)
        for s, b, hp in sorted(log, key=lambda q: abs(q[0] - start)):
            key = _binding_row(hp, b, which)
            if key is None:
                break
            if key != key0:
                sa, ba, hpa = last
                da = _row_bound(hpa, key, ba) - _row_bound(hpa, key0, ba)
                db = _row_bound(hp, key, b) - _row_bound(hp, key0, b)
                if which == "min":
                    da, db = -da, -db
                if not (np.isfinite(da) and np.isfinite(db) and da >= 0 > db) or s == sa:
                    break
                found.append((sa + (s - sa) * da / (da - db), abs(db - da) / abs(s - sa)))
                key0 = key
            last = (s, b, hp)
        return found

    def begin_try(self, retry: bool) -> None:
        """A Runge–Kutta try begins; a ``retry`` follows a rejected one, whose deferred
        queries are dropped uncertified: its values only chose the next step size (a wrong
        one can change that choice, not the curve, which the accepted try's values and its
        dense output's define, and those are certified)."""
        if retry:
            del self._pending[self._try_start:]
        self._try_start = len(self._pending)
        self._log = []

    def check(self, final: bool) -> int | None:
        """Certify the deferred queries in one batched allocation once ``_batch`` of them
        are pending (or at the ``final`` check). None when all hold (the next batch is
        twice as large); else the number of accepted steps before the first step with a
        wrong answer, to go back to. The facets that separate the wrong answers are learnt;
        if none is new, or after ``_MAX_REWINDS``, the rest of the curve certifies every
        query as it is made (falling back to the exact polygon)."""
        if not self._pending or (not final and len(self._pending) < self._batch):
            return None
        pending, self._pending = self._pending, []
        version = self.region.facet_version
        ok = self.region.certify_each([(data, pts) for _, data, pts, _ in pending], [y for *_, y in pending])
        if ok.all():
            self.certified_queries += len(pending)
            self._batch *= 2
            return None
        first = min(entry[0] for entry, good in zip(pending, ok) if not good)
        self.certified_queries += sum(1 for entry in pending if entry[0] < first)
        self.rewinds += 1
        self._arc_rewinds += 1
        self._batch = _FIRST_BATCH
        if self.region.facet_version == version or self._arc_rewinds >= _MAX_REWINDS:
            self.deferred = False
        return first

    def bounds(self, s: float, b: float, which: str | None = None) -> tuple[float, float]:
        """The s̈ bounds (lo, hi) at ``(s, b)``; ``which`` ("max" or "min"): only that one
        is certified (the other is an outer bound, see :func:`_bounds_query`)."""
        q = _bounds_query(b, which)
        return self._certified(s, q) if self.region.point_certified else self.hp(s).accel_bounds(b)

    def _velocity_slack(self, hp: HalfPlanes, b: float) -> float:
        """Smallest slack of the rows with α = 0 (velocity limits) at speed² ``b``."""
        rows = hp._rows_as_floats()
        if rows is not None:
            return min([g - be * b for be, g in rows[2]], default=np.inf)
        bz, gz = hp._rows_by_sign()[6:]
        return float(np.min(gz - bz * b)) if bz.size else np.inf

    def top(self, s: float) -> Top:
        if self.region.point_certified:
            return self._certified(s, _top_query, full=True)
        if self.fast is not None:
            b, lo, hi = self.tops_many(np.array([s]))
            return Top(float(b[0]), float(lo[0]), float(hi[0]))
        return top_of(self.hp(s))

    def certified_on_grid(self, g, queries: list[Callable], exact: dict[int, HalfPlanes]) -> list:
        """Answer ``queries[k]`` at every grid point k of ``g`` with certified candidates.

        The candidate polygons of all the points come from batched QRs and the answers of
        all of them are certified by one batched allocation per round; the points that fail
        teach their separating facets and are tried again. Points left over (and those in
        ``exact``) are answered on the exact polygon, which is then kept in ``exact``.
        """
        if self._grid_cands[0] is not g:  # candidates of an earlier call on this grid: their normals are reused
            self._grid_cands = (g, {})
        return self._certified_batch(g, queries, exact, self._grid_cands[1])

    def _certified_batch(self, g, queries: list[Callable], exact: dict[int, HalfPlanes],
                         cands: dict[int, HalfPlanes | None]) -> list:
        """:meth:`certified_on_grid` at any points, given by their path dynamics ``g`` (a
        :class:`~tens_ocp.dynamics.PathDynamicsGrid`); ``cands`` holds (and receives) their
        candidate polygons, whose facet normals a later call reuses."""
        N = len(queries)
        data = [(g.u[k], g.v2[k], g.v0[k], g.G[k]) for k in range(N)]
        answers: list = [None] * N
        todo = [k for k in range(N) if k not in exact]
        if todo and not self.region.knows_facets:
            # learn the first facets from exact polygons: the first by LPs, the second from
            # the facets these taught, keeping those tight at its vertices
            for k in todo[:2]:
                exact[k] = self.region.halfplanes_from(*data[k])
            todo = todo[2:]
        for _round in range(6):
            version = self.region.facet_version
            tentative: dict[int, tuple] = {}
            for i in range(0, len(todo), 256):
                ks = np.array(todo[i:i + 256])
                previous = [cands.get(int(k)) for k in ks]
                hps = self.region.candidate_halfplanes_many(g.u[ks], g.v2[ks], g.v0[ks], g.G[ks], previous=previous)
                for k, hp in zip(ks, hps):
                    cands[int(k)] = hp
                    if hp is None or not hp.feasible:
                        continue
                    ans, pts = queries[k](hp)
                    if pts is not None and pts.size == 0 and queries[k] is _top_query:
                        pts = strip_section(hp, g.u[k], g.v2[k])  # unbounded: exact for a strip
                        if pts is None:
                            continue
                    if pts is None:
                        answers[k] = ans
                    elif pts.size:
                        tentative[int(k)] = (ans, pts, hp.__dict__.get("_normals"))
            ks = list(tentative)
            ok = self.region.certify_each([(data[k], tentative[k][1]) for k in ks], [tentative[k][2] for k in ks])
            for k, good in zip(ks, ok):
                if good:
                    answers[k] = tentative[k][0]
                    self.certified_queries += 1
            todo = [k for k, good in zip(ks, ok) if not good]
            if not todo or self.region.facet_version == version:
                break
        for k in range(N):
            if answers[k] is None:
                hp = exact.get(k)
                if hp is None:
                    hp = exact[k] = self.region.halfplanes_from(*data[k])
                answers[k] = queries[k](hp)[0]
        return answers

    def mvc(self, s: float) -> float:
        return self.top(s).b_max

    def tops_many(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """MVC and the a-range at the top at many points: ``(b_max, a_lo, a_hi)``, each
        shape (len(s),).

        One compiled call where the polygon has a closed form (:meth:`CompiledBounds.tops`,
        its flagged points on the exact polygons), else one mapped evaluation of the path
        dynamics and one stacked polygon build; certified queries (allocation "inf",
        n ≥ 3) are certified together (:meth:`_certified_tops`).
        """
        s = np.asarray(s, float)
        if not (s.min() >= 0.0 and s.max() <= 1.0):
            s = np.clip(s, 0.0, 1.0)
        if self.region.point_certified:
            tops = self._certified_tops(s) if s.size > 1 else [self.top(float(s[0]))]
            return tuple(np.array([getattr(t, k) for t in tops]) for k in ("b_max", "a_lo", "a_hi"))
        if self.fast is not None:
            b, lo, hi, flagged = self.fast.tops(s)
            if flagged.any():
                b[flagged], lo[flagged], hi[flagged] = self.region.polygons_from(
                    *self._dynamics_many(s[flagged])).tops()
            return b, lo, hi
        return self.region.polygons_from(*self._dynamics_many(s)).tops()

    def _certified_tops(self, s: np.ndarray) -> list[Top]:
        """:meth:`top` at many points (allocation "inf", n ≥ 3), the candidates built and
        certified together (:meth:`_certified_batch`: one batched allocation a round) instead
        of one allocation a point; answers certified (or exact) as there, and
        :class:`_NoTensions` at the first point, in order, whose exact polygon is empty.
        The candidates have the same facets as a point-by-point loop's, computed in one
        batch (round-off apart): on the three-link arm whose curves chatter between two
        facets (``arm3-mixed-kink-chatter.toml``, its searches 6 s of a 10 s solve) T moved
        by 1.8e-10 at the default tolerance and by 1e-12 at rtol 1e-12.
        """
        xs = [float(x) for x in s]
        exact = {k: self._cache[x] for k, x in enumerate(xs) if x in self._cache}  # as _certified: exact first
        cands = {k: self._cand[x][1] for k, x in enumerate(xs) if x in self._cand}
        known = set(exact)
        tops = self._certified_batch(self.region.dynamics.evaluate(np.array(xs)), [_top_query] * len(xs), exact, cands)
        for k in sorted(exact):
            hp = exact[k]
            if k not in known:  # built by the batch: kept as hp() keeps it
                self._keep(xs[k], hp)
            if not hp.feasible:
                raise _NoTensions(xs[k], hp.reason)
        return tops

    def margin(self, s: float, b: float) -> float:
        """Positive inside the region, negative outside, zero on the MVC (continuous)."""
        end = self.end_margin
        if end[0] == s and end[1] == b:  # the end of the last compiled step: computed there
            return end[2]
        fast = self.fast and self.fast.point(s, b)
        if fast:  # finite bounds (crossed above the MVC), b ≥ 0 the only velocity row (CompiledBounds)
            return min(fast[1] - fast[0], b)
        lo, hi = self.bounds(s, b)
        if self.region.point_certified:
            hp = self._candidate(s, full=True)[0] or self.hp(s)
        else:
            hp = self.hp(s)
        vel = self._velocity_slack(hp, b)
        if not np.isfinite(lo) or not np.isfinite(hi):
            width = np.inf
        else:
            width = hi - lo
        if lo > hi and not (np.isfinite(lo) and np.isfinite(hi)):
            width = -1.0
        return float(min(width, vel))

    def accel(self, s: float, b: float, which: str) -> float:
        # the compiled bounds where they answer (finite), else the exact ones; one rule for both
        lo, hi = (self.fast and self.fast.point(s, b)) or self.bounds(s, b, which)
        if self.region.point_certified:
            got = self._cand.get(s)
            if got is not None and got[1] is not None:
                self._log.append((s, b, got[1]))
        if lo > hi and self.region.point_certified:  # the midpoint of every facet's polygon, not a screen's
            hp = self._candidate(s, full=True)[0]
            if hp is not None:
                lo, hi = hp.accel_bounds(b)
        if lo > hi:  # slightly outside (RK stage points): continue smoothly through the MVC
            if np.isfinite(lo) and np.isfinite(hi):
                return 0.5 * (lo + hi)
            return hi if which == "max" and np.isfinite(hi) else lo if np.isfinite(lo) else 0.0
        a = hi if which == "max" else lo
        if not np.isfinite(a):
            raise _Unbounded(s)
        return a


def _binding_row(hp: HalfPlanes, b: float, which: str) -> tuple | None:
    """The facet and side ``(generators, 0 | 1)`` of the candidate polygon's row that
    bounds s̈ at speed² ``b`` (from above for "max", below for "min"), or None."""
    subs = hp.__dict__.get("_subs")
    if subs is None or len(hp.alpha) != 2 * len(subs) + 1:
        return None
    al = hp.alpha[:-1]
    side = al > _ALPHA_ZERO if which == "max" else al < -_ALPHA_ZERO
    if not side.any():
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = np.where(side, (hp.gamma[:-1] - hp.beta[:-1] * b) / np.where(side, al, 1.0),
                         np.inf if which == "max" else -np.inf)
    i = int(np.argmin(bound) if which == "max" else np.argmax(bound))
    return tuple(subs[i % len(subs)].tolist()), i // len(subs)


def _row_bound(hp: HalfPlanes, key: tuple, b: float) -> float:
    """The s̈ bound of the row ``key`` (:func:`_binding_row`) of a candidate polygon at
    speed² ``b``; NaN when the polygon does not have it."""
    subs = hp.__dict__.get("_subs")
    if subs is None or len(hp.alpha) != 2 * len(subs) + 1:
        return np.nan
    where = np.nonzero((subs == np.array(key[0])).all(axis=1))[0]
    if where.size == 0:
        return np.nan
    i = int(where[0]) + key[1] * len(subs)
    a = hp.alpha[i]
    return float((hp.gamma[i] - hp.beta[i] * b) / a) if abs(a) > _ALPHA_ZERO else np.nan


def _row_switches(s: np.ndarray, width: np.ndarray, used: np.ndarray, which: str) -> list[tuple[float, float]]:
    """Where the right-hand side of a compiled try has a kink, with the jump of its slope
    ds̈/ds there (:meth:`_Oracle.kinks` for the certified queries): where the row that
    bounds s̈ changes, and where the try leaves the polygon (the MVC, beyond which the
    right-hand side is the midpoint of the crossed bounds).

    ``s`` holds the try's points (``t + ROW_C h``, the start first), ``width`` the
    polygon's a-range and ``used`` (R, len(s)) every row's bound on the followed side there
    (:meth:`CompiledBounds.step`). Walking the points away from the start, at each change
    of the bounding row the switch is where the two rows' difference, interpolated
    linearly between the last point of the old row and the first of the new one,
    vanishes; the crossing of the MVC is where the width, interpolated likewise, does,
    its jump half the width's slope, and the walk ends there. Step-size hints only: a
    wrong one costs a try. The list stops where a row cannot be told (bounds not finite).
    """
    rows = np.argmin(used, axis=0) if which == "max" else np.argmax(used, axis=0)
    found: list[tuple[float, float]] = []
    if not width[0] >= 0 or (rows.min() == rows.max() and width.min() >= 0):
        return found  # the start outside, or one row and inside throughout (most tries)
    order = _ROW_ORDER
    sign = 1.0 if which == "max" else -1.0
    last = order[0]
    key0 = rows[last]
    for i in order[1:]:
        if s[i] == s[last]:
            continue
        if not width[i] >= 0:
            wa, wb = width[last], width[i]
            if np.isfinite(wb):
                found.append((float(s[last] + (s[i] - s[last]) * wa / (wa - wb)),
                              float(0.5 * abs(wb - wa) / abs(s[i] - s[last]))))
            break
        key = rows[i]
        if key != key0:
            if not np.isfinite(used[key, last]):
                # a row that bounds s̈ on the followed side at i but not at the point before
                # (its α changed sign between them: a nearly flat row, a velocity limit
                # there, whose bound sweeps through every value): a kink of unknown size
                # between the points, to be stepped up to (infinite jump). On a pulley arm
                # one step of 0.0023 past such a row at the start was accepted with error
                # norm 0.4 and the curve came out 1.2e-3 off (T 1.4e-6)
                found.append((float(0.5 * (s[last] + s[i])), np.inf))
                break
            da = sign * (used[key, last] - used[key0, last])
            db = sign * (used[key, i] - used[key0, i])
            if not (np.isfinite(da) and np.isfinite(db) and da >= 0 > db):
                break
            found.append((float(s[last] + (s[i] - s[last]) * da / (da - db)),
                          float(abs(db - da) / abs(s[i] - s[last]))))
            key0 = key
        last = i
    return found


_ROW_ORDER = np.argsort(ROW_C, kind="stable")  # the try's points from its start


def _top_query(hp: HalfPlanes):
    """Top of a candidate polygon and the points that certify it (None: nothing to certify,
    an empty array: unbounded, for the exact polygon to decide)."""
    t = top_of(hp)
    if not np.isfinite(t.b_max):
        return t, np.zeros((0, 2)) if t.b_max == np.inf else None
    return t, np.array([[t.a_lo, t.b_max], [t.a_hi, t.b_max]])


def _bounds_query(b: float, which: str | None = None):
    """Query of the acceleration bounds at speed² ``b`` (see :func:`_top_query`).

    ``which`` = "max" (or "min") certifies only hi (lo), what a curve of maximum (minimum)
    acceleration uses: the outer polygon's hi is at least the true one, so an admissible
    (hi, b) makes it exact. The other bound is then only an outer one (lo ≤ the true lo),
    which changes nothing the curve uses: if the true polygon is empty at b, (hi, b) is
    inadmissible and fails its certification.
    """
    def q(hp: HalfPlanes):
        lo, hi = hp.accel_bounds(b)
        if lo > hi:  # outside the outer polygon: outside the admissible one too
            return (lo, hi), None
        used = hi if which == "max" else lo if which == "min" else None
        if not (np.isfinite(lo) and np.isfinite(hi)) and not (used is not None and np.isfinite(used)):
            return (lo, hi), np.zeros((0, 2))  # unbounded: let the exact polygon decide
        if used is not None:
            return (lo, hi), np.array([[used, b]])
        return (lo, hi), np.array([[lo, b], [hi, b]])

    return q


# Zero-inertia ends (q′ = 0, see common.free_ends): the switching curves start this far
# from the end, where u = O(ε) and the bounds are finite. There b stays within O(ε) of
# its end value (the velocity limit), so the constant piece over [0, ε] or [1 − ε, 1]
# changes T by O(ε²) relative; the ratios (γ − βb)/α lose ~1e-16/ε = 1e-10 relative to
# cancellation, at the integration tolerance.
_EPS_END = 1e-6
# Within this of a zero-inertia end the polygons' round-off (~ε/|u|) is still above 1e-6
# relative (4.3e-6 at s = 1.04e-6 on a free bar on a clamped spline; it falls as s grows)
_NEAR_END = 1e-4


def _end_speed2(problem: Problem, s: float) -> float:
    """Largest admissible speed² at a zero-inertia end (the tendons bound ṡ² alone; the
    same :func:`.common.end_speed_band` as the grid methods)."""
    top = end_speed_band(problem, s)[1]
    if not np.isfinite(top):
        raise _Infeasible(s, f"the path is at rest in the coordinates at s = {s:g} (q′ = 0) and nothing "
                          "bounds the path speed there: the minimum time is not attained (give a path "
                          "with q′ ≠ 0 at its ends)")
    return top * (1.0 - 1e-12)


class _Unbounded(Exception):
    def __init__(self, s: float) -> None:
        super().__init__(s)
        self.s = s


class _NoTensions(Exception):
    """A polygon met between the grid points is empty (:meth:`_Oracle.hp`)."""

    def __init__(self, s: float, reason: str) -> None:
        super().__init__(reason)
        self.s, self.reason = s, reason


class _Infeasible(Exception):
    def __init__(self, s: float, message: str) -> None:
        super().__init__(message)
        self.s = s
        self.message = message


class _Failed(_Infeasible):
    """A failed solve at a path point, not a proof of infeasibility."""


def _too_many_curves(max_arcs: int, s: float) -> _Failed:
    """The switching-point search's cap (``max_arcs``), reached at ``s``: a failure."""
    return _Failed(s, f"more than {max_arcs} switching curves, the last at s = {s:.6g}: the switching-point "
                   "search creeps along an irregular MVC; no profile was computed (this is no proof of "
                   "infeasibility)")


class _Crossed(_Failed):
    """The profile passes above the MVC (:func:`_check_mvc_minima`): a failed solve, not a
    proof of infeasibility."""


@dataclass
class _Piece:
    """One arc of a profile on [s0, s1]: acceleration, deceleration or an MVC ride."""

    s0: float
    s1: float
    kind: str  # "accel" | "decel" | "mvc"
    fn: Callable[[float], float]
    breaks: np.ndarray = field(default_factory=lambda: np.zeros(0))  # where fn is not smooth (step ends)

    def b(self, s: float) -> float:
        return max(float(np.asarray(self.fn(s)).ravel()[0]), 0.0)


def _constant_piece(s0: float, s1: float, kind: str, b: float) -> _Piece:
    """A piece of constant speed² ``b`` (the ε-wide end piece at a zero-inertia end)."""
    return _Piece(s0, s1, kind, lambda s: np.full(np.shape(s), b))


class _PredictingDOP853(DOP853):
    """DOP853 that announces the abscissae of its next step to the oracle.

    Before a step, the stage points ``t + c_i h`` of the step the solver is about to try
    (and its dense-output stages) are known exactly, and the oracle builds their polygons
    in one batch. After a rejected step, the first stage point ``t + c_1 h`` of the retry
    gives its h to ~1e-15 relative, and the retry's points are announced as approximate
    (:meth:`_Oracle.prefetch`). A point that no prediction matches is evaluated on its own.
    """

    oracle: "_Oracle | None" = None
    which: str = "max"  # the curve: maximum ("max") or minimum ("min") acceleration
    _compiled: np.ndarray | None = None  # the last step's dense-output coefficients, if it was compiled

    def __init__(self, fun, t0, y0, t_bound, oracle: "_Oracle", which: str, breaks: np.ndarray | None = None,
                 **options) -> None:
        self.oracle, self.which = oracle, which  # before the first right-hand side call
        self._arc_kinks = 0  # kink retries in this curve (_KINK_ARC_RETRIES)
        self._breaks = np.zeros(0) if breaks is None else np.asarray(breaks, float)
        super().__init__(fun, t0, y0, t_bound, **options)
        inner, self._calls = self.fun, -1  # right-hand side calls in the current step (-1: none)
        per_try = len(self.C)  # stages 2..n and the end point of each try

        def fun_predicted(t, y):
            if self._calls >= 0:
                if self._calls and self._calls % per_try == 0 and not self.oracle.cached(t):
                    self.oracle.prefetch(self._points((t - self.t) / self.C[1]), approximate=True)
                self._calls += 1
            return inner(t, y)

        self.fun = fun_predicted

    def _points(self, h: float) -> np.ndarray:
        """Stage abscissae of a step h from ``self.t``, its end and its dense-output stages."""
        return np.concatenate([self.t + self.C[1:] * h, [self.t + h], self.t + self.C_EXTRA * h])

    def _speeds2(self, h: float) -> np.ndarray | None:
        """Speeds² spanning a step h from ``self.t``: the Euler prediction's range, widened
        by half its change on each side (three samples, ≥ 0)."""
        b0, db = float(self.y[0]), float(self.f[0]) * h
        if not (np.isfinite(b0) and np.isfinite(db)):
            return None
        return np.maximum(np.linspace(min(b0, b0 + db) - 0.5 * abs(db), max(b0, b0 + db) + 0.5 * abs(db), 3), 0.0)

    def _count_kink_retry(self) -> None:
        """A try retried up to a kink: counted for the curve (:data:`_KINK_ARC_RETRIES`) and
        the solve (``stats["kink_retries"]``)."""
        self._arc_kinks += 1
        self.oracle.kink_retries += 1

    def _first_try(self) -> float:
        """The step the next :meth:`_step_impl` tries first (its step-size clipping)."""
        return self._span(self._step_bounds()[1])[1]

    def _grow(self, err: float, rejected: bool) -> float:
        """scipy's factor on the step after an accepted try with error norm ``err`` (no
        growth after a rejection in the same step)."""
        factor = _MAX_FACTOR if err == 0 else min(_MAX_FACTOR, _SAFETY * err ** self.error_exponent)
        return min(1.0, factor) if rejected else factor

    def _shrink(self, err: float) -> float:
        """scipy's factor on the step after a rejected try with error norm ``err``."""
        return max(_MIN_FACTOR, _SAFETY * err ** self.error_exponent)

    def _start_key(self) -> float:
        """The step's start as the point the step before announced, ``t_old + h`` (the
        solver's ``t`` can differ from it by ulps), where its candidate polygon is kept."""
        return self.t if self.h_previous is None else self.t_old + self.h_previous

    def _step_bounds(self) -> tuple[float, float]:
        """``(min_step, h_abs)``: scipy's smallest step at ``self.t`` and the first try's
        length (the last step size clipped to ``[min_step, max_step]``)."""
        t = self.t
        min_step = 10 * np.abs(np.nextafter(t, self.direction * np.inf) - t)
        return min_step, min(max(self.h_abs, min_step), self.max_step)

    def _span(self, h_abs: float) -> tuple[float, float]:
        """``(t_new, h)`` of a try of length ``h_abs`` from ``self.t``, ending at the bound
        (scipy's rule) or at the path's next breakpoint (:meth:`_bound`) if it would pass it."""
        t_new = self.t + h_abs * self.direction
        bound = self._bound()
        if self.direction * (t_new - bound) > 0:
            t_new = bound
        return t_new, t_new - self.t

    def _bound(self) -> float:
        """Where the step from ``self.t`` must end at the latest: the integration's bound,
        or the path's first breakpoint ahead (beyond 10 ulp of t; a derivative of q jumps
        there, :attr:`~tens_ocp.path.base.GeometricPath.breakpoints`): a step across one
        can be accepted with an error far above the tolerance (a spline's knot: 1.1e-6 in
        T at rtol 1e-10, measured on a pulley link)."""
        b = self._breaks
        if b.size:
            gap = 10 * abs(np.nextafter(self.t, self.direction * np.inf) - self.t)
            ahead = b[(self.direction * (b - self.t) > gap) & (self.direction * (self.t_bound - b) > 0)]
            if ahead.size:
                return float(ahead.min() if self.direction > 0 else ahead.max())
        return self.t_bound

    def _step_impl(self):
        self._compiled = None
        if self.oracle.fast is not None:
            done = self._compiled_step()
            if done is not None:
                return done
        if self.oracle.region.point_certified:
            return self._certified_step()
        self.oracle.prefetch(self._points(self._first_try()))
        self._calls = 0
        t_bound, self.t_bound = self.t_bound, self._bound()  # scipy's step ends at t_bound
        try:
            return super()._step_impl()
        finally:
            self._calls = -1
            self.t_bound = t_bound

    def _compiled_step(self):
        """The step with one compiled call per try (:class:`CompiledBounds`), with the step
        size control of scipy's Runge–Kutta solvers and the kink retries of
        :meth:`_certified_step` (the bounding rows from the try's own output,
        :func:`_row_switches`); None (nothing done) when a try is flagged, for the step to
        be taken on the exact polygons instead."""
        t, y = self.t, self.y
        min_step, h_abs = self._step_bounds()
        rejected, retries, flagged, first_flagged = False, 0, 0, 0.0
        while True:
            if h_abs < min_step:
                return False, self.TOO_SMALL_STEP
            t_new, h = self._span(h_abs)
            h_abs = abs(h)
            got = self.oracle.fast.step(t, float(y[0]), float(self.f[0]), h, self.which, self.rtol, self.atol)
            if got is None:
                first_flagged = first_flagged or h_abs
                if flagged < _FLAGGED_RETRIES and h_abs * _FLAGGED_SHRINK >= min_step:
                    flagged += 1  # most often a stage beyond b = 0 of a try far too long
                    h_abs *= _FLAGGED_SHRINK
                    rejected = True
                    continue
                self.h_abs = first_flagged  # the exact step retries the first flagged try
                return None
            K, y_new, err, margin, width, used, F = got
            scale = self.atol + max(abs(float(y[0])), abs(y_new)) * self.rtol
            found = _row_switches(t + ROW_C * h, width, used, self.which)
            to_kink = self._to_kink(found, t, err, h_abs, min_step, scale, retries, self._arc_kinks)
            if err < 1 and to_kink is None:
                h_abs *= self._grow(err, rejected)
                break
            if to_kink is not None:
                h_abs = to_kink
                retries += 1
                self._count_kink_retry()
            else:
                h_abs *= self._shrink(err)
            rejected = True
        self.h_previous, self.y_old, self.t, self.h_abs = h, y, t_new, h_abs
        self.y = np.array([y_new])
        self.f = K[self.n_stages].copy()
        self._compiled = F
        self.oracle.end_margin = (t_new, y_new, margin)  # the hit-the-MVC event's value there
        return True, None

    @staticmethod
    def _to_kink(found: list[tuple[float, float]], t: float, err: float, h_abs: float, min_step: float,
                 scale: float, retries: int, arc_retries: int = 0) -> float | None:
        """The length of the retry up to the first kink of a try from ``t`` (``found``:
        (s, jump of the bound's slope) of its kinks, from the start), or None (no retry
        for a kink).

        A rejected try (``err`` ≥ 1) is retried up to a kink inside it, beyond
        ``_KINK_MIN`` of its length and ``min_step`` from the start (the curve is smooth
        up to there); an accepted one only where the kink's own error, which DOP853's
        estimate does not see, exceeds ``_KINK_ERROR`` of the error ``scale``: the jump
        J of the bound's slope costs about J δ² in ṡ² at δ from the nearer end. After
        ``_KINK_RETRIES`` retries in one step (``retries``) only the error estimate steers
        it (a guard against hints that keep missing)."""
        if retries >= _KINK_RETRIES or arc_retries >= _KINK_ARC_RETRIES:
            return None
        found = [(abs(sk - t), jump) for sk, jump in found]
        found = [(d, jump) for d, jump in found if max(_KINK_MIN * h_abs, min_step) < d < h_abs]
        if err < 1:
            found = [(d, jump) for d, jump in found if jump * min(d, h_abs - d) ** 2 > _KINK_ERROR * scale]
        return found[0][0] if found else None

    def _certified_step(self):
        """The step on certified queries (allocation "inf", n ≥ 3), with the step size
        control of scipy's Runge–Kutta solvers, every try's points announced exactly, and
        kinks of the right-hand side (where the row of the polygon that bounds s̈ changes
        between the try's points, :meth:`_Oracle.kink`). A try rejected across one is
        retried up to it, where the curve is smooth, instead of shrinking by the error
        estimate alone (which took up to 14 tries to pass one). A try accepted across one
        is retried up to it too unless the kink's own error, which the estimate does not
        see (a smooth interpolant across a jump of the slope), is below ``_KINK_ERROR`` of
        the tolerance: a 4-cell helix had accepted steps over weak kinks with local errors
        ~1000 times the tolerance (T off by 2.6e-10 at rtol 1e-10, 5.9e-11 at 1e-12)."""
        t, y, oracle = self.t, self.y, self.oracle
        start = self._start_key()
        min_step, h_abs = self._step_bounds()
        rejected, retries = False, 0
        while True:
            if h_abs < min_step:
                return False, self.TOO_SMALL_STEP
            t_new, h = self._span(h_abs)
            h_abs = abs(h)
            oracle.prefetch(self._points(h), b=self._speeds2(h), start=start)
            oracle.begin_try(retry=rejected)
            oracle.tries += 1
            y_new, f_new = rk_step(self.fun, t, y, self.f, h, self.A, self.B, self.C, self.K)
            scale = self.atol + np.maximum(np.abs(y), np.abs(y_new)) * self.rtol
            err = self._estimate_error_norm(self.K, h, scale)
            to_kink = self._to_kink(oracle.kinks(start, float(y[0]), self.which), t, err, h_abs, min_step,
                                    float(scale[0]), retries, self._arc_kinks)
            if err < 1 and to_kink is None:
                h_abs *= self._grow(err, rejected)
                break
            if to_kink is not None:
                h_abs = to_kink
                retries += 1
                self._count_kink_retry()
            else:
                h_abs *= self._shrink(err)
            rejected = True
        self.h_previous, self.y_old, self.t, self.y, self.h_abs, self.f = h, y, t_new, y_new, h_abs, f_new
        return True, None

    def _dense_output_impl(self):
        """DOP853's dense output (Hairer, Nørsett & Wanner II.6), its coefficients computed
        by the compiled try where the step was compiled."""
        if self._compiled is None:
            return super()._dense_output_impl()
        return Dop853DenseOutput(self.t_old, self.t, self.y_old, self._compiled)


# A rejected try retries up to a kink found in it (:meth:`_PredictingDOP853._certified_step`)
# unless the kink is this close to the try's start (relative to its length): there the try
# is already on the far side of it, up to a negligible sliver.
_KINK_MIN = 1e-6
# A flagged compiled try (a stage point near a special case of the exact polygons) is
# retried this many times, this much shorter, before the step goes to the exact polygons:
# most flags are a try far too long, whose stages overshoot below b = 0 (4 of 4 on the
# pulley arm, each exact step ~1.5 ms, a compiled try ~0.06 ms)
_FLAGGED_RETRIES = 2
_FLAGGED_SHRINK = 0.25
# At most this many kink retries in one step: hints that keep missing (a kink right at a
# rejected try's end, which is not what its error comes from) crept towards it, up to 7
# retries on the pulley arm. Measured tries with a cap of 2 / 4 / none: two-link arm
# 32 / 30 / 57, pulley arm 98 / 101 / 105, helix (3, 4, 5 cells) 154, 348, 265 /
# 126, 352, 236 / 202, 354, 234.
_KINK_RETRIES = 4
# At most this many kink retries in one switching curve; beyond, the error estimate alone
# steers its steps. A three-link arm's deceleration curve found a kink ~1e-11 ahead at every
# step (the binding row alternating along the line where two facets meet) and ran for hours
# at ~1e-11 per step; the named problems and the tests' files take at most 36 in a curve
# (helix-mcmp 29, grids 200 and 1000).
_KINK_ARC_RETRIES = 200
# An accepted try with a kink inside is retried up to it unless the kink's error (the jump
# of the bound's slope times the squared distance to the nearer end) is within this
# fraction of the step's error scale (atol + rtol |ṡ²|).
_KINK_ERROR = 0.1


def _arc(oracle: _Oracle, s0: float, b0: float, s_end: float, which: str, events: list,
         opts: PhasePlaneOptions) -> ArcResult:
    """One switching curve. With certified facets (allocation "inf", n ≥ 3) the region
    queries are certified in growing batches (:meth:`_Oracle.check`); where one fails, the
    facets it teaches are added and the integration goes back to the step that asked it
    (:func:`.arcs.integrate_arc`), so the curve is the one integrated on exact answers
    throughout (last resort: certify every query as it is made)."""

    def rhs(s, y):
        return [2.0 * oracle.accel(s, y[0], which)]

    solver = _PredictingDOP853(rhs, s0, [b0], s_end, oracle, which, oracle.region.dynamics.path.breakpoints,
                               rtol=opts.rtol, atol=opts.atol)
    if not oracle.region.point_certified:
        return integrate_arc(solver, events)
    oracle.defer(True)
    try:
        return integrate_arc(solver, events, checkpoints=oracle)
    finally:
        oracle.defer(False)


def _slopes_left(oracle: _Oracle, s: np.ndarray, h: float = 1e-7) -> tuple[np.ndarray, ...]:
    """The MVC's backward-difference slope over ``[s − h, s]`` (over ``[0, h]`` within h of
    the start) at many points, and the MVC and ``a_lo`` at the top there."""
    k = s.size
    with np.errstate(invalid="ignore"):  # inf − inf where the MVC is unbounded (tested by the caller)
        if s.min() >= h:  # one query less per point
            b, a_lo, _ = oracle.tops_many(np.concatenate([s, s - h]))
            return (b[:k] - b[k:]) / h, b[:k], a_lo[:k]
        sc = np.maximum(s, h)
        b, a_lo, _ = oracle.tops_many(np.concatenate([s, sc, sc - h]))
        return (b[k:2 * k] - b[2 * k:]) / h, b[:k], a_lo[:k]


def _uncontrollability(oracle: _Oracle, s: np.ndarray) -> np.ndarray:
    """``2 a_lo − MVC′`` (left slopes, :func:`_slopes_left`) at the points, positive where
    the MVC cannot be followed leftwards; ``+_BIG`` where the MVC is unbounded, ``−_BIG``
    where the test is undefined (NaN: the MVC is then followed, as ``NaN > 0`` is false)."""
    slope, mvc, a_lo = _slopes_left(oracle, s)
    with np.errstate(invalid="ignore"):  # MVC unbounded: inf − inf
        val = _as_big(2.0 * a_lo - slope, nan=-_BIG)
    return np.where(np.isfinite(mvc), val, _BIG)


def _as_big(x: np.ndarray, nan: float) -> np.ndarray:
    """``numpy.nan_to_num(x, nan=nan, posinf=_BIG, neginf=-_BIG)`` for the test values (none
    finite beyond ±_BIG), in three ufuncs (nan_to_num costs ~10 µs on a few points, one
    search step's worth)."""
    return np.where(np.isnan(x), nan, np.minimum(np.maximum(x, -_BIG), _BIG))


def _uncontrollable(oracle: _Oracle, s: np.ndarray) -> np.ndarray:
    """Where the MVC cannot be followed leftwards: ``2 a_lo − MVC′ > 0`` or the MVC unbounded."""
    return _uncontrollability(oracle, s) > 0


_BIG = 1e300  # a test value standing for ±inf in the root searches


def _ride_left(oracle: _Oracle, s_hit: float, grid: np.ndarray) -> float:
    """From a point where a backward curve met the MVC, ride left while controllable.

    Returns the switching point: the largest s < s_hit where ``2 a_lo − MVC′ > 0``
    (0.0 if the MVC is controllable all the way to the start). The search points
    (``grid``, :func:`_search_points`) are scanned leftwards in growing blocks of points
    evaluated together (:func:`_first_true`); the switching point is then located between
    the first point where the test holds and its right neighbour, to 1e-13, by Brent's
    method (:func:`_boundary`), and moved onto a kink of the MVC just left of it if there
    is one (:func:`_kink_left`).
    """
    ks = np.nonzero(grid < s_hit)[0][::-1]
    j = _first_true(lambda k: _uncontrollable(oracle, grid[ks[k]]), ks.size)
    if j is None:
        return 0.0
    lo, hi = float(grid[ks[j]]), (float(grid[ks[j - 1]]) if j > 0 else s_hit)
    return _kink_left(oracle, _last_uncontrollable(oracle, lo, hi))


def _first_true(test: Callable[[np.ndarray], np.ndarray], n: int, first: int = 8) -> int | None:
    """The first index in ``range(n)`` where the vectorized ``test`` (of an index array)
    holds, or None: evaluated in blocks of ``first``, then twice as many each time (a
    search that usually ends near its start pays for a few points, one that goes far
    for at most twice its length, in a few calls)."""
    start, block = 0, first
    while start < n:
        k = np.arange(start, min(start + block, n))
        hit = np.asarray(test(k))
        if hit.any():
            return start + int(np.argmax(hit))
        start += block
        block *= 2
    return None


def _last_uncontrollable(oracle: _Oracle, lo: float, hi: float, tol: float = 1e-13) -> float:
    """Shrink ``[lo, hi]`` (test true at lo, false at hi) to where it stops holding."""
    return _boundary(lambda x: _uncontrollability(oracle, x), lo, hi, tol)


def _boundary(value: Callable[[np.ndarray], np.ndarray], lo: float, hi: float, tol: float = 1e-13) -> float:
    """Where the test ``value > 0`` changes between ``lo`` and ``hi``, to ``tol``: Brent's
    method on ``value`` (vectorized, finite), continuous but at kinks of the MVC, where
    Brent keeps a bracket of the sign change and converges to the kink. Returns ``hi`` if
    the ends do not differ in sign (the bracket came from the same test, so only a value
    exactly at zero can do that)."""
    def f(x: float) -> float:
        return float(value(np.array([x]))[0])

    f_lo, f_hi = f(lo), f(hi)
    if (f_lo > 0) == (f_hi > 0) or f_lo == 0.0 or f_hi == 0.0:
        return hi
    return float(brentq(f, lo, hi, xtol=tol, rtol=4 * np.finfo(float).eps))


def _exit_value(oracle: _Oracle, s: np.ndarray, h: float = 1e-7) -> np.ndarray:
    """Positive where the profile cannot ride the MVC rightwards at ``s``: ``MVC′/2``
    (one-sided, right) above ``a_hi`` at the top; ``+_BIG`` where the MVC is unbounded.

    On a ridden piece of the boundary B the MVC falls away from the deceleration curves
    (``2 a_lo ≤ MVC′``, :func:`_ride_left`); it is a trajectory only where the top's
    a-range also reaches ``MVC′/2`` (a horizontal top edge: singular arcs, velocity
    limits). Elsewhere the profile leaves it accelerating. The relative tolerance 1e-6
    covers the forward difference (error ~ h·MVC″ + ε·MVC/h ≈ 1e-7 relative).
    """
    slope, b, a_hi = _slopes_right(oracle, s, h)
    with np.errstate(invalid="ignore"):  # unbounded MVC: nothing to ride
        val = 0.5 * slope - a_hi - 1e-6 * (1.0 + np.abs(a_hi) + np.abs(slope))
        val = _as_big(val, nan=_BIG)
    return np.where(np.isfinite(b), val, _BIG)


def _slopes_right(oracle: _Oracle, s: np.ndarray, h: float = 1e-7) -> tuple[np.ndarray, ...]:
    """The MVC's forward-difference slope over ``[s, s + h]`` (over ``[1 − h, 1]`` within h
    of the end), and the MVC and ``a_hi`` at its left point: ``(slope, b_max, a_hi)``."""
    x = np.minimum(np.asarray(s, float), 1.0 - h)
    k = x.size
    b, _, a_hi = oracle.tops_many(np.concatenate([x, x + h]))
    with np.errstate(invalid="ignore"):  # inf − inf where the MVC is unbounded (tested by the caller)
        return (b[k:] - b[:k]) / h, b[:k], a_hi[:k]


def _mvc_exit(oracle: _Oracle, s0: float, s1: float, grid: np.ndarray) -> float:
    """Where a profile riding the MVC from ``s0`` must leave it (``s1`` if it can ride to
    the end of the piece): the first s in ``[s0, s1]`` where :func:`_exit_value` turns
    positive, bracketed on the search points inside and located to 1e-13 by
    :func:`_boundary` (``s0`` for a ride shorter than ``_KINK_SPAN``)."""
    pts = np.concatenate([[s0], grid[(grid > s0) & (grid < s1)], [s1]])
    j = _first_true(lambda k: _exit_value(oracle, pts[k]) > 0, pts.size)
    if j is None:
        return s1
    if j == 0:
        return s0
    end = _boundary(lambda x: _exit_value(oracle, x), float(pts[j - 1]), float(pts[j]))
    # a ride shorter than the slopes' resolution is the test's tolerance at a tangent
    # point, not an arc: leave at once (an accelerating curve meets a real one again)
    return s0 if end - s0 < _KINK_SPAN else end


_KINK_SPAN = 4e-7  # a few times the slopes' difference step (1e-7)

SEARCH_MIN_POINTS = 256
"""Fewest intervals over [0, 1] the switching-point searches scan (``SEARCH_MIN_POINTS`` + 1
equally spaced points besides the grid's), whatever the grid."""


def _search_points(grid: np.ndarray) -> np.ndarray:
    """The points the switching-point searches scan (:func:`_ride_left`, :func:`_mvc_exit`):
    the grid's, and ``SEARCH_MIN_POINTS`` + 1 equally spaced ones.

    A search brackets a change of its test between neighbouring points; a stretch of MVC
    that cannot be followed, shorter than their spacing, is missed. On a two-link arm
    along a spline one 0.0099 long began at a corner of the MVC between the grid-50
    points 0.102 and 0.122: B rode the MVC over it and T came out 2.4e-4 below the other
    grids', with no violation at any grid point (that path's MVC also dips where the
    curves step over it, so its solve now fails: :func:`_check_mvc_minima`). The scan
    costs about 30 µs a point (compiled tops) over the stretches ridden.
    """
    return np.union1d(grid, np.linspace(0.0, 1.0, SEARCH_MIN_POINTS + 1))


def _kink_left(oracle: _Oracle, s: float, span: float = _KINK_SPAN, tol: float = 1e-14) -> float:
    """The switching point at a kink of the MVC up to ``span`` left of ``s``, else ``s``.

    Where the top of the polygon changes vertex the MVC has a kink and the a-range at the
    top jumps. A switching point located with finite-difference slopes (step 1e-7) lies
    up to that step right of such a kink, on the MVC a deceleration curve cannot leave
    (it would meet the MVC again at once). The kink is a jump of ``a_lo``
    (:func:`_jump`), and the bracket's left end is returned; or a breakpoint of the path
    where the MVC's one-sided slopes differ (a cubic spline's interior knot, where q‴
    jumps and with it the MVC's slope; :func:`_slope_jumps`), the nearer of the two. A
    three-link arm on a spline had its switching points ~4e-8 right of a knot, where the
    MVC's slope jumps from −73 to +45 with ``a_lo`` continuous, and the deceleration
    curves crept towards the knot ~1e-10 an arc, until "more than 200 switching curves"
    (stress round 12, ``arm3-spline-knot-kink.toml``).
    """
    lo = max(s - span, 0.0)
    knots = oracle.region.dynamics.path.breakpoints
    knots = [float(x) for x in knots[(knots >= lo) & (knots < s)] if _slope_jumps(oracle, float(x))]
    at = _jump(oracle, lo, s, tol)
    found = ([] if at is None else [at]) + knots
    return max(found) if found else s


def _slope_jumps(oracle: _Oracle, s: float, h: float = 1e-7) -> bool:
    """Do the MVC's one-sided difference slopes at ``s`` (step ``h``, as the searches')
    differ by more than 1e-3 relative (a discontinuity switching point, :func:`_classify`;
    a knot the switching point goes onto, :func:`_kink_left`)?"""
    left, right = _slopes_left(oracle, np.array([s]), h)[0][0], _slopes_right(oracle, np.array([s]), h)[0][0]
    with np.errstate(invalid="ignore"):  # an unbounded MVC: no kink to go onto
        return bool(abs(right - left) > 1e-3 * (1 + abs(left) + abs(right)))


def _jump(oracle: _Oracle, lo: float, hi: float, tol: float) -> float | None:
    """Where the top's ``a_lo`` jumps in ``[lo, hi]``: the left end of a bracket of the
    jump ``tol`` wide, or None if it changes smoothly.

    It is sampled at five points across the interval (one batched tops call); a
    jump is one difference between neighbouring samples above 1e-6 relative and more
    than ``_JUMP_RATIO`` times every other one, where a smooth ``a_lo`` changes by about
    the same over each quarter. The jump is then bracketed by 16-section (Brent's answer
    could fall on either side of it).

    The ratio test replaced a three-sample one (the value at the middle near one end's),
    which a smooth ``a_lo`` fooled when ``hi`` itself lay on a kink, 1e-13 from a vertex
    where the top's a-range is a short edge: ``a_lo`` rose linearly by 2.7e-4 over the
    span and its value at ``hi`` was off that line by 1.5e-4, so the switching point moved
    3.2e-7 left of the true corner and the forward pass crept along the MVC (a two-link
    arm on a spline, "more than 200 switching curves" at grid 2000).
    """
    x = lo + (hi - lo) * np.arange(5) / 4.0
    a = oracle.tops_many(x)[1]
    d = np.abs(np.diff(a))
    k = int(np.argmax(d))
    if not (d[k] > 1e-6 * (1.0 + abs(a[0]) + abs(a[-1])) and d[k] > _JUMP_RATIO * np.max(np.delete(d, k))):
        return None
    lo, hi, a_left, a_right = float(x[k]), float(x[k + 1]), a[k], a[k + 1]
    while hi - lo > tol:
        x = lo + (hi - lo) * np.arange(1, 16) / 16.0
        a = oracle.tops_many(x)[1]
        right = np.nonzero(np.abs(a - a_right) < np.abs(a - a_left))[0]  # already past the jump
        if right.size:
            k = int(right[0])
            lo, hi = (float(x[k - 1]) if k > 0 else lo), float(x[k])
        else:
            lo = float(x[-1])
    return lo


_JUMP_RATIO = 8.0  # a jump against the largest other quarter's change of a smooth value


def _classify(oracle: _Oracle, s: float) -> str:
    top = oracle.top(s)
    if top.a_hi - top.a_lo > 1e-9 * (1 + abs(top.a_hi)):
        return "singular"
    return "discontinuity" if _slope_jumps(oracle, s) else "tangent"


def _backward(oracle: _Oracle, b_end: float, grid: np.ndarray, opts: PhasePlaneOptions,
              s_end: float = 1.0, zero_inertia: tuple[bool, bool] = (False, False)) -> list[_Piece]:
    """Upper boundary B(s) of the controllable states, as pieces ordered by s, from the
    end state ``(s_end, b_end)`` (``s_end < 1`` next to a zero-inertia end, see :func:`solve`;
    ``zero_inertia``: which ends, start and end, are such, :func:`.common.free_ends`)."""
    pieces: list[_Piece] = []
    s_cur, b_cur = s_end, b_end
    creep = 0  # curves in a row that met the MVC again at once
    for _ in range(opts.max_arcs):
        def hit_mvc(s, y):
            return oracle.margin(s, y[0])

        hit_mvc.terminal, hit_mvc.direction = True, -1

        def stall(s, y):
            return y[0] - 1e-14

        stall.terminal, stall.direction = True, -1
        arc = _arc(oracle, s_cur, b_cur, 0.0, "min", [hit_mvc, stall], opts)
        if arc.status < 0:
            raise _Failed(s_cur, f"deceleration curve integration failed: {arc.message}")
        s_stop = arc.t_end
        # a stall: its event, or the margin's velocity row b ≥ 0 firing with it in the same
        # step at b = 0 (with the MVC well above: not a curve that met an MVC at zero speed)
        if arc.fired[1] or (arc.fired[0] and float(arc.dense(s_stop)[0]) <= 1e-12 * (1.0 + b_cur)
                            and not oracle.mvc(s_stop) <= 1e-9 * (1.0 + b_cur)):
            _raise_if_held_at_rest(oracle, s_stop)
            raise _Infeasible(s_stop, f"the end state cannot be reached from s < {s_stop:.6g}: even "
                              "maximum deceleration brings the speed to zero there")
        if arc.fired[0] and s_stop > _EPS_END:
            # the margin closes at the MVC or at a least admissible speed below it (each
            # polygon's speeds² are an interval; the stall above is the least speed 0);
            # through the latter, no state left of it reaches the end (a free bar with a
            # minimum tension in gravity: B had ridden the MVC from there, the profile jumped
            # from ṡ² = 31.7 down to 0.06 at s = 0.5258, "ok"; convex and toppra said
            # infeasible). It is the latter where b_stop lies well below the MVC and speeds²
            # just above it are admissible. Both tests, and not within _EPS_END of the start:
            # next to a zero-inertia end the polygons are ill-conditioned (a clamped two-link
            # arm's margin closed at s = 1e-8 with the MVC at 1.5e17; a free bar's polygon at
            # s = 1e-6 admitted speeds² 4e-6 relative above its MVC). "Well below" is 1e-6
            # relative, 1e-4 within _NEAR_END of a zero-inertia end: the same bar at rtol
            # 1e-12 stopped at s = 1.04e-6, 4.3e-6 below its MVC of 4.7e12, and a 1e-6 gap had
            # called it infeasible (the least-speed exit of free-bar-least-speed.toml: 99.8 %)
            b_stop, top = float(arc.dense(s_stop)[0]), oracle.mvc(s_stop)
            near_end = (zero_inertia[0] and s_stop < _NEAR_END) or (zero_inertia[1] and s_stop > 1.0 - _NEAR_END)
            up = b_stop + 1e-6 * (1.0 + abs(b_stop))
            gap = 1e-4 if near_end else 1e-6
            lo_up, hi_up = oracle.bounds(s_stop, up) if up < top * (1.0 - gap) else (np.inf, -np.inf)
            if lo_up <= hi_up:
                raise _Infeasible(s_stop, f"the end state cannot be reached from s < {s_stop:.6g}: the maximum-"
                                  f"deceleration curve from it leaves the admissible region there at ṡ² = "
                                  f"{b_stop:.6g}, the least admissible speed² (the MVC is {top:.6g}): no tensions "
                                  "hold the structure slower, and none bring it there faster")
        pieces.append(_Piece(s_stop, s_cur, "decel", lambda s, d=arc.dense: d(s)[0], arc.dense.breaks()))
        if s_stop <= 0.0 or not arc.fired[0]:
            break
        s_sw = _ride_left(oracle, s_stop, grid)
        if s_sw < s_stop:
            pieces.append(_Piece(s_sw, s_stop, "mvc", lambda x: oracle.tops_many(np.atleast_1d(x))[0]))
        if s_sw <= 0.0:
            break
        # a curve that met the MVC again within 1e-9 of its start (at a corner of the MVC,
        # where the polygon's top changes vertex, the margin near the top is at round-off)
        # starts the next one further below it, 1e-9 relative and 10x more each time up to
        # 1e-7 (B is then that much low over the curve's first steps): the curves had crept
        # left by ~1e-13 each until max_arcs (a two-link arm on a spline, at some grids)
        creep = creep + 1 if s_cur - s_stop < 1e-9 else 0
        drop = 1e-12 if creep == 0 else 1e-9 * 10.0 ** min(creep - 1, 2)
        s_cur, b_cur = s_sw, oracle.mvc(s_sw) * (1 - drop)
        if not np.isfinite(b_cur):  # no MVC there: the curve left the region through a least speed
            # or into a stretch without tensions, whose start is then the verdict (as where a
            # grid point falls in it: a two-link arm had reported 0.914277 at grids 50 and 200,
            # the stretch's end, and 0.909845 at 1000)
            oracle.hp(s_sw)  # raises _NoTensions where the polygon is empty
            raise _Infeasible(s_sw, f"the end state cannot be reached from s < {s_sw:.6g}: the deceleration "
                              "curve leaves the admissible region there below its least admissible speed (no "
                              "tensions hold the structure that slowly)")
    else:
        raise _too_many_curves(opts.max_arcs, s_cur)
    return sorted(pieces, key=lambda p: p.s0)


#: An MVC at most this times its 90th percentile along the path is zero
#: (:func:`_raise_if_held_at_rest`).
_ZERO_MVC = 1e-9


def _raise_if_held_at_rest(oracle: _Oracle, s_stop: float) -> None:
    """Where the deceleration curve stalled inside a stretch of zero MVC, raise the
    stretch's start as the verdict: the tendons hold the structure there only at rest, so
    it cannot move on from where the stretch begins, whichever way it is approached.

    Judged on the ``SEARCH_MIN_POINTS`` + 1 uniform search points, whatever the grid (on
    the grid's points the verdict had changed with it: next to a zero-inertia end the MVC
    is unbounded at some points and a few 1e-7 at others): the stretch holds the uniform
    point nearest the stall on its left and the points left of it where the MVC is
    "zero", at most :data:`_ZERO_MVC` of its 90th percentile over the points left of the
    stall (the percentile, not the median, so that a path zero over most of its length
    still has a scale); its start is located to 1e-13 between them by :func:`_boundary`.
    A clamped straight three-link spline's MVC is 0.084 at s = 0.962 and zero at every
    uniform point from 0.9648 to 0.9961 (its 90th percentile 6.8e3 1/s²); its stall, at
    s = 0.999998 next to its zero-inertia end, was the verdict ("even maximum
    deceleration brings the speed to zero"), where the speed had been zero since 0.9621.
    Returns (no zero stretch there) or raises :class:`_Infeasible`.
    """
    pts = np.linspace(0.0, 1.0, SEARCH_MIN_POINTS + 1)
    pts = pts[pts < s_stop]
    if not pts.size:
        return
    with np.errstate(invalid="ignore"):
        b = oracle.tops_many(pts)[0]
    finite = b[np.isfinite(b)]
    threshold = _ZERO_MVC * float(np.percentile(finite, 90)) if finite.size else 0.0
    zero = np.isfinite(b) & (b <= threshold)
    if not zero[-1]:
        return
    nonzero = np.flatnonzero(~zero)
    k = int(nonzero[-1]) + 1 if nonzero.size else 0  # the zero run ending at the last point starts at k
    start = 0.0 if k == 0 else _boundary(lambda x: _as_big(oracle.tops_many(x)[0] - threshold, nan=-_BIG),
                                         float(pts[k - 1]), float(pts[k]))
    raise _Infeasible(start, f"the structure cannot move along the path from s = {start:.6g} on: the tendons "
                      f"hold it there only at rest (its largest speed² is at most {float(b[k:].max()):.3g} 1/s² "
                      f"at the {pts.size - k} uniform samples in [{start:.6g}, {s_stop:.6g}], against "
                      f"{threshold / _ZERO_MVC:.4g} 1/s², the 90th percentile along the path)")


#: MVC values above this times the profile's largest speed² are a strip's, unbounded to
#: round-off (:func:`_check_mvc_minima`): the inverse of the region module's test of u ∥ v₂.
_MVC_UNBOUNDED = 1.0 / RANK1_RTOL


def _check_mvc_minima(oracle: _Oracle, pieces: list[_Piece], grid: np.ndarray, mvc_grid: np.ndarray,
                      opts: PhasePlaneOptions) -> None:
    """Raise :class:`_Crossed` where the profile passes above the MVC at one of its minima.

    The curves meet the MVC through an event tested at their step ends, so a dip of the
    MVC narrower than a step goes unseen: on a two-link arm along a spline the MVC falls
    to ṡ² ~ 1e-9 at s = 0.1045871 (a tendon's static tension at its limit) from ~1e-7
    within 3e-8, and a deceleration curve stepped over it at ṡ² ≈ 1e-7 (T came out
    2.9202 s at every grid, with no violation at any grid point; the convex method gave
    2.2–2.4 s). Each interior local minimum of the MVC on the grid is refined by bounded
    Brent minimization between its neighbours (to 1e-10: a crossing of the integration
    tolerance shows on an MVC of slope up to 10 on either side), and the profile may
    exceed the MVC there by the integration tolerance only (1e3 times ``atol + rtol b``;
    at rtol ≥ 1e-3 the check cannot fire). A minimum at an empty polygon is a stretch
    without tensions (:class:`_NoTensions`), as anywhere else.

    A minimum is not refined where the profile stays clearly below it: its largest value
    at five equally spaced points over the two grid intervals, raised by eight times its
    largest slope between neighbouring samples times half their spacing, is below the
    MVC's value at the minimum's grid point, lowered by eight times the MVC's largest slope
    between the three grid points times their spacing (bounds that hold unless a slope
    there exceeds eight times the sampled ones). On the named problems every minimum is
    skipped so; a refinement costs ~30 MVC evaluations (~1.5 ms compiled, ~0.2 s
    certified on helix-mcmp). A dip narrower than the grid spacing that the grid's MVC
    does not show is not found.

    Grid values above ``_MVC_UNBOUNDED`` times the profile's largest speed² at its pieces'
    ends count as unbounded, as infinite ones do: they are a strip's MVC (u ∥ v₂ to
    round-off, the value ~1/ε of the data and its wiggles round-off), whose minima are
    not dips. A free bar along a clamped spline had 24 such minima at ~1e15–1e17 refined,
    3.3 s of its 5.7 s solve, each refined value still ~1e14 times the profile's.
    """
    b_top = max((max(p.b(p.s0), p.b(p.s1)) for p in pieces), default=0.0)
    fin = np.isfinite(mvc_grid) & (mvc_grid <= _MVC_UNBOUNDED * max(b_top, 1e-300))
    m = np.where(fin, mvc_grid, np.inf)
    for k in np.nonzero(fin[1:-1] & (m[1:-1] < m[:-2]) & (m[1:-1] <= m[2:]))[0] + 1:
        lo, hi = float(grid[k - 1]), float(grid[k + 1])
        mvc_lo = m[k] - 8.0 * np.max(np.abs(np.diff(m[k - 1:k + 2])))
        x = np.linspace(lo, hi, 5)
        prof = np.array([_piece_at(pieces, float(s)).b(float(s)) for s in x])
        prof_hi = np.max(prof) + 8.0 * np.max(np.abs(np.diff(prof))) * 0.5
        if prof_hi < mvc_lo:
            continue
        # capped: the MVC may be unbounded next to the minimum (a strip), and Brent's
        # parabolic steps on inf values give NaN (a free bar on a clamped spline)
        cap = 2.0 * float(np.max(m[fin])) + 1.0
        found = minimize_scalar(lambda x: min(oracle.mvc(x), cap), bounds=(lo, hi), method="bounded",
                                options={"xatol": 1e-10})
        s = float(found.x)
        if found.fun == -np.inf:  # an empty polygon (compiled tops): a stretch without tensions
            oracle.hp(s)  # raises _NoTensions there
        b = _piece_at(pieces, s).b(s)
        if b - found.fun > 1e3 * (opts.atol + opts.rtol * abs(b)):
            hint = ""
            if found.fun < 1e-6 * float(np.max(m[fin])):
                hint = (" The MVC all but touches zero there: the tendons can barely hold that configuration "
                        "at rest, and a maneuver through it crawls, with a minimum time that depends on how "
                        "close to zero the MVC comes (a path further from it is better conditioned).")
            raise _Crossed(s, f"the profile passes above the MVC at s = {s:.9g} (ṡ² = {b:.6g} against the MVC's "
                           f"{found.fun:.6g}): the MVC dips there over less than the integrator's steps, "
                           "which step over it; no admissible profile was computed." + hint)


def _check_continuous(pieces: list[_Piece]) -> None:
    """Raise :class:`_Failed` where consecutive pieces of the profile do not meet (to 1e-6
    relative): a profile that jumps in ṡ² is no motion, whatever its tensions at the grid
    points (a safety net: the one such profile found, a curve that had left the region
    through its least speed taken for one that met the MVC, is now infeasible)."""
    for p, q in zip(pieces, pieces[1:]):
        left, right = p.b(p.s1), q.b(q.s0)
        if abs(left - right) > 1e-6 * (1.0 + max(abs(left), abs(right))) or abs(p.s1 - q.s0) > 1e-12:
            raise _Failed(q.s0, f"the computed profile jumps from ṡ² = {left:.6g} to {right:.6g} at s = "
                          f"{q.s0:.9g}: no admissible profile was computed (an internal inconsistency of "
                          "the switching-point search)")


#: Speed², relative to the profile's largest, at or below which it counts as at rest.
_REST_B = 1e-14


def _check_not_at_rest(oracle: _Oracle, pieces: list[_Piece]) -> None:
    """Raise :class:`_Infeasible` where the fastest profile stays at rest inside the path.

    From rest at a point where the tendons admit no positive path acceleration (a_hi ≤ 0
    at ṡ = 0) the structure cannot move on: the acceleration curve stays at ṡ² = 0 and
    its time diverges (a two-link arm without gravity whose clamped spline leaves s = 0
    in a direction its tendons cannot push, a_hi(s, 0) = 0 on (0, 0.18): T came out
    1.8e149 s, "ok"). Every piece is sampled at 17 points and its step ends, so a rest
    shorter than the output grid's spacing is seen too (at rest: ṡ² ≤ 1e-14 of the
    profile's largest, so that a 1e100 kg bar's slow profile is none); a rest point
    counts only where a_hi(s, 0) ≤ 1e-9 |a_lo(s, 0)| there (a profile may pass ṡ² = 0
    where the MVC touches zero and then accelerate, in finite time). The verdict is
    reported from where the rest begins among those samples (the start, for a start at
    rest).
    """
    s_all, b_all = [], []
    for p in pieces:
        steps = p.breaks[(p.breaks > p.s0) & (p.breaks < p.s1)]
        x = np.unique(np.concatenate([np.linspace(p.s0, p.s1, 17), steps]))
        s_all.append(x)
        b_all.append(np.asarray(p.fn(x), float).ravel())
    s_all, b_all = np.concatenate(s_all), np.concatenate(b_all)
    order = np.argsort(s_all, kind="stable")
    s_all, b_all = s_all[order], b_all[order]
    inside = (s_all > _EPS_END) & (s_all < 1.0 - _EPS_END)
    rest = b_all <= _REST_B * float(np.max(b_all, initial=0.0))  # relative: no scale is assumed
    for k in np.nonzero(inside & rest)[0]:
        s_in = float(s_all[k])
        lo, hi = oracle.bounds(s_in, 0.0, "max")
        if not hi <= 1e-9 * (abs(lo) if np.isfinite(lo) else 0.0):  # it can accelerate from rest there
            continue
        j = int(k)
        while j > 0 and rest[j - 1]:
            j -= 1
        s_rest = float(s_all[j])
        raise _Infeasible(s_rest, f"the fastest admissible profile stays at rest from s = {s_rest:.6g} (the largest "
                          f"path acceleration from rest at s = {s_in:.6g} is {hi:.3g} 1/s²): the tendons cannot "
                          "move the structure on along the path from rest there, so no maneuver takes a "
                          "finite time")


def _piece_at(pieces: list[_Piece], s: float) -> _Piece:
    for p in pieces:
        if p.s0 - 1e-14 <= s <= p.s1 + 1e-14:
            return p
    return pieces[-1] if s > pieces[-1].s1 else pieces[0]


def _forward(oracle: _Oracle, b_start: float, B: list[_Piece], grid: np.ndarray,
             opts: PhasePlaneOptions, s_start: float = 0.0,
             s_stop: float = 1.0) -> tuple[list[_Piece], list[SwitchingPoint]]:
    """The minimum-time profile from ``(s_start, b_start)``, under B, up to ``s_stop``."""
    def Bfun(s: float) -> float:
        return _piece_at(B, s).b(s)

    pieces: list[_Piece] = []
    switches: list[SwitchingPoint] = []
    s_cur, b_cur = s_start, b_start
    if b_start > Bfun(s_start) * (1 + 1e-9) + 1e-14:
        raise _Infeasible(s_start, f"the start speed² {b_start:.6g} exceeds the largest one from which the "
                          f"end can still be reached ({Bfun(s_start):.6g})")
    creep = 0  # acceleration curves in a row that met B again at once
    for _ in range(opts.max_arcs):
        def meet(s, y):
            # not within 1e-12 of the start: an arc that leaves the MVC at a kink starts
            # with the slope of the vertex left of it, which would cross B at once
            return y[0] - Bfun(s) if s > s_cur + 1e-12 else -1.0

        meet.terminal, meet.direction = True, 1

        def stall(s, y):
            return y[0] + 1e-14 if s > s_cur + 1e-12 else 1.0

        stall.terminal, stall.direction = True, -1
        arc = _arc(oracle, s_cur, b_cur, s_stop, "max", [meet, stall], opts)
        if arc.status < 0:
            raise _Failed(s_cur, f"acceleration curve integration failed: {arc.message}")
        s_m = arc.t_end
        if arc.fired[1]:
            raise _Infeasible(s_m, f"the structure cannot keep moving at s = {s_m:.6g}: even maximum "
                              "acceleration stops it (e.g. gravity cannot be overcome)")
        if s_m > s_cur:
            pieces.append(_Piece(s_cur, s_m, "accel", lambda s, d=arc.dense: d(s)[0], arc.dense.breaks()))
        if s_m >= s_stop or not arc.fired[0]:
            break
        # follow B from s_m: deceleration curves to their ends, MVC rides while the MVC
        # is a trajectory (:func:`_mvc_exit`); leave B accelerating where it is not
        p = _piece_at(B, s_m)
        if p.kind == "decel":
            switches.append(SwitchingPoint(s_m, Bfun(s_m), "accel-to-decel"))
        s_follow = s_m
        idx = B.index(p)
        while True:
            p = B[idx]
            end = _mvc_exit(oracle, s_follow, p.s1, grid) if p.kind == "mvc" else p.s1
            if end > s_follow:
                if p.kind == "mvc":
                    switches.append(SwitchingPoint(s_follow, Bfun(s_follow), "mvc-arc"))
                pieces.append(_Piece(s_follow, end, p.kind, p.fn, p.breaks))
            s_follow = end
            if end < p.s1 or s_follow >= s_stop or idx + 1 >= len(B):
                break
            idx += 1
            if p.kind == "decel" and B[idx].kind == "mvc":  # where a deceleration curve starts
                switches.append(SwitchingPoint(s_follow, Bfun(s_follow), _classify(oracle, s_follow)))
        if s_follow >= s_stop:
            break
        # an acceleration curve that met B within 1e-9 of its start, again and again: B
        # rides the MVC over a sliver where the MVC is not a trajectory (a switching point
        # of the backward pass a few 1e-9 left of a corner of the MVC, where certified
        # tops differ by ~1e-8 relative: a three-link arm's curves crept on by 1e-12 each
        # until max_arcs). After two, the profile follows B on over 1e-9, then 10 and 100
        # times that (T changes by about that span over ṡ, far below the tolerance)
        creep = creep + 1 if s_m - s_cur < 1e-9 else 0
        if creep >= 2:
            s_jump = min(s_follow + 1e-9 * 10.0 ** min(creep - 2, 2), s_stop)
            p = _piece_at(B, s_follow)
            pieces.append(_Piece(s_follow, s_jump, p.kind, p.fn, p.breaks))
            s_follow = s_jump
            if s_follow >= s_stop:
                break
        s_cur = s_follow
        b_cur = Bfun(s_cur) * (1 - 1e-12)
        switches.append(SwitchingPoint(s_cur, b_cur, _classify(oracle, s_cur)))
    else:
        raise _too_many_curves(opts.max_arcs, s_cur)
    # once each: an arc that leaves B at a kink may meet it again within 1e-12
    kept = switches[:1]
    for sw in switches[1:]:
        if sw.kind != kept[-1].kind or sw.s > kept[-1].s + 1e-9:
            kept.append(sw)
    return pieces, kept


_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


def _piece_times(p: _Piece, nodes: np.ndarray) -> np.ndarray:
    """Cumulative ``t(s) = ∫_{s0}^{s} ds / √b`` at ``nodes`` (sorted, inside the piece).

    16-point Gauss–Legendre on every interval between the nodes, 32 extra subdivisions
    of the piece and the piece's step ends (``p.breaks``: b is a polynomial between them,
    and its second derivative may jump at them, at a kink of s̈'s bound, where a rule
    across one loses its order: ~2e-11 in T on the pulley arm, varying with the grid),
    vectorized over one evaluation of b. At a rest end point (b = 0) the interval is
    rewritten with ``s = s₀ + w²`` (or ``s₁ − w²``), where ``1/√b`` behaves like
    ``1/√(s − s₀)`` and the new integrand ``2w/√b`` is smooth. That end interval keeps
    the length the subdivisions give it (no step end inside it): its nodes nearest the
    end see b with the absolute round-off of ``s₀ + w²``, relatively ~ε/w², and a
    shorter interval (the short first steps of a curve from rest) has them nearer
    (measured 8e-13 in T on the pulley link, against 1e-14).
    """
    a, c = p.s0, p.s1
    if c <= a:
        return np.zeros(nodes.size)
    pts = np.unique(np.concatenate([[a, c], np.linspace(a, c, 33), nodes]))
    b_ends = np.maximum(np.asarray(p.fn(np.array([a, c])), float).ravel(), 0.0)
    scale = max(float(b_ends.max()), 1e-300)
    rest_a = b_ends[0] <= 1e-12 * scale
    rest_c = b_ends[1] <= 1e-12 * scale
    inner = (pts[1] if rest_a else a, pts[-2] if rest_c else c)
    pts = np.unique(np.concatenate([pts, p.breaks[(p.breaks > inner[0]) & (p.breaks < inner[1])]]))
    L, R = pts[:-1], pts[1:]
    half = 0.5 * (R - L)
    # plain nodes
    S = (L + R)[:, None] * 0.5 + half[:, None] * _GL_X[None, :]
    W = half[:, None] * _GL_W[None, :]
    F = None
    kinds = np.zeros(L.size, int)
    if rest_a:
        kinds[0] = 1
    if rest_c:
        kinds[-1] = 2 if kinds[-1] == 0 else 3
    # substituted nodes: w in [0, sqrt(R − L)] (left rest) or s = R − w² (right rest)
    wl = np.sqrt(R - L)
    Wn = 0.5 * wl[:, None] * (_GL_X[None, :] + 1.0)
    Ww = 0.5 * wl[:, None] * _GL_W[None, :]
    S_left = L[:, None] + Wn**2
    S_right = R[:, None] - Wn**2
    S_all = np.where((kinds == 1)[:, None], S_left, np.where((kinds == 2)[:, None], S_right, S))
    if np.any(kinds == 3):  # one interval with rest at both ends: split it at its middle
        k = int(np.nonzero(kinds == 3)[0][0])
        mid = 0.5 * (L[k] + R[k])
        sub = _Piece(L[k], mid, p.kind, p.fn), _Piece(mid, R[k], p.kind, p.fn)
        t_sub = _piece_times(sub[0], np.array([mid]))[-1] + _piece_times(sub[1], np.array([R[k]]))[-1]
    B = np.maximum(np.asarray(p.fn(S_all.ravel()), float).reshape(S_all.shape), 1e-300)
    F = np.where((kinds == 0)[:, None], W / np.sqrt(B), 2.0 * Wn * Ww / np.sqrt(B))
    dt = F.sum(axis=1)
    if np.any(kinds == 3):
        dt[k] = t_sub
    cum = np.concatenate([[0.0], np.cumsum(dt)])
    return np.interp(nodes, pts, cum)


def _profile_accel(oracle: _Oracle, grid_bounds: Callable, grid: np.ndarray, b_grid: np.ndarray,
                   kind: np.ndarray, h: float = 1e-7) -> np.ndarray:
    """s̈ on the grid: the bound of the polygon at each point on the switching curves and
    half the MVC slope (one-sided, :func:`_slopes_right`, left at s = 1) on MVC arcs."""
    lo, hi = grid_bounds(b_grid)
    swap = lo > hi  # on the MVC up to round-off
    with np.errstate(invalid="ignore"):  # inf − inf at zero-inertia points, replaced below
        mid = 0.5 * (lo + hi)
    lo, hi = np.where(swap, mid, lo), np.where(swap, mid, hi)
    a = np.where(kind == "accel", hi, lo)
    bad = ~np.isfinite(a)
    if np.any(bad):  # u = 0 (s̈ does not act there): half the profile's slope b′/2
        a[bad] = 0.5 * np.gradient(b_grid, grid)[bad]
    on_mvc = np.nonzero(kind == "mvc")[0]
    if on_mvc.size:
        a[on_mvc] = 0.5 * _slopes_right(oracle, grid[on_mvc], h)[0]
    return a


def _side_accel(oracle: _Oracle, s: float, b: float, kind: str, side: str, h: float = 1e-7) -> float:
    """s̈ of a piece of ``kind`` at its end ``(s, b)`` on ``side`` ("left": the piece ends
    there, "right": it begins there): the switching curve's own right-hand side
    (:meth:`_Oracle.accel`), or half the MVC's one-sided slope on an MVC ride (as
    :func:`_profile_accel` at grid points)."""
    if kind == "mvc":
        slopes = _slopes_left if side == "left" else _slopes_right
        return 0.5 * float(slopes(oracle, np.array([s]), h)[0][0])
    return oracle.accel(s, b, "max" if kind == "accel" else "min")


def _accel_jumps(oracle: _Oracle, pieces: list[_Piece], joints: list[tuple[float, float]]) -> AccelJumps | None:
    """The jumps of s̈ at the joints ``(s, t)`` of the profile's pieces where the kind
    changes (its switches), inside (0, 1), with s̈ finite on both sides and differing by
    more than the slopes' resolution (a tangent switch leaves the MVC with its slope:
    5.8e-11 apart on two-link-pulley-arm); None without any. Left out: joints between
    pieces of one kind (an MVC ride over a kink of the MVC, where s̈ jumps too, is not a
    switch), joints with the ε-wide constant pieces at a zero-inertia end (s̈ does not
    act there), and a joint whose s̈ cannot be had (the jumps only serve the
    re-simulation, never the verdict)."""
    rows = []
    for (s, t), left, right in zip(joints, pieces[:-1], pieces[1:]):
        if left.kind == right.kind or not _EPS_END < s < 1.0 - _EPS_END:
            continue
        b = left.b(s)
        try:
            before = _side_accel(oracle, s, b, left.kind, "left")
            after = _side_accel(oracle, s, b, right.kind, "right")
        except (_Unbounded, _NoTensions):
            continue
        # beyond the one-sided difference slopes' resolution on an MVC ride (1e-6, as _exit_value)
        jumps = abs(after - before) > 1e-6 * (1.0 + abs(before) + abs(after))
        if np.isfinite(before) and np.isfinite(after) and jumps:
            rows.append((t, s, np.sqrt(b), before, after))
    if not rows:
        return None
    return AccelJumps(*(np.array(col, float) for col in zip(*rows)))


def _grid_region(problem: Problem, grid: np.ndarray, compiled: bool = True):
    """The oracle, the path dynamics on the grid, the MVC there, the reasons of the grid
    points without admissible tensions and the acceleration bounds on the grid (a function
    of the speeds² there).

    Only what the solver needs is built: for certified queries (allocation "inf", n ≥ 3)
    not the whole polygons, but their tops and the bounds at the profile, certified in
    batches (:meth:`_Oracle.certified_on_grid`); otherwise the polygons in one stack.
    """
    if problem.limits.allocation == "inf" and problem.model.n >= 3:
        region, g, exact = region_on_grid(problem, grid)
        oracle = _Oracle(region)
        mvc = np.array([t.b_max for t in oracle.certified_on_grid(g, [_top_query] * grid.size, exact)])
        for k in np.nonzero(~(mvc >= 0))[0]:  # no admissible speed: the exact polygon decides
            hp = exact.get(int(k)) or region.halfplanes_from(g.u[k], g.v2[k], g.v0[k], g.G[k])
            exact[int(k)] = hp
            mvc[k] = top_of(hp).b_max
        reasons = {k: hp.reason for k, hp in exact.items() if not hp.feasible}
        if not reasons:  # keep the facets of the end polygon only (the backward pass starts there)
            k = grid.size - 1
            exact.setdefault(k, region.halfplanes_from(g.u[k], g.v2[k], g.v0[k], g.G[k]))

        def grid_bounds(b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            res = oracle.certified_on_grid(g, [_bounds_query(float(x)) for x in b], exact)
            return np.array([r[0] for r in res]), np.array([r[1] for r in res])

        return oracle, g, mvc, reasons, grid_bounds
    # the stack's rows and tops only: one HalfPlanes object per grid point cost ~5 ms at
    # N = 1000 (pulley arm), more than the rest of the grid's region
    region, g, lost = region_on_grid(problem, grid)
    stack = region.polygons_from(g.u, g.v2, g.v0, g.G)
    mvc = stack.b_max.copy()
    reasons = {int(k): stack.reasons[k] for k in np.nonzero(~stack.feasible)[0]}
    for k, hp in lost.items():
        mvc[k], reasons[k] = top_of(hp).b_max, hp.reason
    return _Oracle(region, compiled), g, mvc, dict(sorted(reasons.items())), stack.accel_bounds


def solve(problem: Problem, options: PhasePlaneOptions | None = None) -> Solution:
    """Minimum-time maneuver of ``problem`` by the phase-plane switching-point method.

    Parameters
    ----------
    problem : Problem
    options : PhasePlaneOptions, optional

    Returns
    -------
    Solution
        ``status`` ok with T and the profiles, or infeasible with the path point and the
        reason (never an exception for an infeasible maneuver); failed, with the point,
        where the profile passes above the MVC at one of its minima, a dip the curves'
        steps went over (:func:`_check_mvc_minima`), or s̈ is unbounded. ``stats``: ``wall_s``;
        ``region_evaluations`` (polygons built whole); ``certified_queries`` (answers from
        remembered facets, certified by an allocation), ``rewinds`` (curve integrations
        gone back to a step with a wrong answer), ``certified_tries`` (Runge–Kutta tries
        on certified answers), ``lp_count`` (LPs of the exact polygons) — these for
        allocation "inf" with n ≥ 3; ``compiled_steps`` and ``flagged_queries`` (compiled
        DOP853 tries, and queries sent to the exact polygons, where compiled); ``kink_retries``
        (tries, certified or compiled, retried up to a kink of the right-hand side);
        ``arcs`` and ``switching_points``.
    """
    opts = options or PhasePlaneOptions()
    t0 = time.perf_counter()
    N = opts.grid or problem.solver.grid
    grid = np.linspace(0.0, 1.0, N)
    oracle, dyn_grid, mvc_grid, reasons, grid_bounds = _grid_region(problem, grid, opts.compiled)
    region = oracle.region
    base = dict(problem=problem.name, method="phase-plane", allocation=problem.limits.allocation)
    lo_t, hi_t = region.lower, region.upper

    def verdict(status: Status, s: float, message: str, **stats) -> Solution:
        return Solution(status=status, s=grid, mvc=mvc_grid, infeasible_at=float(s), message=message,
                        tension_lower=lo_t, tension_upper=hi_t,
                        stats={"wall_s": time.perf_counter() - t0, **stats}, **base)

    def no_tensions(lo: float, hi: float, why: str) -> Solution:
        s_bad, why = first_inadmissible(region, lo, hi, why)
        return verdict(Status.INFEASIBLE, s_bad, f"no admissible tensions at s = {s_bad:.6g}: {why}")

    if reasons:
        k = min(reasons)
        return no_tensions(grid[max(k - 1, 0)], grid[k], reasons[k])
    b0 = problem.boundary.start_speed_per_s ** 2
    b1 = problem.boundary.end_speed_per_s ** 2
    free0, free1 = free_ends(problem)
    try:
        bad_end = boundary_diagnosis(problem)
        if bad_end is not None:
            raise _Infeasible(*bad_end)
        s_end, s_start = 1.0, 0.0
        if free1:  # start the backward pass next to the end, at its velocity limit
            b1, s_end = _end_speed2(problem, 1.0), 1.0 - _EPS_END
        search = _search_points(grid)
        B = _backward(oracle, b1, search, opts, s_end=s_end, zero_inertia=(free0, free1))
        if free1:
            B.append(_constant_piece(s_end, 1.0, "decel", b1))
        if free0:
            b0, s_start = min(_end_speed2(problem, 0.0), _piece_at(B, _EPS_END).b(_EPS_END)), _EPS_END
        pieces, switches = _forward(oracle, b0, B, search, opts, s_start=s_start, s_stop=s_end)
        if free0:
            pieces.insert(0, _constant_piece(0.0, s_start, "accel", b0))
        if free1 and pieces[-1].s1 < 1.0:
            pieces.append(B[-1])
        _check_continuous(pieces)
        _check_mvc_minima(oracle, pieces, grid, mvc_grid, opts)
        _check_not_at_rest(oracle, pieces)
        b_arrive = pieces[-1].b(1.0)
        if abs(b_arrive - b1) > 1e-6 * max(1.0, b1):
            raise _Infeasible(1.0, f"the end speed² {b1:.6g} cannot be reached (the fastest admissible "
                              f"profile arrives with {b_arrive:.6g})")
        # time along the profile (its quadrature and the MVC rides' slopes query the region too)
        T = 0.0
        t_grid = np.zeros(N)
        b_grid = np.zeros(N)
        kind = np.empty(N, object)
        joints = []  # (s, t) where one piece ends and the next begins
        for p in pieces:
            inside = np.nonzero((grid >= p.s0) & (grid <= p.s1))[0]
            times = _piece_times(p, np.concatenate([grid[inside], [p.s1]]))
            t_grid[inside] = T + times[:-1]
            if inside.size:  # a short piece may hold no grid point (a dense output refuses no points)
                b_grid[inside] = np.maximum(np.asarray(p.fn(grid[inside]), float).ravel(), 0.0)
            kind[inside] = p.kind
            T += float(times[-1])
            joints.append((p.s1, T))
        t_grid[-1] = T
        a_grid = _profile_accel(oracle, grid_bounds, grid, b_grid, kind)
        jumps = _accel_jumps(oracle, pieces, joints[:-1])
    except _Infeasible as exc:  # and _Failed (_Crossed, ...), a failure
        return verdict(Status.FAILED if isinstance(exc, _Failed) else Status.INFEASIBLE, exc.s, exc.message,
                       region_evaluations=oracle.evaluations)
    except _NoTensions as exc:
        # a stretch without tensions between two grid points (where the grid's polygons
        # all exist): located from the grid point before it, as a grid point's would be
        # (a two-link arm at grid 50: its curves had ground 146 s through the stretch
        # until DOP853's step fell below the spacing of floats, at 0.428, not 0.425868)
        return no_tensions(grid[max(int(np.searchsorted(grid, exc.s)) - 1, 0)], exc.s, exc.reason)
    except _Unbounded as exc:
        return verdict(Status.FAILED, exc.s, f"the path acceleration is unbounded at s = {exc.s:.6g} (the "
                       "tendons do not resist motion along the path there)")
    stats = {
        "wall_s": time.perf_counter() - t0,
        "region_evaluations": oracle.evaluations,
        "certified_queries": oracle.certified_queries,
        "rewinds": oracle.rewinds,
        "certified_tries": oracle.tries,  # Runge–Kutta tries on certified queries (n ≥ 3) ...
        "kink_retries": oracle.kink_retries,  # tries (certified or compiled) retried up to a kink
        "lp_count": region.lp_count,
        "arcs": len(pieces),
        "switching_points": len(switches),
        "compiled_steps": oracle.fast.steps if oracle.fast else 0,
        "flagged_queries": oracle.fast.flagged if oracle.fast else 0,
    }
    return finish_solution(problem, "phase-plane", grid, dyn_grid, t_grid, np.sqrt(b_grid), a_grid, T,
                           mvc_grid, switches, stats, region, jumps=jumps)
