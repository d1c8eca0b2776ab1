"""Least-squares minimizers of seed §4: η₂* (closed form) and η₂† (a QP).

With an orthonormal null-space basis (``G⊥ᵀG⊥ = I``, ``G⊥ᵀG⁺ = 0``; ERRATA §2–4)

.. math::  \\|t(η) - t_d\\|_2^2 = \\|G^+τ - t_d\\|_2^2 - \\|G^{⊥T} t_d\\|_2^2
           + \\|η - G^{⊥T} t_d\\|_2^2, \\qquad \\|t(η)\\|_2^2 = \\|G^+τ\\|_2^2 + \\|η\\|_2^2,

so ``η₂* = G⊥ᵀ t_d`` and ``η₂† = argmin ηᵀη s.t. G⊥η + G⁺τ ≥ t_min``.

η₂† is a *least-distance program* (distance of the origin to the polyhedron
``{η : G⊥η ≥ t_min − G⁺τ}``). It is solved exactly through the non-negative least
squares problem of Lawson and Hanson (Solving Least Squares Problems, ch. 23): with
``E = [G⊥, h]ᵀ`` (``h = t_min − G⁺τ``) and ``f = (0, …, 0, 1)``, let ``u ≥ 0`` minimize
``‖E u − f‖₂`` and ``r = E u − f``; the QP is infeasible iff ``r = 0``, otherwise
``η = −r_{1:ρ} / r_{ρ+1}`` and ``μ = u / (−r_{ρ+1}) ≥ 0`` are its KKT multipliers
(``η = G⊥ᵀμ``). The KKT conditions are checked afterwards.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

__all__ = ["least_squares_eta", "MinNormSolution", "min_norm_tension_batch"]

logger = logging.getLogger(__name__)

# Acceptance of the η₂† certificate: feasibility violation (relative to the size of the
# terms of G⊥η − h) and complementarity μᵀ(G⊥η − h) (relative to the objective 1 + ‖η‖²)
# of the NNLS solution. NNLS solves small least-squares
# subproblems by QR, so both are at round-off level (~1e-15); 1e-9 leaves room for
# ill-conditioned G⊥ rows while still meaning "exact".
KKT_RTOL = 1e-9


def least_squares_eta(G_perp: np.ndarray, t_d: np.ndarray) -> np.ndarray:
    """η₂* = G⊥ᵀ t_d (seed §4), for one matrix or a stack.

    Parameters
    ----------
    G_perp : ndarray, shape (..., m, ρ)
        Orthonormal null-space bases.
    t_d : ndarray, shape (..., m) or (m,)
        The 50 %-yield tensions ``t_d = D⁻¹ e = f_y / 2``.

    Returns
    -------
    ndarray, shape (..., ρ)
    """
    return np.einsum("...mp,...m->...p", G_perp, t_d)


@dataclass(frozen=True)
class MinNormSolution:
    """Solutions of ``min ‖η‖₂ s.t. G⊥η + G⁺τ ≥ t_min`` for a batch.

    Attributes
    ----------
    eta : ndarray, shape (N, ρ)
        Minimizers (zero for infeasible items).
    multipliers : ndarray, shape (N, m)
        KKT multipliers ``μ ≥ 0`` with ``η = G⊥ᵀμ``.
    feasible : ndarray of bool, shape (N,)
    gap : ndarray, shape (N,)
        Duality gap ``μᵀ(G⊥η − h) = ‖η‖² − μᵀh``, N² (complementarity).
    kkt_residual : ndarray, shape (N,)
        ``max(relative violation, gap / (1 + ‖η‖²))``, evaluated on the problem scaled to
        ``max |h| = 1`` (the least-distance program is homogeneous: η and μ scale with
        ``max |h|``, the gap with its square), so that it does not depend on the force
        unit.
    """

    eta: np.ndarray
    multipliers: np.ndarray
    feasible: np.ndarray
    gap: np.ndarray
    kkt_residual: np.ndarray


def _kkt(Gp: np.ndarray, h: np.ndarray, e: np.ndarray, mu: np.ndarray, scale: float) -> tuple[float, float]:
    """``(gap, residual)`` of a candidate KKT point of min ‖η‖² s.t. G⊥η ≥ h.

    Feasibility (and μ ≥ 0) relative to the size of the terms of G⊥η − h; the duality gap
    ``μᵀ(G⊥η − h) = ‖η‖² − μᵀh`` relative to the objective ‖η‖².
    """
    slack = Gp @ e - h
    viol = max(0.0, float(-slack.min()), float(-mu.min()) * (1.0 + float(np.abs(e).max()))) \
        / (scale + float(np.abs(slack + h).max()))
    gap = abs(float(mu @ slack))
    return gap, max(viol, gap / (1.0 + float(e @ e)))


def _polished(Gp: np.ndarray, h: np.ndarray, mu: np.ndarray, scale: float, resid: float):
    """The KKT point of min ‖η‖² s.t. G⊥η ≥ h on the active set of an NNLS answer.

    With A the constraints whose multiplier is positive, η = A⁺h_A (the least-norm point
    of A η = h_A) and μ_A from ``A ᵀμ_A = η``. Measured on random networks needing tensions
    ~100× f_y: the NNLS dual left gaps of 2e-9 relative; the polished point meets 1e-9.
    Returns ``(η, μ, gap, residual)``, or None if the polish is no better than ``resid``.
    """
    act = mu > 0.0
    if not np.any(act):
        return None
    A = Gp[act]
    e = np.linalg.lstsq(A, h[act], rcond=None)[0]
    mu_new = np.zeros_like(mu)
    mu_new[act] = np.linalg.lstsq(A.T, e, rcond=None)[0]
    gap, res = _kkt(Gp, h, e, mu_new, scale)
    return (e, mu_new, gap, res) if res < resid else None


def min_norm_tension_batch(G_perp: np.ndarray, t_part: np.ndarray, t_min: np.ndarray) -> MinNormSolution:
    """η₂† for a batch, one NNLS per item.

    Parameters
    ----------
    G_perp : ndarray, shape (N, m, ρ)
    t_part : ndarray, shape (N, m)
        Particular solution ``G⁺τ``.
    t_min : ndarray, shape (N, m)

    Returns
    -------
    MinNormSolution
    """
    from ..errors import SolverError

    N, m, p = G_perp.shape
    h = t_min - t_part
    eta = np.zeros((N, p))
    mult = np.zeros((N, m))
    feasible = np.zeros(N, dtype=bool)
    resid = np.zeros(N)
    gap = np.zeros(N)
    f = np.zeros(p + 1)
    f[p] = 1.0
    for i in range(N):
        if p == 0:
            viol = float(h[i].max())
            feasible[i] = viol <= KKT_RTOL * (1.0 + float(np.abs(h[i]).max()))
            continue
        # The least-distance program is homogeneous: η(c h) = c η(h). It is solved for
        # h / c with c = max |h|, so that the NNLS residual test below, where
        # −r_{ρ+1} = 1 / (1 + ‖η‖²), does not depend on the units of the tensions (unscaled,
        # tensions of ~1e6 N made −r_{ρ+1} ≈ 1e-12 and read as a failed solve).
        c = float(np.abs(h[i]).max()) or 1.0
        hs = h[i] / c
        scale = 1.0 + float(np.abs(hs).max())
        E = np.vstack([G_perp[i].T, hs[None, :]])
        u, rnorm = nnls(E, f, maxiter=50 * (m + p))
        r = E @ u - f
        if rnorm <= 1e-12 or -r[p] <= 1e-12:
            # r = 0: u ≥ 0 with G⊥ᵀu = 0 and hᵀu = 1 is a Farkas certificate of infeasibility
            farkas = np.abs(G_perp[i].T @ u).max() <= KKT_RTOL * (1 + u.max()) and hs @ u > 0.5
            if farkas:
                continue
            if not -r[p] > 0.0:
                raise SolverError(f"NNLS returned neither a solution nor a certificate (problem {i})")
            # no certificate: a feasible problem whose minimizer is ≳ 1e6 × max |h| (a nearly
            # rank-deficient G); its KKT point is computed, polished and checked below
        e = -r[:p] / r[p]
        mu = u / (-r[p])  # ≥ 0 (NNLS)
        g_i, resid[i] = _kkt(G_perp[i], hs, e, mu, scale)
        if resid[i] > KKT_RTOL:  # NNLS round-off on large tensions: polish on its active set
            better = _polished(G_perp[i], hs, mu, scale, resid[i])
            if better is not None:
                e, mu, g_i, resid[i] = better
        if resid[i] > KKT_RTOL:
            raise SolverError(f"η₂† KKT check failed (residual {resid[i]:.2e}) for problem {i}")
        eta[i] = c * e
        mult[i] = c * mu
        gap[i] = c * c * g_i
        feasible[i] = True
    return MinNormSolution(eta=eta, multipliers=mult, feasible=feasible, gap=gap, kkt_residual=resid)
