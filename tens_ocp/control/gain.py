"""The robust gain condition (5) of seed §6, evaluated from the model errors.

For the plant ``M q̈ + V q̇ + g + d_w = G t̂`` driven by ``t̂ = Ĝ⁺τ̂ + Ĝ⊥η + u_r`` the
closed loop is ``M q̈ + V q̇ + g + d_t = τ + G u_r`` with the total disturbance (ERRATA §6)

.. math::  d_t = d_w + G\\tilde G^+ τ + G\\tilde G^⊥ η + G\\hat G^+ \\tilde τ
               = d_w + τ − G(\\hat G^+ \\hat τ + \\hat G^⊥ η),

where τ is the nominal law evaluated with the true model and τ̃ = τ − τ̂. The second form
needs no common basis of ``G⊥`` and ``Ĝ⊥`` (the null-space error ``G̃⊥`` depends on the
basis, ``G Ĝ⊥ η`` does not). With ``E = G G̃⁺ = I − G Ĝ⁺`` (G full row rank) and
``ḡ = ‖E‖∞`` (the induced ∞-norm, max absolute row sum, which is what the bound
``|rᵀ E sgn r| ≤ ḡ ‖r‖₁`` needs), ``V₁ = ½ rᵀ M r`` obeys

.. math::  \\dot V_1 ≤ −rᵀ K_r r − ‖r‖_1 \\big(|k_d|(1 − ḡ) − ‖d_t‖_∞\\big),

so ``V̇₁ ≤ −rᵀ K_r r`` whenever ``|k_d| ≥ ‖d_t‖∞ / (1 − ḡ)`` (seed eq. 5), which requires
``ḡ < 1``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..linalg import pseudo_inverse

__all__ = ["GainCheck", "gain_requirement"]


def gain_requirement(G: np.ndarray, G_est_pinv: np.ndarray, tau_ideal: np.ndarray,
                     t_nominal: np.ndarray, d_w: np.ndarray) -> tuple[float, float, float]:
    """Right-hand side of the gain condition (5) at one state.

    Parameters
    ----------
    G : ndarray, shape (n, m)
        The plant's coupling matrix at q.
    G_est_pinv : ndarray, shape (m, n)
        The controller's ``Ĝ⁺`` at q.
    tau_ideal : ndarray, shape (n,)
        The nominal law evaluated with the true model.
    t_nominal : ndarray, shape (m,)
        The commanded tensions without the robust part, ``Ĝ⁺τ̂ + Ĝ⊥η``.
    d_w : ndarray, shape (n,)
        The external disturbance (or its bound per coordinate).

    Returns
    -------
    required, g_bar, d_t_inf : float
        ``‖d_t‖∞ / (1 − ḡ)`` (``inf`` when ``ḡ ≥ 1``), ``ḡ = ‖G G̃⁺‖∞`` and ``‖d_t‖∞``.
    """
    E = G @ (pseudo_inverse(G) - G_est_pinv)  # G G̃⁺ (= I − G Ĝ⁺ when G has full row rank)
    g_bar = float(np.abs(E).sum(axis=1).max())
    d_t = d_w + tau_ideal - G @ t_nominal
    d_inf = float(np.abs(d_t).max())
    required = d_inf / (1.0 - g_bar) if g_bar < 1.0 else float("inf")
    return required, g_bar, d_inf


@dataclass(frozen=True)
class GainCheck:
    """The gain condition (5), designed and checked.

    Attributes
    ----------
    k_d : float
        The robust gain used (≤ 0).
    design_required : float
        ``max ‖d_t‖∞/(1 − ḡ)`` along the reference (zero tracking error, disturbance at
        its bound), the value ``|k_d|`` was designed from; ``nan`` when ``k_d`` was given.
    run_required_max : float
        The largest requirement met along the closed-loop run (recorded samples).
    g_bar_max : float
        Largest ``ḡ = ‖G G̃⁺‖∞`` along the run.
    holds_fraction : float
        Fraction of recorded samples where ``|k_d| ≥ ‖d_t‖∞/(1 − ḡ)``.
    """

    k_d: float
    design_required: float
    run_required_max: float
    g_bar_max: float
    holds_fraction: float

    @property
    def holds(self) -> bool:
        """True when (5) held at every recorded sample."""
        return self.holds_fraction >= 1.0

    def summary(self) -> dict[str, float | bool]:
        return {"k_d": self.k_d, "design_required": self.design_required,
                "run_required_max": self.run_required_max, "g_bar_max": self.g_bar_max,
                "holds_fraction": self.holds_fraction, "holds": self.holds}
