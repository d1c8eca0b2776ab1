"""Tendon force allocation in the null space of G (seed §3–4).

Given the coupling matrix ``G`` (n × m) and a generalized force τ, a tension vector
solving ``G t = τ`` exists iff ``G_L τ = 0`` (τ in the range of G, seed §3); then every
solution is (seed eq. 2)

.. math::  t(η) = G^+ τ + G^⊥ η, \\qquad η ∈ ℝ^ρ, \\quad ρ(G) = m - \\operatorname{rank} G,

with an orthonormal ``G⊥``. The free parameters are chosen by one of the four minimizers
of seed §4 (``D = diag(2/f_yi)``, ``e = (1, …, 1)``, ``t_d = D⁻¹e = f_y/2``):

``"inf"`` — η∞*
    ``argmin_η ‖D t(η) − e‖∞``: maximizes the saturation margin (Theorem 1; for uniform
    tendons ``argmin ‖t(η) − t_d‖∞``, Corollary 1). A linear program, solved exactly
    (closed form for ρ = 1, a batched simplex method with a duality certificate for ρ ≥ 2;
    see :mod:`tens_ocp.allocation.minmax`).
``"2"`` — η₂*
    ``argmin_η ‖t(η) − t_d‖₂ = G⊥ᵀ t_d`` (closed form, Corollary 2).
``"inf-min-force"`` — η∞†
    ``argmin_η ‖t(η)‖∞`` s.t. ``t ≥ t_min``: a linear program.
``"2-min-force"`` — η₂†
    ``argmin_η ‖t(η)‖₂ = argmin ηᵀη`` s.t. ``t ≥ t_min``: a quadratic program.

The percent saturation ``S = ‖D t − e‖∞`` (eq. 3) and the margin γ (Corollary 1) of the
result decide its status (:class:`~tens_ocp.allocation.result.AllocationStatus`).
"""

from __future__ import annotations

import logging
from typing import Callable

import numpy as np

from ..linalg import range_and_null_space
from .least_squares import least_squares_eta, min_norm_tension_batch
from .minmax import INFEASIBLE, OPTIMAL, chebyshev_batch, min_max_tension_batch
from .nullspace import batch_range_and_null_space, clean_null_space
from .result import AllocationResult, AllocationStatus, BatchAllocationResult, _message
from .saturation import _margin, _saturation

__all__ = ["ALLOCATION_METHODS", "allocate", "allocate_batch"]

logger = logging.getLogger(__name__)

#: Method name -> one-line description (the valid values of ``method``).
ALLOCATION_METHODS: dict[str, str] = {
    "inf": "η∞*: min ‖D t − e‖∞ (min-max about t_d = f_y/2, max saturation margin), an LP",
    "2": "η₂*: min ‖t − t_d‖₂, closed form G⊥ᵀ t_d",
    "inf-min-force": "η∞†: min ‖t‖∞ s.t. t ≥ t_min, an LP",
    "2-min-force": "η₂†: min ‖t‖₂ s.t. t ≥ t_min, a QP",
}
_MIN_FORCE = ("inf-min-force", "2-min-force")

#: A tension ``t_i < t_min,i − TAUT_RTOL · max f_y`` violates the tautness bound when ρ = 0
#: (``t = G⁻¹τ`` is then the only allocation): the solve is exact to round-off,
#: ~1e-15 · cond(G) of the forces, so 1e-9 separates that from a real violation.
TAUT_RTOL = 1e-9


def _slack(t: np.ndarray, t_min: np.ndarray, fy_max: float) -> np.ndarray:
    """Over the last axis: is some tension below ``t_min − TAUT_RTOL · max f_y``?"""
    return np.any(t < t_min - TAUT_RTOL * fy_max, axis=-1)

#: Default relative tolerance of the range test ``‖(I − GG⁺)τ‖₂ ≤ rtol (‖τ‖₂ + ‖G‖_F max f_y)``.
#: For τ in the range the residual is round-off, ~eps · cond(G) · ‖τ‖ (≲ 1e-12 for
#: cond(G) ≤ 1e4); 1e-9 separates that from a real left-null-space component.
RANGE_RTOL = 1e-9


# --------------------------------------------------------------------------------------
# argument checks
# --------------------------------------------------------------------------------------
def _as_finite(x, name: str) -> np.ndarray:
    if np.iscomplexobj(x):  # np.asarray(..., float) would drop the imaginary part with a warning
        raise ValueError(f"{name} must be real, got complex entries")
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array, got {type(x).__name__}") from exc
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    return a


def _check_method(method: str, min_tension) -> None:
    if not isinstance(method, str) or method not in ALLOCATION_METHODS:
        raise ValueError(f"unknown method {method!r}; valid methods: {', '.join(repr(k) for k in ALLOCATION_METHODS)}")
    if method in _MIN_FORCE and min_tension is None:
        raise ValueError(f"method {method!r} needs min_tension (the tautness bound t_min > 0, N)")
    if method not in _MIN_FORCE and min_tension is not None:
        raise ValueError(
            f"min_tension is only used by the min-force methods {', '.join(map(repr, _MIN_FORCE))}; "
            f"method {method!r} takes min_tension=None"
        )


def _per_tendon(x, name: str, m: int, *, positive: bool) -> np.ndarray:
    a = _as_finite(x, name)
    if a.ndim == 0:
        a = np.full(m, float(a))
    if a.shape != (m,):
        raise ValueError(f"{name} must be a scalar or have shape ({m},) (one per tendon), got shape {a.shape}")
    if positive and not np.all(a > 0):
        raise ValueError(f"{name} must be > 0 for every tendon, got {a}")
    if not positive and not np.all(a >= 0):
        raise ValueError(f"{name} must be ≥ 0 for every tendon, got {a}")
    return a


def _check_forces(yield_force, min_tension, m: int) -> tuple[np.ndarray, np.ndarray | None]:
    fy = _per_tendon(yield_force, "yield_force", m, positive=True)
    if min_tension is None:
        return fy, None
    tmin = _per_tendon(min_tension, "min_tension", m, positive=False)
    if not np.all(tmin < fy):
        raise ValueError(f"min_tension must be below yield_force for every tendon (t_min = {tmin}, f_y = {fy})")
    return fy, tmin


def _check_range_rtol(range_rtol: float) -> float:
    r = float(range_rtol)
    if not (np.isfinite(r) and r > 0):
        raise ValueError(f"range_rtol must be a positive number, got {range_rtol!r}")
    return r


# --------------------------------------------------------------------------------------
# the four minimizers, each on one rank group: G_perp (N, m, ρ) with 1 ≤ rank, ρ ≥ 1
# --------------------------------------------------------------------------------------
# Each returns (eta (N, ρ), optimality gap (N,), basis (N, ρ+1) or None, infeasible (N,))
_Solver = Callable[..., tuple[np.ndarray, np.ndarray, "np.ndarray | None", np.ndarray]]


def _solve_inf(G_perp, t_part, fy, t_min, warm):
    D = 2.0 / fy
    A = D[None, :, None] * G_perp
    b = D[None, :] * t_part - 1.0
    sol = chebyshev_batch(A, b, warm_basis=warm)
    return sol.eta, np.maximum(sol.gap, 0.0), sol.basis, np.zeros(len(b), dtype=bool)


def _solve_2(G_perp, t_part, fy, t_min, warm):
    eta = least_squares_eta(G_perp, 0.5 * fy)
    N = G_perp.shape[0]
    return eta, np.zeros(N), None, np.zeros(N, dtype=bool)


def _solve_inf_min_force(G_perp, t_part, fy, t_min, warm):
    N = G_perp.shape[0]
    sol = min_max_tension_batch(G_perp, t_part, np.broadcast_to(t_min, (N, t_min.size)), warm_basis=warm)
    infeasible = sol.status == INFEASIBLE
    gap = np.where(sol.status == OPTIMAL, np.maximum(sol.gap, 0.0), 0.0)
    return sol.eta, gap, sol.basis, infeasible


def _solve_2_min_force(G_perp, t_part, fy, t_min, warm):
    N = G_perp.shape[0]
    sol = min_norm_tension_batch(G_perp, t_part, np.broadcast_to(t_min, (N, t_min.size)))
    return sol.eta, sol.gap, None, ~sol.feasible


_SOLVERS: dict[str, _Solver] = {
    "inf": _solve_inf,
    "2": _solve_2,
    "inf-min-force": _solve_inf_min_force,
    "2-min-force": _solve_2_min_force,
}


# --------------------------------------------------------------------------------------
# the shared core
# --------------------------------------------------------------------------------------
def _core(G, tau, rank, G_pinv, G_perp, fy, t_min, method, warm, range_rtol) -> BatchAllocationResult:
    """Allocation for a stack whose null spaces are known. G is (N, n, m) or (n, m)."""
    N, n = tau.shape
    m = G_pinv.shape[-2]
    shared = G.ndim == 2
    G_pinv_b = np.broadcast_to(G_pinv, (N, m, n)) if G_pinv.ndim == 2 else G_pinv
    G_perp_b = np.broadcast_to(G_perp, (N,) + G_perp.shape[-2:]) if G_perp.ndim == 2 else G_perp
    rank_b = np.broadcast_to(rank, (N,)).astype(int)
    rho_max = G_perp_b.shape[2]

    t_part = np.einsum("nmj,nj->nm", G_pinv_b, tau)
    if shared:
        residual = tau - t_part @ G.T
        g_norm = np.full(N, np.linalg.norm(G))
    else:
        residual = tau - np.einsum("nim,nm->ni", G, t_part)
        g_norm = np.linalg.norm(G, axis=(1, 2))
    range_residual = np.linalg.norm(residual, axis=1)
    # G of full row rank has range ℝⁿ: its residual is the round-off of G G⁺ τ, which grows
    # with cond(G) (~1e-7 relative at cond 1e9, where the range test would fail), never a
    # left-null-space component of τ; below full rank that component is measured directly
    deficient = np.nonzero(rank_b < n)[0]
    if deficient.size:
        range_residual[deficient] = _left_null_part(G if shared else G[deficient], tau[deficient], rank_b[deficient])
    out_of_range = (range_residual > range_rtol * (np.linalg.norm(tau, axis=1) + g_norm * fy.max())) \
        & (rank_b < n)

    eta = np.zeros((N, rho_max))
    gap = np.zeros(N)
    basis = np.full((N, rho_max + 1), -1, dtype=np.intp)
    infeasible = np.zeros(N, dtype=bool)
    solver = _SOLVERS[method]
    for r in np.unique(rank_b):
        rho = m - int(r)
        idx = np.flatnonzero(rank_b == r) if not shared else np.arange(N)
        if rho == 0:
            if method in _MIN_FORCE:  # the unique allocation must itself be taut
                infeasible[idx] = _slack(t_part[idx], t_min, fy.max())
            continue
        Gq = G_perp_b[idx, :, :rho]
        if r == 0:
            # G = 0: t is free; t_d (inf, 2) or t_min (min-force, optimal for both norms)
            target = 0.5 * fy if method in ("inf", "2") else t_min
            eta[idx, :rho] = least_squares_eta(Gq, target)
            continue
        w = None
        if warm is not None and warm.shape[1] == rho + 1:  # one basis for all, or one per problem
            w = warm[idx] if warm.shape[0] == N > 1 else np.broadcast_to(warm, (idx.size, rho + 1))
        e, g, bas, inf = solver(Gq, t_part[idx], fy, t_min, w)
        if inf.any():
            # no η gives t ≥ t_min: fall back to the best achievable saturation (η∞*)
            sub = np.flatnonzero(inf)
            e = e.copy()
            e2, g2, _, _ = _solve_inf(Gq[sub], t_part[idx[sub]], fy, None, None)
            e[sub] = e2
            g = g.copy()
            g[sub] = g2
            bas = None if bas is None else bas.copy()
            if bas is not None:
                bas[sub] = -1
        eta[idx, :rho] = e
        gap[idx] = g
        infeasible[idx] = inf
        if bas is not None:
            basis[idx, : rho + 1] = bas

    tensions = t_part + np.einsum("nmp,np->nm", G_perp_b, eta)
    saturation = _saturation(tensions, fy)  # fy checked by _check_forces
    margin = _margin(tensions, fy)
    status = np.full(N, AllocationStatus.OK.value, dtype="<U12")
    status[saturation > 1.0] = AllocationStatus.SATURATED.value
    status[infeasible] = AllocationStatus.INFEASIBLE.value
    status[out_of_range] = AllocationStatus.OUT_OF_RANGE.value
    if logger.isEnabledFor(logging.DEBUG):
        logger.debug("allocated %d problems with %r: %s", N, method, dict(zip(*np.unique(status, return_counts=True))))
    return BatchAllocationResult(
        tensions=tensions,
        eta=eta,
        saturation=saturation,
        margin=margin,
        feasible=status == AllocationStatus.OK.value,
        status=status,
        method=method,
        rank=np.array(rank_b),
        G_pinv=np.array(G_pinv_b),
        G_perp=np.array(G_perp_b),
        range_residual=range_residual,
        optimality_gap=gap,
        active_set=basis,
    )


def _left_null_part(G: np.ndarray, tau: np.ndarray, rank: np.ndarray) -> np.ndarray:
    """``‖U_⊥ᵀ τ_k‖`` for K problems: the part of each τ outside the range of its
    rank-deficient G, with ``U_⊥`` the left singular vectors beyond the rank (orthonormal,
    so accurate to ~ε‖τ‖ whatever the conditioning of G's retained singular values).
    ``G`` is one (n, m) matrix for all, or (K, n, m); ``tau`` (K, n); ``rank`` (K,).
    ``τ − G G⁺ τ`` through the explicit pseudo-inverse carries round-off ~ε cond ‖τ‖: a
    rank-2 G of three rows with σ₂/σ₁ = 2e-9 had called 15 of 50 produced τ = G t₀ out of
    range."""
    U = np.linalg.svd(G, full_matrices=True)[0]  # one SVD for a shared G
    proj = tau @ U if U.ndim == 2 else np.einsum("kij,ki->kj", U, tau)  # rows: (Uᵀ τ_k)ᵀ
    beyond = np.arange(tau.shape[1])[None, :] >= np.asarray(rank)[:, None]
    return np.linalg.norm(np.where(beyond, proj, 0.0), axis=1)


def _core_single(G, tau, rank, G_pinv, G_perp, fy, t_min, method, warm, range_rtol) -> AllocationResult:
    """:func:`_core` for one problem with 1-D arrays (a control loop calls it per step)."""
    m, rho = G_perp.shape
    t_part = G_pinv @ tau
    # full row rank: τ is in the range whatever the round-off of G G⁺ τ (see _core)
    deficient = rank < G.shape[0]
    range_residual = float(_left_null_part(G, tau[None, :], np.array([rank]))[0]) if deficient \
        else float(np.linalg.norm(tau - G @ t_part))
    out_of_range = deficient and \
        range_residual > range_rtol * (float(np.linalg.norm(tau)) + float(np.linalg.norm(G)) * float(fy.max()))
    gap = 0.0
    basis: tuple[int, ...] = ()
    infeasible = False
    if rho == 0:
        eta = np.zeros(0)
        # the unique allocation t = G⁻¹τ must itself be taut for the min-force methods
        infeasible = method in _MIN_FORCE and bool(_slack(t_part, t_min, fy.max()))
    elif rank == 0:
        eta = G_perp.T @ (0.5 * fy if method in ("inf", "2") else t_min)
    else:
        w = warm if (warm is not None and warm.shape[1] == rho + 1) else None
        e, g, bas, inf = _SOLVERS[method](G_perp[None], t_part[None], fy, t_min, w)
        if inf[0]:
            e, g, bas, _ = _solve_inf(G_perp[None], t_part[None], fy, None, None)
            bas = None
            infeasible = True
        eta = e[0]
        gap = float(g[0])
        if bas is not None and bas[0, 0] >= 0:
            basis = tuple(int(j) for j in bas[0])
    tensions = t_part + G_perp @ eta
    saturation = float(_saturation(tensions, fy))
    margin = float(_margin(tensions, fy))
    if out_of_range:
        status = AllocationStatus.OUT_OF_RANGE
    elif infeasible:
        status = AllocationStatus.INFEASIBLE
    elif saturation > 1.0:
        status = AllocationStatus.SATURATED
    else:
        status = AllocationStatus.OK
    return AllocationResult(
        tensions=tensions, eta=eta, saturation=saturation, margin=margin,
        feasible=status is AllocationStatus.OK, status=status, method=method, rank=int(rank),
        G_pinv=G_pinv, G_perp=G_perp, range_residual=range_residual, optimality_gap=gap,
        active_set=basis, message=_message(status, saturation, method),
    )


# --------------------------------------------------------------------------------------
# public API
# --------------------------------------------------------------------------------------
def allocate(
    G: np.ndarray,
    tau: np.ndarray,
    yield_force: float | np.ndarray,
    method: str = "inf",
    min_tension: float | np.ndarray | None = None,
    *,
    warm_start: AllocationResult | None = None,
    range_rtol: float = RANGE_RTOL,
) -> AllocationResult:
    """Tendon tensions ``t = G⁺τ + G⊥η`` with η chosen by one minimizer of seed §4.

    Parameters
    ----------
    G : array_like, shape (n, m)
        Tendon coupling matrix (``n ≤ m``); ``τ = G t`` (seed eq. 1).
    tau : array_like, shape (n,)
        Generalized force τ (N·m for angles, N for positions).
    yield_force : float or array_like, shape (m,)
        Yield forces ``f_y`` (> 0, N); ``D = diag(2/f_yi)``, ``t_d = f_y/2``.
    method : {"inf", "2", "inf-min-force", "2-min-force"}
        ``"inf"``: η∞* = argmin ‖D t − e‖∞ (seed §4; ``= argmin ‖t − t_d‖∞`` for uniform
        tendons), the largest saturation margin. ``"2"``: η₂* = G⊥ᵀ t_d =
        argmin ‖t − t_d‖₂. ``"inf-min-force"``: η∞† = argmin ‖t‖∞ s.t. t ≥ t_min.
        ``"2-min-force"``: η₂† = argmin ‖t‖₂ s.t. t ≥ t_min.
    min_tension : float or array_like, shape (m,), optional
        Tautness bound ``t_min`` (0 ≤ t_min < f_y, N); required by the min-force methods
        and only allowed with them.
    warm_start : AllocationResult, optional
        A previous result of the same LP method (``"inf"``, ``"inf-min-force"``) for a
        nearby (G, τ), e.g. the last control step: its optimal basis starts the simplex
        method (it is discarded when not dual feasible for the new G). Ignored by the
        closed forms; the result is the same, only faster.
    range_rtol : float
        Relative tolerance of the range test ``‖(I − GG⁺)τ‖₂ ≤ range_rtol (‖τ‖₂ +
        ‖G‖_F max f_y)``, made only when G is rank deficient (numerical rank < n): a G of
        full row rank produces every τ.

    Returns
    -------
    AllocationResult
        Never raises for an infeasible request: ``status`` says ``"out_of_range"``
        (τ ∉ range G; the projection of τ is allocated), ``"infeasible"`` (no η gives
        t ≥ t_min; the η∞* allocation is returned), ``"saturated"`` (S > 1) or ``"ok"``.

    Raises
    ------
    ValueError
        Wrong shapes, non-finite entries, unknown method, ``yield_force ≤ 0``, a
        ``min_tension`` outside ``[0, f_y)``, given for a non-min-force method or missing
        for a min-force one.

    Examples
    --------
    Seed system 1 (``G₁ = r[1, −1]``, r = 0.1 m) carrying τ = 0.5 N·m: ``t = f_y/2 ± τ/(2r)``
    and ``S = |τ|/(r f_y)``.

    >>> import numpy as np
    >>> res = allocate(np.array([[0.1, -0.1]]), np.array([0.5]), 10.0)
    >>> np.round(res.tensions, 12), round(res.saturation, 12), str(res.status)
    (array([7.5, 2.5]), 0.5, 'ok')
    """
    _check_method(method, min_tension)
    Ga = _as_finite(G, "G")
    if Ga.ndim != 2 or Ga.shape[0] < 1 or Ga.shape[1] < Ga.shape[0]:
        raise ValueError(f"G must be a 2-D array of shape (n, m) with 1 ≤ n ≤ m, got shape {Ga.shape}")
    n, m = Ga.shape
    ta = _as_finite(tau, "tau")
    if ta.shape != (n,):
        raise ValueError(f"tau must have shape ({n},) to match G of shape {Ga.shape}, got shape {ta.shape}")
    fy, tmin = _check_forces(yield_force, min_tension, m)
    rr = _check_range_rtol(range_rtol)
    warm = None
    if warm_start is not None:
        if not isinstance(warm_start, AllocationResult):
            raise ValueError(f"warm_start must be an AllocationResult or None, got {type(warm_start).__name__}")
        if warm_start.method == method and warm_start.active_set:
            warm = np.array(warm_start.active_set, dtype=np.intp)[None, :]
    rank, G_pinv, G_perp = range_and_null_space(Ga)
    G_perp = clean_null_space(Ga, G_pinv, G_perp)
    return _core_single(Ga, ta, rank, G_pinv, G_perp, fy, tmin, method, warm, rr)


def allocate_batch(
    G_stack: np.ndarray,
    tau_stack: np.ndarray,
    yield_force: float | np.ndarray,
    method: str = "inf",
    min_tension: float | np.ndarray | None = None,
    *,
    range_rtol: float = RANGE_RTOL,
    G_index: np.ndarray | None = None,
    warm_basis: np.ndarray | None = None,
) -> BatchAllocationResult:
    """:func:`allocate` for ``N`` problems at once (a path grid, a saturation map).

    The null spaces come from one batched SVD (same rank rule as
    :func:`tens_ocp.linalg.range_and_null_space`) and the LPs are solved by one
    vectorized simplex run, so the cost per problem is a few microseconds.

    Parameters
    ----------
    G_stack : array_like, shape (N, n, m) or (n, m)
        Coupling matrices ``G_k``; a single (n, m) matrix is shared by all τ.
    tau_stack : array_like, shape (N, n)
        Generalized forces ``τ_k``.
    yield_force, method, min_tension, range_rtol
        As in :func:`allocate` (the same for every problem).
    G_index : array_like of int, shape (N,), optional
        Problem k uses ``G_stack[G_index[k]]`` (G_stack of shape (K, n, m)): the null
        spaces are computed once per matrix, not once per problem (several τ at one path
        point).
    warm_basis : array_like of int, shape (N, ρ + 1), optional
        A starting basis of the min-max LP per problem (methods ``"inf"`` and
        ``"inf-min-force"``; in the numbering of ``active_set``), e.g. the tendons known to
        be saturated at the optimum. Bases that are not dual feasible for their problem are
        replaced by a cold start, so it changes the pivots taken, not the optimum.

    Returns
    -------
    BatchAllocationResult
        Arrays with leading axis N: ``tensions`` (N, m), ``eta`` (N, ρ_max),
        ``saturation``, ``margin``, ``feasible``, ``status``, ``range_residual``,
        ``optimality_gap`` (N,), ``rank`` (N,), ``G_pinv`` (N, m, n), ``G_perp``
        (N, m, ρ_max), ``active_set`` (N, ρ_max + 1); ``result[k]`` is the
        :class:`AllocationResult` of problem k.

    Raises
    ------
    ValueError
        As :func:`allocate`, and when the leading dimensions of the stacks differ.
    """
    _check_method(method, min_tension)
    Ga = _as_finite(G_stack, "G_stack")
    if Ga.ndim not in (2, 3) or Ga.shape[-2] < 1 or Ga.shape[-1] < Ga.shape[-2]:
        raise ValueError(
            f"G_stack must have shape (N, n, m) or (n, m) with 1 ≤ n ≤ m, got shape {Ga.shape}"
        )
    n, m = Ga.shape[-2:]
    ta = _as_finite(tau_stack, "tau_stack")
    if ta.ndim != 2 or ta.shape[1] != n:
        raise ValueError(f"tau_stack must have shape (N, {n}) to match G_stack of shape {Ga.shape}, got shape {ta.shape}")
    N = ta.shape[0]
    if G_index is not None:
        idx = np.asarray(G_index)
        if Ga.ndim != 3 or idx.shape != (N,) or not np.issubdtype(idx.dtype, np.integer) \
                or (N and not (0 <= idx.min() and idx.max() < Ga.shape[0])):
            raise ValueError(f"G_index must hold one index into the {Ga.shape[0] if Ga.ndim == 3 else 0} "
                             f"matrices of G_stack per row of tau_stack ({N}), got {G_index!r}")
    elif Ga.ndim == 3 and Ga.shape[0] != N:
        raise ValueError(f"G_stack has {Ga.shape[0]} matrices but tau_stack has {N} rows; they must match")
    fy, tmin = _check_forces(yield_force, min_tension, m)
    rr = _check_range_rtol(range_rtol)
    warm = None
    if warm_basis is not None:
        warm = np.asarray(warm_basis)
        if warm.ndim != 2 or warm.shape[0] != N or not np.issubdtype(warm.dtype, np.integer):
            raise ValueError(f"warm_basis must be an integer array with one row per problem ({N}), "
                             f"got shape {warm.shape}")
    if Ga.ndim == 2:
        rank, G_pinv, G_perp = range_and_null_space(Ga)
        G_perp = clean_null_space(Ga, G_pinv, G_perp)
        return _core(Ga, ta, np.array(rank), G_pinv, G_perp, fy, tmin, method, warm, rr)
    ns = batch_range_and_null_space(Ga)
    G_perp = clean_null_space(Ga, ns.G_pinv, ns.G_perp)
    if G_index is not None:
        return _core(Ga[idx], ta, ns.rank[idx], ns.G_pinv[idx], G_perp[idx], fy, tmin, method, warm, rr)
    return _core(Ga, ta, ns.rank, ns.G_pinv, G_perp, fy, tmin, method, warm, rr)
