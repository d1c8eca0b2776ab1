"""Range and null space of a whole stack of coupling matrices at once (seed §3, eq. 2).

For one matrix use :func:`tens_ocp.linalg.range_and_null_space`; this module applies the
same decomposition and the same rank rule (:func:`tens_ocp.linalg.rank_tolerance`) to a
stack ``G_stack`` of shape ``(N, n, m)`` with one batched SVD call, which is what the path
grids and saturation maps need.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..linalg import rank_tolerance

__all__ = ["NullSpaceStack", "batch_range_and_null_space", "clean_null_space"]


@dataclass(frozen=True)
class NullSpaceStack:
    """``G⁺`` and an orthonormal ``G⊥`` for each matrix of a stack.

    Attributes
    ----------
    rank : ndarray of int, shape (N,)
        Numerical rank ``r_k`` of ``G_k``.
    G_pinv : ndarray, shape (N, m, n)
        Moore–Penrose pseudo-inverses ``G_k⁺``.
    G_perp : ndarray, shape (N, m, ρ_max)
        ``G_perp[k, :, :ρ_k]`` is an orthonormal basis of null(G_k), ``ρ_k = m − r_k``;
        the remaining columns (present when the ranks differ) are zero, so
        ``G⁺τ + G⊥η`` keeps its meaning with the padding.
    singular_values : ndarray, shape (N, min(n, m))
        Singular values of each ``G_k``, in decreasing order.
    """

    rank: np.ndarray
    G_pinv: np.ndarray
    G_perp: np.ndarray
    singular_values: np.ndarray

    @property
    def nullity(self) -> np.ndarray:
        """``ρ_k = m − rank G_k`` (seed §3), shape (N,)."""
        return self.G_pinv.shape[1] - self.rank


def batch_range_and_null_space(G_stack: np.ndarray) -> NullSpaceStack:
    """Batched :func:`tens_ocp.linalg.range_and_null_space`.

    With the SVD ``G_k = U_k Σ_k V_kᵀ`` and ``r_k`` singular values above the rank
    tolerance of :func:`tens_ocp.linalg.rank_tolerance`,

    .. math::  G_k^+ = V_{k,1:r} Σ_{k,1:r}^{-1} U_{k,1:r}^T, \\qquad
               G_k^\\perp = V_{k,\\,r+1:m}

    The tolerance is ``rank_tolerance`` evaluated once for a unit largest singular value
    and scaled by each ``σ_max(G_k)`` (it is linear in ``σ_max``), so the rank rule is the
    package's single one.

    Parameters
    ----------
    G_stack : ndarray, shape (N, n, m)

    Returns
    -------
    NullSpaceStack
    """
    G_stack = np.asarray(G_stack, dtype=float)
    N, n, m = G_stack.shape
    U, s, Vt = np.linalg.svd(G_stack, full_matrices=True)
    unit_tol = rank_tolerance(np.ones(1), (n, m))
    smax = s[:, 0] if s.shape[1] else np.zeros(N)
    rank = np.sum(s > (unit_tol * smax)[:, None], axis=1).astype(int)
    k = s.shape[1]
    inv_s = np.zeros_like(s)
    keep = np.arange(k)[None, :] < rank[:, None]
    np.divide(1.0, s, out=inv_s, where=keep)
    # G⁺ = V diag(1/σ) Uᵀ, with the first k right singular vectors
    G_pinv = np.einsum("nkm,nk,njk->nmj", Vt[:, :k, :], inv_s, U[:, :, :k], optimize=False)
    rho = m - rank
    rho_max = int(rho.max()) if N else 0
    G_perp = np.zeros((N, m, rho_max))
    for r in np.unique(rank):
        idx = np.flatnonzero(rank == r)
        G_perp[idx, :, : m - r] = np.swapaxes(Vt[idx, r:, :], 1, 2)
    return NullSpaceStack(rank=rank, G_pinv=G_pinv, G_perp=G_perp, singular_values=s)


def clean_null_space(G: np.ndarray, G_pinv: np.ndarray, G_perp: np.ndarray) -> np.ndarray:
    r"""Set the entries of ``G⊥`` that are round-off to exactly zero.

    A tendon that no self-stress can change (its tension is fixed by τ) has a zero row in
    ``G⊥``, but the SVD returns entries of order ``eps · cond(G)`` there. Left in place,
    they let an LP "satisfy" a bound on that tendon with ``|η| ~ 1/eps``. Entries below
    the accuracy of the computed basis,

    .. math::  |G^⊥_{ij}| \le τ_0\, \|G\|_F \|G^+\|_F \quad (\ge τ_0 \operatorname{cond}_2 G),

    with ``τ₀ = rank_tolerance`` for a unit largest singular value, are zeroed; the basis
    stays orthonormal to that accuracy.

    Parameters
    ----------
    G : ndarray, shape (..., n, m)
    G_pinv : ndarray, shape (..., m, n)
    G_perp : ndarray, shape (..., m, ρ)

    Returns
    -------
    ndarray, shape (..., m, ρ)
        A cleaned copy (or ``G_perp`` itself when nothing is below the threshold).
    """
    n, m = G.shape[-2:]
    unit_tol = rank_tolerance(np.ones(1), (n, m))
    tol = unit_tol * np.linalg.norm(G, axis=(-2, -1)) * np.linalg.norm(G_pinv, axis=(-2, -1))
    small = np.abs(G_perp) <= np.asarray(tol)[..., None, None]
    if not small.any():
        return G_perp
    return np.where(small, 0.0, G_perp)
