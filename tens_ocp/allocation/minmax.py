"""Exact, batched solvers for the min-max linear programs of seed §4.

Both infinity-norm minimizers of the seed are *epigraph* linear programs

.. math::  \\min_{η ∈ ℝ^ρ,\\, θ} θ \\quad \\text{s.t.} \\quad
           s_j^T η + k_j \\le w_j θ, \\qquad j = 1, …, L, \\quad w_j ∈ \\{0, 1\\}

* η∞* (seed §4, Theorem 1): ``min ‖Aη + b‖∞`` with ``A = D G⊥``, ``b = D G⁺τ − e``, i.e.
  the ``L = 2m`` lines ``±(Aη + b)_i ≤ θ`` (all ``w_j = 1``) — a discrete Chebyshev
  problem;
* η∞† (seed §4): ``min max_i t_i`` s.t. ``t ≥ t_min`` with ``t = G⊥η + G⁺τ``, i.e. the
  ``m`` lines ``t_i ≤ θ`` (``w = 1``) and the ``m`` constraints ``t_min,i − t_i ≤ 0``
  (``w = 0``).

Their dual is the small LP

.. math::  \\max_{λ ≥ 0} \\; λ^T k \\quad \\text{s.t.} \\quad \\sum_j λ_j s_j = 0,
           \\quad \\sum_j λ_j w_j = 1

whose basic solutions use ``ρ + 1`` lines (the *reference* of Chebyshev approximation).
:func:`epigraph_simplex` runs the primal simplex method on this dual (the exchange
algorithm of discrete Chebyshev approximation) for a whole batch at once in numpy:
every item keeps its own basis and inverse basis matrix (product-form updates, refactored
periodically), entering lines are chosen by the largest violation (Bland's rule after many
iterations, which cannot cycle), and each item leaves the loop when its basis is optimal.
Optimality is then *certified* from a fresh factorization: the primal point ``η`` gives
the objective ``θ(η)``, the basis multipliers ``λ ≥ 0`` give the lower bound ``λᵀk``
(weak duality), and their difference is the reported ``gap``. Items whose certificate
fails fall back to HiGHS (``scipy.optimize.linprog``), noted in the log at INFO level
(``tens-ocp -v``): the answer is then HiGHS's, nothing for the user to do (a warning
had printed on every such batch, several per solve on a structure mixing 1e6 N and
1e-2 N tendons).

For ``ρ = 1`` the Chebyshev problem is solved in closed form by
:func:`chebyshev_1d`: the minimum of ``max_i |c_i η + b_i|`` is the largest value at which
an increasing line ``|c_i| η + β_i`` meets a decreasing line ``−|c_k| η − β_k``
(``β_i = sign(c_i) b_i``),

.. math::  \\min_η \\max_i |c_i η + b_i| = \\max_{i,k}
           \\frac{|c_k| β_i − |c_i| β_k}{|c_i| + |c_k|},

attained at ``η = −(β_i + β_k)/(|c_i| + |c_k|)`` for the maximizing pair; each pair value
is a lower bound (the maximum of one increasing and one decreasing line is smallest where
they cross) and LP duality makes the largest one tight.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

__all__ = [
    "EpigraphSolution",
    "OPTIMAL",
    "INFEASIBLE",
    "NOT_CONVERGED",
    "epigraph_simplex",
    "chebyshev_batch",
    "chebyshev_1d",
    "min_max_tension_batch",
    "initial_reference",
]

logger = logging.getLogger(__name__)

OPTIMAL = 0
INFEASIBLE = 1
NOT_CONVERGED = 2

# Optimality test of the simplex: a line counts as violated when it exceeds the level h by
# more than OPT_RTOL · (1 + |h|) (at the optimum |h| is the largest line value). 1e-11 is
# ~10⁴ ulp of the values (the reduced costs are computed from a product-form inverse), far
# below the 1e-9 agreement asked of the optimal values, and large enough that round-off
# cannot trigger pivots.
OPT_RTOL = 1e-11
# A pivot element d_l counts as positive when d_l > PIV_RTOL · max |d|. Smaller pivots
# would make the next basis nearly singular (the product-form inverse then loses digits);
# skipping one can only leave a multiplier negative by ≤ 1e-9 relative, which the
# certificate (λ ≥ −CERT_RTOL) still accepts or sends to the HiGHS fallback.
PIV_RTOL = 1e-9
# Certificate acceptance: duality gap θ(η) − λᵀk, λ and the constraint violation, all
# relative to 1 + max |line value|; 1e-9 (the required agreement of optimal values).
CERT_RTOL = 1e-9
# Refactor the basis inverse every REFACTOR iterations to stop product-form drift.
REFACTOR = 16


@dataclass(frozen=True)
class EpigraphSolution:
    """Solutions of a batch of epigraph LPs ``min θ s.t. S η + k ≤ w θ``.

    Attributes
    ----------
    eta : ndarray, shape (N, p)
        Minimizers (for infeasible items: the last iterate, not meaningful).
    value : ndarray, shape (N,)
        Primal objective at ``eta``: ``max_{j: w_j=1} (s_jᵀη + k_j)``.
    bound : ndarray, shape (N,)
        Certified lower bound ``λᵀk`` from the dual multipliers (``value − bound`` is the
        duality gap; it is ≤ ``CERT_RTOL`` relative for every optimal item).
    basis : ndarray of int, shape (N, p + 1)
        Line indices of the optimal basis (the active lines); −1 for items solved by the
        HiGHS fallback or by a special case without a basis.
    weights : ndarray, shape (N, p + 1)
        Dual multipliers ``λ`` on the basis lines (``λ ≥ 0``, ``Σ λ_j w_j = 1``).
    violation : ndarray, shape (N,)
        Largest violation ``max_{j: w_j = 0} (s_jᵀη + k_j)⁺`` of the hard constraints.
    status : ndarray of int, shape (N,)
        ``OPTIMAL`` (0), ``INFEASIBLE`` (1, the dual is unbounded: no η satisfies the
        ``w = 0`` constraints, with a Farkas ray) or ``NOT_CONVERGED`` (2).
    iterations : ndarray of int, shape (N,)
        Simplex pivots per item.
    """

    eta: np.ndarray
    value: np.ndarray
    bound: np.ndarray
    basis: np.ndarray
    weights: np.ndarray
    violation: np.ndarray
    status: np.ndarray
    iterations: np.ndarray

    @property
    def gap(self) -> np.ndarray:
        """Duality gap ``value − bound`` (≥ 0 up to round-off), shape (N,)."""
        return self.value - self.bound


# --------------------------------------------------------------------------------------
# initial reference
# --------------------------------------------------------------------------------------
def initial_reference(A: np.ndarray, score: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``ρ + 1`` rows of each ``A`` (N, m, ρ) with the linear dependency between them.

    Gaussian elimination with row pivoting (pivot on ``|A_ic| · score_i``) picks ``ρ``
    rows that form a nonsingular ``ρ × ρ`` submatrix; one more row (the unused one of
    largest score) is written in that basis, which gives ``μ`` with
    ``Σ_l μ_l a_{i_l} = 0`` and ``μ_extra = −1``. Choosing the side ``sign(μ_l)`` of each
    row then gives a dual-feasible basis (``λ ∝ |μ|``), and the ``(ρ+1) × (ρ+1)`` basis
    matrix ``[σ_l a_{i_l}ᵀ, w_l]`` is nonsingular.

    Returns
    -------
    rows : ndarray of int, shape (N, ρ + 1)
    mu : ndarray, shape (N, ρ + 1)
    """
    N, m, p = A.shape
    ar = np.arange(N)
    if score is None:
        score = np.ones((N, m))
    W = A.copy()
    rows = np.empty((N, p + 1), dtype=np.intp)
    used = np.zeros((N, m), dtype=bool)
    for c in range(p):
        key = np.abs(W[:, :, c]) * score
        key[used] = -1.0
        r = key.argmax(axis=1)
        rows[:, c] = r
        used[ar, r] = True
        piv = W[ar, r, :]
        factor = W[:, :, c] / piv[:, c][:, None]
        W -= factor[:, :, None] * piv[:, None, :]
    key = score + 1.0
    key[used] = -1.0
    rows[:, p] = key.argmax(axis=1)
    AB = A[ar[:, None], rows[:, :p], :]  # (N, p, p)
    extra = A[ar, rows[:, p], :]  # (N, p)
    coef = np.linalg.solve(np.swapaxes(AB, 1, 2), extra[:, :, None])[:, :, 0]
    mu = np.concatenate([coef, -np.ones((N, 1))], axis=1)
    return rows, mu


# --------------------------------------------------------------------------------------
# the simplex method on the dual, batched
# --------------------------------------------------------------------------------------
def _take_rows(M: np.ndarray, idx: np.ndarray) -> np.ndarray:
    return np.take_along_axis(M, idx[:, :, None], axis=1)


def epigraph_simplex(
    S: np.ndarray,
    k: np.ndarray,
    w: np.ndarray,
    basis: np.ndarray,
    *,
    max_iter: int | None = None,
    bland_after: int | None = None,
) -> EpigraphSolution:
    """Solve ``min θ s.t. S η + k ≤ w θ`` for a batch, from dual-feasible bases.

    Parameters
    ----------
    S : ndarray, shape (N, L, p)
        Line slopes ``s_j``.
    k : ndarray, shape (N, L)
        Line offsets ``k_j``.
    w : ndarray, shape (L,)
        1 for objective lines (``≤ θ``), 0 for hard constraints (``≤ 0``).
    basis : ndarray of int, shape (N, p + 1)
        Starting bases: line indices whose multipliers ``λ_B = E_B⁻ᵀ e_{p+1}`` are ≥ 0,
        where ``E_B`` has the rows ``[s_jᵀ, w_j]``.
    max_iter : int, optional
        Pivot limit per item (default ``50 (L + p)``); items that reach it are re-solved
        by HiGHS.
    bland_after : int, optional
        Pivots made with the largest-violation rule before switching to Bland's rule
        (default ``5 (L + p)``; Bland's rule cannot cycle on degenerate bases).

    Returns
    -------
    EpigraphSolution
    """
    S = np.asarray(S, float)
    k = np.asarray(k, float)
    w = np.asarray(w, float)
    N, L, p = S.shape
    if max_iter is None:
        max_iter = 50 * (L + p)
    if bland_after is None:
        bland_after = 5 * (L + p)
    E_all = np.concatenate([S, np.broadcast_to(w, (N, L))[:, :, None]], axis=2)  # (N, L, q)
    B = np.array(basis, dtype=np.intp, copy=True)
    status = np.full(N, NOT_CONVERGED, dtype=np.intp)
    iterations = np.zeros(N, dtype=np.intp)
    ray = np.zeros((N, L))

    act = np.arange(N)
    Er, kk, Bw = E_all, k, B.copy()
    Ei = np.linalg.inv(_take_rows(Er, Bw))
    fresh = np.ones(N, dtype=bool)  # Ei is a fresh inverse (no product-form update since)
    npiv = np.zeros(N, dtype=np.intp)
    for it in range(max_iter + 1):
        n_act = act.size
        if n_act == 0:
            break
        ar = np.arange(n_act)
        kB = np.take_along_axis(kk, Bw, axis=1)
        z = (Ei @ kB[:, :, None])[:, :, 0]  # E_B z = k_B: η = −z_{1:p}, level h = z_{p+1}
        red = kk - (Er @ z[:, :, None])[:, :, 0]  # L_j(η) − w_j h for every line
        tol = OPT_RTOL * (1.0 + np.abs(z[:, p]))
        if it < bland_after:
            j = red.argmax(axis=1)
        else:  # Bland: the first violated line
            j = (red > tol[:, None]).argmax(axis=1)
        done = red[ar, j] <= tol
        e = Er[ar, j]
        d = (e[:, None, :] @ Ei)[:, 0, :]
        pos = d > PIV_RTOL * np.abs(d).max(axis=1, keepdims=True)
        unbounded = ~pos.any(axis=1) & ~done
        stop = done | unbounded
        # a verdict from a product-form inverse is confirmed with a fresh one first
        recheck = stop & ~fresh
        finished = stop & fresh
        if it == max_iter:
            finished = np.ones(n_act, dtype=bool)
        if recheck.any() and it < max_iter:
            rc = np.flatnonzero(recheck)
            Ei[rc] = np.linalg.inv(_take_rows(Er[rc], Bw[rc]))
            fresh[rc] = True
        if finished.any():
            fin = act[finished]
            status[fin[done[finished]]] = OPTIMAL
            ub = np.flatnonzero(unbounded & finished)
            if ub.size:
                status[act[ub]] = INFEASIBLE
                r = np.zeros((ub.size, L))
                r[np.arange(ub.size), j[ub]] = 1.0
                np.put_along_axis(r, Bw[ub], -d[ub], axis=1)
                ray[act[ub]] = r
            B[fin] = Bw[finished]
            iterations[fin] = npiv[finished]
            keep = ~finished
            act, Er, kk, Bw, Ei = act[keep], Er[keep], kk[keep], Bw[keep], Ei[keep]
            j, d, pos, fresh, npiv, stop = j[keep], d[keep], pos[keep], fresh[keep], npiv[keep], stop[keep]
            n_act = act.size
            if n_act == 0:
                break
        pv = np.flatnonzero(~stop)  # the items that pivot now
        if pv.size:
            lam = np.maximum(Ei[pv, p, :], 0.0)
            dp, pp, Bp = d[pv], pos[pv], Bw[pv]
            ratio = np.where(pp, lam / np.where(pp, dp, 1.0), np.inf)
            if it < bland_after:
                leave = ratio.argmin(axis=1)
            else:  # Bland: among the tied minimum ratios, the smallest line index
                rmin = ratio.min(axis=1, keepdims=True)
                tied = ratio <= rmin * (1.0 + 1e-12) + 1e-300
                leave = np.where(tied, Bp, L + 1).argmin(axis=1)
            ap = np.arange(pv.size)
            Eip = Ei[pv]
            col = Eip[ap, :, leave]
            dl = dp[ap, leave]
            dp[ap, leave] -= 1.0
            Eip -= col[:, :, None] * (dp / dl[:, None])[:, None, :]
            Bp[ap, leave] = j[pv]
            Ei[pv] = Eip
            Bw[pv] = Bp
            fresh[pv] = False
            npiv[pv] += 1
        if (it + 1) % REFACTOR == 0:
            Ei = np.linalg.inv(_take_rows(Er, Bw))
            fresh[:] = True

    return _certify(E_all, k, w, B, status, iterations, ray)


def _certify(E_all, k, w, B, status, iterations, ray) -> EpigraphSolution:
    """Fresh factorization of every basis: primal point, multipliers, value and bound."""
    N, L, q = E_all.shape
    p = q - 1
    EB = _take_rows(E_all, B)
    kB = np.take_along_axis(k, B, axis=1)
    with np.errstate(all="ignore"):
        try:
            z = np.linalg.solve(EB, -kB[:, :, None])[:, :, 0]
            lam = np.linalg.solve(np.swapaxes(EB, 1, 2), np.broadcast_to(np.eye(q)[p], (N, q))[:, :, None])[:, :, 0]
        except np.linalg.LinAlgError:  # a singular basis somewhere: solve one by one
            z = np.zeros((N, q))
            lam = np.zeros((N, q))
            for i in range(N):
                try:
                    z[i] = np.linalg.solve(EB[i], -kB[i])
                    lam[i] = np.linalg.solve(EB[i].T, np.eye(q)[p])
                except np.linalg.LinAlgError:
                    status[i] = NOT_CONVERGED
    eta = z[:, :p]
    Lv = np.einsum("nlp,np->nl", E_all[:, :, :p], eta) + k
    obj = w > 0
    value = Lv[:, obj].max(axis=1)
    violation = np.maximum(Lv[:, ~obj].max(axis=1), 0.0) if (~obj).any() else np.zeros(N)
    bound = np.einsum("nq,nq->n", lam, kB)
    scale = 1.0 + np.abs(Lv).max(axis=1)
    ok = status == OPTIMAL
    good = (
        np.isfinite(value)
        & (value - bound <= CERT_RTOL * scale)
        & (lam.min(axis=1) >= -CERT_RTOL)
        & (violation <= CERT_RTOL * scale)
    )
    bad = ok & ~good
    if (status == INFEASIBLE).any():
        inf = np.flatnonzero(status == INFEASIBLE)
        # Farkas certificate: Δλ ≥ 0, Σ Δλ s = 0, Σ Δλ w = 0 and Δλᵀk > 0
        r = ray[inf]
        scl = np.abs(r).max(axis=1) * (1.0 + np.abs(k[inf]).max(axis=1))
        comb = np.einsum("nl,nlq->nq", r, E_all[inf])
        farkas = (
            (r.min(axis=1) >= -CERT_RTOL * scl)
            & (np.abs(comb).max(axis=1) <= CERT_RTOL * scl)
            & (np.einsum("nl,nl->n", r, k[inf]) > CERT_RTOL * scl)
        )
        bad[inf[~farkas]] = True
    status = status.copy()
    status[bad] = NOT_CONVERGED
    sol = EpigraphSolution(
        eta=eta, value=value, bound=bound, basis=B, weights=lam, violation=violation,
        status=status, iterations=iterations,
    )
    if (status == NOT_CONVERGED).any():
        sol = _highs_fallback(sol, E_all, k, w)
    return sol


def _highs_fallback(sol: EpigraphSolution, E_all, k, w) -> EpigraphSolution:
    """Re-solve the items whose certificate failed with HiGHS, one by one."""
    from ..lp import linprog

    idx = np.flatnonzero(sol.status == NOT_CONVERGED)
    logger.info("exact min-max simplex did not certify %d of %d problems; re-solving them with HiGHS",
                   idx.size, sol.status.size)
    N, L, q = E_all.shape
    p = q - 1
    eta, value, bound = sol.eta.copy(), sol.value.copy(), sol.bound.copy()
    basis, weights, violation = sol.basis.copy(), sol.weights.copy(), sol.violation.copy()
    status = sol.status.copy()
    c = np.zeros(q)
    c[p] = 1.0
    obj = w > 0
    for i in idx:
        # S η − w θ ≤ −k
        A_ub = np.concatenate([E_all[i, :, :p], -w[:, None]], axis=1)
        res = linprog(c, A_ub=A_ub, b_ub=-k[i], bounds=[(None, None)] * q, method="highs")
        basis[i] = -1
        weights[i] = 0.0
        if res.status == 0:
            eta[i] = res.x[:p]
            Lv = E_all[i, :, :p] @ eta[i] + k[i]
            value[i] = Lv[obj].max()
            violation[i] = max(float(Lv[~obj].max()), 0.0) if (~obj).any() else 0.0
            bound[i] = -float(res.ineqlin.marginals @ k[i]) if res.ineqlin is not None else value[i]
            status[i] = OPTIMAL
        elif res.status == 2:
            status[i] = INFEASIBLE
        else:
            from ..errors import SolverError

            raise SolverError(f"HiGHS failed on min-max allocation problem {i}: {res.message}")
    return EpigraphSolution(eta=eta, value=value, bound=bound, basis=basis, weights=weights,
                            violation=violation, status=status, iterations=sol.iterations)


# --------------------------------------------------------------------------------------
# the two problems of seed §4
# --------------------------------------------------------------------------------------
def chebyshev_1d(A: np.ndarray, b: np.ndarray, *, chunk: int = 4_000_000) -> EpigraphSolution:
    """Exact ``min_η ‖A η + b‖∞`` for ``ρ = 1`` by breakpoint (pair) analysis.

    Parameters
    ----------
    A : ndarray, shape (N, m, 1)
    b : ndarray, shape (N, m)
    chunk : int
        Largest number of pair values ``N_chunk · m²`` held in memory at once.

    Returns
    -------
    EpigraphSolution
        ``basis`` holds the two active lines in the numbering of :func:`chebyshev_batch`
        (line ``i`` is ``+(Aη + b)_i``, line ``m + i`` is ``−(Aη + b)_i``).
    """
    N, m, _ = A.shape
    eta = np.zeros((N, 1))
    bound = np.zeros(N)
    basis = np.zeros((N, 2), dtype=np.intp)
    weights = np.zeros((N, 2))
    step = max(1, chunk // max(1, m * m))
    for s0 in range(0, N, step):
        sl = slice(s0, min(N, s0 + step))
        c = A[sl, :, 0]
        a = np.abs(c)
        beta = np.where(c >= 0, b[sl], -b[sl])
        den = a[:, :, None] + a[:, None, :]  # [n, i, k] = a_i + a_k
        num = beta[:, :, None] * a[:, None, :] - a[:, :, None] * beta[:, None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            V = np.where(den > 0, num / den, -np.inf)
        flat = V.reshape(V.shape[0], -1).argmax(axis=1)
        i, kk = np.divmod(flat, m)
        ar = np.arange(flat.size)
        dik = den[ar, i, kk]
        eta[sl, 0] = -(beta[ar, i] + beta[ar, kk]) / dik
        bound[sl] = V[ar, i, kk]
        # increasing line of tendon i is +(Aη+b)_i if c_i ≥ 0, decreasing of k is −(Aη+b)_k if c_k ≥ 0
        basis[sl, 0] = np.where(c[ar, i] >= 0, i, i + m)
        basis[sl, 1] = np.where(c[ar, kk] >= 0, kk + m, kk)
        weights[sl, 0] = a[ar, kk] / dik
        weights[sl, 1] = a[ar, i] / dik
    r = A[:, :, 0] * eta + b
    value = np.abs(r).max(axis=1)
    status = np.full(N, OPTIMAL, dtype=np.intp)
    scale = 1.0 + value
    bad = ~(value - bound <= CERT_RTOL * scale)
    sol = EpigraphSolution(eta=eta, value=value, bound=bound, basis=basis, weights=weights,
                           violation=np.zeros(N), status=status, iterations=np.zeros(N, dtype=np.intp))
    if bad.any():
        status[bad] = NOT_CONVERGED
        S, k, w = _chebyshev_lines(A, b)
        sol = _highs_fallback(sol, np.concatenate([S, np.ones((N, 2 * m, 1))], axis=2), k, w)
    return sol


def _chebyshev_lines(A: np.ndarray, b: np.ndarray):
    S = np.concatenate([A, -A], axis=1)
    k = np.concatenate([b, -b], axis=1)
    w = np.ones(S.shape[1])
    return S, k, w


def chebyshev_batch(A: np.ndarray, b: np.ndarray, *, warm_basis: np.ndarray | None = None) -> EpigraphSolution:
    """Exact ``min_η ‖A η + b‖∞`` for a batch (η∞* of seed §4 with ``A = D G⊥``).

    Parameters
    ----------
    A : ndarray, shape (N, m, ρ)
        Full column rank, ``ρ < m``.
    b : ndarray, shape (N, m)
    warm_basis : ndarray of int, shape (N, ρ + 1), optional
        Starting reference (line ``i`` is ``+(Aη+b)_i ≤ θ``, line ``m + i`` is
        ``−(Aη+b)_i ≤ θ``), e.g. the optimal basis of a neighbouring problem; bases that
        are not dual feasible for this problem are replaced by a cold start.

    Returns
    -------
    EpigraphSolution
        ``value`` is ``min ‖Aη + b‖∞``.
    """
    A = np.asarray(A, float)
    b = np.asarray(b, float)
    N, m, p = A.shape
    if p == 0:
        value = np.abs(b).max(axis=1) if m else np.zeros(N)
        return EpigraphSolution(eta=np.zeros((N, 0)), value=value, bound=value.copy(),
                                basis=np.full((N, 1), -1, dtype=np.intp), weights=np.ones((N, 1)),
                                violation=np.zeros(N), status=np.zeros(N, dtype=np.intp),
                                iterations=np.zeros(N, dtype=np.intp))
    if p == 1:  # the closed form is exact and cheaper than any warm start
        return chebyshev_1d(A, b)
    if N == 1:
        return _chebyshev_single(A[0], b[0], None if warm_basis is None else np.asarray(warm_basis)[0])
    S, k, w = _chebyshev_lines(A, b)
    if warm_basis is None:
        basis = _cold_chebyshev_basis(A, b)
    else:  # the cold start only where the warm basis does not serve
        basis = _merge_warm(S, w, lambda bad: _cold_chebyshev_basis(A[bad], b[bad]),
                            np.asarray(warm_basis, dtype=np.intp))
    return epigraph_simplex(S, k, w, basis)


def _cold_chebyshev_basis(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    N, m, p = A.shape
    # prefer tendons far from the least-squares fit: they tend to be active at the optimum
    eta_ls = -np.linalg.solve(np.einsum("nmi,nmj->nij", A, A), np.einsum("nmi,nm->ni", A, b)[:, :, None])[:, :, 0]
    resid = np.abs(np.einsum("nmp,np->nm", A, eta_ls) + b)
    score = resid / (resid.max(axis=1, keepdims=True) + 1e-300) + 1e-3
    rows, mu = initial_reference(A, score)
    return np.where(mu >= 0, rows, rows + m)


def _merge_warm(S, w, cold, warm):
    """Use the warm basis where it is valid (nonsingular, dual feasible), else the cold one,
    ``cold(mask)``: the cold bases of the problems ``mask`` (computed for those only)."""
    N, L, p = S.shape
    q = p + 1
    if warm.shape != (N, q) or warm.min() < 0 or warm.max() >= L:
        return cold(np.ones(N, dtype=bool))
    EB = _take_rows(np.concatenate([S, np.broadcast_to(w, (N, L))[:, :, None]], axis=2), warm)
    ok = np.ones(N, dtype=bool)
    lam = np.zeros((N, q))
    with np.errstate(all="ignore"):
        cond = np.linalg.cond(EB)
        ok &= np.isfinite(cond) & (cond < 1e10)
        if ok.any():
            lam[ok] = np.linalg.solve(np.swapaxes(EB[ok], 1, 2), np.broadcast_to(np.eye(q)[p], (int(ok.sum()), q))[:, :, None])[:, :, 0]
    ok &= lam.min(axis=1) >= -1e-12
    if ok.all():
        return warm
    basis = warm.copy()
    basis[~ok] = cold(~ok)
    return basis


def min_max_tension_batch(
    A: np.ndarray, b: np.ndarray, t_min: np.ndarray, *, warm_basis: np.ndarray | None = None
) -> EpigraphSolution:
    """Exact ``min_η max_i t_i`` s.t. ``t = A η + b ≥ t_min`` for a batch (η∞†, seed §4).

    Lines ``0 … m−1`` are ``t_i ≤ θ``; lines ``m … 2m−1`` are ``t_min,i − t_i ≤ 0``.

    Parameters
    ----------
    A : ndarray, shape (N, m, ρ)
        ``G⊥`` (full column rank, ``ρ < m``).
    b : ndarray, shape (N, m)
        ``G⁺τ``.
    t_min : ndarray, shape (N, m)
    warm_basis : ndarray of int, shape (N, ρ + 1), optional
        Starting basis in the line numbering above (replaced by a cold start where it is
        not dual feasible).

    Returns
    -------
    EpigraphSolution
        ``value`` is the minimal largest tension; ``status`` is ``INFEASIBLE`` when no η
        gives ``t ≥ t_min``.
    """
    A = np.asarray(A, float)
    b = np.asarray(b, float)
    N, m, p = A.shape
    S = np.concatenate([A, -A], axis=1)
    k = np.concatenate([b, t_min - b], axis=1)
    w = np.concatenate([np.ones(m), np.zeros(m)])
    if p == 0:
        value = b.max(axis=1)
        viol = np.maximum((t_min - b).max(axis=1), 0.0)
        st = np.where(viol > CERT_RTOL * (1 + np.abs(b).max(axis=1)), INFEASIBLE, OPTIMAL)
        return EpigraphSolution(eta=np.zeros((N, 0)), value=value, bound=value.copy(),
                                basis=np.full((N, 1), -1, dtype=np.intp), weights=np.ones((N, 1)),
                                violation=viol, status=st, iterations=np.zeros(N, dtype=np.intp))
    rows, mu = initial_reference(A)
    flip = ~(mu > 0).any(axis=1)
    mu = np.where(flip[:, None], -mu, mu)
    basis = np.where(mu >= 0, rows, rows + m)
    if warm_basis is not None:
        basis = _merge_warm(S, w, lambda bad: basis[bad], np.asarray(warm_basis, dtype=np.intp))
    return epigraph_simplex(S, k, w, basis)


# --------------------------------------------------------------------------------------
# one problem: the same method with 2-D arrays (fewer numpy calls per pivot)
# --------------------------------------------------------------------------------------
def _chebyshev_single(A: np.ndarray, b: np.ndarray, warm: np.ndarray | None) -> EpigraphSolution:
    """:func:`chebyshev_batch` for a single problem (A: (m, p) with p ≥ 2, b: (m,)).

    The same dual simplex method as :func:`epigraph_simplex`, specialised to the lines
    ``±(Aη + b)_i ≤ θ`` and written for one problem with as few numpy calls per pivot as
    possible, because a control loop allocates one problem at a time and numpy's per-call
    overhead then dominates. With ``z = E_B⁻¹ k_B`` (so ``η = −z_{1:p}``, level
    ``h = z_{p+1}``) the reduced costs of all ``2m`` lines are ``k − E z``. The starting
    reference comes from a column-pivoted QR of ``(diag(score) A)ᵀ`` (LAPACK), or from the
    warm basis when one is given and dual feasible.
    """
    from scipy.linalg import qr

    m, p = A.shape
    q = p + 1
    L = 2 * m
    E_all = np.empty((L, q))
    E_all[:m, :p] = A
    E_all[m:, :p] = -A
    E_all[:, p] = 1.0
    k = np.concatenate([b, -b])
    B = None
    Einv = None
    if warm is not None and warm.shape == (q,) and warm.min() >= 0 and warm.max() < L:
        try:
            Einv = np.linalg.inv(E_all[warm])
            if np.isfinite(Einv).all() and Einv[p].min() >= -1e-12 and np.abs(Einv).max() < 1e12:
                B = warm.astype(np.intp)
        except np.linalg.LinAlgError:
            pass
    if B is None:
        # least-squares residuals rank the tendons (large ones tend to be active)
        AtA = A.T @ A
        resid = np.abs(b - A @ np.linalg.solve(AtA, A.T @ b))
        score = resid * (1.0 / (resid.max() + 1e-300)) + 1e-3
        piv = qr((A * score[:, None]).T, mode="r", pivoting=True, check_finite=False)[1]
        rows = piv[:q]
        coef = np.linalg.solve(A[rows[:p]].T, A[rows[p]])
        B = np.where(np.append(coef, -1.0) >= 0, rows, rows + m).astype(np.intp)
        Einv = np.linalg.inv(E_all[B])
    bland_after = 5 * (L + p)
    max_iter = 50 * (L + p)
    status = NOT_CONVERGED
    fresh = True  # Einv is a fresh inverse (no product-form update since)
    npiv = 0
    for it in range(max_iter + 1):
        z = Einv @ k[B]
        red = k - E_all @ z  # L_j(η) − h for every line
        if it < bland_after:
            j = int(red.argmax())
        else:  # Bland: the first violated line
            j = int((red > OPT_RTOL * (1.0 + abs(z[p]))).argmax())
        if red[j] <= OPT_RTOL * (1.0 + abs(z[p])):
            if fresh:
                status = OPTIMAL
                break
            Einv = np.linalg.inv(E_all[B])  # confirm with a fresh inverse
            fresh = True
            continue
        if it == max_iter:
            break
        d = E_all[j] @ Einv
        pos = d > PIV_RTOL * d.max()
        ratio = np.divide(Einv[p], d, out=np.full(q, np.inf), where=pos)
        if it < bland_after:
            leave = int(ratio.argmin())
        else:
            tied = ratio <= ratio.min() * (1.0 + 1e-12) + 1e-300
            leave = int(np.where(tied, B, L + 1).argmin())
        dl = d[leave]
        if not dl > 0:  # no positive pivot: impossible for a Chebyshev problem (round-off)
            break
        d[leave] -= 1.0
        Einv -= Einv[:, leave, None] * (d / dl)
        B[leave] = j
        npiv += 1
        fresh = False
        if npiv % REFACTOR == 0:
            Einv = np.linalg.inv(E_all[B])
            fresh = True
    # certificate from a fresh inverse: η, value max|Aη + b|, multipliers λ, bound λᵀk_B
    if not fresh:
        Einv = np.linalg.inv(E_all[B])
    kB = k[B]
    z = Einv @ kB
    eta = -z[:p]
    value = float(np.abs(A @ eta + b).max())
    lam = Einv[p]
    bound = float(lam @ kB)
    if status == OPTIMAL and not (value - bound <= CERT_RTOL * (1.0 + value) and lam.min() >= -CERT_RTOL):
        status = NOT_CONVERGED
    sol = EpigraphSolution(
        eta=eta[None], value=np.array([value]), bound=np.array([bound]), basis=B[None], weights=lam[None],
        violation=np.zeros(1), status=np.array([status], dtype=np.intp), iterations=np.array([npiv], dtype=np.intp),
    )
    if status != OPTIMAL:
        S, kk, w = _chebyshev_lines(A[None], b[None])
        sol = _highs_fallback(sol, np.concatenate([S, np.ones((1, L, 1))], axis=2), kk, w)
    return sol
