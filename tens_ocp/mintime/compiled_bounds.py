"""Compiled acceleration bounds and Runge–Kutta steps of the phase-plane solver.

For allocation ``"inf"`` with n ≤ 2 the admissible polygon at a path point has a fixed
set of rows in closed form (the region module: the interval ``G·box`` for n = 1, the
zonotope facets normal to the generators for n = 2), and for allocation ``"2"`` with
any n (up to ``ALLOC2_MAX_N`` here: Corollary 2, each tendon's two limits on the tensions
``G⁺τ + (I − G⁺G) t_d``, affine in (s̈, ṡ²)), so the acceleration bounds

.. math::

    a_{hi}(s, b) = \\min_{\\alpha_k > 0} \\frac{\\gamma_k - \\beta_k b}{\\alpha_k}, \\qquad
    a_{lo}(s, b) = \\max_{\\alpha_k < 0} \\frac{\\gamma_k - \\beta_k b}{\\alpha_k}

are one CasADi expression of (s, b), path dynamics included. This module builds it once
per region, and from it one CasADi Function per DOP853 step: the twelve stages, the
first-same-as-last stage at the step end, the three dense-output stages, the error norm
and the interpolant's coefficients, for one call from Python instead of sixteen
right-hand-side calls, each with its polygon build. The rows depend on s alone, so a
step is the rows at its start and 14 stage abscissae (one mapped call) followed by the
stage recursion on them, which depends only on the number of rows and is built once per
process for each (building CasADi graphs from Python costs ~20 µs an operation, more
than a whole solve's steps on a small model). The try also returns every row's bound and
the a-range at its points, from which the solver tells where the bounding row changes
inside it (a kink of the right-hand side, :func:`.phase_plane._row_switches`).

The compiled values are used only where they provably equal the exact polygon's: each
call also returns a flag, raised when any stage point is near a case the exact code treats
specially (a row with |α| near zero, that is a velocity limit or a zero-inertia point; a
dropped row or generator; G near rank loss; speed² below zero; unbounded
bounds). The caller then answers that query, or takes that step, on the exact
polygons (:mod:`.phase_plane`). The flags' margins are generous, 1e3 or more times the
exact code's thresholds, so a flag decides only which of two computations, equal to
round-off, is made.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np
from scipy.integrate import DOP853

from ..gridmap import map_scalar, point_eval
from ..region import AdmissibleRegion

__all__ = ["CompiledBounds", "ROW_C"]

# common subexpressions merged in the Functions built once per process and shape (the
# per-problem Functions only compose them with the path dynamics, which come merged)
_CSE = {"cse": True}
# margins of the flag, each well outside the exact code's own threshold (region module)
_ALPHA_FLAG = 1e-9  # normalized |α| below this (exact: 1e-12 makes a row a velocity limit)
_ROW_FLAG = 1e-10  # |(α, β)| below this times the data scale (exact: 1e-13 drops the row)
_GEN_FLAG = 1e-9  # a generator shorter than this times the longest (exact: 1e-12 drops it)
_RANK_FLAG = 1e-18  # det(G Gᵀ)/tr(G Gᵀ)² below this, ≥ (σ_min/σ_max)² (exact: 1e-12 ratio)


class CompiledBounds:
    """Acceleration bounds of an :class:`AdmissibleRegion` as compiled CasADi Functions.

    Build with :meth:`for_region`, which returns None where the polygon has no closed form
    (allocation ``"inf"`` with n ≥ 3) or allocation ``"2"`` has n > ``ALLOC2_MAX_N``.

    Attributes
    ----------
    steps, flagged : int
        Steps taken by :meth:`step` and calls whose flag sent them to the exact code.
    """

    def __init__(self, region: AdmissibleRegion) -> None:
        # SX Functions of this problem from Functions built once per process and shape,
        # called on symbols (CasADi inlines them in C++; building the same expressions
        # operation by operation from Python cost ~3x more per region)
        s = ca.SX.sym("s")
        _, _, _, u, v2, v0, G = region.dynamics.function(ca.fmin(ca.fmax(s, 0.0), 1.0))  # as exact: clip s
        t_mid, r = ca.DM((region.lower + region.upper) / 2.0), ca.DM((region.upper - region.lower) / 2.0)
        if region.allocation == "2":
            rows_fn = _rows_allocation_2(region.n, region.m)
            alpha, beta, gamma, flag = rows_fn(u, v2, v0, G, t_mid, r, ca.DM(region.center))
        else:
            rows_fn = _rows_from_dynamics(region.n, region.m)
            alpha, beta, gamma, flag = rows_fn(u, v2, v0, G, t_mid, r)
        R = rows_fn.size1_out(0)
        rows = self._rows = ca.Function("bound_rows", [s], [alpha, beta, gamma, flag])
        b = ca.SX.sym("b")
        lo, hi, flag_b = _bounds_from_rows(R)(alpha, beta, gamma, b)
        self._point = point_eval(ca.Function("accel_bounds", [s, b],
                                             [ca.vertcat(lo, hi, ca.logic_or(flag, flag_b))]))
        x = ca.MX.sym("x", 7)
        row_s = x[0] + ca.DM(ROW_C) * x[3]
        al, be, ga, fl = rows.map(ROW_C.size)(row_s.T)
        self._step = point_eval(ca.Function("dop853_try", [x], [_dop853_try(R)(x, al, be, ga, fl)]))
        self.n_rows = R
        self._tops_fn: ca.Function | None = None  # built on the first tops() (not every solve needs one)
        self.steps = 0
        self.flagged = 0

    @classmethod
    def for_region(cls, region: AdmissibleRegion) -> "CompiledBounds | None":
        """The compiled bounds of ``region``, or None where its polygon has no closed form
        (allocation "inf" with n ≥ 3) or where a symbolic pseudo-inverse would be large
        (allocation "2" with n > ``ALLOC2_MAX_N``)."""
        if region.allocation == "2":
            return cls(region) if region.n <= ALLOC2_MAX_N else None
        if region.n > 2:
            return None
        return cls(region)

    def point(self, s: float, b: float) -> tuple[float, float] | None:
        """``(a_lo, a_hi)`` at ``(s, b)`` (``a_lo > a_hi`` above the MVC), or None where the
        exact polygon must answer."""
        lo, hi, flag = self._point(np.array([s]), np.array([b]))[0].tolist()
        if flag:
            self.flagged += 1
            return None
        return lo, hi

    def tops(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The MVC and the a-range at the top at the points ``s`` (one mapped call):
        ``(b_max, a_lo, a_hi, flagged)``, each (len(s),); the flagged points' values are to
        be taken from the exact polygons instead (:func:`~tens_ocp.region.top_of`)."""
        if self._tops_fn is None:  # composed as MX (building it inlined cost 3x more, evaluating the same)
            x = ca.MX.sym("s")
            alpha, beta, gamma, flag = self._rows(x)
            b_top, lo_top, hi_top, flag_top = _tops_from_rows(self.n_rows)(alpha, beta, gamma)
            self._tops_fn = ca.Function("tops", [x], [ca.vertcat(b_top, lo_top, hi_top, ca.logic_or(flag, flag_top))])
        s = np.asarray(s, float).ravel()
        k = s.size
        # padded to a power of two: the searches ask for many sizes, each a new mapped Function
        x = np.full(1 << max(k - 1, 0).bit_length(), s[-1])
        x[:k] = s
        out = map_scalar(self._tops_fn, x)[:k]
        flagged = out[:, 3] != 0
        if flagged.any():
            self.flagged += int(flagged.sum())
        return out[:, 0], out[:, 1], out[:, 2], flagged

    def step(self, t: float, y: float, f: float, h: float, which: str, rtol: float,
             atol: float) -> tuple[np.ndarray, float, float, float, np.ndarray, np.ndarray, np.ndarray] | None:
        """One DOP853 try from ``(t, y)`` with slope ``f`` over ``h``, on the curve of
        maximum (``which="max"``) or minimum acceleration.

        Returns ``(K, y_new, error_norm, margin, width, used, F)`` with ``K`` the 16 stage
        slopes (12 stages, the slope at the step end, 3 dense-output stages; shape (16, 1)),
        the error norm of scipy's DOP853 (a try is accepted when it is below 1), the margin
        ``min(a_hi − a_lo, b)`` at the step end ``(t + h, y_new)``, ``width``, shape (15,),
        the polygon's ``a_hi − a_lo`` (negative above the MVC) and ``used``, shape (R,
        15), every row's bound on s̈ on the side the curve follows (``(γ − βb)/α`` for
        α > 0 with "max", α < 0 with "min", ±inf for the other rows) at the points
        ``t + ROW_C h`` and the try's speeds² there (the start's, the stages', the end's),
        from which the caller tells where the bounding row changes (a kink of the
        right-hand side), and ``F`` (7, 1) the try's dense-output coefficients (those of
        scipy's ``Dop853DenseOutput``); or None when a stage point is flagged.
        """
        w = 1.0 if which == "max" else -1.0
        out = self._step(np.array([t, y, f, h, w, rtol, atol]))[0]
        if out[18]:
            self.flagged += 1
            return None
        self.steps += 1
        k, F = 20 + ROW_C.size, out[-_DENSE_ROWS:]
        return (out[:16].reshape(16, 1), float(out[16]), float(out[17]), float(out[19]),
                out[20:k], out[k:-_DENSE_ROWS].reshape(ROW_C.size, -1).T, F.reshape(-1, 1))


@lru_cache(maxsize=None)
def _rows_from_dynamics(n: int, m: int) -> ca.Function:
    """``(u, v₂, v₀, G, t_mid, r) -> (α, β, γ, flag)``: the polygon's rows at a path point
    (unnormalized, as the region module's ``_rows_stack`` for allocation "inf", n ≤ 2)
    from the path dynamics there and the tension box ``t_mid ± r``, and the flag of their
    special cases."""
    u, v2, v0 = (ca.SX.sym(c, n) for c in ("u", "v2", "v0"))
    G = ca.SX.sym("G", n, m)
    t_mid, r = ca.SX.sym("t_mid", m), ca.SX.sym("r", m)
    tc = G @ t_mid
    flags = []
    if n == 1:
        half = ca.fabs(G) @ r
        alpha = ca.vertcat(u, -u)
        beta = ca.vertcat(v2, -v2)
        gamma = ca.vertcat(tc + half - v0, -(tc - half - v0))
    else:
        gx, gy = G[0, :].T, G[1, :].T  # generators (m,)
        nrm = ca.sqrt(gx**2 + gy**2)
        flags.append(ca.mmin(nrm) <= _GEN_FLAG * ca.mmax(nrm))
        # det(G Gᵀ) by Cauchy–Binet, a sum of squares (no cancellation), against tr(G Gᵀ)²
        det = 0.5 * ca.sumsqr(gx @ gy.T - gy @ gx.T)
        flags.append(det <= _RANK_FLAG * ca.sumsqr(G) ** 2)
        safe = ca.fmax(nrm, 1e-300)
        W = ca.vertcat(ca.horzcat(-gy, gx), ca.horzcat(gy, -gx)) / ca.repmat(safe, 2, 2)  # facet normals (2m, 2)
        h = W @ tc + ca.fabs(W @ G) @ r
        alpha, beta, gamma = W @ u, W @ v2, h - W @ v0
    flag = _row_flags(alpha, beta, ca.fmax(ca.mmax(ca.fabs(u)), ca.mmax(ca.fabs(v2))), flags)
    return ca.Function("rows_from_dynamics", [u, v2, v0, G, t_mid, r], [alpha, beta, gamma, flag], _CSE)


def _row_flags(alpha: ca.SX, beta: ca.SX, scale: ca.SX, flags: list) -> ca.SX:
    """``flags`` or'ed with the rows' own special cases: a row shorter than ``_ROW_FLAG``
    times the data ``scale`` (the exact code drops it) or with |α| at most ``_ALPHA_FLAG``
    of its length (a velocity limit there)."""
    rows = ca.sqrt(alpha**2 + beta**2)
    flag = ca.mmin(rows) <= _ROW_FLAG * ca.fmax(scale, 1e-300)
    flag = ca.logic_or(flag, ca.mmin(ca.fabs(alpha) / ca.fmax(rows, 1e-300)) <= _ALPHA_FLAG)
    for f in flags:
        flag = ca.logic_or(flag, f)
    return flag


#: Largest n for which allocation "2" is compiled (its rows need (G Gᵀ)⁻¹ symbolically).
ALLOC2_MAX_N = 6
# tr(G Gᵀ)·tr((G Gᵀ)⁻¹) at or above this (≥ cond(G)², ≤ n² cond(G)²): the exact SVD decides.
# Unflagged, cond(G) < 316, and the normal equations' round-off ~ε cond(G)² stays below
# ~2e-11 relative (the named problems: cond(G) ≤ 11.4, the product ≤ 520)
_COND_FLAG = 1e5


@lru_cache(maxsize=None)
def _rows_allocation_2(n: int, m: int) -> ca.Function:
    """``(u, v₂, v₀, G, t_mid, r, t_d) -> (α, β, γ, flag)``: the polygon's rows at a path
    point for allocation "2" (Corollary 2: the tensions ``t = G⁺τ + (I − G⁺G) t_d`` are
    affine in (s̈, ṡ²); the region module's ``_rows_stack``), each tendon's two limits
    ``t_mid ± r``, and the flag of the special cases.

    ``G⁺ = Gᵀ(G Gᵀ)⁻¹`` is formed through the normal equations, whose round-off grows as
    cond(G)² where the region module's SVD's grows as cond(G): points with
    tr(G Gᵀ)·tr((G Gᵀ)⁻¹) ≥ ``_COND_FLAG`` (or not finite) are flagged to the exact
    polygon, and with them rank loss, besides the row flags (:func:`_row_flags`)."""
    u, v2, v0 = (ca.SX.sym(c, n) for c in ("u", "v2", "v0"))
    G = ca.SX.sym("G", n, m)
    t_mid, r, t_d = (ca.SX.sym(c, m) for c in ("t_mid", "r", "t_d"))
    A = G @ G.T
    X = ca.solve(A, ca.horzcat(u, v2, v0, G @ t_d, ca.SX.eye(n)))  # (G Gᵀ)⁻¹ [u v₂ v₀ G t_d I]
    c, d, e0, back = (G.T @ X[:, j] for j in range(4))
    e = e0 + t_d - back  # G⁺v₀ + (I − G⁺G) t_d
    hi, lo = t_mid + r, t_mid - r
    alpha, beta, gamma = ca.vertcat(c, -c), ca.vertcat(d, -d), ca.vertcat(hi - e, e - lo)
    cond = ca.trace(A) * ca.trace(X[:, 4:])
    flag = _row_flags(alpha, beta, ca.fmax(ca.mmax(ca.fabs(c)), ca.mmax(ca.fabs(d))),
                      [ca.logic_not(ca.logic_and(cond < _COND_FLAG, cond > 0))])
    return ca.Function("rows_allocation_2", [u, v2, v0, G, t_mid, r, t_d], [alpha, beta, gamma, flag], _CSE)


@lru_cache(maxsize=None)
def _bounds_from_rows(R: int) -> ca.Function:
    """``(α, β, γ, b) -> (a_lo, a_hi, flag)`` for R rows with no |α| near zero (flagged by
    :func:`_row_flags`): a_hi the least ``(γ − βb)/α`` over α > 0, a_lo the largest over
    α < 0. The flag is raised below b = 0 (the row b ≥ 0) and for unbounded or NaN bounds,
    which the exact polygon answers (it also knows why)."""
    alpha, beta, gamma = (ca.SX.sym(c, R) for c in "abg")
    b = ca.SX.sym("b")
    ratio = (gamma - beta * b) / ca.if_else(alpha == 0, 1.0, alpha)
    hi = ca.mmin(ca.if_else(alpha > 0, ratio, np.inf))
    lo = ca.mmax(ca.if_else(alpha < 0, ratio, -np.inf))
    flag = ca.logic_or(b < 0, ca.logic_not(ca.logic_and(lo > -np.inf, hi < np.inf)))
    return ca.Function("bounds_from_rows", [alpha, beta, gamma, b], [lo, hi, flag], _CSE)


_TOP_FLAG = 1e3  # margins of the top's tests, in units of the exact code's tolerances


@lru_cache(maxsize=None)
def _tops_from_rows(R: int) -> ca.Function:
    """``(α, β, γ) -> (b_max, a_lo, a_hi, flag)``: the region module's ``_tops_rows`` for R
    rows with no |α| near zero (flagged by :func:`_row_flags`).

    Every pair of a row with α > 0 and one with α < 0 bounds b by ``C + D b ≥ 0`` (on the
    rows' boundaries ``a = c + d b``, ``c = γ/α``, ``d = −β/α``); the MVC is the least upper
    bound ``C/(−D)`` of the pairs with ``D < 0``. The flag is raised where the exact code
    could decide otherwise, within ``_TOP_FLAG`` times its tolerances: a pair with ``D``
    near the flatness tolerance, a flat pair with ``C`` near or below zero (empty), a lower
    bound of b near the MVC (empty), an MVC near or below zero, and the top's bounds not
    finite. Without any pair bounding b the MVC is infinite (a-range NaN, as exact).
    """
    alpha, beta, gamma = (ca.SX.sym(c, R) for c in "abg")
    pos, neg = alpha > 0, alpha < 0
    safe = ca.if_else(alpha == 0, 1.0, alpha)
    c, d = gamma / safe, -beta / safe
    # each unordered pair once, ordered (α > 0 first) by the sign σ
    j, k = (list(x) for x in np.triu_indices(R, 1))
    sigma = ca.if_else(ca.logic_and(pos[j], neg[k]), 1.0, ca.if_else(ca.logic_and(neg[j], pos[k]), -1.0, 0.0))
    pair = sigma != 0
    C = sigma * (c[j] - c[k])
    D = sigma * (d[j] - d[k])
    tol = 1e-13 * (1.0 + ca.fabs(D))
    dec = ca.logic_and(pair, D < -tol)
    inc = ca.logic_and(pair, D > tol)
    safe_d = ca.if_else(ca.logic_or(dec, inc), D, 1.0)
    b_hi = ca.mmin(ca.if_else(dec, C / -safe_d, np.inf))
    b_lo = ca.mmax(ca.if_else(inc, -C / safe_d, -np.inf))
    geom = 1e-10 * _TOP_FLAG  # the region module's _GEOM_TOL, with the margin
    # a pair whose class (flat or not) could differ, or flat with C near or below zero
    unsure = ca.logic_and(pair, ca.logic_and(ca.fabs(D) <= _TOP_FLAG * tol, ca.fabs(D) >= tol / _TOP_FLAG))
    flat_tight = ca.logic_and(ca.logic_and(pair, ca.fabs(D) <= _TOP_FLAG * tol), C <= geom * (1.0 + ca.fabs(C)))
    bounded = b_hi < np.inf
    b = ca.if_else(bounded, ca.fmax(b_hi, 0.0), 0.0)
    ratio = (gamma - beta * b) / safe
    hi = ca.mmin(ca.if_else(pos, ratio, np.inf))
    lo = ca.mmax(ca.if_else(neg, ratio, -np.inf))
    mid = 0.5 * (lo + hi)
    lo, hi = ca.if_else(lo > hi, mid, lo), ca.if_else(lo > hi, mid, hi)
    flag = ca.logic_or(ca.mmax(unsure), ca.mmax(flat_tight))
    flag = ca.logic_or(flag, ca.logic_and(bounded, b_hi <= b_lo + geom * (1.0 + ca.fabs(b_lo))))
    flag = ca.logic_or(flag, ca.logic_and(bounded, b_hi <= geom))
    flag = ca.logic_or(flag, ca.logic_and(bounded, ca.logic_not(ca.logic_and(lo > -np.inf, hi < np.inf))))
    # no upper bound: the MVC is infinite and the a-range there undefined (NaN), as exact
    lo, hi = ca.if_else(bounded, lo, np.nan), ca.if_else(bounded, hi, np.nan)
    return ca.Function("tops_from_rows", [alpha, beta, gamma], [b_hi, lo, hi, flag], _CSE)


# The abscissae of a DOP853 try at which the rows are evaluated, as fractions of h: the
# start, stages 2..12 (the last at the end), the dense-output stages; and each stage's
# (stages 2..12, the end, dense output) column among them
ROW_C = np.concatenate([[0.0], DOP853.C[1:], DOP853.C_EXTRA])
_DENSE_ROWS = 3 + DOP853.D.shape[0]  # coefficients of DOP853's interpolant
_STAGE_COL = [*range(1, DOP853.n_stages), DOP853.n_stages - 1,
              *range(DOP853.n_stages, DOP853.n_stages + len(DOP853.C_EXTRA))]


@lru_cache(maxsize=None)
def _dop853_try(R: int) -> ca.Function:
    """One DOP853 try on the rows at its abscissae: ``(x, α, β, γ, flags) -> [K (16),
    y_new, error_norm, flag, margin, width (15), used (R·15), F (7)]`` with
    ``x = [t, y, f, h, w, rtol, atol]`` and the rows (R, 15) at ``t + ROW_C h``; ``w > 0``
    follows a_hi, else a_lo (the tableau and error norm of scipy's DOP853). ``margin`` is
    the phase-plane oracle's margin at the step end, ``min(a_hi − a_lo, y_new)`` there (the
    hit-the-MVC event, without another call); ``width`` the a-range ``a_hi − a_lo`` and
    ``used`` the rows' bounds on the followed side at the 15 points (column-major, see
    :meth:`CompiledBounds.step`); ``F`` the interpolant's coefficients. The start's rows
    serve ``width`` and ``used`` only: its flag does not stop the try (its slope ``f`` is
    given)."""
    x = ca.SX.sym("x", 7)
    t, y, f, h, w, rtol, atol = ca.vertsplit(x)
    al, be, ga = (ca.SX.sym(c, R, ROW_C.size) for c in "abg")
    fl = ca.SX.sym("flags", 1, ROW_C.size)
    bounds = _bounds_from_rows(R)
    n_st = DOP853.n_stages
    A = np.vstack([DOP853.A, DOP853.B])  # rows 1..11 give the stages, row 12 y_new
    coef = [A[i, :i] for i in range(1, n_st + 1)] + [a[:n_st + 1 + e] for e, a in enumerate(DOP853.A_EXTRA)]

    def used_at(col: int, b: ca.SX) -> ca.SX:
        a = al[:, col]
        ratio = (ga[:, col] - be[:, col] * b) / ca.if_else(a == 0, 1.0, a)
        return ca.if_else(w > 0, ca.if_else(a > 0, ratio, np.inf), ca.if_else(a < 0, ratio, -np.inf))

    lo0, hi0, _ = bounds(al[:, 0], be[:, 0], ga[:, 0], y)
    used = [used_at(0, y)] + [None] * (ROW_C.size - 1)
    width = [hi0 - lo0] + [None] * (ROW_C.size - 1)
    K = f
    flag = ca.SX(0)
    y_new = None
    for i, a in enumerate(coef):
        col = _STAGE_COL[i]
        b = y + h * ca.dot(ca.DM(a), K)
        lo, hi, flag_b = bounds(al[:, col], be[:, col], ga[:, col], b)
        used[col] = used_at(col, b)  # the end's speed² at the end (it follows stage 12 there)
        width[col] = hi - lo
        if i == n_st - 1:
            y_new, margin = b, ca.fmin(hi - lo, b)
        # above the MVC (lo > hi: stage points of a step that crosses it) the midpoint, as
        # the exact right-hand side: the curve continues smoothly to the crossing event
        acc = ca.if_else(lo > hi, 0.5 * (lo + hi), ca.if_else(w > 0, hi, lo))
        K = ca.vertcat(K, 2.0 * acc)
        flag = ca.logic_or(flag, ca.logic_or(fl[col], flag_b))
    # error norm of DOP853 (Hairer, Nørsett & Wanner; scipy's _estimate_error_norm), one state
    scale = atol + ca.fmax(ca.fabs(y), ca.fabs(y_new)) * rtol
    err5 = ca.dot(ca.DM(DOP853.E5), K[:n_st + 1]) / scale
    err3 = ca.dot(ca.DM(DOP853.E3), K[:n_st + 1]) / scale
    denom = err5**2 + 0.01 * err3**2
    err = ca.if_else(denom > 0, ca.fabs(h) * err5**2 / ca.sqrt(ca.fmax(denom, 1e-300)), 0.0)
    # DOP853's dense-output coefficients (scipy's Dop853DenseOutput F, one state)
    dy = y_new - y
    F = ca.vertcat(dy, h * K[0] - dy, 2 * dy - h * (K[n_st] + K[0]), h * (ca.DM(DOP853.D) @ K))
    out = ca.vertcat(K, y_new, err, flag, margin, *width, *used, F)
    return ca.Function("dop853_try_rows", [x, al, be, ga, fl], [out], _CSE)
