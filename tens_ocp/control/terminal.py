"""Terminal-configuration controller: minimum control energy under an output covariance bound (seed §7).

Problem
-------
For the linear plant (seed §7, e.g. the linearized model of eq. 7)

.. math::  \\dot x = A x + B_u u + B_w w, \\qquad z = C_z x, \\qquad y = C_y x + v,

with ``w`` and ``v`` zero-mean white noises of intensities ``W ≻ 0`` and ``V ≻ 0``, find a
full-order dynamic output-feedback controller

.. math::  \\dot x_c = A_c x_c + B_c y, \\qquad u = C_c x_c

that minimizes ``lim E(uᵀu)`` subject to ``lim E(zzᵀ) ⪯ Ω``.

LMI (seed §7, ERRATA §7)
------------------------
.. math::
    \\min_{U, K, X, Y} \\operatorname{tr} U \\quad\\text{s.t.}\\quad
    C_z X C_z^T ⪯ Ω,\\qquad
    \\begin{bmatrix} U & K & 0\\\\ K^T & X & I\\\\ 0 & I & Y\\end{bmatrix} ⪰ 0,

    \\begin{bmatrix} AX + XA^T + B_uK + K^TB_u^T & B_w\\\\ B_w^T & -W^{-1}\\end{bmatrix} ≺ 0,\\qquad
    \\begin{bmatrix} YA + A^TY - C_y^TV^{-1}C_y & YB_w\\\\ B_w^TY & -W^{-1}\\end{bmatrix} ≺ 0.

``X`` bounds the plant-state covariance, ``Q := Y⁻¹`` bounds the covariance of the
estimation error ``e = x − x_c`` and ``X̂ := X − Y⁻¹`` the covariance of ``x_c``;
``K = C_c X̂``, so the first block LMI is ``U ⪰ K X̂⁻¹ Kᵀ = C_c X̂ C_cᵀ`` (Schur).

Controller recovery (ERRATA §7; the printed one is wrong)
---------------------------------------------------------
.. math::
    Φ = YA + A^TY + YB_wWB_w^TY - C_y^TV^{-1}C_y,\\quad
    B_c = Y^{-1}C_y^TV^{-1},\\quad C_c = K(X - Y^{-1})^{-1},

    A_c = A + B_uC_c - B_cC_y - Y^{-1}Φ(I - XY)^{-1}.

Why it works (derivation, checked numerically by every :func:`design` call). Write
``Δ := Y⁻¹Φ(I − XY)⁻¹ = −Q Φ Q X̂⁻¹`` (since ``(I − XY)⁻¹ = −Q X̂⁻¹``) and use the
coordinates ``(e, x_c)`` with ``e = x − x_c``. With ``L := B_c = Q C_yᵀ V⁻¹``,

.. math::
    \\dot e = (A - LC_y)e + Δ x_c + B_w w - L v, \\qquad
    \\dot x_c = LC_y e + (A + B_uC_c - Δ) x_c + L v.

Take the candidate covariance ``P̃ = diag(Q, X̂)`` of ``(e, x_c)`` (that is
``P = [[X, X̂], [X̂, X̂]]`` for ``(x, x_c)``) and form the Lyapunov residual
``R̃ = Ã P̃ + P̃ Ãᵀ + B̃ diag(W, V) B̃ᵀ``. Because ``Q C_yᵀ Lᵀ = L V Lᵀ``,

* ``R̃₁₁ = N₁ := Q Φ Q`` (the filter Riccati inequality; ``N₁ ≺ 0`` by the fourth LMI),
* ``R̃₁₂ = Δ X̂ + Q C_yᵀLᵀ − LVLᵀ = Δ X̂ = −N₁``,
* ``R̃₂₂ = N₂ − ΔX̂ − X̂Δᵀ = N₂ + 2N₁`` with ``N₁ + N₂ = Ψ := AX + XAᵀ + B_uK + KᵀB_uᵀ +
  B_wWB_wᵀ ≺ 0`` (third LMI).

Back in ``(x, x_c)`` coordinates the residual is ``R = [I; I] Ψ [I, I] + diag(0, N₁) ≺ 0``
(strictly: ``vᵀRv = (v₁ + v₂)ᵀΨ(v₁ + v₂) + v₂ᵀN₁v₂ = 0`` only for ``v = 0``). Hence
``A_cl P + P A_clᵀ ≺ 0`` with ``P ≻ 0``: the loop is stable, and the true covariance
``P_true`` solves the Lyapunov equation with ``R = 0``, so ``P − P_true`` solves it with
``−R ⪰ 0``: ``P_true ⪯ P``. Therefore ``E(zzᵀ) = C_z P_true,11 C_zᵀ ⪯ C_z X C_zᵀ ⪯ Ω`` and
``E(uᵀu) = tr(C_c P_true,22 C_cᵀ) ≤ tr(C_c X̂ C_cᵀ) ≤ tr U``. At the optimum the energy
inequalities are tight, so ``E(uᵀu) = tr U`` to solver tolerance; :func:`design` checks
this, and the bound and the stability, from a Lyapunov solve of the recovered loop.

Methods
-------
``design(method="lmi")`` solves the LMI above. ``design(method="separated")`` fixes ``Y`` at
its supremum ``Q₀⁻¹`` (``Q₀`` the stabilizing solution of the filter Riccati equation,
the smallest ``Q`` allowed by the fourth LMI): the optimum is the same, ``Φ = 0`` and the
recovery reduces to a Kalman filter with ``C_c = K X̂⁻¹`` (separation principle); the SDP
has about half the size and avoids the degenerate boundary ``Y → Q₀⁻¹``.
:func:`lqg_design` computes the same optimum for a scalar ``z`` without an SDP (Lagrangian
dual, LQG with a tuned output weight) and certifies it with a lower bound.

Numerics
--------
Before the SDP, the data are normalized exactly: ``x = T x̄`` (an optional state
transformation, e.g. modal coordinates), ``B_w → B_w L_W`` (``W = L_W L_Wᵀ``),
``C_y → L_V⁻¹ C_y``, ``C_z → L_Ω⁻¹ C_z``, so that ``W = V = Ω = I``; then the states are
whitened by a guess of the optimal ``X`` (the state covariance of an LQG design that
meets the bound, ``balance="lqg"``) or by ``Q₀`` (``balance="filter"``), and the inputs are
scaled so that the optimal ``tr U`` is O(1) (a second solve when the first optimum is
far from the guess). The third and fourth LMIs are divided by ``ω = ‖Ā‖₂`` (a positive
factor, same feasible set). Strict inequalities are written ``⪯ −εI`` / ``⪰ εI`` in these
units (ERRATA: ``ε`` biases the optimum by about ``ε`` times the multiplier, so keep it
small); the bound on Ω is non-strict. ``λ_max(Ω^-½ C_z Q₀ C_zᵀ Ω^-½) ≥ 1`` certifies
infeasibility before any SDP (every feasible ``X`` exceeds ``Y⁻¹ ≻ Q₀``). The controller is
mapped back to the original coordinates, with its state an estimate of ``x``.
"""

from __future__ import annotations

import enum
import logging
import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Any, Literal, Sequence

import numpy as np
import scipy.linalg as sla

from ..errors import InfeasibleError, ModelError, SolverError
from ..linalg import range_and_null_space

__all__ = [
    "Plant",
    "DesignStatus",
    "Verification",
    "SolverStats",
    "TerminalDesign",
    "ClosedLoop",
    "design",
    "lqg_design",
    "closed_loop",
    "static_tensions",
    "ModelPlant",
    "plant_from_model",
    "modal_state_transform",
]

logger = logging.getLogger(__name__)

SolverName = Literal["clarabel", "scs"]
_SOLVERS = ("clarabel", "scs")

# Relative symmetry tolerance for W, V, Ω: matrices typed or computed in floating point are
# symmetric to a few ulps of their norm; 1e-10 leaves room for such rounding only.
_SYMMETRY_RTOL = 1e-10


# ----------------------------------------------------------------------------------------
# plant
# ----------------------------------------------------------------------------------------
def _as_matrix(name: str, value: Any) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real matrix, got {type(value).__name__}") from None
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D matrix, got an array of shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} has non-finite entries (nan or inf)")
    return arr


def _check_spd(name: str, M: np.ndarray) -> np.ndarray:
    """Check that ``M`` is square, symmetric (to rounding) and positive definite."""
    if M.shape[0] != M.shape[1]:
        raise ValueError(f"{name} must be square, got shape {M.shape}")
    scale = max(float(np.max(np.abs(M))), np.finfo(float).tiny)
    if np.max(np.abs(M - M.T)) > _SYMMETRY_RTOL * scale:
        raise ValueError(f"{name} must be symmetric (max |{name} - {name}ᵀ| = {np.max(np.abs(M - M.T)):.3g})")
    M = 0.5 * (M + M.T)
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        lam = float(np.linalg.eigvalsh(M).min())
        raise ValueError(
            f"{name} must be positive definite (smallest eigenvalue {lam:.3g}); noise intensities "
            "and the covariance bound need W ≻ 0, V ≻ 0, Ω ≻ 0"
        ) from None
    return M


@dataclass(frozen=True)
class Plant:
    """A linear plant with process and sensor noise (seed §7).

    ``ẋ = A x + B_u u + B_w w``, ``z = C_z x``, ``y = C_y x + v``; ``w`` and ``v`` are white
    noises with intensities ``W`` and ``V``.

    Attributes
    ----------
    A : ndarray, shape (nx, nx)
    Bu : ndarray, shape (nx, nu)
    Bw : ndarray, shape (nx, nw)
    Cy : ndarray, shape (ny, nx)
    Cz : ndarray, shape (nz, nx)
    W : ndarray, shape (nw, nw)
        Intensity of ``w``, symmetric positive definite.
    V : ndarray, shape (ny, ny)
        Intensity of ``v``, symmetric positive definite.

    Raises
    ------
    ValueError
        If a matrix is not 2-D or not finite, the shapes disagree, or ``W``/``V`` are not
        symmetric positive definite. The message names the matrix.
    """

    A: np.ndarray
    Bu: np.ndarray
    Bw: np.ndarray
    Cy: np.ndarray
    Cz: np.ndarray
    W: np.ndarray
    V: np.ndarray

    def __post_init__(self) -> None:
        mats = {name: _as_matrix(name, getattr(self, name)) for name in ("A", "Bu", "Bw", "Cy", "Cz", "W", "V")}
        A = mats["A"]
        if A.shape[0] != A.shape[1] or A.shape[0] == 0:
            raise ValueError(f"A must be square and non-empty, got shape {A.shape}")
        nx = A.shape[0]
        for name in ("Bu", "Bw"):
            if mats[name].shape[0] != nx or mats[name].shape[1] == 0:
                raise ValueError(f"{name} must have {nx} rows (A is {nx}×{nx}) and ≥ 1 column, got shape {mats[name].shape}")
        for name in ("Cy", "Cz"):
            if mats[name].shape[1] != nx or mats[name].shape[0] == 0:
                raise ValueError(f"{name} must have {nx} columns (A is {nx}×{nx}) and ≥ 1 row, got shape {mats[name].shape}")
        nw, ny = mats["Bw"].shape[1], mats["Cy"].shape[0]
        if mats["W"].shape != (nw, nw):
            raise ValueError(f"W must be {nw}×{nw} (Bw has {nw} columns), got shape {mats['W'].shape}")
        if mats["V"].shape != (ny, ny):
            raise ValueError(f"V must be {ny}×{ny} (Cy has {ny} rows), got shape {mats['V'].shape}")
        mats["W"] = _check_spd("W", mats["W"])
        mats["V"] = _check_spd("V", mats["V"])
        for name, arr in mats.items():
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def nx(self) -> int:
        return self.A.shape[0]

    @property
    def nu(self) -> int:
        return self.Bu.shape[1]

    @property
    def nw(self) -> int:
        return self.Bw.shape[1]

    @property
    def ny(self) -> int:
        return self.Cy.shape[0]

    @property
    def nz(self) -> int:
        return self.Cz.shape[0]


# ----------------------------------------------------------------------------------------
# closed loop
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ClosedLoop:
    """Steady state of the plant in feedback with ``(A_c, B_c, C_c)``.

    Attributes
    ----------
    A, B : ndarray
        ``A_cl = [[A, B_u C_c], [B_c C_y, A_c]]``, ``B_cl = [[B_w, 0], [0, B_c]]``.
    max_real_eig : float
        Largest real part of the eigenvalues of ``A_cl``.
    covariance : ndarray, shape (2nx, 2nx)
        Solution ``P`` of ``A_cl P + P A_clᵀ + B_cl diag(W, V) B_clᵀ = 0`` (the steady-state
        covariance of ``[x; x_c]`` when the loop is stable).
    output_covariance : ndarray, shape (nz, nz)
        ``E(zzᵀ) = C_z P₁₁ C_zᵀ``.
    control_covariance : ndarray, shape (nu, nu)
        ``E(uuᵀ) = C_c P₂₂ C_cᵀ``.
    """

    A: np.ndarray
    B: np.ndarray
    max_real_eig: float
    covariance: np.ndarray
    output_covariance: np.ndarray
    control_covariance: np.ndarray

    @property
    def stable(self) -> bool:
        """All eigenvalues of ``A_cl`` left of ``−STABILITY_RTOL · max|λ|`` (an undamped
        mode computed at ~1e-16 is not stable: it has no steady-state covariance)."""
        return _stable(self.max_real_eig, self.A)

    @property
    def energy(self) -> float:
        """``E(uᵀu) = tr E(uuᵀ)``."""
        return float(np.trace(self.control_covariance))


#: Relative margin of the stability test: round-off in the eigenvalues of an (n x n) matrix
#: is ~n·ε·|λ|max, orders below this; a slower decay has a covariance beyond 1e9 of its scale.
STABILITY_RTOL = 1e-9


def _stable(max_real_eig: float, A: np.ndarray) -> bool:
    scale = float(np.max(np.abs(np.linalg.eigvals(A)), initial=0.0)) if A.size else 0.0
    return max_real_eig < -STABILITY_RTOL * max(scale, np.finfo(float).tiny)


def closed_loop(plant: Plant, Ac: np.ndarray, Bc: np.ndarray, Cc: np.ndarray) -> ClosedLoop:
    """Closed-loop matrices and steady-state covariances (Lyapunov equation).

    Parameters
    ----------
    plant : Plant
    Ac : ndarray, shape (nc, nc)
    Bc : ndarray, shape (nc, ny)
    Cc : ndarray, shape (nu, nc)

    Returns
    -------
    ClosedLoop
        For an unstable loop (no steady state) the covariances are NaN; check
        :attr:`ClosedLoop.stable`.
    """
    Ac, Bc, Cc = (np.asarray(M, float) for M in (Ac, Bc, Cc))
    nc = Ac.shape[0]
    if Ac.shape != (nc, nc) or Bc.shape != (nc, plant.ny) or Cc.shape != (plant.nu, nc):
        raise ValueError(
            f"controller shapes Ac {Ac.shape}, Bc {Bc.shape}, Cc {Cc.shape} do not fit the plant "
            f"(ny = {plant.ny}, nu = {plant.nu}); expected (nc, nc), (nc, {plant.ny}), ({plant.nu}, nc)"
        )
    nx = plant.nx
    Acl = np.block([[plant.A, plant.Bu @ Cc], [Bc @ plant.Cy, Ac]])
    Bcl = np.block([[plant.Bw, np.zeros((nx, plant.ny))], [np.zeros((nc, plant.nw)), Bc]])
    Wcl = sla.block_diag(plant.W, plant.V)
    max_re = float(np.max(np.linalg.eigvals(Acl).real))
    if _stable(max_re, Acl):
        P = sla.solve_continuous_lyapunov(Acl, -(Bcl @ Wcl @ Bcl.T))
        P = 0.5 * (P + P.T)
    else:  # no steady state
        P = np.full((nx + nc, nx + nc), np.nan)
    Ez = plant.Cz @ P[:nx, :nx] @ plant.Cz.T
    Eu = Cc @ P[nx:, nx:] @ Cc.T
    return ClosedLoop(
        A=Acl,
        B=Bcl,
        max_real_eig=max_re,
        covariance=P,
        output_covariance=0.5 * (Ez + Ez.T),
        control_covariance=0.5 * (Eu + Eu.T),
    )


# ----------------------------------------------------------------------------------------
# result
# ----------------------------------------------------------------------------------------
class DesignStatus(str, enum.Enum):
    """Outcome of :func:`design` (compares equal to its string value).

    ``optimal``
        The solver reports an optimum and the recovered controller passed verification.
    ``inaccurate``
        The solver reports a reduced-accuracy optimum; the controller passed verification.
    ``verification_failed``
        The solver reports an optimum but the recovered controller fails a check (unstable
        loop, bound violated, or energy different from ``tr U``): do not use it.
    ``infeasible``
        No controller meets the bound (or the solver certifies infeasibility inaccurately).
    """

    OPTIMAL = "optimal"
    INACCURATE = "inaccurate"
    VERIFICATION_FAILED = "verification_failed"
    INFEASIBLE = "infeasible"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class Verification:
    """What the Lyapunov solve of the recovered loop says.

    Attributes
    ----------
    max_real_eig : float
        Largest real part of the closed-loop eigenvalues (``< 0``: stable).
    bound_violation : float
        ``λ_max(L_Ω⁻¹ E(zzᵀ) L_Ω⁻ᵀ) − 1``: relative violation of ``E(zzᵀ) ⪯ Ω``
        (``≤ 0`` when the bound holds).
    energy_mismatch : float
        ``|E(uᵀu) − tr U| / max(tr U, E(uᵀu))``.
    rtol : float
        Tolerance used for the bound and the energy checks.
    atol : float
        Absolute energy tolerance: the energy check passes when
        ``|E(uᵀu) − tr U| ≤ rtol · max(tr U, E(uᵀu)) + atol``.
    passed : bool
    reasons : tuple of str
        Which checks failed (empty when passed).
    """

    max_real_eig: float
    bound_violation: float
    energy_mismatch: float
    rtol: float
    atol: float
    passed: bool
    reasons: tuple[str, ...] = ()


@dataclass(frozen=True)
class SolverStats:
    """Solver name, wall time, cvxpy status string and iteration count."""

    solver: str
    solve_time_s: float
    status: str
    iterations: int | None = None
    setup_time_s: float | None = None
    solves: int = 1


@dataclass(frozen=True)
class TerminalDesign:
    """Result of :func:`design`.

    Attributes
    ----------
    status : DesignStatus
    message : str
    Ac, Bc, Cc : ndarray or None
        Controller ``ẋ_c = A_c x_c + B_c y``, ``u = C_c x_c``; shapes (nx, nx), (nx, ny),
        (nu, nx); ``x_c`` is an estimate of ``x``. ``None`` when infeasible.
    energy : float
        Optimal ``E(uᵀu) = tr U`` predicted by the LMI (``inf`` when infeasible).
    energy_verified : float
        ``E(uᵀu)`` of the recovered loop from its Lyapunov equation (``nan`` if infeasible).
    state_covariance : ndarray or None, shape (nx, nx)
        Verified ``E(xxᵀ)``.
    output_covariance : ndarray or None, shape (nz, nz)
        Verified ``E(zzᵀ)``.
    control_covariance : ndarray or None, shape (nu, nu)
        Verified ``E(uuᵀ)``.
    closed_loop_covariance : ndarray or None, shape (2nx, 2nx)
        Verified covariance of ``[x; x_c]``.
    lmi : dict
        The LMI solution in original coordinates: ``X``, ``Y``, ``K``, ``U``.
    verification : Verification or None
    solver : SolverStats
    Omega : ndarray
    energy_lower_bound : float or None
        A certified lower bound on the optimal energy (the dual value of
        :func:`lqg_design`); ``None`` for the SDP methods.
    """

    status: DesignStatus
    message: str
    Ac: np.ndarray | None
    Bc: np.ndarray | None
    Cc: np.ndarray | None
    energy: float
    energy_verified: float
    state_covariance: np.ndarray | None
    output_covariance: np.ndarray | None
    control_covariance: np.ndarray | None
    closed_loop_covariance: np.ndarray | None
    lmi: dict[str, np.ndarray]
    verification: Verification | None
    solver: SolverStats
    Omega: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))
    energy_lower_bound: float | None = None

    @property
    def ok(self) -> bool:
        """True for a verified controller (``optimal`` or ``inaccurate``)."""
        return self.status in (DesignStatus.OPTIMAL, DesignStatus.INACCURATE)


# ----------------------------------------------------------------------------------------
# design
# ----------------------------------------------------------------------------------------
Method = Literal["lmi", "separated"]
_METHODS = ("lmi", "separated")
Balance = Literal["lqg", "filter", "none"]
_BALANCES = ("lqg", "filter", "none")

# Absolute energy tolerance of the verification, in solver units (energy / scale): ten
# times the solver's absolute gap tolerance (1e-8), so that an optimum of zero energy
# (loose bound, stable plant) is recognized as such.
_ENERGY_ATOL = 1e-7

# Floor added to the filter covariance before it is used to whiten the states (relative to
# its largest eigenvalue): keeps the balancing transformation invertible when a mode is
# (almost) not excited by the noise; it only affects conditioning, not the result.
_BALANCE_FLOOR = 1e-8


def _omega_matrix(Omega: Any, nz: int) -> np.ndarray:
    Om = _as_matrix("Omega", Omega)
    if Om.shape == (1, 1) and nz > 1:
        raise ValueError(f"Omega must be {nz}×{nz} (Cz has {nz} rows); a scalar is accepted only for nz = 1")
    if Om.shape != (nz, nz):
        raise ValueError(f"Omega must be {nz}×{nz} (Cz has {nz} rows), got shape {Om.shape}")
    return _check_spd("Omega", Om)


def _solver_call(solver: str, options: dict[str, Any] | None) -> tuple[str, dict[str, Any]]:
    import cvxpy as cp

    if solver == "clarabel":
        # Clarabel's default tolerances (gap and feasibility 1e-8) are the accuracy the
        # verification's rtol is built on. Its default static KKT regularization (1e-8)
        # biased the optimum of the beam plants of seed §9 by ~1e-5 relative (measured
        # against the LQG dual, :func:`lqg_design`); 1e-10 removes the bias (to ~1e-8).
        # `_run` falls back to 1e-12 and then to Clarabel's default on a numerical error.
        opts: dict[str, Any] = {"max_iter": 400, "static_regularization_constant": 1e-10}
        name = cp.CLARABEL
    else:
        # SCS is first order: ask for 1e-9 and many iterations; it may still only reach
        # "optimal_inaccurate" (ERRATA §7: SCS is unreliable here at tight tolerance).
        opts = {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 200_000}
        name = cp.SCS
    opts.update(options or {})
    return name, opts


@dataclass(frozen=True)
class _Normalized:
    """Plant data with ``x = T x̄`` and ``W = V = Ω = I`` (module docstring, Numerics)."""

    A: np.ndarray
    Bu: np.ndarray
    Bw: np.ndarray
    Cy: np.ndarray
    Cz: np.ndarray
    T: np.ndarray
    LV: np.ndarray

    def plant(self) -> Plant:
        return Plant(
            A=self.A, Bu=self.Bu, Bw=self.Bw, Cy=self.Cy, Cz=self.Cz,
            W=np.eye(self.Bw.shape[1]), V=np.eye(self.Cy.shape[0]),
        )


def _normalize(plant: Plant, Om: np.ndarray, T: np.ndarray) -> _Normalized:
    LW = np.linalg.cholesky(plant.W)
    LV = np.linalg.cholesky(plant.V)
    LO = np.linalg.cholesky(Om)
    return _Normalized(
        A=np.linalg.solve(T, plant.A @ T),
        Bu=np.linalg.solve(T, plant.Bu),
        Bw=np.linalg.solve(T, plant.Bw @ LW),
        Cy=sla.solve_triangular(LV, plant.Cy @ T, lower=True),
        Cz=sla.solve_triangular(LO, plant.Cz @ T, lower=True),
        T=T,
        LV=LV,
    )


def _retransform(nd: _Normalized, S: np.ndarray) -> _Normalized:
    """Further change of state coordinates ``x̄ = S x̃``."""
    return _Normalized(
        A=np.linalg.solve(S, nd.A @ S),
        Bu=np.linalg.solve(S, nd.Bu),
        Bw=np.linalg.solve(S, nd.Bw),
        Cy=nd.Cy @ S,
        Cz=nd.Cz @ S,
        T=nd.T @ S,
        LV=nd.LV,
    )


def _filter_covariance(nd: _Normalized) -> np.ndarray | None:
    """Stabilizing solution ``Q₀`` of ``AQ + QAᵀ − QC_yᵀC_yQ + B_wB_wᵀ = 0`` (or None).

    ``Q₀`` is the smallest ``Q`` satisfying the filter Riccati inequality, i.e. ``Q₀⁻¹`` is
    the supremum of the ``Y`` allowed by the fourth LMI (Kalman filter, seed §7).
    """
    try:
        Q = sla.solve_continuous_are(nd.A.T, nd.Cy.T, nd.Bw @ nd.Bw.T, np.eye(nd.Cy.shape[0]))
    except (np.linalg.LinAlgError, ValueError):
        return None
    Q = 0.5 * (Q + Q.T)
    lam = np.linalg.eigvalsh(Q)
    L = nd.A - Q @ nd.Cy.T @ nd.Cy
    if lam[0] < -1e-9 * max(lam[-1], 1e-300) or np.max(np.linalg.eigvals(L).real) >= 0:
        return None
    return Q


@dataclass(frozen=True)
class _Sol:
    status: str
    X: np.ndarray
    Y: np.ndarray
    K: np.ndarray
    U: np.ndarray
    energy: float
    stats: SolverStats
    Q: np.ndarray | None = None  # Y⁻¹ when known exactly (separated method)


def _stats(problem: Any, solver: str, wall: float) -> SolverStats:
    st = problem.solver_stats
    return SolverStats(
        solver=solver,
        solve_time_s=float(st.solve_time) if st is not None and st.solve_time is not None else wall,
        status=str(problem.status),
        iterations=int(st.num_iters) if st is not None and st.num_iters is not None else None,
        setup_time_s=float(st.setup_time) if st is not None and st.setup_time is not None else None,
    )


def _run(problem: Any, solver: str, options: dict[str, Any] | None, nx: int) -> SolverStats:
    import cvxpy as cp

    cp_solver, opts = _solver_call(solver, options)
    attempts = [opts]
    if solver == "clarabel" and "static_regularization_constant" not in (options or {}):
        # other regularizations if the first breaks down (seen near the infeasibility
        # boundary and on the 17-stage beam); the verification judges the result
        attempts.append({**opts, "static_regularization_constant": 1e-12})
        attempts.append({k: v for k, v in opts.items() if k != "static_regularization_constant"})
    t0 = time.perf_counter()
    inaccurate = None  # the first attempt that ended "optimal_inaccurate"

    def solve_with(kw: dict[str, Any]) -> None:
        with warnings.catch_warnings():
            # reduced accuracy is reported through the status, not as a warning
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            problem.solve(solver=cp_solver, **kw)

    for i, kw in enumerate(attempts):
        last = i + 1 == len(attempts)
        try:
            solve_with(kw)
            if problem.status == "optimal_inaccurate" and not last:
                # another regularization may converge (seen with Clarabel 0.11 on a badly
                # scaled state: 1e-10 stalled "inaccurate", failing the verification by
                # 4e-4, where the default 1e-8 is "optimal")
                inaccurate = inaccurate or kw
                logger.info("terminal design: %s inaccurate; retrying with static regularization %s", solver,
                            attempts[i + 1].get("static_regularization_constant", "default"))
                continue
            break
        except cp.error.SolverError as exc:
            if not last:
                logger.warning("terminal design: %s failed (%s); retrying with static regularization %s", solver,
                               exc, attempts[i + 1].get("static_regularization_constant", "default"))
                continue
            if inaccurate is not None:  # the inaccurate answer again, for the verification to judge
                solve_with(inaccurate)
                break
            if solver == "clarabel" and not options:
                # Clarabel's KKT solves break down on some plants at the infeasibility
                # boundary, where SCS still certifies infeasibility (or gives a point for the
                # verification to judge): measured on random 6-state plants that
                # lqg_design also calls infeasible
                logger.warning("terminal design: clarabel failed (%s); trying SCS", exc)
                try:
                    return _run(problem, "scs", None, nx)
                except SolverError as scs_exc:
                    raise SolverError(f"terminal design: clarabel failed on the {nx}-state LMI ({exc}), "
                                      f"and so did SCS ({scs_exc})") from exc
            raise SolverError(f"terminal design: {solver} failed on the {nx}-state LMI: {exc}") from exc
    return _stats(problem, solver, time.perf_counter() - t0)


def _sym(M: Any) -> Any:
    return 0.5 * (M + M.T)


def _solve_lmi(nd: _Normalized, eps: float, solver: str, options: dict[str, Any] | None, scale: float) -> _Sol:
    """The seed's LMI (module docstring) in normalized data, inputs scaled by ``√scale``.

    With ``u = √scale · u'`` the input matrix is ``√scale · B_u`` and the optimal
    ``tr U'`` is the energy divided by ``scale``. Returned ``K`` and ``U`` are unscaled.
    """
    import cvxpy as cp

    A, Bw, Cy, Cz = nd.A, nd.Bw, nd.Cy, nd.Cz
    nx, nu, nw, nz = A.shape[0], nd.Bu.shape[1], Bw.shape[1], Cz.shape[0]
    su = math.sqrt(scale)
    Bs = nd.Bu * su
    omega = max(float(np.linalg.norm(A, 2)), float(np.linalg.norm(Bw, 2)) ** 2, 1e-300)
    X = cp.Variable((nx, nx), symmetric=True, name="X")
    Y = cp.Variable((nx, nx), symmetric=True, name="Y")
    K = cp.Variable((nu, nx), name="K")
    U = cp.Variable((nu, nu), symmetric=True, name="U")
    I_x, I_w = np.eye(nx), np.eye(nw)
    # third and fourth LMIs divided by ω (same feasible set; ε in units of ω)
    lmi3 = cp.bmat([[A @ X + X @ A.T + Bs @ K + K.T @ Bs.T, Bw], [Bw.T, -I_w]]) / omega
    lmi4 = cp.bmat([[Y @ A + A.T @ Y - Cy.T @ Cy, Y @ Bw], [Bw.T @ Y, -I_w]]) / omega
    lmi2 = cp.bmat([[U, K, np.zeros((nu, nx))], [K.T, X, I_x], [np.zeros((nx, nu)), I_x, Y]])
    constraints = [
        _sym(np.eye(nz) - Cz @ X @ Cz.T) >> 0,  # non-strict (ERRATA §7)
        _sym(lmi2) >> 0,
        _sym(cp.bmat([[X, I_x], [I_x, Y]])) >> eps * np.eye(2 * nx),  # X − Y⁻¹ ≻ 0 (C_c needs the inverse)
        _sym(lmi3) << -eps * np.eye(nx + nw),
        _sym(lmi4) << -eps * np.eye(nx + nw),
    ]
    problem = cp.Problem(cp.Minimize(cp.trace(U)), constraints)
    stats = _run(problem, solver, options, nx)
    logger.info("terminal design (lmi): %s %s in %.3g s (nx=%d, nu=%d, scale %.3g)",
                solver, problem.status, stats.solve_time_s, nx, nu, scale)
    status = str(problem.status)
    if status in ("optimal", "optimal_inaccurate") and X.value is not None:
        Uv = _sym(U.value) * scale
        return _Sol(status, _sym(X.value), _sym(Y.value), np.asarray(K.value, float).reshape(nu, nx) * su,
                    Uv, float(np.trace(Uv)), stats)
    empty = np.zeros((0, 0))
    return _Sol(status, empty, empty, empty, empty, math.nan, stats)


def _solve_separated(
    nd: _Normalized, Q0: np.ndarray, eps: float, solver: str, options: dict[str, Any] | None, scale: float
) -> _Sol:
    """The seed's LMI with ``Y`` at its supremum ``Q₀⁻¹`` (Kalman filter).

    ``Y`` enters the objective only through ``X − Y⁻¹`` in the second LMI, which a larger
    ``Y`` relaxes; every ``Y`` of the fourth LMI satisfies ``Y⁻¹ ≻ Q₀`` and ``Y⁻¹ → Q₀`` is
    approached, so the infimum is unchanged by fixing ``Y = Q₀⁻¹``. With ``X = Q₀ + X̂``
    and the Riccati equation ``AQ₀ + Q₀Aᵀ + B_wWB_wᵀ = Q₀C_yᵀV⁻¹C_yQ₀`` the problem is

    .. math::
        \\min \\operatorname{tr} U \\;\\text{s.t.}\\;
        C_z(Q_0 + \\hat X)C_z^T ⪯ Ω,\\;
        \\begin{bmatrix} U & K\\\\ K^T & \\hat X\\end{bmatrix} ⪰ 0,\\;
        A\\hat X + \\hat XA^T + B_uK + K^TB_u^T + Q_0C_y^TV^{-1}C_yQ_0 ≺ 0,\\; \\hat X ≻ 0.
    """
    import cvxpy as cp

    A, Cy, Cz = nd.A, nd.Cy, nd.Cz
    nx, nu, nz = A.shape[0], nd.Bu.shape[1], Cz.shape[0]
    su = math.sqrt(scale)
    Bs = nd.Bu * su
    N = Q0 @ Cy.T @ Cy @ Q0
    omega = max(float(np.linalg.norm(A, 2)), float(np.linalg.norm(N, 2)), 1e-300)
    Xh = cp.Variable((nx, nx), symmetric=True, name="Xhat")
    K = cp.Variable((nu, nx), name="K")
    U = cp.Variable((nu, nu), symmetric=True, name="U")
    I_x = np.eye(nx)
    lyap = (A @ Xh + Xh @ A.T + Bs @ K + K.T @ Bs.T + N) / omega
    constraints = [
        _sym(np.eye(nz) - Cz @ (Q0 + Xh) @ Cz.T) >> 0,
        _sym(cp.bmat([[U, K], [K.T, Xh]])) >> 0,
        Xh >> eps * I_x,
        _sym(lyap) << -eps * I_x,
    ]
    problem = cp.Problem(cp.Minimize(cp.trace(U)), constraints)
    stats = _run(problem, solver, options, nx)
    logger.info("terminal design (separated): %s %s in %.3g s (nx=%d, nu=%d, scale %.3g)",
                solver, problem.status, stats.solve_time_s, nx, nu, scale)
    status = str(problem.status)
    if status in ("optimal", "optimal_inaccurate") and Xh.value is not None:
        Uv = _sym(U.value) * scale
        Xv = Q0 + _sym(Xh.value)
        return _Sol(status, Xv, np.linalg.inv(Q0), np.asarray(K.value, float).reshape(nu, nx) * su,
                    Uv, float(np.trace(Uv)), stats, Q=Q0)
    empty = np.zeros((0, 0))
    return _Sol(status, empty, empty, empty, empty, math.nan, stats)


def _recover(nd: _Normalized, sol: _Sol, solver: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Corrected controller recovery (ERRATA §7) in normalized coordinates (``V = W = I``)."""
    nx = nd.A.shape[0]
    I_x = np.eye(nx)
    try:
        Q = sol.Q if sol.Q is not None else _sym(sla.cho_solve(sla.cho_factor(sol.Y), I_x))  # Y⁻¹
        cXh = sla.cho_factor(_sym(sol.X - Q))  # X̂ = X − Y⁻¹
    except np.linalg.LinAlgError as exc:
        raise SolverError(
            f"terminal design: {solver} returned Y or X − Y⁻¹ that is not positive definite "
            f"(status {sol.status}); the LMI solution is unusable"
        ) from exc
    Cc = sla.cho_solve(cXh, sol.K.T).T  # C_c = K (X − Y⁻¹)⁻¹
    Bc = Q @ nd.Cy.T  # B_c = Y⁻¹ C_yᵀ V⁻¹
    if sol.Q is not None:
        Delta = np.zeros((nx, nx))  # Φ = 0: Y = Q₀⁻¹ solves the Riccati equation
    else:
        Y, A, Bw, Cy = sol.Y, nd.A, nd.Bw, nd.Cy
        Phi = Y @ A + A.T @ Y + Y @ Bw @ Bw.T @ Y - Cy.T @ Cy
        Delta = -(Q @ Phi @ Q) @ sla.cho_solve(cXh, I_x)  # = Y⁻¹ Φ (I − XY)⁻¹
    Ac = nd.A + nd.Bu @ Cc - Bc @ nd.Cy - Delta
    return Ac, Bc, Cc


def _not_stabilizable(nd: "_Normalized") -> str | None:
    """Why no output feedback can stabilize the plant (PBH test), or None.

    An eigenvalue λ of A with Re λ > 0 whose mode the inputs cannot move
    (rank [A − λI, B_u] < n) or the sensors cannot see (rank [A − λI; C_y] < n) grows
    under every controller (Hautus); the rank is judged to 1e-9 of the scale. Modes on the
    imaginary axis are left to the LMI, which handles those the noise does not excite.
    """
    A = nd.A
    n = A.shape[0]
    scale = max(float(np.abs(A).max(initial=0.0)), 1.0)
    for lam in np.linalg.eigvals(A):
        if lam.real <= 1e-9 * scale:
            continue
        M = A - lam * np.eye(n)
        for name, block, stack in (("the inputs cannot move it (not stabilizable)", nd.Bu, np.hstack),
                                   ("the sensors cannot see it (not detectable)", nd.Cy, np.vstack)):
            sv = np.linalg.svd(stack([M, block]), compute_uv=False)
            if sv.size < n or sv[n - 1] <= 1e-9 * scale:
                return (f"no controller stabilizes the plant: the mode with eigenvalue {lam:.4g} is "
                        f"unstable and {name}")
    return None


def _infeasible(message: str, stats: SolverStats, Om: np.ndarray) -> TerminalDesign:
    return TerminalDesign(
        status=DesignStatus.INFEASIBLE,
        message=message,
        Ac=None, Bc=None, Cc=None,
        energy=math.inf, energy_verified=math.nan,
        state_covariance=None, output_covariance=None, control_covariance=None,
        closed_loop_covariance=None, lmi={}, verification=None, solver=stats, Omega=Om,
    )


def _verified(
    plant: Plant,
    nd: _Normalized,
    Ac: np.ndarray,
    Bc: np.ndarray,
    Cc: np.ndarray,
    energy: float,
    predicted: float,
    atol: float,
    rtol: float,
    solver_status: str,
    stats: SolverStats,
    Om: np.ndarray,
    lmi: dict[str, np.ndarray],
    lower_bound: float | None = None,
) -> TerminalDesign:
    """Verify a controller given in normalized coordinates and package the result.

    The Lyapunov solve is done in the normalized coordinates (an exact change of
    variables: ``x = T x̄``, ``y = L_V y'``, ``z = L_Ω z'``), which are better conditioned.
    """
    nx = plant.nx
    cl = closed_loop(nd.plant(), Ac, Bc, Cc)
    e_true = cl.energy
    mismatch = abs(e_true - predicted) / max(abs(predicted), e_true, np.finfo(float).tiny)
    energy_ok = abs(e_true - predicted) <= rtol * max(abs(predicted), e_true) + atol
    violation = float(np.linalg.eigvalsh(cl.output_covariance).max()) - 1.0
    reasons = []
    if not cl.stable:
        reasons.append(f"closed loop unstable (max Re λ = {cl.max_real_eig:.3g})")
    if violation > rtol:
        reasons.append(f"E(zzᵀ) exceeds Ω by {violation:.3g} (relative) > rtol {rtol:g}")
    if not energy_ok:
        reasons.append(
            f"E(uᵀu) = {e_true:.6g} differs from the predicted {predicted:.6g} by {mismatch:.3g} (relative) "
            f"> rtol {rtol:g} (+ atol {atol:.3g})"
        )
    ver = Verification(
        max_real_eig=cl.max_real_eig, bound_violation=violation, energy_mismatch=mismatch,
        rtol=rtol, atol=atol, passed=not reasons, reasons=tuple(reasons),
    )
    if reasons:
        status = DesignStatus.VERIFICATION_FAILED
        message = "recovered controller failed verification: " + "; ".join(reasons)
        logger.warning("terminal design: %s", message)
    elif solver_status == "optimal":
        status, message = DesignStatus.OPTIMAL, "optimal; recovered controller verified"
    else:
        status, message = DesignStatus.INACCURATE, f"{stats.solver} reports reduced accuracy; controller verified"
    # back to original coordinates: x_c ≈ x = T x̄, y = L_V y'
    T = nd.T
    Tinv = np.linalg.inv(T)
    Tcl = sla.block_diag(T, T)
    P = _sym(Tcl @ cl.covariance @ Tcl.T)
    Ez = _sym(plant.Cz @ P[:nx, :nx] @ plant.Cz.T)
    return TerminalDesign(
        status=status,
        message=message,
        Ac=T @ Ac @ Tinv,
        Bc=T @ sla.solve_triangular(nd.LV, Bc.T, lower=True, trans="T").T,
        Cc=Cc @ Tinv,
        energy=energy,
        energy_verified=e_true,
        state_covariance=P[:nx, :nx],
        output_covariance=Ez,
        control_covariance=cl.control_covariance,
        closed_loop_covariance=P,
        lmi={k: v for k, v in lmi.items()},
        verification=ver,
        solver=stats,
        Omega=Om,
        energy_lower_bound=lower_bound,
    )


_LqgPoint = tuple[float, float, tuple[np.ndarray, np.ndarray, np.ndarray], ClosedLoop]


def _lqg_loop(nd: _Normalized, Q0: np.ndarray, lam: float) -> _LqgPoint | None:
    """LQG controller with state weight ``λ C_zᵀC_z`` and input weight ``I`` (normalized data).

    Returns ``(λ_max E(zzᵀ), E(uᵀu), (A_c, B_c, C_c), loop)`` with ``E(zzᵀ)`` in units of
    Ω, or None if the control Riccati equation has no stabilizing solution.
    """
    nu = nd.Bu.shape[1]
    Bc = Q0 @ nd.Cy.T  # Kalman gain (V = I)
    try:
        with warnings.catch_warnings():
            # a failed Riccati solve is reported by the return value
            warnings.simplefilter("ignore", RuntimeWarning)
            P = sla.solve_continuous_are(nd.A, nd.Bu, lam * (nd.Cz.T @ nd.Cz), np.eye(nu))
    except (np.linalg.LinAlgError, ValueError):
        return None
    Cc = -nd.Bu.T @ _sym(P)
    Ac = nd.A + nd.Bu @ Cc - Bc @ nd.Cy
    cl = closed_loop(nd.plant(), Ac, Bc, Cc)
    if not cl.stable:
        return None
    return float(np.linalg.eigvalsh(cl.output_covariance).max()), cl.energy, (Ac, Bc, Cc), cl


def _lambda_scale(nd: _Normalized) -> float:
    """The natural scale ``(max(‖A‖₂, 1) / ‖B_u‖₂)²`` of the output weight λ (normalized
    data), 1 when ‖B_u‖ is zero or the ratio is not finite.

    ‖A‖ is floored at 1 (the former λ₀ = 1 for unit inputs): a nearly static plant
    (‖A‖ ~ 1e-10) had put the whole bracket where the control Riccati equation has no
    numerical solution, and lqg_design raised where λ = 1 had given the optimum."""
    a = max(float(np.linalg.norm(nd.A, 2)), 1.0)
    b = float(np.linalg.norm(nd.Bu, 2))
    scale = (a / b) ** 2 if b > 0.0 else 1.0
    return scale if math.isfinite(scale) and scale > 0.0 else 1.0


def _lqg_proxy(nd: _Normalized, Q0: np.ndarray) -> tuple[np.ndarray, float] | None:
    """State covariance and energy of an LQG design that (nearly) meets the bound.

    The output weight ``λ`` is bisected, coarsely (bracket ratio 1.1), until
    ``λ_max(E(zzᵀ)) ≤ 1``: a feasible, near-optimal controller whose state covariance is a
    good guess of the optimal ``X`` (used only to condition the SDP).
    """
    zero = _lqg_loop(nd, Q0, 0.0)
    if zero is not None and zero[0] <= 1.0:
        return zero[3].covariance[: nd.A.shape[0], : nd.A.shape[0]], zero[1]
    lo = hi = None
    lam = _lambda_scale(nd)  # the input units' scale of λ (as in lqg_design)
    for _ in range(40):
        r = _lqg_loop(nd, Q0, lam)
        if r is None:
            return None
        if r[0] > 1.0:
            lo, lam = lam, lam * 10.0
        else:
            hi, lam = lam, lam / 10.0
        if lo is not None and hi is not None:
            break
    if lo is None or hi is None:
        return None
    while hi / lo > 1.1:
        mid = math.sqrt(lo * hi)
        r = _lqg_loop(nd, Q0, mid)
        if r is None:
            return None
        lo, hi = (mid, hi) if r[0] > 1.0 else (lo, mid)
    r = _lqg_loop(nd, Q0, hi)
    if r is None:
        return None
    nx = nd.A.shape[0]
    return r[3].covariance[:nx, :nx], r[1]


def _check_common(plant: Any, Omega: Any, rtol: Any, state_transform: Any) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(plant, Plant):
        raise ValueError(f"plant must be a tens_ocp.control.terminal.Plant, got {type(plant).__name__}")
    if not (isinstance(rtol, (int, float)) and math.isfinite(rtol) and 0 < rtol < 1):
        raise ValueError(f"rtol must lie in (0, 1), got {rtol!r}")
    Om = _omega_matrix(Omega, plant.nz)
    nx = plant.nx
    if state_transform is None:
        return Om, np.eye(nx)
    T = _as_matrix("state_transform", state_transform)
    if T.shape != (nx, nx):
        raise ValueError(f"state_transform must be {nx}×{nx}, got shape {T.shape}")
    cond = np.linalg.cond(T)
    if not cond < 1e12:
        raise ValueError(f"state_transform is singular or nearly so (condition number {cond:.3g})")
    return Om, T


def design(
    plant: Plant,
    Omega: Any,
    *,
    method: Method = "lmi",
    solver: SolverName = "clarabel",
    eps: float = 1e-9,
    state_transform: np.ndarray | None = None,
    balance: Balance = "lqg",
    rtol: float = 1e-5,
    energy_scale: float | None = None,
    solver_options: dict[str, Any] | None = None,
) -> TerminalDesign:
    """Minimum-energy output-feedback controller under ``E(zzᵀ) ⪯ Ω`` (seed §7, ERRATA §7).

    Solves the LMI of the module docstring with cvxpy, recovers ``(A_c, B_c, C_c)`` with
    the corrected formulas and verifies the recovered loop by a Lyapunov solve.

    Parameters
    ----------
    plant : Plant
    Omega : array_like, shape (nz, nz)
        Bound on the steady-state output covariance, symmetric positive definite (a scalar
        for ``nz = 1``).
    method : {"lmi", "separated"}
        ``"lmi"``: the seed's LMI in ``(U, K, X, Y)``. ``"separated"``: the same LMI with
        ``Y`` fixed at its supremum ``Q₀⁻¹`` from the filter Riccati equation (same optimum;
        see :func:`_solve_separated`); the SDP is about half the size and avoids the
        degenerate boundary ``Y → Q₀⁻¹`` that the interior-point method approaches slowly.
    solver : {"clarabel", "scs"}
        Clarabel (interior point, default) or SCS (first order; often only inaccurate).
    eps : float
        Margin of the strict inequalities, in normalized units (module docstring).
    state_transform : ndarray, shape (nx, nx), optional
        Invertible ``T`` with ``x = T x̄`` used to condition the SDP (e.g.
        :func:`modal_state_transform`). The optimum does not depend on it mathematically;
        the controller is returned in the original coordinates.
    balance : {"lqg", "filter", "none"}
        Further state scaling ``x̄ = S x̃`` before the SDP (conditioning only; the optimum
        does not depend on it). ``"lqg"``: ``S Sᵀ`` is the state covariance of an LQG
        controller whose output weight is tuned (coarsely) to meet the bound, a guess of the
        optimal ``X`` (so ``X ≈ I``), and that LQG energy is the default ``energy_scale``;
        on the beam plants of seed §9 this cut the SDP error against the exact optimum from
        ~1e-5 to ~1e-8 and the iterations by half. ``"filter"``: ``S Sᵀ = Q₀``, the Kalman
        error covariance (so ``Y ≈ I``). ``"lqg"`` falls back to ``"filter"`` and both to
        ``"none"`` (logged) when their Riccati equations have no stabilizing solution.
    rtol : float
        Relative tolerance of the verification: the bound may be exceeded by ``rtol``
        (relative, in the metric of Ω) and ``|E(uᵀu) − tr U|`` may reach ``rtol`` relative.
        The default ``1e-5`` is a thousand times the solver's relative gap and feasibility
        tolerances (1e-8), leaving room for the amplification of those errors by the
        inverses in the recovery (``Y⁻¹``, ``(X − Y⁻¹)⁻¹``) on moderately conditioned plants.
    energy_scale : float, optional
        Expected order of magnitude of the optimal energy (units of ``uᵀu``); the inputs
        are rescaled so that the solver sees an O(1) objective. Default: the LQG energy
        with ``balance="lqg"``, else 1. If the optimum
        comes out more than a factor 100 away from it, the SDP is solved once more with
        the scale set to the first optimum (interior-point tolerances are absolute for
        objectives far from 1).
    solver_options : dict, optional
        Passed to the solver (e.g. ``{"max_iter": 1000}`` for Clarabel).

    Returns
    -------
    TerminalDesign
        ``status`` is ``"infeasible"`` when no controller meets the bound (not an exception),
        ``"verification_failed"`` when the recovered controller does not pass the check.

    Raises
    ------
    ValueError
        Bad ``Omega``, ``method``, ``solver``, ``eps``, ``rtol``, ``energy_scale`` or
        ``state_transform``.
    SolverError
        The solver crashed, hit its iteration limit, or returned an unusable status; or
        ``method="separated"`` and the filter Riccati equation has no stabilizing solution.
    """
    Om, T = _check_common(plant, Omega, rtol, state_transform)
    if method not in _METHODS:
        raise ValueError(f"unknown method {method!r}; methods: {', '.join(_METHODS)}")
    if balance not in _BALANCES:
        raise ValueError(f"unknown balance {balance!r}; choices: {', '.join(_BALANCES)}")
    if solver not in _SOLVERS:
        raise ValueError(f"unknown solver {solver!r}; solvers: {', '.join(_SOLVERS)}")
    if not (isinstance(eps, (int, float)) and math.isfinite(eps) and eps > 0):
        raise ValueError(f"eps must be a finite number > 0, got {eps!r}")
    if energy_scale is not None and not (
        isinstance(energy_scale, (int, float)) and math.isfinite(energy_scale) and energy_scale > 0
    ):
        raise ValueError(f"energy_scale must be a finite number > 0 or None, got {energy_scale!r}")
    nd = _normalize(plant, Om, T)
    why = _not_stabilizable(nd)
    if why is not None:  # the same verdict for both methods (and lqg_design)
        return _infeasible(why, SolverStats(solver=solver, solve_time_s=0.0, status="infeasible", iterations=0,
                                            solves=0), Om)
    Q0 = _filter_covariance(nd)
    if Q0 is None and method == "separated":
        raise SolverError(
            "terminal design: the filter Riccati equation has no stabilizing solution ((A, C_y) not "
            "detectable, or a mode on the imaginary axis that the noise does not excite); use method='lmi'"
        )
    if Q0 is not None:
        floor = float(np.linalg.eigvalsh(_sym(nd.Cz @ Q0 @ nd.Cz.T)).max())
        if floor >= 1.0:
            # every feasible X satisfies X ⪰ Y⁻¹ ≻ Q₀ (fourth LMI; physically, the Kalman error
            # is a lower bound on any state covariance), so C_z X C_zᵀ ⪯ Ω is impossible
            return _infeasible(
                f"no controller meets E(zzᵀ) ⪯ Ω: the estimation error alone gives "
                f"λ_max(Ω^-½ C_z Q₀ C_zᵀ Ω^-½) = {floor:.4g} ≥ 1",
                SolverStats(solver=solver, solve_time_s=0.0, status="infeasible", iterations=0, solves=0),
                Om,
            )
    S = None
    proxy_energy = None
    if balance == "lqg" and Q0 is not None:
        proxy = _lqg_proxy(nd, Q0)
        if proxy is None:
            logger.info("terminal design: no LQG proxy (Riccati failed); balancing by the filter covariance")
        else:
            X0, proxy_energy = proxy
            try:
                S = np.linalg.cholesky(X0 + _BALANCE_FLOOR * float(np.linalg.eigvalsh(X0)[-1]) * np.eye(plant.nx))
            except np.linalg.LinAlgError:  # no positive covariance (e.g. an undamped mode left alone)
                logger.info("terminal design: the LQG proxy covariance is not positive definite; "
                            "balancing by the filter covariance")
                S, proxy_energy = None, None
    if S is None and balance in ("lqg", "filter") and Q0 is not None:
        S = np.linalg.cholesky(Q0 + _BALANCE_FLOOR * float(np.linalg.eigvalsh(Q0)[-1]) * np.eye(plant.nx))
    if S is not None:
        nd = _retransform(nd, S)
        Sinv = np.linalg.inv(S)
        Q0 = _sym(Sinv @ Q0 @ Sinv.T)  # type: ignore[operator]
    elif balance != "none":
        logger.info("terminal design: no stabilizing filter Riccati solution, states not balanced")

    def solve(scale: float) -> _Sol:
        if method == "lmi":
            return _solve_lmi(nd, eps, solver, solver_options, scale)
        return _solve_separated(nd, Q0, eps, solver, solver_options, scale)  # type: ignore[arg-type]

    if energy_scale is not None:
        scale = float(energy_scale)
    elif proxy_energy is not None and proxy_energy > 0:
        scale = proxy_energy
    else:
        scale = 1.0
    sol = solve(scale)
    if sol.status in ("optimal", "optimal_inaccurate") and sol.energy > 0 and not 1e-2 <= sol.energy / scale <= 1e2:
        # Solver tolerances are absolute for objectives far from 1: re-solve once with u
        # rescaled so that the optimum is O(1) in solver units.
        logger.info("terminal design: energy %.3g far from scale %.3g, re-solving rescaled", sol.energy, scale)
        first = sol.stats
        scale = sol.energy
        sol = solve(scale)
        sol = _Sol(
            sol.status, sol.X, sol.Y, sol.K, sol.U, sol.energy,
            SolverStats(
                solver=solver,
                solve_time_s=first.solve_time_s + sol.stats.solve_time_s,
                status=sol.stats.status,
                iterations=(first.iterations or 0) + (sol.stats.iterations or 0),
                setup_time_s=sol.stats.setup_time_s,
                solves=2,
            ),
            sol.Q,
        )
    if sol.status in ("infeasible", "infeasible_inaccurate"):
        return _infeasible(f"no controller meets E(zzᵀ) ⪯ Ω ({solver}: {sol.status})", sol.stats, Om)
    if sol.status not in ("optimal", "optimal_inaccurate"):
        raise SolverError(
            f"terminal design: {solver} returned status {sol.status!r} on the {plant.nx}-state LMI "
            "(expected optimal or infeasible); try the other solver or scale the plant"
        )
    Ac, Bc, Cc = _recover(nd, sol, solver)
    Tn = nd.T
    Tinv = np.linalg.inv(Tn)
    lmi = {"X": Tn @ sol.X @ Tn.T, "Y": Tinv.T @ sol.Y @ Tinv, "K": sol.K @ Tn.T, "U": sol.U}
    return _verified(plant, nd, Ac, Bc, Cc, sol.energy, sol.energy, _ENERGY_ATOL * scale, rtol, sol.status,
                     sol.stats, Om, lmi)


# ----------------------------------------------------------------------------------------
# LQG dual (scalar output): independent optimum
# ----------------------------------------------------------------------------------------
def lqg_design(
    plant: Plant,
    Omega: Any,
    *,
    state_transform: np.ndarray | None = None,
    rtol: float = 1e-8,
    max_evaluations: int = 300,
) -> TerminalDesign:
    """Minimum-energy controller for a scalar output ``z`` by the Lagrangian (LQG) dual.

    For ``λ ≥ 0`` the Lagrangian ``E(uᵀu) + λ (E(z²) − Ω)`` is minimized over all
    controllers by the LQG controller with state weight ``λ C_zᵀC_z`` and input weight
    ``I`` (separation principle): control Riccati ``AᵀP + PA − PB_uB_uᵀP + λC_zᵀC_z = 0``,
    ``C_c = −B_uᵀP``; Kalman filter ``B_c = Q₀C_yᵀV⁻¹``; ``A_c = A + B_uC_c − B_cC_y``.
    Its value ``d(λ) = J_LQG(λ) − λΩ`` is a lower bound on the optimum (weak duality), and
    ``d′(λ) = E(z²)(λ) − Ω``. Bisection on ``log λ`` finds the λ where the bound becomes
    active; the controller at the feasible end is optimal to within the duality gap
    ``E(uᵀu)(λ_hi) − max d``, reported as :attr:`TerminalDesign.energy_lower_bound`. By
    strong duality (the covariance LMI is convex and strictly feasible) the gap closes, so
    this is an optimum independent of the SDP. If the LQG at ``λ = 0`` (no state weight)
    already meets the bound, it is the optimum exactly (minimum-energy stabilization).

    Parameters
    ----------
    plant : Plant
        With ``nz = 1``.
    Omega : float or array_like, shape (1, 1)
    state_transform : ndarray, optional
        Conditioning transformation ``x = T x̄`` (as in :func:`design`).
    rtol : float
        Stop when the duality gap is below ``rtol`` times the energy.
    max_evaluations : int
        Largest number of LQG evaluations.

    Returns
    -------
    TerminalDesign
        ``energy`` is the verified primal energy; ``solver.solver`` is ``"lqg-dual"``.

    Raises
    ------
    ValueError
        ``nz ≠ 1`` or bad arguments.
    SolverError
        A Riccati equation has no stabilizing solution (e.g. ``(A, C_z)`` has undamped
        unobservable modes), or the bisection did not converge.
    """
    Om, T = _check_common(plant, Omega, rtol, state_transform)
    if plant.nz != 1:
        raise ValueError(f"lqg_design handles a scalar output only (nz = 1), the plant has nz = {plant.nz}; use design()")
    if not (isinstance(max_evaluations, int) and max_evaluations >= 10):
        raise ValueError(f"max_evaluations must be an integer >= 10, got {max_evaluations!r}")
    t0 = time.perf_counter()
    nd = _normalize(plant, Om, T)
    why = _not_stabilizable(nd)
    if why is not None:
        return _infeasible(why, SolverStats(solver="lqg-dual", solve_time_s=time.perf_counter() - t0,
                                            status="infeasible", iterations=0), Om)
    Q0 = _filter_covariance(nd)
    if Q0 is None:
        raise SolverError("lqg_design: the filter Riccati equation has no stabilizing solution")
    ez_floor = float((nd.Cz @ Q0 @ nd.Cz.T)[0, 0])
    if ez_floor >= 1.0:
        # every controller has E(xxᵀ) ⪰ Q₀ (the Kalman error is orthogonal to all
        # measurements, hence to u), so E(z²) ≥ C_z Q₀ C_zᵀ > Ω
        return _infeasible(
            f"no controller meets E(zzᵀ) ⪯ Ω: the estimation error alone gives E(z²) ≥ "
            f"{ez_floor * Om[0, 0]:.4g} ≥ Ω = {Om[0, 0]:.4g}",
            SolverStats(solver="lqg-dual", solve_time_s=time.perf_counter() - t0, status="infeasible", iterations=0),
            Om,
        )
    evaluations: dict[float, _LqgPoint | None] = {}

    def evaluate(lam: float) -> _LqgPoint | None:
        """(E z², E uᵀu, controller, loop) of the LQG at λ, or None if it does not stabilize."""
        if lam not in evaluations:
            if len(evaluations) >= max_evaluations:
                raise SolverError(f"lqg_design: no convergence in {max_evaluations} LQG evaluations")
            evaluations[lam] = _lqg_loop(nd, Q0, lam)
        return evaluations[lam]

    def finish(lam: float, lower: float, status: str) -> TerminalDesign:
        res = evaluate(lam)
        if res is None:  # only feasible λ reach here; kept as a guard
            raise SolverError(f"lqg_design: the LQG at λ = {lam:.3g} is not stabilizing")
        ez, eu, (Ac, Bc_, Cc), _ = res
        stats = SolverStats(solver="lqg-dual", solve_time_s=time.perf_counter() - t0, status=status,
                            iterations=len(evaluations))
        lmi = {"lambda": np.array([[lam / float(Om[0, 0])]])}
        # the energy check compares the verified primal energy with the dual lower bound:
        # it passes when the duality gap is below rtol
        return _verified(plant, nd, Ac, Bc_, Cc, eu, lower, 0.0, rtol, status, stats, Om, lmi,
                         lower_bound=lower)

    # λ = 0: minimum-energy stabilization; optimal if it meets the bound
    zero = evaluate(0.0)
    if zero is not None and zero[0] <= 1.0:
        return finish(0.0, zero[1], "optimal")
    lo, hi = None, None
    # λ weighs z² (units of Ω, 1 here) against uᵀu, so its scale is that of the inputs:
    # u ~ ‖A‖ x / ‖B_u‖ moves the state at its own rate (‖A‖ floored at 1, _lambda_scale).
    # The LQG at (B_u, λ) is the one at (c B_u, λ / c²), so bracketing 1e-20 … 1e20 times
    # this scale makes the search independent of the input units (a fixed 1e-20 … 1e20
    # declared a plant infeasible whose actuators need λ > 1e20 in their units, e.g.
    # B_u ~ 1e-12).
    lam0 = _lambda_scale(nd)
    lam = lam0
    for _ in range(42):  # bracket over 1e-20 … 1e20 times λ₀
        r = evaluate(lam)
        if r is None:
            raise SolverError(
                f"lqg_design: the control Riccati equation at λ = {lam:.3g} has no stabilizing solution "
                "((A, B_u) not stabilizable or (A, C_z) with undamped unobservable modes)"
            )
        if r[0] > 1.0:
            lo = lam
            if hi is not None:
                break
            lam *= 10.0
        else:
            hi = lam
            if lo is not None:
                break
            lam /= 10.0
        if not 1e-20 * lam0 <= lam <= 1e20 * lam0:
            break
    if hi is None:
        r = evaluate(lo)  # type: ignore[arg-type]
        bound = r[1] + lo * (r[0] - 1.0) if r is not None else math.nan  # type: ignore[operator]
        return _infeasible(
            f"no controller meets E(zzᵀ) ⪯ Ω: even λ = {lo:.3g} leaves E(z²) = {r[0] * Om[0, 0]:.4g} > Ω "  # type: ignore[index]
            f"(dual bound on the energy {bound:.4g})",
            SolverStats(solver="lqg-dual", solve_time_s=time.perf_counter() - t0, status="infeasible",
                        iterations=len(evaluations)),
            Om,
        )
    if lo is None:
        # bound inactive down to λ = 1e-20 λ₀: the gap is at most λ Ω
        r = evaluate(hi)
        return finish(hi, r[1] + hi * (r[0] - 1.0), "optimal")  # type: ignore[index]
    best_lower = -math.inf
    for lam_ in (lo, hi):
        r = evaluate(lam_)
        best_lower = max(best_lower, r[1] + lam_ * (r[0] - 1.0))  # type: ignore[index]
    while True:
        eu_hi = evaluate(hi)[1]  # type: ignore[index]
        if eu_hi - best_lower <= rtol * eu_hi:
            return finish(hi, best_lower, "optimal")
        mid = math.sqrt(lo * hi)
        if mid in (lo, hi):
            return finish(hi, best_lower, "optimal_inaccurate")
        r = evaluate(mid)
        if r is None:
            raise SolverError(f"lqg_design: the control Riccati equation failed at λ = {mid:.3g}")
        best_lower = max(best_lower, r[1] + mid * (r[0] - 1.0))
        if r[0] > 1.0:
            lo = mid
        else:
            hi = mid


# ----------------------------------------------------------------------------------------
# plants from tendon models (seed §8, eq. 7)
# ----------------------------------------------------------------------------------------
# Relative size of ‖G t − g‖ (compared with ‖G‖·‖t‖ + ‖g‖) accepted as a static equilibrium:
# the tensions come from an SVD-based least-squares solve, accurate to ~1e3 ulps.
_EQUILIBRIUM_RTOL = 1e-9


def static_tensions(
    model: Any,
    q_bar: Any,
    *,
    target_n: Any = None,
    min_tension_n: float = 0.0,
) -> np.ndarray:
    """Static tensions at ``q̄``: ``t = G⁺ g + G⊥ η`` closest to a target (seed §2, eq. 2).

    With an orthonormal null-space basis ``G⊥`` (ERRATA §2–4) every equilibrium tension is
    ``t = G⁺ g(q̄) + G⊥ η``; ``η = G⊥ᵀ (t_target − G⁺ g)`` gives the one closest to
    ``t_target`` in the 2-norm, i.e. a least-squares choice of the self-stress.

    Parameters
    ----------
    model : TendonModel
    q_bar : array_like, shape (n,)
    target_n : array_like, shape (m,), optional
        Desired tensions; default half the yield forces.
    min_tension_n : float
        Smallest acceptable tension (a positive self-stress needs every ``t > 0``).

    Returns
    -------
    ndarray, shape (m,)

    Raises
    ------
    ModelError
        If ``g(q̄)`` is not in the range of ``G(q̄)`` (no equilibrium at ``q̄``).
    InfeasibleError
        If the closest equilibrium tension has a tendon at or below ``min_tension_n``.
    """
    q_bar = np.asarray(q_bar, float).ravel()
    if q_bar.shape != (model.n,):
        raise ValueError(f"q_bar must have length {model.n} ({', '.join(model.coordinate_names)}), got {q_bar.shape}")
    G = np.array(model.G(q_bar), dtype=float)
    g = np.array(model.g(q_bar), dtype=float).ravel()
    _, G_pinv, G_perp = range_and_null_space(G)
    t0 = G_pinv @ g
    res = np.linalg.norm(G @ t0 - g)
    if res > _EQUILIBRIUM_RTOL * (np.linalg.norm(G, 2) * np.linalg.norm(t0) + np.linalg.norm(g)) and res > 1e-12:
        raise ModelError(
            f"q_bar is not a static equilibrium for any tensions: |G G⁺ g − g| = {res:.3g} "
            "(gravity is not in the range of G); choose another configuration or add tendons"
        )
    target = 0.5 * model.yield_forces if target_n is None else np.asarray(target_n, float).ravel()
    if target.shape != (model.m,):
        raise ValueError(f"target_n must have length {model.m} (tendons {', '.join(model.tendon_names)}), got {target.shape}")
    t = t0 + G_perp @ (G_perp.T @ (target - t0))
    k = int(np.argmin(t))
    if t[k] <= min_tension_n:
        raise InfeasibleError(
            f"the equilibrium tensions closest to the target leave tendon {model.tendon_names[k]!r} at "
            f"{t[k]:.4g} N (≤ {min_tension_n:g} N); null-space dimension {G_perp.shape[1]}. "
            + _pretension_advice(t0, G_perp, min_tension_n, model.yield_forces, model.tendon_names)
        )
    return t


def _pretension_advice(t0: np.ndarray, G_perp: np.ndarray, min_tension_n: float, fy: np.ndarray,
                       names: Sequence[str]) -> str:
    """Which target :func:`static_tensions` would accept at a configuration with particular
    tensions ``t0`` and null-space basis ``G_perp``: the equilibrium ``t0 + G⊥ η`` farthest
    inside ``(min_tension_n, f_y)`` (an LP: max m with ``min + m ≤ t ≤ f_y − m``), as a
    ``target_n`` to pass (its own projection), or that none exists.

    More uniform pretension need not help: its projection on the null space can lower a
    tendon further (a two-link arm on six cables, measured: a uniform 60 N target left a
    tendon at −4.2 N, 150 N at −9.5 N, "more pretension" the advice then).
    """
    from ..lp import linprog

    m, rho = G_perp.shape
    # variables (η, margin): maximize the margin
    A_ub = np.vstack([np.hstack([-G_perp, np.ones((m, 1))]), np.hstack([G_perp, np.ones((m, 1))])])
    b_ub = np.concatenate([t0 - min_tension_n, fy - t0])
    res = linprog(np.r_[np.zeros(rho), -1.0], A_ub=A_ub, b_ub=b_ub, bounds=[(None, None)] * (rho + 1),
                  method="highs")
    if res.status != 0 or res.x[-1] <= 0.0:
        return (f"No equilibrium here keeps every tendon above {min_tension_n:g} N and below its yield force (an "
                "LP over the self-stresses): another configuration or tendon network is needed")
    t = t0 + G_perp @ res.x[:rho]
    listed = ", ".join(f"{n}: {x:.6g}" for n, x in zip(names, t))
    return (f"Equilibria with every tendon above {min_tension_n:g} N and below its yield force exist (an LP over the "
            f"self-stresses: at best {res.x[-1]:.4g} N inside both), e.g. target_n = [{listed}] N")


NodeAxis = tuple[str, int]


@dataclass(frozen=True)
class ModelPlant:
    """A :class:`Plant` built from a tendon model, with what it was built from.

    Attributes
    ----------
    plant : Plant
        ``x = [q̃; q̃̇]`` (seed eq. 7 in first-order form).
    linear : LinearizedModel
    tensions_n : ndarray, shape (m,)
    rest_lengths_m : ndarray, shape (m,)
    actuators : tuple of str
        Tendons whose rest lengths are the inputs ``u`` (metres), in column order.
    disturbance_labels : tuple of str
        One label per column of ``B_w``: ``"noise:TENDON"`` for actuator noise (entering
        like ``u``), ``"force:NODE.AXIS"`` for random nodal forces.
    sensor_labels, output_labels : tuple of str
        ``"NODE.x"``/``"NODE.y"``/``"NODE.z"`` per row of ``C_y`` and ``C_z``.
    """

    plant: Plant
    linear: Any
    tensions_n: np.ndarray
    rest_lengths_m: np.ndarray
    actuators: tuple[str, ...]
    disturbance_labels: tuple[str, ...]
    sensor_labels: tuple[str, ...]
    output_labels: tuple[str, ...]


def _node_axes(model: Any, items: Sequence[str | NodeAxis], what: str) -> list[NodeAxis]:
    out: list[NodeAxis] = []
    for it in items:
        if isinstance(it, str):
            node, axes = it, range(model.dimension)
        else:
            try:
                node, ax = it
            except (TypeError, ValueError):
                raise ValueError(f"{what}: {it!r} is neither a node name nor a (node, axis) pair") from None
            axes = [ax]
        if node not in model.node_names:
            raise ValueError(f"{what}: unknown node {node!r}; nodes: {', '.join(model.node_names)}")
        for ax in axes:
            if not (isinstance(ax, (int, np.integer)) and 0 <= ax < model.dimension):
                raise ValueError(f"{what}: axis of node {node!r} must be 0..{model.dimension - 1}, got {ax!r}")
            out.append((node, int(ax)))
    return out


def _intensities(value: Any, count: int, what: str, unit: str) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, float), (count,)).copy() if np.ndim(value) == 0 else np.asarray(value, float).ravel()
    if arr.shape != (count,):
        raise ValueError(f"{what} must be a scalar or {count} values ({unit}), got {np.shape(value)}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"{what} must be > 0 {unit}, got {arr}")
    return arr


def plant_from_model(
    model: Any,
    q_bar: Any,
    tensions_n: Any,
    *,
    actuators: Sequence[str],
    sensors: Sequence[str | NodeAxis],
    outputs: Sequence[str | NodeAxis],
    sensor_noise_m2: Any,
    actuator_noise_m2: Any = None,
    forces: Sequence[NodeAxis] = (),
    force_intensity_n2: Any = (),
) -> ModelPlant:
    """Linear plant of a tendon model about a prestressed equilibrium (seed eq. 7, §7, §9).

    The rest lengths ``ū = ℓ(q̄) − S⁻¹ t`` make ``t`` the tensions at ``q̄``; eq. (7) gives
    ``M̃ q̃̈ + K̃ q̃ = B̃ ũ`` with ``B̃ = −G S``, and with ``x = [q̃; q̃̇]``

    .. math::
        A = \\begin{bmatrix} 0 & I\\\\ -M̃^{-1}K̃ & 0\\end{bmatrix},\\quad
        B_u = \\begin{bmatrix} 0\\\\ M̃^{-1}B̃_{:,a}\\end{bmatrix},\\quad
        B_w = [\\,B_u \\;\\; B_f\\,],\\quad
        B_f = \\begin{bmatrix} 0\\\\ M̃^{-1} J_f^T\\end{bmatrix},

    with ``a`` the actuated tendons (rest-length changes in metres), actuator noise
    entering where the actuators do, ``J_f`` the rows of the node Jacobian ``∂p/∂q`` of
    the forced node components, and ``C_y = [J_s, 0]``, ``C_z = [J_z, 0]`` node
    displacements. ``∂p/∂q`` is ``model.H(q̄)ᵀ`` (CasADi's exact Jacobian of ``nodes``).

    Parameters
    ----------
    model : TendonModel
    q_bar : array_like, shape (n,)
        Configuration of the operating point.
    tensions_n : array_like, shape (m,)
        Tendon tensions at ``q̄``; must balance gravity (e.g. :func:`static_tensions`).
    actuators : sequence of str
        Tendon names whose rest lengths are controlled.
    sensors, outputs : sequence of str or (str, int)
        Node names (all components) or ``(node, axis)`` pairs; measured displacements and
        the regulated outputs ``z``.
    sensor_noise_m2 : float or sequence
        Intensity of each sensor's noise, m² (per row of ``C_y``).
    actuator_noise_m2 : float or sequence, optional
        Intensity of each actuator's rest-length noise, m²; ``None`` for noise-free actuators.
    forces : sequence of (str, int)
        Node components driven by random forces.
    force_intensity_n2 : float or sequence
        Their intensities, N².

    Returns
    -------
    ModelPlant

    Raises
    ------
    ValueError
        Unknown tendon/node names, bad intensities, no disturbance at all.
    ModelError
        If ``(q̄, t)`` is not a static equilibrium or ``M̃`` is singular.
    """
    q_bar = np.asarray(q_bar, float).ravel()
    t = np.asarray(tensions_n, float).ravel()
    if t.shape != (model.m,):
        raise ValueError(f"tensions_n must have length {model.m}, got {t.shape}")
    names = list(model.tendon_names)
    act_idx = []
    for a in actuators:
        if a not in names:
            raise ValueError(f"actuator {a!r} is not a tendon; tendons: {', '.join(names)}")
        act_idx.append(names.index(a))
    if not act_idx:
        raise ValueError("actuators must name at least one tendon")
    u_bar = model.rest_lengths(q_bar, t)
    lin = model.linearize(q_bar, u_bar)
    G = np.array(model.G(q_bar), dtype=float)
    g = np.array(model.g(q_bar), dtype=float).ravel()
    res = float(np.linalg.norm(lin.equilibrium_residual))
    if res > _EQUILIBRIUM_RTOL * (np.linalg.norm(G, 2) * np.linalg.norm(t) + np.linalg.norm(g)) and res > 1e-12:
        raise ModelError(f"(q_bar, tensions) is not a static equilibrium: |G t − g| = {res:.3g}")
    n = model.n
    Minv = np.linalg.inv(lin.M)
    K = 0.5 * (lin.K + lin.K.T)  # symmetric at an equilibrium; remove rounding asymmetry
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ lin.D]])
    Bu = np.vstack([np.zeros((n, len(act_idx))), Minv @ lin.B[:, act_idx]])
    J = np.array(model.H(q_bar), dtype=float).T  # (dim·N, n), row dim·k + axis

    def rows(items: list[NodeAxis]) -> np.ndarray:
        return np.array([J[model.dimension * model.node_names.index(nd) + ax] for nd, ax in items]).reshape(len(items), n)

    axis_names = "xyz"
    s_items = _node_axes(model, sensors, "sensors")
    z_items = _node_axes(model, outputs, "outputs")
    f_items = _node_axes(model, forces, "forces")
    if not s_items:
        raise ValueError("sensors must name at least one node")
    if not z_items:
        raise ValueError("outputs must name at least one node")
    Cy = np.hstack([rows(s_items), np.zeros((len(s_items), n))])
    Cz = np.hstack([rows(z_items), np.zeros((len(z_items), n))])
    V = np.diag(_intensities(sensor_noise_m2, len(s_items), "sensor_noise_m2", "m²"))
    bw_cols, w_diag, labels = [], [], []
    if actuator_noise_m2 is not None:
        bw_cols.append(Bu)
        w_diag.append(_intensities(actuator_noise_m2, len(act_idx), "actuator_noise_m2", "m²"))
        labels += [f"noise:{names[i]}" for i in act_idx]
    if f_items:
        Jf = rows(f_items)
        bw_cols.append(np.vstack([np.zeros((n, len(f_items))), Minv @ Jf.T]))
        w_diag.append(_intensities(force_intensity_n2, len(f_items), "force_intensity_n2", "N²"))
        labels += [f"force:{nd}.{axis_names[ax]}" for nd, ax in f_items]
    if not bw_cols:
        raise ValueError("the plant needs a disturbance: give actuator_noise_m2 and/or forces")
    plant = Plant(A=A, Bu=Bu, Bw=np.hstack(bw_cols), Cy=Cy, Cz=Cz, W=np.diag(np.concatenate(w_diag)), V=V)
    return ModelPlant(
        plant=plant,
        linear=lin,
        tensions_n=t,
        rest_lengths_m=u_bar,
        actuators=tuple(names[i] for i in act_idx),
        disturbance_labels=tuple(labels),
        sensor_labels=tuple(f"{nd}.{axis_names[ax]}" for nd, ax in s_items),
        output_labels=tuple(f"{nd}.{axis_names[ax]}" for nd, ax in z_items),
    )


def modal_state_transform(M: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """State transformation to scaled modal coordinates of ``M q̈ + K q = …``.

    With ``K Φ = M Φ diag(ω²)``, ``ΦᵀMΦ = I``, the transformation ``x = T x̄``,
    ``T = blkdiag(Φ, Φ diag(ω))`` maps ``x = [q; q̇]`` to ``x̄ = [η; η̇/ω]`` and the undamped
    ``A`` to ``[[0, diag ω], [−diag ω, 0]]``, a normal matrix: a good conditioning for the
    SDP of :func:`design` (pass ``state_transform=T``).

    Returns
    -------
    T : ndarray, shape (2n, 2n)
    omega : ndarray, shape (n,)
        Natural frequencies in rad/s, ascending.

    Raises
    ------
    ModelError
        If ``K`` is not positive definite (the structure is not stable at the prestress),
        or ``M`` is not (a coordinate without inertia).
    """
    Ms = 0.5 * (np.asarray(M, float) + np.asarray(M, float).T)
    Ks = 0.5 * (np.asarray(K, float) + np.asarray(K, float).T)
    try:
        lam, Phi = sla.eigh(Ks, Ms)
    except np.linalg.LinAlgError:
        raise ModelError(f"mass matrix is not positive definite (eigenvalues {np.linalg.eigvalsh(Ms)}): "
                         "every coordinate needs inertia") from None
    if lam[0] <= 0:
        raise ModelError(
            f"stiffness matrix is not positive definite at the operating point (smallest ω² = {lam[0]:.3g}); "
            "the prestressed structure is not stable"
        )
    omega = np.sqrt(lam)
    T = sla.block_diag(Phi, Phi * omega)
    return T, omega
