"""Admissible region of the path acceleration and speed (seed §5, Theorem 2, Corollary 2).

At a path point s the tendon constraint ``G t = u a + v2 b + v0`` with
``t ∈ [t_lo, t_hi]``, ``a = s̈``, ``b = ṡ²`` defines a convex polygon of admissible
``(a, b)``. It is represented exactly by half-planes ``α a + β b ≤ γ`` (rows normalized
so that ``α² + β² = 1``), always including ``b ≥ 0``:

- allocation ``"2"`` (Corollary 2, η = η₂* fixed): ``t = G⁺τ + (I − G⁺G) t_d`` with
  ``t_d = f_y/2`` is affine in (a, b), so each tendon gives two half-planes
  (the seed's f and g, written without dividing by c_i);
- allocation ``"inf"`` (Theorem 2, η free): the (a, b) for which τ lies in the zonotope
  ``Z = G·box``. For n = 1, Z is an interval; for n = 2 its facets are normal to the
  generators; for n ≥ 3 the polygon is computed exactly as the projection of the
  polytope in (a, b, t) by support-function linear programs.

Constraints whose α vanishes bound b alone: they are the velocity limits at the
"zero-inertia" points of the phase-plane literature (ERRATA §5), never divided by zero.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from .dynamics import PathDynamics
from .linalg import range_and_null_space
from .lp import linprog

__all__ = ["HalfPlanes", "AdmissibleRegion", "Top", "PolygonStack"]

log = logging.getLogger(__name__)

_GEOM_TOL = 1e-10  # feasibility slack on normalized half-planes (relative to the data scale)
# a certified point's forces must lie in G's range to this, relative to their size (the
# allocation's round-off is ~1e-15 cond(G))
_RANGE_RTOL = 1e-9
RANK1_RTOL = 1e-10  # σ₂/σ₁ of [u v₂] below this: u ∥ v₂, the polygon is a strip in a + κ b
_ALPHA_ZERO = 1e-12  # |α| below this: the row bounds b alone (a velocity limit)
_FLOAT_ROWS = 24  # polygons with at most this many rows answer queries in plain Python floats
_NO_SPEED = ("no admissible tensions at any speed: no s̈ and ṡ² ≥ 0 give generalized forces "
             "u s̈ + v₂ ṡ² + v₀ that the tendons can produce within their limits (e.g. a static "
             "load v₀ such as gravity beyond their capacity)")


def facet_normals(gens: np.ndarray) -> np.ndarray:
    """Unit normals of the hyperplanes spanned by n − 1 generators.

    Parameters
    ----------
    gens : ndarray, shape (..., n, n − 1)
        The generators of each facet as columns.

    Returns
    -------
    ndarray, shape (..., n)
        y with ``gensᵀ y = 0`` and ``|y| = 1`` (sign arbitrary).

    Notes
    -----
    y solves ``[gens | x]ᵀ y = e_n`` for a fixed generic unit vector x (an LU solve, about
    3x cheaper than the complete QR whose last column is the normal, measured on stacks of
    12 x 11 matrices). Where x lies too close to the span of the generators the residual
    ``|gensᵀ y|`` exceeds 1e-12 · |gens| and that facet falls back to the QR. Any y gives
    a valid (outer) zonotope inequality, so the accuracy only affects how tight a candidate
    facet is, and certification is exact either way.
    """
    return _facet_normals_rows(np.swapaxes(gens, -1, -2))


def _facet_normals_rows(rows: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
    """:func:`facet_normals` of the generators given as rows, shape (..., n − 1, n): the
    system ``[rows; xᵀ] y = e_n`` is assembled with one copy (the generators of a stack of
    facets come as rows from one fancy index of Gᵀ). ``scale``: ``max |rows|`` per facet,
    shape (...,), if known (from the columns of G, cheaper than a pass over the stack)."""
    n = rows.shape[-1]
    x = _generic_unit(n)
    At = np.concatenate([rows, np.broadcast_to(x, rows.shape[:-2] + (1, n))], axis=-2)
    e = np.zeros((n, 1))
    e[-1] = 1.0
    with np.errstate(all="ignore"):
        try:
            y = np.linalg.solve(At, np.broadcast_to(e, At.shape[:-1] + (1,)))[..., 0]
        except np.linalg.LinAlgError:  # exactly singular ones (det 0, the same LU): by QR
            y = np.full(rows.shape[:-2] + (n,), np.nan)
            regular = np.linalg.det(At) != 0
            if regular.any():
                try:
                    y[regular] = np.linalg.solve(At[regular], e)[..., 0]
                except np.linalg.LinAlgError:
                    pass
        y = y / np.linalg.norm(y, axis=-1, keepdims=True)
        resid = np.abs(np.matmul(rows, y[..., None])[..., 0]).max(axis=-1, initial=0.0)
        if scale is None:
            scale = np.abs(rows).max(axis=(-1, -2), initial=0.0)
        bad = ~(resid <= 1e-12 * np.maximum(scale, 1e-300))
    if np.any(bad):
        Q, _ = np.linalg.qr(np.swapaxes(rows[bad], -1, -2), mode="complete")
        y[bad] = Q[..., -1]
    return y


_UNIT: dict[int, np.ndarray] = {}


def _generic_unit(n: int) -> np.ndarray:
    """A fixed pseudo-random unit vector of Rⁿ (the same in every run)."""
    x = _UNIT.get(n)
    if x is None:
        x = np.random.default_rng(20261213 + n).normal(size=n)
        x = _UNIT[n] = x / np.linalg.norm(x)
    return x


def _split_floats(al: list, be: list, ga: list) -> tuple[list, list, list]:
    """Rows as float tuples split by the sign of α (see :meth:`HalfPlanes._rows_as_floats`)."""
    pos = [(a, b, g) for a, b, g in zip(al, be, ga) if a > _ALPHA_ZERO]
    neg = [(a, b, g) for a, b, g in zip(al, be, ga) if a < -_ALPHA_ZERO]
    zer = [(b, g) for a, b, g in zip(al, be, ga) if -_ALPHA_ZERO <= a <= _ALPHA_ZERO]
    return pos, neg, zer


@dataclass(frozen=True)
class HalfPlanes:
    """Polygon ``{(a, b): alpha a + beta b <= gamma}`` at one path point.

    Attributes
    ----------
    alpha, beta, gamma : ndarray, shape (K,)
        Normalized rows (``alpha² + beta² = 1``).
    feasible : bool
        False when the polygon is empty (no admissible tensions even at rest) or the
        tendon network is singular here; ``reason`` says which.
    reason : str
    """

    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    feasible: bool = True
    reason: str = ""
    top: "Top | None" = field(default=None, compare=False, repr=False)
    """The :func:`top_of` result when it was computed with the polygon (batched builds)."""

    def _rows_by_sign(self) -> tuple:
        """Rows split by the sign of α (computed once per polygon: queries repeat)."""
        split = self.__dict__.get("_split")
        if split is None:
            al, be, ga = self.alpha, self.beta, self.gamma
            pos, neg = al > _ALPHA_ZERO, al < -_ALPHA_ZERO
            zer = ~(pos | neg)
            split = (al[pos], be[pos], ga[pos], al[neg], be[neg], ga[neg], be[zer], ga[zer])
            object.__setattr__(self, "_split", split)
        return split

    def _rows_as_floats(self) -> tuple | None:
        """The split rows as Python floats (small polygons: cheaper than numpy calls):
        ``([(α, β, γ) with α > 0], [(α, β, γ) with α < 0], [(β, γ) with α = 0])``."""
        rows = self.__dict__.get("_floats", False)
        if rows is False:
            rows = None
            if len(self.alpha) <= _FLOAT_ROWS:
                rows = _split_floats(self.alpha.tolist(), self.beta.tolist(), self.gamma.tolist())
            object.__setattr__(self, "_floats", rows)
        return rows

    def speed_band(self) -> tuple[float, float]:
        """``(b_lo, b_hi)`` set by the rows with α = 0 (velocity limits ``β b ≤ γ``, with
        b ≥ 0); ``(0, inf)`` when there are none."""
        bz, gz = self._rows_by_sign()[6:]
        up, dn = bz > 0, bz < 0
        hi = float(np.min(gz[up] / bz[up], initial=np.inf))
        lo = max(0.0, float(np.max(gz[dn] / bz[dn], initial=0.0)))
        return lo, hi

    def accel_bounds(self, b: float) -> tuple[float, float]:
        """Smallest and largest admissible ``a`` at speed² ``b`` (``lo > hi``: none)."""
        rows = self._rows_as_floats()
        if rows is not None:
            pos, neg, zer = rows
            tol = -_GEOM_TOL * (1.0 + abs(b))
            if any(g - be * b < tol for be, g in zer):
                return np.inf, -np.inf
            hi = min([(g - be * b) / a for a, be, g in pos], default=np.inf)
            lo = max([(g - be * b) / a for a, be, g in neg], default=-np.inf)
            return lo, hi
        ap, bp, gp, an, bn, gn, bz, gz = self._rows_by_sign()
        lo, hi = -np.inf, np.inf
        if bz.size and np.any(gz - bz * b < -_GEOM_TOL * (1.0 + abs(b))):
            return np.inf, -np.inf
        if ap.size:
            hi = float(np.min((gp - bp * b) / ap))
        if an.size:
            lo = float(np.max((gn - bn * b) / an))
        return lo, hi

    def vertices_fast(self, interior: np.ndarray | None = None) -> np.ndarray | None:
        """Vertices by Qhull's half-space intersection (O(K log K)); None if it cannot.

        Needs a point strictly inside; without one the slower :meth:`vertices` is used.
        """
        if interior is None:
            V = self.vertices()
            return V if V.shape[0] else None
        from scipy.spatial import HalfspaceIntersection
        from scipy.spatial import QhullError

        slack = self.gamma - self.alpha * interior[0] - self.beta * interior[1]
        if np.any(slack <= 1e-12 * (1 + np.abs(interior).max())):
            return None
        try:
            with np.errstate(divide="ignore", invalid="ignore"):  # non-finite vertices are refused below
                hs = HalfspaceIntersection(np.column_stack([self.alpha, self.beta, -self.gamma]), interior)
        except (QhullError, ValueError):
            return None
        V = hs.intersections
        if not np.all(np.isfinite(V)):
            return None
        c = V.mean(axis=0)
        return V[np.argsort(np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0]))]

    def vertices(self) -> np.ndarray:
        """Vertices (k, 2) of the polygon, counter-clockwise; empty if unbounded/empty."""
        A = np.column_stack([self.alpha, self.beta])
        K = A.shape[0]
        i, j = np.triu_indices(K, 1)
        det = A[i, 0] * A[j, 1] - A[i, 1] * A[j, 0]
        ok = np.abs(det) > 1e-12
        i, j, det = i[ok], j[ok], det[ok]
        a = (self.gamma[i] * A[j, 1] - A[i, 1] * self.gamma[j]) / det
        b = (A[i, 0] * self.gamma[j] - self.gamma[i] * A[j, 0]) / det
        P = np.column_stack([a, b])
        scale = 1.0 + np.abs(P).max(axis=1)
        viol = (A @ P.T - self.gamma[:, None]).max(axis=0)
        P = P[viol <= _GEOM_TOL * scale * 10]
        if P.shape[0] == 0:
            return P
        P = np.unique(np.round(P, 12), axis=0)
        c = P.mean(axis=0)
        order = np.argsort(np.arctan2(P[:, 1] - c[1], P[:, 0] - c[0]))
        return P[order]


@dataclass(frozen=True)
class Top:
    """Top of the polygon: the maximum velocity curve value and the a-range there.

    ``b_max`` is ``inf`` where the speed is not bounded; ``a_lo == a_hi`` except at
    singular (zero-inertia) points where the top is a horizontal edge.
    """

    b_max: float
    a_lo: float
    a_hi: float


def top_of(hp: HalfPlanes) -> Top:
    """Maximum b over the polygon and the range of a at that b (exact, O(K²) vectorized).

    With ``hi(b) = min_j (γ_j − β_j b)/α_j`` over rows with α > 0 and
    ``lo(b) = max_k (γ_k − β_k b)/α_k`` over rows with α < 0, the speed ``b`` is
    admissible iff every pair satisfies ``hi_j(b) ≥ lo_k(b)`` (a linear inequality in
    b) and the rows with α = 0 hold. The MVC is the smallest upper bound these give.
    """
    if hp.top is not None:
        return hp.top
    if not hp.feasible:
        return Top(-np.inf, np.nan, np.nan)
    al, be, ga = hp.alpha, hp.beta, hp.gamma
    pos, neg = al > 1e-12, al < -1e-12
    zer = ~(pos | neg)
    b_hi, b_lo = np.inf, -np.inf
    up, dn = zer & (be > 0), zer & (be < 0)
    if up.any():
        b_hi = float(np.min(ga[up] / be[up]))
    if dn.any():
        b_lo = float(np.max(ga[dn] / be[dn]))
    if pos.any() and neg.any():
        cj, dj = ga[pos] / al[pos], -be[pos] / al[pos]  # hi_j(b) = cj + dj b
        ck, dk = ga[neg] / al[neg], -be[neg] / al[neg]  # lo_k(b) = ck + dk b
        C = cj[:, None] - ck[None, :]
        D = dj[:, None] - dk[None, :]
        tol = 1e-13 * (1.0 + np.abs(D))
        dec, inc, flat = D < -tol, D > tol, np.abs(D) <= tol
        if np.any(C[flat] < -_GEOM_TOL * (1.0 + np.abs(C[flat]))):
            return Top(-np.inf, np.nan, np.nan)
        if dec.any():
            b_hi = min(b_hi, float(np.min(C[dec] / -D[dec])))
        if inc.any():
            b_lo = max(b_lo, float(np.max(-C[inc] / D[inc])))
    if b_hi < b_lo - _GEOM_TOL * (1.0 + abs(b_lo)) or b_hi < -_GEOM_TOL:
        return Top(-np.inf, np.nan, np.nan)
    if not np.isfinite(b_hi):
        return Top(np.inf, np.nan, np.nan)
    lo, hi = hp.accel_bounds(b_hi)
    if lo > hi:  # round-off at the vertex
        lo = hi = 0.5 * (lo + hi)
    return Top(b_hi, lo, hi)


def _normalize(alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray, scale: float) -> HalfPlanes:
    """Scale rows to unit (α, β); rows with (α, β) ≈ 0 are checked and dropped."""
    nrm = np.hypot(alpha, beta)
    tiny = nrm <= 1e-13 * max(scale, 1e-300)
    if np.any(gamma[tiny] < -1e-9 * max(scale, 1.0) * (1 + np.abs(gamma[tiny]).max(initial=0))):
        return HalfPlanes(np.zeros(0), np.zeros(0), np.zeros(0), False,
                          "a tendon limit is violated whatever the motion (tensions fixed by G here)")
    keep = ~tiny
    al, be, ga = alpha[keep] / nrm[keep], beta[keep] / nrm[keep], gamma[keep] / nrm[keep]
    # b >= 0 always
    al = np.append(al, 0.0)
    be = np.append(be, -1.0)
    ga = np.append(ga, 0.0)
    hp = HalfPlanes(al, be, ga)
    lo, hi = hp.accel_bounds(0.0)
    if lo <= hi:  # admissible at rest: the common case, no further test needed
        return hp
    if top_of(hp).b_max < 0:
        return HalfPlanes(al, be, ga, False, _NO_SPEED)
    return hp


def _degenerate_polygon(V: np.ndarray) -> HalfPlanes:
    """The polygon that is the segment between the two rows of ``V`` (or the point ``V[0]``):
    four rows, the segment's line both ways and its two ends (and b ≥ 0, as every polygon).

    The support LPs of a polygon with u ∦ v₂ span a segment or a point where the plane
    ``τ = u a + v₂ b + v₀`` only touches the zonotope ``G·box`` (on an edge or at a
    vertex: a tendon network whose self-stress reaches a limit there). The set is bounded,
    since (a, b) ↦ u a + v₂ b is one-to-one and the zonotope is bounded. It had been
    taken for a strip (the rank-1 rows, bounded along ``a + κ b`` only, b unbounded):
    a three-link arm on a clamped straight spline, whose polygons are the point (0, 0)
    from s = 0.965 (scipy LPs), had an unbounded MVC there.
    """
    p, q = V[0], V[-1]
    d = q - p
    L = float(np.hypot(d[0], d[1]))
    e = d / L if L > 0 else np.array([1.0, 0.0])
    w = np.array([e[1], -e[0]])
    c = float(w @ p)
    alpha = np.array([w[0], -w[0], e[0], -e[0]])
    beta = np.array([w[1], -w[1], e[1], -e[1]])
    gamma = np.array([c, -c, float(e @ q), -float(e @ p)])
    return _normalize(alpha, beta, gamma, 1.0)


def _signs(al: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    pos = valid & (al > _ALPHA_ZERO)
    neg = valid & (al < -_ALPHA_ZERO)
    return pos, neg, valid & ~(pos | neg)


def _bounds_rows(al, be, ga, valid, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`HalfPlanes.accel_bounds` for stacked rows (N, K) at speeds² ``b`` (N,)."""
    pos, neg, zer = _signs(al, valid)
    rhs = ga - be * b[:, None]
    ratio = rhs / np.where(pos | neg, al, 1.0)
    hi = np.where(pos, ratio, np.inf).min(axis=1, initial=np.inf)
    lo = np.where(neg, ratio, -np.inf).max(axis=1, initial=-np.inf)
    bad = np.any(zer & (rhs < (-_GEOM_TOL * (1.0 + np.abs(b)))[:, None]), axis=1)
    lo[bad], hi[bad] = np.inf, -np.inf
    return lo, hi


def _first(mask: np.ndarray, *arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """Per row of ``mask`` (N, K), move the selected entries first and keep as many columns
    as the largest selection: ``(mask', *arrays')`` with shape (N, K')."""
    order = np.argsort(~mask, axis=1, kind="stable")
    width = int(mask.sum(axis=1).max(initial=0))
    order = order[:, :width]
    return tuple(np.take_along_axis(a, order, axis=1) for a in (mask,) + arrays)


def _tops_rows(al, be, ga, valid, feasible) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`top_of` for stacked rows (N, K): ``(b_max, a_lo, a_hi)``, same rules and
    tolerances; the test of every pair of rows with α > 0 and α < 0 is an (N, K₊, K₋) array."""
    pos, neg, zer = _signs(al, valid)
    up, dn = zer & (be > 0), zer & (be < 0)
    ratio_b = ga / np.where(up | dn, be, 1.0)
    b_hi = np.where(up, ratio_b, np.inf).min(axis=1, initial=np.inf)
    b_lo = np.where(dn, ratio_b, -np.inf).max(axis=1, initial=-np.inf)
    safe = np.where(pos | neg, al, 1.0)
    c, d = ga / safe, -be / safe  # a = c + d b on each row's boundary
    pos_k, c_p, d_p = _first(pos, c, d)
    neg_k, c_n, d_n = _first(neg, c, d)
    pair = pos_k[:, :, None] & neg_k[:, None, :]
    C = c_p[:, :, None] - c_n[:, None, :]
    D = d_p[:, :, None] - d_n[:, None, :]
    tol = 1e-13 * (1.0 + np.abs(D))
    dec, inc = pair & (D < -tol), pair & (D > tol)
    flat = pair & (np.abs(D) <= tol)
    empty = np.any(flat & (C < -_GEOM_TOL * (1.0 + np.abs(C))), axis=(1, 2))
    safe_d = np.where(dec | inc, D, 1.0)
    b_hi = np.minimum(b_hi, np.where(dec, C / -safe_d, np.inf).min(axis=(1, 2), initial=np.inf))
    b_lo = np.maximum(b_lo, np.where(inc, -C / safe_d, -np.inf).max(axis=(1, 2), initial=-np.inf))
    with np.errstate(invalid="ignore"):  # b_lo = -inf
        empty |= (b_hi < b_lo - _GEOM_TOL * (1.0 + np.abs(b_lo))) | (b_hi < -_GEOM_TOL) | ~feasible
    finite = np.isfinite(b_hi) & ~empty
    lo, hi = _bounds_rows(al, be, ga, valid, np.where(finite, b_hi, 0.0))
    with np.errstate(invalid="ignore"):  # -inf + inf where u = 0 (the a-range is unbounded)
        mid = 0.5 * (lo + hi)
    swap = lo > hi  # round-off at the vertex
    lo, hi = np.where(swap, mid, lo), np.where(swap, mid, hi)
    b_max = np.where(empty, -np.inf, b_hi)
    return b_max, np.where(finite, lo, np.nan), np.where(finite, hi, np.nan)


@dataclass(frozen=True)
class PolygonStack:
    """Polygons at N path points as padded row arrays (one numpy pass over the grid).

    Attributes
    ----------
    alpha, beta, gamma : ndarray, shape (N, K)
        Normalized rows; ``valid[k]`` selects the rows of polygon k (the others are padding).
    valid : ndarray of bool, shape (N, K)
    feasible : ndarray of bool, shape (N,)
    reasons : list of str
    """

    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    valid: np.ndarray
    feasible: np.ndarray
    reasons: list

    @classmethod
    def from_list(cls, polys: list[HalfPlanes]) -> "PolygonStack":
        """Stack of already built polygons (padded with rows ``0 ≤ 1``)."""
        N, K = len(polys), max((len(hp.alpha) for hp in polys), default=0)
        al, be, ga = np.zeros((N, K)), np.zeros((N, K)), np.ones((N, K))
        valid = np.zeros((N, K), bool)
        for k, hp in enumerate(polys):
            r = len(hp.alpha)
            al[k, :r], be[k, :r], ga[k, :r], valid[k, :r] = hp.alpha, hp.beta, hp.gamma, True
        feasible = np.array([hp.feasible for hp in polys], bool)
        return cls(al, be, ga, valid, feasible, [hp.reason for hp in polys])

    def tops(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:func:`top_of` of every polygon, ``(b_max, a_lo, a_hi)`` each (N,): the maximum
        velocity curve and the a-range at its top (computed once, in chunks of bounded memory)."""
        got = self.__dict__.get("_tops")
        if got is None:
            N, K = self.alpha.shape
            got = (np.empty(N), np.empty(N), np.empty(N))
            step = max(1, 2_000_000 // max(K * K, 1))
            for i in range(0, N, step):
                sl = slice(i, i + step)
                vals = _tops_rows(self.alpha[sl], self.beta[sl], self.gamma[sl], self.valid[sl], self.feasible[sl])
                for out, val in zip(got, vals):
                    out[sl] = val
            object.__setattr__(self, "_tops", got)
        return got

    @property
    def b_max(self) -> np.ndarray:
        """The maximum velocity curve (speed² at the top of each polygon)."""
        return self.tops()[0]

    @property
    def a_lo(self) -> np.ndarray:
        return self.tops()[1]

    def accel_bounds(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`HalfPlanes.accel_bounds` of every polygon at its own speed² ``b[k]``."""
        return _bounds_rows(self.alpha, self.beta, self.gamma, self.valid, np.asarray(b, float))

    def halfplanes(self, with_tops: bool = True, with_floats: bool = False) -> list[HalfPlanes]:
        """One :class:`HalfPlanes` per point (views of the rows where none is padding),
        carrying its top when ``with_tops`` and, for small polygons, its rows as Python
        floats when ``with_floats`` (for many single queries each)."""
        out = []
        full = self.valid.all(axis=1)
        tops = self.tops() if with_tops else None
        small = with_floats and self.alpha.shape[1] <= _FLOAT_ROWS
        if small:
            al, be, ga, va = (x.tolist() for x in (self.alpha, self.beta, self.gamma, self.valid))
        for k in range(self.alpha.shape[0]):
            top = Top(float(tops[0][k]), float(tops[1][k]), float(tops[2][k])) if with_tops else None
            if full[k]:
                rows = self.alpha[k], self.beta[k], self.gamma[k]
            else:
                v = self.valid[k]
                rows = self.alpha[k, v], self.beta[k, v], self.gamma[k, v]
            hp = HalfPlanes(*rows, bool(self.feasible[k]), self.reasons[k], top)
            if small:
                row = (al[k], be[k], ga[k])
                if not full[k]:
                    row = tuple([x for x, v in zip(r, va[k]) if v] for r in row)
                object.__setattr__(hp, "_floats", _split_floats(*row))
            out.append(hp)
        return out


def _normalize_rows(alpha, beta, gamma, ok, scale) -> tuple[np.ndarray, ...]:
    """:func:`_normalize` for stacked rows (N, K) with row mask ``ok`` and scales (N,).

    Returns normalized rows with the row ``b ≥ 0`` appended, their mask, and a code per
    point: 0 feasible so far, 1 a tendon limit violated whatever the motion (no rows).
    """
    nrm = np.hypot(alpha, beta)
    sc = np.maximum(scale, 1e-300)[:, None]
    tiny = ok & (nrm <= 1e-13 * sc)
    g_tiny = np.where(tiny, np.abs(gamma), 0.0).max(axis=1, initial=0.0)
    lim = -1e-9 * np.maximum(scale, 1.0) * (1.0 + g_tiny)
    violated = np.any(tiny & (gamma < lim[:, None]), axis=1)
    keep = ok & ~tiny
    inv = 1.0 / np.where(keep, nrm, 1.0)
    N = alpha.shape[0]
    al = np.column_stack([np.where(keep, alpha * inv, 0.0), np.zeros(N)])
    be = np.column_stack([np.where(keep, beta * inv, 0.0), -np.ones(N)])
    ga = np.column_stack([np.where(keep, gamma * inv, 1.0), np.zeros(N)])
    valid = np.column_stack([keep, np.ones(N, bool)])
    valid[violated] = False
    return al, be, ga, valid, violated


def _stack_from_rows(rows: tuple, ok: np.ndarray, scale: np.ndarray, rank_reason: dict[int, str]) -> PolygonStack:
    """Normalized polygons from unnormalized rows (the rules of :func:`_normalize`, per point)."""
    N = ok.shape[0]
    al, be, ga, valid, violated = _normalize_rows(*rows, ok, scale)
    reasons = [""] * N
    for k in np.nonzero(violated)[0]:
        reasons[k] = "a tendon limit is violated whatever the motion (tensions fixed by G here)"
    for k, why in rank_reason.items():
        valid[k], violated[k], reasons[k] = False, True, why
    stack = PolygonStack(al, be, ga, valid, ~violated, reasons)
    lo0, hi0 = stack.accel_bounds(np.zeros(N))
    for k in np.nonzero(stack.feasible & (lo0 > hi0))[0]:  # not at rest: at any speed?
        v = valid[k]
        if top_of(HalfPlanes(al[k, v], be[k, v], ga[k, v])).b_max < 0:
            stack.feasible[k], reasons[k] = False, _NO_SPEED
    return stack


# Screening of the remembered facets over one Runge–Kutta step (:func:`_may_bind`): a
# facet is kept where its least slack at the step's two ends is within _BIND_REACH times
# its change between them (a slack that varies about linearly over the step), or within
# _BIND_FLOOR of the bounds' size.
_BIND_REACH = 3.0
_BIND_FLOOR = 1e-6


def is_strip(u: np.ndarray, v2: np.ndarray) -> bool:
    """u ∥ v₂ (σ₂/σ₁ of [u v₂] at most ``RANK1_RTOL``): the forces depend on a + κ b
    only, and the polygon is a strip (or empty)."""
    sv = np.linalg.svd(np.column_stack([u, v2]), compute_uv=False)
    return bool(sv[-1] <= RANK1_RTOL * max(sv[0], 1e-300))


def strip_section(hp: "HalfPlanes", u: np.ndarray, v2: np.ndarray) -> np.ndarray | None:
    """The two ends ``[(lo, 0), (hi, 0)]`` of an outer (candidate) polygon's section at
    b = 0 where the true polygon is a strip (:func:`is_strip`), else None (also where the
    section is not finite). With both ends admissible the strip is the candidate's, top
    (b_max = inf) included: the true one is a strip too, and inside the outer one."""
    if not is_strip(u, v2):
        return None
    lo, hi = hp.accel_bounds(0.0)
    if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
        return None
    return np.array([[lo, 0.0], [hi, 0.0]])


def _full_rows(hp: "HalfPlanes | None", subs: np.ndarray) -> tuple | None:
    """The rows (α, β, γ), each (1, 2F), of a candidate polygon built with every facet of
    ``subs`` and none of its rows dropped (normalized rows: the same bounds), else None."""
    if hp is None or hp.__dict__.get("_partial"):
        return None
    old = hp.__dict__.get("_subs")
    if old is None or old.shape != subs.shape or not np.array_equal(old, subs):
        return None
    if len(hp.alpha) != 2 * len(subs) + 1:  # tiny rows dropped (or no b ≥ 0 row): no row map
        return None
    return hp.alpha[None, :-1], hp.beta[None, :-1], hp.gamma[None, :-1]


def _may_bind(rows: tuple, b: np.ndarray) -> np.ndarray | None:
    """Facets that may bound s̈ between two path points, from their rows at both.

    Parameters
    ----------
    rows : tuple of ndarray, each (2, 2F)
        Unnormalized rows (α, β, γ) of F facets at the two points, the facets with
        normal y then with −y (:meth:`AdmissibleRegion._candidate_rows`).
    b : ndarray, shape (B,)
        Speeds² spanning the queries between the two points.

    Returns
    -------
    ndarray of bool, shape (F,), or None
        The facets to keep; None when a bound is unbounded at either point, or when
        there are no two points (screening does not apply).

    Notes
    -----
    A row bounds s̈ ≤ (γ − βb)/α (α > 0) or ≥ (α < 0); its slack is the distance of its
    bound from the binding one. Kept: facets whose least slack (over both points and b)
    is at most ``_BIND_REACH`` times its change between the points plus
    ``_BIND_FLOOR`` times the size of the bounds; facets with a row that bounds b alone
    (|α| ≤ 1e-9 |(α, β)|) or whose α changes sign between the points (the bound passes
    through infinity). A heuristic by design: its misses are caught by certification.
    """
    al, be, ga = (np.asarray(x, float) for x in rows)
    if al.shape[0] != 2:
        return None
    F = al.shape[1] // 2
    nrm = np.hypot(al, be)
    vel = np.abs(al) <= 1e-9 * np.maximum(nrm, 1e-300)
    up, dn = (al > 0) & ~vel, (al < 0) & ~vel
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = (ga[:, :, None] - be[:, :, None] * b[None, None, :]) / np.where(vel, 1.0, al)[:, :, None]
    hi = np.where(up[:, :, None], bound, np.inf).min(axis=1)  # (2, B)
    lo = np.where(dn[:, :, None], bound, -np.inf).max(axis=1)
    if not (np.all(np.isfinite(hi)) and np.all(np.isfinite(lo))):
        return None
    slack = np.where(up[:, :, None], bound - hi[:, None, :], np.where(dn[:, :, None], lo[:, None, :] - bound, np.inf))
    per_facet = np.minimum(slack[:, :F], slack[:, F:])  # (2, F, B)
    least = per_facet.min(axis=(0, 2))
    with np.errstate(invalid="ignore"):  # inf − inf: a facet whose rows bound nothing on a side
        change = np.abs(per_facet[0] - per_facet[1])
    change = np.where(np.isfinite(change), change, np.inf).max(axis=1)
    size = float(np.max(np.abs(np.concatenate([hi, lo]))))
    keep = least <= _BIND_REACH * change + _BIND_FLOOR * size
    keep |= (vel[:, :F] | vel[:, F:]).any(axis=0)
    keep |= np.sign(al[0, :F]) != np.sign(al[1, :F])
    return keep


class AdmissibleRegion:
    """Admissible (s̈, ṡ²) polygons along a path.

    Parameters
    ----------
    dynamics : PathDynamics
    lower, upper : ndarray, shape (m,)
        Tension limits in newtons.
    allocation : {"inf", "2"}
    center : ndarray, shape (m,), optional
        ``t_d`` for allocation "2" (default ``f_y/2`` of the model, seed Corollary 2).
    """

    def __init__(
        self,
        dynamics: PathDynamics,
        lower: np.ndarray,
        upper: np.ndarray,
        allocation: Literal["inf", "2"] = "inf",
        center: np.ndarray | None = None,
    ) -> None:
        if allocation not in ("inf", "2"):
            raise ValueError(f"allocation must be 'inf' or '2', got {allocation!r}")
        self.dynamics = dynamics
        self.lower = np.asarray(lower, float)
        self.upper = np.asarray(upper, float)
        m = dynamics.model.m
        if self.lower.shape != (m,) or self.upper.shape != (m,):
            raise ValueError(f"lower and upper must have shape ({m},) (one per tendon), got "
                             f"{self.lower.shape} and {self.upper.shape}")
        if not (np.all(np.isfinite(self.lower)) and np.all(np.isfinite(self.upper))
                and np.all(self.lower < self.upper)):
            raise ValueError(f"tension limits must be finite with lower < upper for every tendon, got "
                             f"lower = {self.lower}, upper = {self.upper}")
        self.allocation = allocation
        self.center = (dynamics.model.yield_forces / 2.0 if center is None else np.asarray(center, float))
        self.n, self.m = dynamics.model.n, dynamics.model.m
        self.lp_count = 0
        self.lp_polygons = 0
        self.facet_polygons = 0
        self._facets: dict[tuple[int, ...], None] = {}
        self.facet_version = 0
        self._interior: np.ndarray | None = None

    # ------------------------------------------------------------------ one point
    def halfplanes(self, s: float) -> HalfPlanes:
        """Exact polygon at path point ``s``."""
        u, v2, v0, G = self.dynamics.at(s)
        return self.halfplanes_from(u, v2, v0, G)

    def halfplanes_from(self, u: np.ndarray, v2: np.ndarray, v0: np.ndarray, G: np.ndarray) -> HalfPlanes:
        """Polygon from the path dynamics at one point (see the module docstring)."""
        n = self.n
        if n == 2 and self.allocation == "inf":
            sv2 = np.linalg.svd(G, compute_uv=False)
            if sv2[-1] <= 1e-12 * max(sv2[0], 1e-300):
                return HalfPlanes(np.zeros(0), np.zeros(0), np.zeros(0), False,
                                  "G loses rank (rank < 2 coordinates)")
        if self.allocation == "2" or n >= 3:
            rank, Gp, Gperp = range_and_null_space(G)
            if rank < n:
                return HalfPlanes(np.zeros(0), np.zeros(0), np.zeros(0), False,
                                  f"G loses rank (rank {rank} < {n} coordinates)")
        scale = float(max(np.abs(u).max(initial=0), np.abs(v2).max(initial=0), 1e-300))
        lo, hi = self.lower, self.upper
        if self.allocation == "2":
            c = Gp @ u
            d = Gp @ v2
            e = Gp @ v0 + Gperp @ (Gperp.T @ self.center)
            alpha = np.concatenate([c, -c])
            beta = np.concatenate([d, -d])
            gamma = np.concatenate([hi - e, e - lo])
            return _normalize(alpha, beta, gamma, float(max(np.abs(c).max(), np.abs(d).max(), 1e-300)))
        tc = G @ self.centre_tension
        r = (hi - lo) / 2.0
        if n == 1:
            g = G[0]
            half = float(np.sum(np.abs(g) * r))
            alpha = np.array([u[0], -u[0]])
            beta = np.array([v2[0], -v2[0]])
            gamma = np.array([tc[0] + half - v0[0], -(tc[0] - half - v0[0])])
            return _normalize(alpha, beta, gamma, scale)
        if n == 2:
            cols = G.T  # generators, (m, 2)
            nrm = np.hypot(cols[:, 0], cols[:, 1])
            cols = cols[nrm > 1e-12 * nrm.max()]
            W = np.column_stack([-cols[:, 1], cols[:, 0]]) / np.hypot(cols[:, 0], cols[:, 1])[:, None]
            W = np.vstack([W, -W])
            h = W @ tc + np.abs(W @ G) @ r
            return _normalize(W @ u, W @ v2, h - W @ v0, scale)
        hp = self._halfplanes_strip(u, v2, v0, G)
        if hp is None:
            hp = self._halfplanes_facets(u, v2, v0, G, scale)
        if hp is None:
            self.lp_polygons += 1
            hp = self._halfplanes_lp(u, v2, v0, G, scale)
        else:
            self.facet_polygons += 1
        if hp.feasible:
            V = hp.vertices_fast(self._interior)
            if V is None and len(hp.alpha) <= 64:
                V = hp.vertices()
            if V is not None and V.shape[0] >= 3:
                self._interior = V.mean(axis=0)
        return hp

    # ------------------------------------------------------------------ many points
    def polygons_from(self, u: np.ndarray, v2: np.ndarray, v0: np.ndarray, G: np.ndarray) -> PolygonStack:
        """Polygons at N points from stacked path dynamics (u, v2, v0: (N, n); G: (N, n, m)).

        The same rows and rules as :meth:`halfplanes_from`, computed by numpy over all the
        points at once for n ≤ 2 and for allocation "2"; for allocation "inf" with n ≥ 3
        the polygons are certified point by point (:meth:`halfplanes_from`).
        """
        u, v2, v0, G = (np.asarray(x, float) for x in (u, v2, v0, G))
        N, n = u.shape
        if self.allocation == "inf" and n >= 3:
            return PolygonStack.from_list([self.halfplanes_from(u[k], v2[k], v0[k], G[k]) for k in range(N)])
        rows, ok, scale, rank_reason = self._rows_stack(u, v2, v0, G)
        return _stack_from_rows(rows, ok, scale, rank_reason)

    def candidate_halfplanes_many(self, u: np.ndarray, v2: np.ndarray, v0: np.ndarray,
                                  G: np.ndarray, previous: list | None = None,
                                  screen: np.ndarray | None = None,
                                  start: HalfPlanes | None = None) -> list[HalfPlanes | None]:
        """:meth:`candidate_halfplanes` at N points at once (one batched solve for all the
        facet normals, one stacked normalization); ``previous`` as there, one per point.

        ``screen``: speeds² b spanning the queries to come at these points, which lie
        between the first and the last (the stage points of one Runge–Kutta step, in the
        order of their distance from its start). Then only those two get every remembered
        facet; the points between get the facets that may bind there (:func:`_may_bind`),
        marked ``_partial``. Any subset
        of facets still gives a valid outer polygon, so a facet wrongly left out makes a
        query's answer fail its certification (and be learnt again), never a wrong curve.
        ``start``: the candidate polygon of every facet at the step's start, which then
        stands for the first point as the near end of the screen (its rows are reused).
        """
        if not self._facets:
            return [None] * u.shape[0]
        subs = np.array(list(self._facets))
        N = u.shape[0]
        if screen is None or N < 4 or previous is not None:
            return self._candidates_from(u, v2, v0, G, subs, previous)
        near = _full_rows(start, subs)
        ends = np.array([N - 1] if near is not None else [0, N - 1])
        Y_ends, rows_ends = self._candidate_rows(u[ends], v2[ends], v0[ends], G[ends], subs, None)
        bracket = rows_ends if near is None else tuple(np.vstack([x0, x1]) for x0, x1 in zip(near, rows_ends))
        keep = _may_bind(bracket, np.asarray(screen, float))
        if keep is None or keep.sum() > 0.75 * len(subs):
            return self._candidates_from(u, v2, v0, G, subs, previous)
        mid = np.arange(0 if near is not None else 1, N - 1)
        part_subs = subs[keep]
        Y_mid, rows_mid = self._candidate_rows(u[mid], v2[mid], v0[mid], G[mid], part_subs, None)
        out = [None] * N
        for idx, Y0, rows, sb, partial in ((ends, Y_ends, rows_ends, subs, False),
                                           (mid, Y_mid, rows_mid, part_subs, True)):
            for k, hp in zip(idx, self._polygons_of(u[idx], v2[idx], rows, Y0, sb)):
                if partial:
                    object.__setattr__(hp, "_partial", True)
                out[k] = hp
        return out

    def _candidates_from(self, u, v2, v0, G, subs: np.ndarray, previous: list | None) -> list[HalfPlanes]:
        """Candidate polygons of the facets ``subs`` at every point."""
        Y0, rows = self._candidate_rows(u, v2, v0, G, subs, previous)
        return self._polygons_of(u, v2, rows, Y0, subs)

    def _candidate_rows(self, u, v2, v0, G, subs: np.ndarray, previous: list | None) -> tuple[np.ndarray, tuple]:
        """Facet normals (N, F, n) and the unnormalized rows (α, β, γ), each (N, 2F): the
        facets with normal y, then with −y."""
        lo, hi = self.lower, self.upper
        Y0 = self._normals(G, subs, previous)  # (N, F, n)
        Y = np.concatenate([Y0, -Y0], axis=1)
        h = np.einsum("kfn,kn->kf", Y, G @ self.centre_tension) + np.abs(Y @ G) @ ((hi - lo) / 2.0)
        rows = (np.einsum("kfn,kn->kf", Y, u), np.einsum("kfn,kn->kf", Y, v2),
                h - np.einsum("kfn,kn->kf", Y, v0))
        return Y0, rows

    @staticmethod
    def _polygons_of(u, v2, rows: tuple, Y0: np.ndarray, subs: np.ndarray) -> list[HalfPlanes]:
        """Normalized candidate polygons from :meth:`_candidate_rows`, each knowing its
        facets (``_subs``) and their normals (``_normals``)."""
        scale = np.maximum(np.abs(u).max(axis=1, initial=0), np.abs(v2).max(axis=1, initial=0))
        hps = _stack_from_rows(rows, np.ones(rows[0].shape, bool), scale, {}).halfplanes(with_tops=False)
        for k, hp in enumerate(hps):
            object.__setattr__(hp, "_subs", subs)
            object.__setattr__(hp, "_normals", Y0[k])
        return hps

    def _normals(self, G: np.ndarray, subs: np.ndarray, previous: list | None) -> np.ndarray:
        """Normals (N, F, n) of the facets ``subs`` at N points with tendon matrices G.

        ``previous[k]`` is a candidate polygon built earlier from the same G[k]. When all of
        them were built with the same facets, the normals of the facets of ``subs`` among
        those are taken from them (the same LU solves, so the same numbers) and only the
        others are computed.
        """
        N, n, F = G.shape[0], G.shape[1], len(subs)
        idx = self._reusable(subs, previous)
        if idx is None:
            if F == 0:
                return np.zeros((N, 0, n))
            rows = np.swapaxes(G, 1, 2)[:, subs]  # the facets' generators as rows, (N, F, n − 1, n)
            scale = np.abs(G).max(axis=1)[:, subs].max(axis=-1, initial=0.0)  # max |generator entry| per facet
            return _facet_normals_rows(rows, scale)
        have = idx >= 0
        Y = np.empty((N, F, n))
        Y[:, have] = np.stack([hp.__dict__["_normals"] for hp in previous])[:, idx[have]]
        if not have.all():
            Y[:, ~have] = self._normals(G, subs[~have], None)
        return Y

    @staticmethod
    def _reusable(subs: np.ndarray, previous: list | None) -> np.ndarray | None:
        """For each facet of ``subs``, its row in the facets every ``previous`` polygon was
        built with (−1: not there); None when they differ or share no facet."""
        if not previous or any(hp is None for hp in previous):
            return None
        olds = [hp.__dict__.get("_subs") for hp in previous]
        first = olds[0]
        if first is None or any(o is None or (o is not first and not np.array_equal(o, first)) for o in olds):
            return None
        pos = {f: i for i, f in enumerate(map(tuple, first.tolist()))}
        idx = np.array([pos.get(f, -1) for f in map(tuple, subs.tolist())], dtype=np.int64)
        return idx if (idx >= 0).any() else None

    def _rows_stack(self, u, v2, v0, G) -> tuple[tuple, np.ndarray, np.ndarray, dict[int, str]]:
        """Unnormalized rows (N, K), their mask, the scale per point and rank-loss reasons."""
        N, n = u.shape
        lo, hi = self.lower, self.upper
        rank_reason: dict[int, str] = {}
        if self.allocation == "2":
            from .allocation import batch_range_and_null_space

            ns = batch_range_and_null_space(G)
            for k in np.nonzero(ns.rank < n)[0]:
                rank_reason[int(k)] = f"G loses rank (rank {ns.rank[k]} < {n} coordinates)"
            Gp, Gperp = ns.G_pinv, ns.G_perp
            c = np.einsum("kmn,kn->km", Gp, u)
            d = np.einsum("kmn,kn->km", Gp, v2)
            e = np.einsum("kmn,kn->km", Gp, v0) + np.einsum("kmr,kr->km", Gperp,
                                                             np.einsum("kmr,m->kr", Gperp, self.center))
            rows = (np.hstack([c, -c]), np.hstack([d, -d]), np.hstack([hi - e, e - lo]))
            scale = np.maximum(np.abs(c).max(axis=1), np.abs(d).max(axis=1))
            return rows, np.ones(rows[0].shape, bool), scale, rank_reason
        scale = np.maximum(np.abs(u).max(axis=1, initial=0), np.abs(v2).max(axis=1, initial=0))
        tc = G @ self.centre_tension
        r = (hi - lo) / 2.0
        if n == 1:
            half = np.abs(G[:, 0, :]) @ r
            rows = (np.column_stack([u[:, 0], -u[:, 0]]), np.column_stack([v2[:, 0], -v2[:, 0]]),
                    np.column_stack([tc[:, 0] + half - v0[:, 0], -(tc[:, 0] - half - v0[:, 0])]))
            return rows, np.ones((N, 2), bool), scale, rank_reason
        # n == 2: zonotope facets normal to the generators (the columns of G)
        sv = np.linalg.svd(G, compute_uv=False)
        for k in np.nonzero(sv[:, -1] <= 1e-12 * np.maximum(sv[:, 0], 1e-300))[0]:
            rank_reason[int(k)] = "G loses rank (rank < 2 coordinates)"
        cols = np.swapaxes(G, 1, 2)  # (N, m, 2)
        nrm = np.hypot(cols[..., 0], cols[..., 1])
        use = nrm > 1e-12 * nrm.max(axis=1, keepdims=True)
        W = np.stack([-cols[..., 1], cols[..., 0]], axis=-1) / np.where(use, nrm, 1.0)[..., None]
        W = np.concatenate([W, -W], axis=1)  # (N, 2m, 2)
        h = np.einsum("kjn,kn->kj", W, tc) + np.abs(W @ G) @ r
        rows = (np.einsum("kjn,kn->kj", W, u), np.einsum("kjn,kn->kj", W, v2),
                h - np.einsum("kjn,kn->kj", W, v0))
        return rows, np.concatenate([use, use], axis=1), scale, rank_reason

    # ------------------------------------------------------------------ n >= 3
    def _learn_facet(self, y: np.ndarray, G: np.ndarray) -> None:
        """Remember the zonotope facets next to the vertex an LP dual ``y`` certifies.

        At a polygon vertex the dual is normal to a ridge of Z = G·box (n − 2
        generators S); the facets through that ridge are S ∪ {j}. All of them are kept
        as candidates (extra ones only add redundant, valid inequalities).
        """
        n = G.shape[0]
        ny = np.linalg.norm(y)
        if n < 3 or ny == 0:
            return
        score = np.abs(y @ G) / (ny * np.maximum(np.linalg.norm(G, axis=0), 1e-300))
        S = np.argsort(score)[: n - 2].tolist()
        for j in range(G.shape[1]):
            if j not in S:
                self._facets[tuple(sorted(S + [j]))] = None
        self.facet_version += 1
        while len(self._facets) > 4000:
            self._facets.pop(next(iter(self._facets)))

    @property
    def knows_facets(self) -> bool:
        """True once zonotope facets have been learnt (allocation "inf", n ≥ 3)."""
        return bool(self._facets)

    @property
    def point_certified(self) -> bool:
        """True when single queries use certified candidate facets (allocation "inf", n ≥ 3)."""
        return self.allocation == "inf" and self.n >= 3

    def candidate_halfplanes(self, u, v2, v0, G, previous: HalfPlanes | None = None) -> HalfPlanes | None:
        """Outer polygon from the remembered zonotope facets (valid, not yet certified).

        Every y ∈ Rⁿ gives a valid inequality ``yᵀ(u a + v2 b + v0) ≤ h_Z(y)`` with
        ``h_Z(y) = yᵀG t_c + Σ r_i |yᵀG_i|``; for y normal to n − 1 generators it is a
        facet of Z = G·box. The polygon of any set of them contains the admissible one.
        ``previous``: a candidate polygon built earlier from the same G, whose facet
        normals are reused (see :meth:`_normals`).
        """
        if not self._facets:
            return None
        lo, hi = self.lower, self.upper
        tc, r = G @ self.centre_tension, (hi - lo) / 2.0
        subs = np.array(list(self._facets))
        Y0 = self._normals(G[None], subs, None if previous is None else [previous])[0]
        Y = np.vstack([Y0, -Y0])
        h = Y @ tc + np.abs(Y @ G) @ r
        scale = float(max(np.abs(u).max(initial=0), np.abs(v2).max(initial=0), 1e-300))
        hp = _normalize(Y @ u, Y @ v2, h - Y @ v0, scale)
        object.__setattr__(hp, "_subs", subs)
        object.__setattr__(hp, "_normals", Y0)
        return hp

    def certify(self, u, v2, v0, G, points: np.ndarray) -> bool:
        """Are all (a, b) ``points`` admissible? Learns the facets that cut off the others.

        Admissibility is decided exactly by the min-max allocation (S ≤ 1 up to 1e-9,
        the round-off of the facet normals). At an inadmissible τ the allocation has
        ρ + 1 tendons at the largest deviation; its dual z (supported on them) satisfies
        G⊥ᵀz = 0, so z = Gᵀy with y ⟂ the other n − 1 generators: the zonotope facet that
        separates τ, remembered with no LP. Returns False also when nothing new was
        learnt (the caller then falls back to LPs). One query of :meth:`certify_each`.
        """
        return bool(self.certify_each([((u, v2, v0, G), points)])[0])

    def _learn_separating(self, res, bad: np.ndarray) -> None:
        """Remember the facets that separate the inadmissible points ``bad`` of an
        allocation ``res``: the tendons off its active set (see :meth:`certify`)."""
        m = self.m
        for k in bad:
            # rows of the epigraph LP: i and i + m are the two sides of tendon i
            act = {int(i) % m for i in np.asarray(res.active_set[k]).ravel() if int(i) >= 0}
            rest = tuple(sorted(set(range(m)) - act))
            if len(rest) == self.n - 1 and rest not in self._facets:
                self._facets[rest] = None
                self.facet_version += 1

    def certify_each(self, queries: list[tuple[tuple, np.ndarray]],
                     normals: list[np.ndarray | None] | None = None) -> np.ndarray:
        """:meth:`certify` for many ``((u, v2, v0, G), points)`` queries: are all the points
        of each admissible? (One batched allocation; the facets that separate the
        inadmissible points are learnt.)

        ``normals[q]``: the facet normals of the candidate polygon that answered query q
        (its ``_normals``). Its points lie on those facets, where the saturated tendons
        are known: each starts the min-max LP from that basis (:meth:`_facet_bases`).
        Measured on helix-mcmp (phase plane, N = 200): 74 % of the points then need no
        pivot (85 % with 4 cells), against 0–41 pivots from a cold start; 14 % of the
        bases are not dual feasible (a point at a vertex, or on a candidate facet that is
        not the true one) and start cold. The verdicts are the same (0 differences in
        16 446 points with 4 cells); the facets learnt from inadmissible points can differ
        (another optimal active set), and with them T by ~1e-10.
        """
        from .allocation import allocate_batch

        Gs, which, taus, owner, index = [], {}, [], [], []
        unbounded = np.zeros(len(queries), bool)
        for q, ((u, v2, v0, G), P) in enumerate(queries):
            P = np.atleast_2d(P)
            if P.size == 0:
                continue
            if not np.isfinite(P).all():
                # a point at an unbounded s̈ (the top of a zero-inertia point's polygon, whose
                # rows are all velocity limits): nothing to certify there, the exact polygon
                # answers (a clamped spline's end with n ≥ 3 had raised on τ = NaN)
                unbounded[q] = True
                continue
            tau = np.outer(P[:, 0], u) + np.outer(P[:, 1], v2) + v0
            j = which.setdefault(id(G), len(Gs))  # one null space per path point (queries repeat them)
            if j == len(Gs):
                Gs.append(G)
            taus.append(tau - G @ self.lower)
            owner += [q] * P.shape[0]
            index += [j] * P.shape[0]
        ok = ~unbounded
        if not taus:
            return ok
        T, owner = np.concatenate(taus), np.array(owner)
        G_stack, index = np.stack(Gs), np.array(index)
        warm = None
        asked = [q for q, (_, P) in enumerate(queries) if np.size(P) and not unbounded[q]]
        if normals is not None and all(normals[q] is not None for q in asked):
            shift = self.lower - self.centre_tension  # τ − G t_c = (τ − G lower) + G (lower − t_c)
            warm = np.concatenate(self._facet_bases(
                np.stack([queries[q][0][3] for q in asked]),
                [np.atleast_2d(t) + queries[q][0][3] @ shift for q, t in zip(asked, taus)],
                [normals[q] for q in asked]))
        res = allocate_batch(G_stack, T, self.upper - self.lower, method="inf", G_index=index, warm_basis=warm)
        off_range = res.range_residual > _RANGE_RTOL * (1 + np.abs(T).max(axis=1))
        bad = np.nonzero(res.saturation > 1.0 + 1e-9)[0]
        ok[owner[off_range]] = False
        ok[owner[bad]] = False
        self._learn_separating(res, bad)
        return ok

    @property
    def centre_tension(self) -> np.ndarray:
        """``t_c = (lower + upper)/2`` (the tension box's centre)."""
        return 0.5 * (self.lower + self.upper)

    def _facet_bases(self, G: np.ndarray, taus: list[np.ndarray], normals: list[np.ndarray]) -> list[np.ndarray]:
        """A basis of the min-max LP for each point of each query, the points on a facet.

        Of the query's candidate facets (unit normals y), a point τ is on the one with the
        largest ``σ yᵀ(τ − G t_c) / Σ r_i |yᵀG_i|`` (1 on the facet, σ = ±1 its side).
        There every tendon outside the facet's n − 1 generators is saturated, on the side
        of ``σ yᵀG_i``: the ρ + 1 = m − n + 1 tendons of largest ``|yᵀG_i|``, as LP lines
        (``i`` upper, ``m + i`` lower, the numbering of ``active_set``).

        Parameters
        ----------
        G : ndarray, shape (Q, n, m)
            Each query's tendon matrix.
        taus : list of ndarray, each (P_q, n)
            ``τ − G t_c`` at the query's points.
        normals : list of ndarray, each (F_q, n)

        Returns
        -------
        list of ndarray of int, each (P_q, m − n + 1)
        """
        Q, n, m = G.shape
        r = 0.5 * (self.upper - self.lower)
        out: list[np.ndarray] = [np.empty(0)] * Q
        sizes = np.array([y.shape[0] for y in normals])
        P = max(t.shape[0] for t in taus)
        for F in np.unique(sizes):  # queries whose candidates have the same number of facets
            qs = np.nonzero(sizes == F)[0]
            Y = np.stack([normals[q] for q in qs])  # (k, F, n)
            T = np.zeros((qs.size, n, P))
            for i, q in enumerate(qs):
                T[i, :, : taus[q].shape[0]] = taus[q].T
            Z = Y @ G[qs]  # yᵀG_i, (k, F, m)
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = (Y @ T) / (np.abs(Z) @ r)[:, :, None]  # (k, F, P)
            both = np.nan_to_num(np.concatenate([ratio, -ratio], axis=1), nan=-np.inf)
            j = both.argmax(axis=1)  # (k, P)
            z = np.where((j < F)[:, :, None], 1.0, -1.0) * np.take_along_axis(Z, (j % F)[:, :, None], axis=1)
            sat = np.argpartition(-np.abs(z), m - n, axis=2)[:, :, : m - n + 1]
            lines = np.where(np.take_along_axis(z, sat, axis=2) > 0, sat, sat + m)
            for i, q in enumerate(qs):
                out[q] = lines[i, : taus[q].shape[0]]
        return out

    def _halfplanes_strip(self, u, v2, v0, G) -> HalfPlanes | None:
        """Where u ∥ v₂ (``RANK1_RTOL``) the polygon is a strip in a + κ b: the candidate of
        the known facets, certified exact by the two ends of its section at b = 0 (the
        true polygon is a strip too, and the candidate is outer); None otherwise, or if the
        ends are not admissible (their facets are learnt for the next point)."""
        if not self._facets or not is_strip(u, v2):
            return None
        hp = self.candidate_halfplanes(u, v2, v0, G)
        points = None if hp is None or not hp.feasible else strip_section(hp, u, v2)
        return hp if points is not None and self.certify(u, v2, v0, G, points) else None

    def _halfplanes_facets(self, u, v2, v0, G, scale) -> HalfPlanes | None:
        """Polygon from known zonotope facets, certified exact (all vertices admissible), or None."""
        if not self._facets or self._interior is None:
            return None
        interior = self._interior
        for _round in range(8):
            version = self.facet_version
            hp = self.candidate_halfplanes(u, v2, v0, G)
            if hp is None or not hp.feasible:
                return None
            V = hp.vertices_fast(interior)
            if V is None or V.shape[0] < 3:
                return None
            if self.certify(u, v2, v0, G, V):
                # keep the facets that are tight at a vertex (and so define the polygon)
                subs = hp._subs  # type: ignore[attr-defined]
                if len(hp.alpha) != 2 * len(subs) + 1:  # rows were dropped: keep every facet
                    return hp
                slack = hp.gamma[:, None] - np.column_stack([hp.alpha, hp.beta]) @ V.T
                tight = np.abs(slack[:-1]) <= 1e-7 * (1.0 + np.abs(hp.gamma[:-1]))[:, None]
                keep = np.nonzero(tight.any(axis=1))[0] % len(subs)
                self._facets = {tuple(subs[i].tolist()): None for i in np.unique(keep)}
                self.facet_version += 1
                return hp
            if self.facet_version == version:  # degenerate active sets: ask an LP
                c = V.mean(axis=0)
                for k in range(V.shape[0]):
                    d = V[k] - c
                    nd = np.linalg.norm(d)
                    if nd == 0 or self._support(d / nd, u, v2, v0, G)[0] != "ok":
                        return None
            interior = V.mean(axis=0)
        return None

    def has_tensions(self, u: np.ndarray, v2: np.ndarray, v0: np.ndarray, G: np.ndarray) -> bool:
        """Is there any (s̈, ṡ² ≥ 0) with tensions in the box at the path dynamics
        ``(u, v2, v0, G)`` (allocation "inf": the polytope the polygon projects)? One
        feasibility LP (:meth:`_support` with a zero direction), not the polygon; an LP
        that does not conclude counts as having tensions."""
        return self._support(np.zeros(2), u, v2, v0, G)[0] != "infeasible"

    def _support(self, d: np.ndarray, u, v2, v0, G) -> tuple[str, np.ndarray | None]:
        """max d·(a, b) over the polytope in (a, b, t); returns (status, argmax (a, b)).

        The LP's equality duals y give the zonotope facet that supports the optimum,
        which :meth:`_learn_facet` remembers for later path points.
        """
        m = self.m
        c = np.concatenate([-d, np.zeros(m)])
        A_eq = np.hstack([-u[:, None], -v2[:, None], G])
        bounds = [(None, None), (0.0, None)] + list(zip(self.lower, self.upper))
        self.lp_count += 1
        res = linprog(c, A_eq=A_eq, b_eq=v0, bounds=bounds, method="highs")
        if res.status == 0:
            self._learn_facet(np.asarray(res.eqlin.marginals, float), G)
            return "ok", res.x[:2]
        if res.status == 3:
            return "unbounded", None
        if res.status == 2:
            return "infeasible", None
        return "failed", None

    def _halfplanes_lp(self, u, v2, v0, G, scale) -> HalfPlanes:
        if is_strip(u, v2):
            return self._halfplanes_rank1(u, v2, v0, G, scale)
        dirs = [np.array(x, float) for x in ((1, 0), (0, 1), (-1, 0), (0, -1))]
        verts = []
        for d in dirs:
            st, x = self._support(d, u, v2, v0, G)
            if st == "infeasible":
                return HalfPlanes(np.zeros(0), np.zeros(0), np.zeros(0), False,
                                  _NO_SPEED)
            if st != "ok":
                raise RuntimeError(f"support LP {st} for a bounded polygon")
            verts.append(x)
        V = _hull(np.array(verts))
        confirmed: set[tuple[int, int]] = set()
        for _ in range(200):
            k = V.shape[0]
            # two vertices are refined too (their two edges look across the segment): the
            # four supports can tie at two vertices of a true polygon (an edge b = 0 and a top
            # vertex left of the edge's ends: a three-link arm at rest, whose polygon had been
            # taken for a strip, b unbounded, and the profile's start for 1.6 % too fast)
            if k < 2:
                break
            new = None
            for i in range(k):
                p, q = V[i], V[(i + 1) % k]
                key = (hash(p.round(12).tobytes()), hash(q.round(12).tobytes()))
                if key in confirmed:
                    continue
                e = q - p
                nrm = np.array([e[1], -e[0]])
                L = np.linalg.norm(nrm)
                if L == 0:
                    confirmed.add(key)
                    continue
                nrm /= L
                st, x = self._support(nrm, u, v2, v0, G)
                if st == "ok" and nrm @ x > nrm @ p + 1e-9 * (1 + np.abs(x).max()):
                    new = x
                    break
                confirmed.add(key)
            if new is None:
                break
            V = _hull(np.vstack([V, new]))
        k = V.shape[0]
        chord = V if k < 3 else _thin_chord(V)
        if chord is not None:  # a segment or a point: u ∦ v₂ (a strip returned above), so bounded
            return _degenerate_polygon(chord)
        al, be, ga = [], [], []
        for i in range(k):
            p, q = V[i], V[(i + 1) % k]
            e = q - p
            nrm = np.array([e[1], -e[0]]) / np.linalg.norm(e)
            al.append(nrm[0])
            be.append(nrm[1])
            ga.append(nrm @ p)
        return _normalize(np.array(al), np.array(be), np.array(ga), 1.0)

    def _halfplanes_rank1(self, u, v2, v0, G, scale) -> HalfPlanes:
        """u ∥ v2: feasibility depends on one combination p = λ₁a + λ₂b only."""
        U = np.column_stack([u, v2])
        Uu, sv, Vt = np.linalg.svd(U)
        chat = Uu[:, 0]
        lam = sv[0] * Vt[0]  # u a + v2 b = chat (lam · (a, b))
        m = self.m
        bounds = [(None, None)] + list(zip(self.lower, self.upper))
        A_eq = np.hstack([-chat[:, None], G])
        vals = []
        for sgn in (1.0, -1.0):
            self.lp_count += 1
            res = linprog(np.concatenate([[-sgn], np.zeros(m)]), A_eq=A_eq, b_eq=v0, bounds=bounds,
                          method="highs")
            if res.status == 2:
                return HalfPlanes(np.zeros(0), np.zeros(0), np.zeros(0), False,
                                  _NO_SPEED)
            if res.status == 0:  # the dual: the zonotope facet there, for later candidates
                self._learn_facet(np.asarray(res.eqlin.marginals, float), G)
            vals.append(res.x[0] if res.status == 0 else sgn * np.inf)
        pmax, pmin = vals
        alpha, beta, gamma = [], [], []
        if np.isfinite(pmax):
            alpha.append(lam[0]); beta.append(lam[1]); gamma.append(pmax)
        if np.isfinite(pmin):
            alpha.append(-lam[0]); beta.append(-lam[1]); gamma.append(-pmin)
        return _normalize(np.array(alpha), np.array(beta), np.array(gamma), scale)

    # ------------------------------------------------------------------ conveniences
    def top(self, s: float) -> Top:
        """MVC value and a-range at the top of the polygon at ``s``."""
        return top_of(self.halfplanes(s))

    def accel_bounds(self, s: float, b: float) -> tuple[float, float]:
        """``(a_min, a_max)`` at ``(s, b)``; ``a_min > a_max`` when (s, b) is inadmissible."""
        return self.halfplanes(s).accel_bounds(b)

    def on_grid(self, s: np.ndarray) -> list[HalfPlanes]:
        """Polygons at every grid point (path dynamics evaluated in one mapped call)."""
        grid = self.dynamics.evaluate(s)
        return self.polygons_from(grid.u, grid.v2, grid.v0, grid.G).halfplanes()


def _thin_chord(V: np.ndarray, rtol: float = 1e-9) -> np.ndarray | None:
    """The ends of the longest chord of the convex polygon with vertices ``V`` (k ≥ 3) where
    every vertex lies within ``rtol (1 + max |V|)`` of its line (the support LPs' own
    resolution, :meth:`AdmissibleRegion._halfplanes_lp`): a segment, up to a sliver of
    round-off. None for a polygon wider than that. The LPs can return a segment's end
    twice, ~1e-13 apart: the hull was then a sliver triangle whose two nearly parallel
    edges the tops took for flat (b unbounded), for about 40 % of the segments' slopes."""
    i, j = np.triu_indices(V.shape[0], 1)
    d = V[j] - V[i]
    longest = int(np.argmax(np.hypot(d[:, 0], d[:, 1])))
    p, e = V[i[longest]], d[longest]
    L = float(np.hypot(e[0], e[1]))
    off = np.abs(e[0] * (V[:, 1] - p[1]) - e[1] * (V[:, 0] - p[0])) / max(L, 1e-300)
    if off.max() > rtol * (1.0 + np.abs(V).max()):
        return None
    return np.array([p, V[j[longest]]])


def _hull(P: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of 2-D points (monotone chain), duplicates removed."""
    P = np.unique(np.round(P, 13), axis=0)
    if P.shape[0] <= 2:
        return P
    pts = sorted(map(tuple, P))

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-15:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-15:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])
