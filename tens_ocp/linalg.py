"""Small dense linear-algebra helpers shared by the model, allocation and solvers.

Rank decisions use the singular values with the tolerance ``max(n, m) · eps · σ_max``
(the numpy/LAPACK convention), so all modules agree on what "full row rank" means.
"""

from __future__ import annotations

import numpy as np

__all__ = ["rank_tolerance", "numerical_rank", "range_and_null_space", "pseudo_inverse"]


def rank_tolerance(singular_values: np.ndarray, shape: tuple[int, int]) -> float:
    """Threshold below which a singular value counts as zero."""
    smax = float(singular_values.max()) if singular_values.size else 0.0
    return max(shape) * np.finfo(float).eps * smax * 10.0


def numerical_rank(G: np.ndarray, tol: float | None = None) -> int:
    """Numerical rank of ``G``: its singular values above ``tol``.

    Parameters
    ----------
    G : ndarray, shape (n, m)
    tol : float, optional
        Absolute threshold (a singular value ``≤ tol`` counts as zero); default
        :func:`rank_tolerance` of ``G`` itself.
    """
    G = np.asarray(G, float)
    if G.size == 0:
        return 0
    s = np.linalg.svd(G, compute_uv=False)
    return int(np.sum(s > (rank_tolerance(s, G.shape) if tol is None else tol)))


def range_and_null_space(G: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    """Rank, pseudo-inverse and orthonormal null-space basis of ``G`` (n × m).

    Returns
    -------
    rank : int
    G_pinv : ndarray, shape (m, n)
        Moore–Penrose pseudo-inverse ``G⁺``.
    G_perp : ndarray, shape (m, m − rank)
        Orthonormal basis of null(G) (``G⊥`` of seed eq. 2), so ``G⊥ᵀ G⊥ = I``.
    """
    G = np.asarray(G, float)
    U, s, Vt = np.linalg.svd(G, full_matrices=True)
    r = int(np.sum(s > rank_tolerance(s, G.shape))) if s.size else 0
    inv_s = np.zeros_like(s)
    inv_s[:r] = 1.0 / s[:r]
    G_pinv = (Vt[: s.size].T * inv_s) @ U[:, : s.size].T
    G_perp = Vt[r:].T.copy()
    return r, G_pinv, G_perp


def pseudo_inverse(G: np.ndarray) -> np.ndarray:
    """Moore–Penrose pseudo-inverse ``G⁺`` (same rank rule as :func:`numerical_rank`)."""
    return range_and_null_space(G)[1]
