"""Tendon force allocation inside a control loop: one (G, τ) per step, state kept.

:func:`~tens_ocp.allocation.allocate` decomposes every ``G`` from scratch (an SVD) and
validates every argument, which costs a few hundred microseconds per call. Along a
trajectory ``G(q(t))`` changes little from one control step to the next and the optimal
LP basis of the min-max allocation usually does not change at all. :class:`RealTimeAllocator`
uses both facts; its result is the one of :func:`allocate` for the same ``(G, τ, method)``.

One step with a full-row-rank, well-conditioned ``G`` (n × m, ``ρ = m − n``):

1. ``C = G Gᵀ = Rᵀ R`` (Cholesky, LAPACK ``potrf``) and an estimate of ``cond₁(C)``
   (``pocon``). ``cond₁(C) > COND_MAX`` (``G`` near rank loss) or a failed Cholesky sends
   the step to :func:`allocate`'s SVD path, which decides the rank and handles
   out-of-range τ exactly.
2. The null-space basis is carried over: the previous basis ``N₀`` is projected onto
   null(G), ``N₁ = N₀ − Gᵀ C⁻¹ G N₀``, and re-orthonormalised by a Cholesky QR,
   ``N = N₁ R₁⁻¹`` with ``R₁ᵀR₁ = N₁ᵀN₁``. With principal angles ``φ_k`` between the old
   and new null spaces, ``tr(N₁ᵀN₁) = ρ − Σ sin² φ_k``; the update is used only while
   ``Σ sin² φ_k ≤ 1/2``, so ``σ_min(N₁)² ≥ 1/2`` and the Cholesky QR loses no accuracy.
   Otherwise (a jump in G) the basis is recomputed from a QR decomposition of ``Gᵀ``.
   The basis then varies continuously along the trajectory, and so does
   ``η = G⊥ᵀ t`` (seed eq. 2 with ``G⊥ᵀ G⁺ = 0``).

   The basis is computed only when it is needed: the ``"fast"`` and ``"pivot"`` routes of
   step 3 work in the tension space. The allocator keeps an *anchor* basis (of the last
   step that computed one); a step whose route needs a basis (``"solve"``), and a result
   whose ``eta`` or ``G_perp`` is read (first access, then cached; the result keeps a copy
   of its ``G`` and the Cholesky factor of ``G Gᵀ``), projects the anchor of that step as
   above, and the new basis becomes the anchor if it belongs to a newer step. When no
   basis was computed for ``basis_refresh`` steps (default :data:`BASIS_REFRESH` = 50) the
   step computes one anyway, so that the anchor stays close and the guard rarely fails:
   along the helix-mcmp tracking loop at 10 kHz, ``Σ sin² φ_k`` between the anchor and the
   current null space stayed below 0.012 with 50 steps (0.12 with 200; it exceeded 1/2
   without refresh). A result's basis depends only on the anchor at its step, not on when
   it is read; the ``"solve"`` route runs the exact solver in the coordinates of its
   basis, so where the LP minimizer is not unique its tensions may depend on the anchor
   (the optimal value does not).
3. The minimizer of seed §4:

   ``"2"``
       closed form ``t = t_d + Gᵀ C⁻¹ (τ − G t_d)`` (``= G⁺τ + G⊥G⊥ᵀ t_d``, Corollary 2).
   ``"inf"``, ``"inf-min-force"``
       the previous optimal basis — ``ρ + 1`` active lines ``a_j t_{i_j} + c_j = w_j θ``
       on distinct tendons ``I`` (for η∞*: ``±(D t − e)_i = θ``; for η∞†: ``t_i = θ`` or
       ``t_i = t_min,i``) — is evaluated in the *tension space*, without any null-space
       basis: with ``J`` the other ``n − 1`` tendons, ``G t = τ`` becomes the n × n system

       .. math::  \\bigl[G_J \\;\\; Σ_{j∈B} g_{i_j} w_j / a_j\\bigr] \\begin{bmatrix} t_J \\\\ θ
                  \\end{bmatrix} = τ + Σ_{j∈B} g_{i_j} c_j / a_j = M x,

       and the LP multipliers follow from ``Mᵀ ν = e_n``, ``λ_j = g_{i_j}ᵀ ν / a_j``
       (stationarity of ``θ + Σ λ_j (a_j t_{i_j} + c_j − w_j θ) − νᵀ(G t − τ)``). The
       basis is accepted when it is certified optimal with the same test as the exact
       solver (:data:`~tens_ocp.allocation.minmax.CERT_RTOL`): every line feasible,
       ``λ ≥ 0`` and the duality gap ``θ(t) − (λᵀc_B + νᵀτ)`` at round-off.
   ``"2-min-force"``
       the previous active set ``A`` (tendons at ``t_min``) gives ``t_A = t_min,A``,
       ``t_F = G_Fᵀ ν`` with ``G_F G_Fᵀ ν = τ − G_A t_min,A``; accepted when ``t_F ≥ t_min,F``
       and the multipliers ``μ_A = t_min,A − G_Aᵀ ν ≥ 0`` (the KKT conditions of the strictly
       convex QP, so the solution is its unique minimizer; tolerance
       :data:`~tens_ocp.allocation.least_squares.KKT_RTOL`).

   When the certificate of an LP basis fails but its multipliers stay ``λ ≥ 0`` (the
   active set changed by a line or two), dual simplex pivots in the same tension-space
   form follow (the exchange step of the exact solver: the most violated line enters, the
   ratio test ``min λ_l / d_l`` picks the one that leaves), each new basis factored
   afresh and certified with the same test, at most ``_MAX_PIVOTS`` of them. Otherwise,
   or when the pivots do not certify, the exact solver of :func:`allocate` runs on the
   updated null space (warm-started from the previous basis); it is the same solver, only
   ``G⁺``, ``G⊥`` come from step 2 instead of an SVD.

Routes of a step (``RealTimeAllocation.route``): ``"fast"`` (closed form or certified
warm basis/active set), ``"pivot"`` (certified basis a few dual simplex pivots away from
the warm one), ``"solve"`` (exact LP/QP solver on the updated null space) and
``"exact"`` (:func:`allocate` itself, for a rank-deficient ``G`` or ``cond₁(GGᵀ) >
cond_max``; the next well-conditioned step starts a fresh null-space basis).

Agreement with :func:`allocate`: the tensions of ``"2"`` and ``"2-min-force"`` (unique
minimizers) and the optimal values ``S`` of ``"inf"`` and ``max t`` of ``"inf-min-force"``
agree to the certificate tolerances (1e-9 relative; the minimizing tensions of the two LPs
need not be unique). For ``"2-min-force"`` the active-set solution is the more accurate of
the two: :func:`allocate`'s NNLS accepts its KKT conditions at 1e-9 relative, and its
tensions were measured up to 7.5e-11 relative away from the exact minimizer.
``η`` is expressed in the allocator's own basis ``RealTimeAllocation.G_perp``, not in
:func:`allocate`'s SVD basis; the statuses are those of :func:`allocate`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack

from .core import RANGE_RTOL, _as_finite, _slack, _check_forces, _check_method, _check_range_rtol, _core_single, allocate
from .least_squares import KKT_RTOL
from .minmax import CERT_RTOL, PIV_RTOL
from .nullspace import clean_null_space
from .result import AllocationResult, AllocationStatus
from .saturation import _margin

__all__ = ["RealTimeAllocator", "RealTimeAllocation", "COND_MAX", "BASIS_REFRESH"]

#: Largest accepted 1-norm condition estimate of ``C = G Gᵀ`` (``cond(G)`` up to ~1e3).
#: ``G⁺τ = Gᵀ C⁻¹ τ`` through the normal equations has a relative error of about
#: ``eps · cond(C)`` ≈ 2e-10 there, below the 1e-9 agreement asked of the results; more
#: ill-conditioned steps take :func:`allocate`'s SVD path.
COND_MAX = 1e6
# The basis update is used while Σ sin² φ_k ≤ 1/2 (principal angles between consecutive
# null spaces): σ_min(N₁)² ≥ 1/2, so the Cholesky QR is accurate to a few ulp.
_MAX_SIN2 = 0.5

#: Steps after which the anchor null-space basis is recomputed even when no route needs it
#: (module docstring, 2), so that a lazy basis is projected from a nearby null space and the
#: guard ``Σ sin² φ_k ≤ 1/2`` rarely fails.
BASIS_REFRESH = 50
# A warm LP basis whose n × n matrix M has a reciprocal condition estimate (LAPACK gecon)
# below this is not trusted: x and ν would carry ~eps / rcond ≈ 1e-6 relative error, which
# the certificate could not be relied on to see. Bases the exact solver returns for
# cond(G) ≤ 1e3 are far better conditioned; a rejected basis only costs a re-solve.
_M_RCOND_MIN = 1e-10

# Dual simplex pivots tried from a warm basis before the exact solver takes the step. Along a
# trajectory the optimal basis changes by one or two lines at a time; each pivot (a fresh
# n × n LU) costs a few tens of µs against ~1 ms for the exact solver on the null space.
_MAX_PIVOTS = 8

# ‖·‖₁ of a small matrix: one LAPACK call (numpy's abs/sum(axis)/max costs several µs)
_dlange = lapack.get_lapack_funcs("lange", (np.zeros((1, 1)),))

_OK = AllocationStatus.OK
_SATURATED = AllocationStatus.SATURATED
_OUT_OF_RANGE = AllocationStatus.OUT_OF_RANGE
_INFEASIBLE = AllocationStatus.INFEASIBLE


def _null_space(G: np.ndarray, R: np.ndarray, N0: np.ndarray | None) -> np.ndarray:
    """Orthonormal basis of null(G) close to ``N0`` (module docstring, 2), read-only.

    ``R`` is the Cholesky factor of ``G Gᵀ``. ``N0`` (an orthonormal basis of a nearby
    null space, or None) is projected and re-orthonormalised by a Cholesky QR while the
    guard ``Σ sin² φ_k ≤ 1/2`` holds; otherwise the basis comes from a fresh QR of ``Gᵀ``.
    """
    if N0 is not None:
        Y, _ = lapack.dpotrs(R, G @ N0)
        N1 = N0 - G.T @ Y
        K = N1.T @ N1
        if K.trace() >= N0.shape[1] - _MAX_SIN2:
            R1, info = lapack.dpotrf(K)
            if info == 0:
                # N = N₁ R₁⁻¹ through the explicit inverse of the small triangle: a
                # triangular solve with m right-hand sides (trtrs) would be handed to
                # BLAS threads, whose wake-up costs far more than the solve
                R1inv, info = lapack.dtrtri(R1)
                if info == 0:
                    N = N1 @ R1inv
                    N.flags.writeable = False
                    return N
    # first step, or a jump: a fresh basis from the complete QR of Gᵀ
    Q = np.linalg.qr(G.T, mode="complete")[0]
    N = np.ascontiguousarray(Q[:, G.shape[0]:])
    N.flags.writeable = False
    return N


class _Anchor:
    """The allocator's current null-space basis ``N`` and the step it belongs to.

    Shared with the lazy results of later steps: the first read of a result's ``G_perp``
    makes that basis the anchor when it belongs to a newer step (module docstring, 2).
    ``N`` is None before the first basis and after an ``"exact"`` step.
    """

    __slots__ = ("N", "step")

    def __init__(self, N: np.ndarray | None, step: int) -> None:
        self.N = N
        self.step = step


class _LazyNullSpace:
    """What a result needs to compute its ``G_perp`` later: a private copy of ``G``, the
    Cholesky factor ``R`` of ``G Gᵀ``, the anchor basis of its step and the shared anchor."""

    __slots__ = ("G", "R", "N0", "step", "anchor")

    def __init__(self, G: np.ndarray, R: np.ndarray, anchor: _Anchor, step: int) -> None:
        self.G = G
        self.R = R
        self.N0 = anchor.N
        self.step = step
        self.anchor = anchor

    def basis(self) -> np.ndarray:
        """``_null_space`` from the anchor of the step; it becomes the anchor if newer."""
        N = _null_space(self.G, self.R, self.N0)
        anchor = self.anchor
        if anchor.step < self.step:
            anchor.N, anchor.step = N, self.step
        return N


class RealTimeAllocation:
    """Tendon tensions of one control step, ``t = G⁺τ + G⊥η`` (seed eq. 2).

    Read-only: every attribute is a property without a setter and the class has no
    ``__dict__``. ``eta`` and ``G_perp`` are computed on first access (the ``"fast"`` and
    ``"pivot"`` routes never need a null-space basis; see
    :mod:`tens_ocp.allocation.realtime`, "The null-space basis") and then cached, so
    repeated reads return the same arrays; the result holds a private copy of ``G`` for it.

    Attributes
    ----------
    tensions : ndarray, shape (m,)
        Tendon tensions ``t``, N.
    eta : ndarray, shape (ρ,)
        ``η = G⊥ᵀ t`` in the basis ``G_perp``.
    saturation : float
        Percent saturation ``S = ‖D t − e‖∞`` (seed eq. 3).
    margin : float
        Saturation margin ``γ = min_i min(t_i, f_yi − t_i)``, N (Corollary 1).
    status : AllocationStatus
        ``ok``, ``saturated``, ``out_of_range`` or ``infeasible``, as for :func:`allocate`.
    range_residual : float
        ``‖τ − G G⁺ τ‖₂`` (round-off unless τ is outside the range of G).
    optimality_gap : float
        Certified duality gap of the LP (``"inf"``: in units of S; ``"inf-min-force"``:
        N), the QP's complementarity for ``"2-min-force"`` (N², zero by construction on the
        ``"fast"`` route), 0 for ``"2"``.
    route : str
        ``"fast"``, ``"pivot"``, ``"solve"`` or ``"exact"`` (see
        :mod:`tens_ocp.allocation.realtime`).
    G_perp : ndarray, shape (m, ρ)
        Orthonormal basis of null(G) in which ``eta`` is expressed (read-only array).

    Parameters
    ----------
    tensions, eta, saturation, margin, status, range_residual, optimality_gap, route, G_perp
        The attributes above. ``eta`` and ``G_perp`` may be None when ``null_space`` is
        given.
    null_space : _LazyNullSpace, optional
        Computes ``G_perp`` on first access (internal to the allocator).
    """

    __slots__ = ("_t", "_eta", "_S", "_margin", "_status", "_residual", "_gap", "_route", "_N", "_lazy")

    def __init__(self, tensions: np.ndarray, eta: np.ndarray | None, saturation: float, margin: float,
                 status: AllocationStatus, range_residual: float, optimality_gap: float, route: str,
                 G_perp: np.ndarray | None, null_space: _LazyNullSpace | None = None) -> None:
        if G_perp is None and null_space is None:
            raise ValueError("RealTimeAllocation needs G_perp or a null_space to compute it from")
        self._t = tensions
        self._eta = eta
        self._S = saturation
        self._margin = margin
        self._status = status
        self._residual = range_residual
        self._gap = optimality_gap
        self._route = route
        self._N = G_perp
        self._lazy = null_space

    @property
    def tensions(self) -> np.ndarray:
        """Tendon tensions ``t``, N, shape (m,)."""
        return self._t

    @property
    def saturation(self) -> float:
        """Percent saturation ``S = ‖D t − e‖∞`` (seed eq. 3)."""
        return self._S

    @property
    def margin(self) -> float:
        """Saturation margin ``γ``, N (Corollary 1)."""
        return self._margin

    @property
    def status(self) -> AllocationStatus:
        """Status of the step, as for :func:`allocate`."""
        return self._status

    @property
    def range_residual(self) -> float:
        """``‖τ − G G⁺ τ‖₂``."""
        return self._residual

    @property
    def optimality_gap(self) -> float:
        """Certified duality gap of the LP, complementarity of the QP, 0 for ``"2"``."""
        return self._gap

    @property
    def route(self) -> str:
        """``"fast"``, ``"pivot"``, ``"solve"`` or ``"exact"``."""
        return self._route

    @property
    def G_perp(self) -> np.ndarray:
        """Orthonormal basis of null(G), shape (m, ρ), computed on first access."""
        if self._N is None:
            self._N = self._lazy.basis()
            self._lazy = None
        return self._N

    @property
    def eta(self) -> np.ndarray:
        """``η = G⊥ᵀ t`` in the basis :attr:`G_perp`, shape (ρ,), computed on first access."""
        if self._eta is None:
            self._eta = self.G_perp.T @ self._t
        return self._eta

    @property
    def feasible(self) -> bool:
        """``status is AllocationStatus.OK``."""
        return self._status is _OK

    def __repr__(self) -> str:
        return (f"RealTimeAllocation(tensions={self._t!r}, saturation={self._S!r}, margin={self._margin!r}, "
                f"status={self._status!r}, range_residual={self._residual!r}, "
                f"optimality_gap={self._gap!r}, route={self._route!r})")


class _Basis:
    """An LP basis in the tension space, as the matrices one step needs (module docstring, 3).

    With ``T`` (m × n) the map ``x = (t_J, θ) ↦ t``, ``t = T x − c̄`` (``T`` holds unit
    columns for the free tendons ``J`` and ``w/a`` on the active tendons ``I`` in its last
    column; ``c̄`` is ``c/a`` on ``I``, zero on ``J``), the basis matrix is ``M = G T`` and
    the right-hand side ``τ + G c̄``: both come from one product ``P Gᵀ`` with
    ``P = [Tᵀ; c̄ᵀ]``. ``Q = [D T; −D T; T; −T]`` gives ``y = Q x − off =
    [D t − 1; 1 − D t; t; f_y − t]`` in one product: ``S = max y[:2m]`` (the lines of
    η∞*), the margin ``γ = min y[2m:]``.
    Per-tendon vectors (``inv_a``, ``wa``, ``a``) are zero on ``J``.
    """

    __slots__ = ("lines", "tendons", "P", "Q", "off", "cbar", "inv_a", "wa", "pos")

    def __init__(self, lines, tendons, P, Q, off, cbar, inv_a, wa, pos) -> None:
        self.lines = lines  # tuple of the ρ + 1 line indices (allocate's numbering)
        self.tendons = tendons  # I, the tendon of each line, (ρ + 1,)
        self.P = P  # (n + 1, m): [Tᵀ; c̄ᵀ]
        self.Q = Q  # (4m, n): [D T; −D T; T; −T]
        self.off = off  # (4m,): [D c̄ + 1; −D c̄ − 1; c̄; −c̄ − f_y]
        self.cbar = cbar  # (m,): c/a on I
        self.inv_a = inv_a  # (m,): 1/a on I
        self.wa = wa  # (m,): w/a on I
        self.pos = pos  # (m,): column of each free tendon in M, −1 on I


class RealTimeAllocator:
    """Stateful :func:`~tens_ocp.allocation.allocate` for one (G, τ) per control step.

    Parameters
    ----------
    yield_force : float or array_like, shape (m,)
        Yield forces ``f_y`` (> 0, N); ``D = diag(2/f_yi)``, ``t_d = f_y/2``.
    method : {"inf", "2", "inf-min-force", "2-min-force"}
        The minimizer of seed §4, as in :func:`allocate`.
    min_tension : float or array_like, shape (m,), optional
        Tautness bound ``t_min`` (0 ≤ t_min < f_y, N) of the min-force methods.
    range_rtol : float
        Relative tolerance of the range test, as in :func:`allocate`.
    cond_max : float
        Largest condition estimate of ``G Gᵀ`` handled by the fast path (default
        :data:`COND_MAX`); beyond it a step uses :func:`allocate`'s SVD path.
    basis_refresh : int
        Steps after which the anchor null-space basis is recomputed although no route
        needed it (default :data:`BASIS_REFRESH`; 1 computes the basis at every step).

    Raises
    ------
    ValueError
        As :func:`allocate` for the method and the forces; ``m`` is the length of
        ``yield_force`` (or of ``min_tension``), or, when both are scalars, the number of
        columns of the first ``G`` passed to :meth:`step`.

    Notes
    -----
    Arguments are validated here; every step checks that G and τ are finite real arrays
    of the first step's shapes. See :mod:`tens_ocp.allocation.realtime` for the algorithm
    and tolerances.

    Examples
    --------
    >>> import numpy as np
    >>> alloc = RealTimeAllocator(10.0, "inf")
    >>> G = np.array([[0.1, -0.1]])
    >>> res = alloc.step(G, np.array([0.5]))
    >>> np.round(res.tensions, 12), round(res.saturation, 12), str(res.status)
    (array([7.5, 2.5]), 0.5, 'ok')
    """

    def __init__(
        self,
        yield_force: float | np.ndarray,
        method: str = "inf",
        min_tension: float | np.ndarray | None = None,
        *,
        range_rtol: float = RANGE_RTOL,
        cond_max: float = COND_MAX,
        basis_refresh: int = BASIS_REFRESH,
    ) -> None:
        _check_method(method, min_tension)
        self.method = method
        self._rr = _check_range_rtol(range_rtol)
        cm = float(cond_max)
        if not (np.isfinite(cm) and cm >= 1.0):
            raise ValueError(f"cond_max must be a finite number ≥ 1, got {cond_max!r}")
        self._rcond_min = 1.0 / cm
        self._yield_arg, self._tmin_arg = yield_force, min_tension
        sizes = {np.size(x) for x in (yield_force, min_tension) if x is not None and np.ndim(x) > 0}
        if len(sizes) > 1:
            raise ValueError(f"yield_force and min_tension have different lengths {sorted(sizes)}; "
                             "give one value per tendon for both (or scalars)")
        self._m: int | None = None
        self._n: int | None = None
        if sizes:
            self._configure(sizes.pop())
        else:  # scalars: check them now, expand them at the first step
            _check_forces(yield_force, min_tension, 1)
        refresh = int(basis_refresh)
        if refresh != basis_refresh or refresh < 1:
            raise ValueError(f"basis_refresh must be an integer ≥ 1 (steps), got {basis_refresh!r}")
        self._refresh = refresh
        self._counts = {"fast": 0, "pivot": 0, "solve": 0, "exact": 0}
        self._k = 0  # steps taken
        self.reset()

    # ----------------------------------------------------------------------------------
    # set-up
    # ----------------------------------------------------------------------------------
    def _configure(self, m: int) -> None:
        fy, tmin = _check_forces(self._yield_arg, self._tmin_arg, m)
        self._m = m
        self.yield_force = fy
        self.min_tension = tmin
        self._D = 2.0 / fy
        self._td = 0.5 * fy
        self._fy_max = float(fy.max())

    def _set_shape(self, G: np.ndarray, tau: np.ndarray) -> None:
        """Validate the first (G, τ) and fix the dimensions (n, m)."""
        res = allocate(G, tau, self._yield_arg if self._m is None else self.yield_force, self.method,
                       self._tmin_arg if self._m is None else self.min_tension, range_rtol=self._rr)
        n, m = res.G_pinv.shape[1], res.G_pinv.shape[0]
        if self._m is None:
            self._configure(m)
        self._n = n
        self._shape = (n, m)
        self._tau_shape = (n,)
        self._e_n = np.zeros(n)
        self._e_n[-1] = 1.0
        self._N_empty = np.zeros((m, 0))  # ρ = 0: null(G) = {0}
        self._N_empty.flags.writeable = False

    def reset(self) -> None:
        """Forget the trajectory state (null-space basis, LP basis, active set).

        The dimensions fixed by the first step stay.
        """
        # orthonormal basis of null(G) of a recent step; a new cell, so that results of
        # earlier steps read later cannot install their basis
        self._anchor = _Anchor(None, self._k)
        self._basis: _Basis | None = None  # LP basis ("inf", "inf-min-force")
        self._active: np.ndarray | None = None  # tendons at t_min ("2-min-force"), bool (m,)
        self._warm_lines: np.ndarray | None = None  # last basis as (1, ρ+1) for the solver

    @property
    def route_counts(self) -> dict[str, int]:
        """Number of steps taken by each route since construction."""
        return dict(self._counts)

    # ----------------------------------------------------------------------------------
    # one control step
    # ----------------------------------------------------------------------------------
    def step(self, G: np.ndarray, tau: np.ndarray) -> RealTimeAllocation:
        """Tensions for ``G t = τ`` chosen by the allocator's minimizer (seed §4).

        Parameters
        ----------
        G : ndarray, shape (n, m)
            Tendon coupling matrix of this step (seed eq. 1).
        tau : ndarray, shape (n,)
            Generalized force τ.

        Returns
        -------
        RealTimeAllocation
            Never raises for an infeasible request; ``status`` says what happened, as for
            :func:`allocate`.

        Raises
        ------
        ValueError
            Shapes different from the first step's, non-finite entries.
        """
        G = _as_finite(G, "G")
        tau = _as_finite(tau, "tau")
        if self._n is None:
            self._set_shape(G, tau)
        if G.shape != self._shape or tau.shape != self._tau_shape:
            raise ValueError(f"G and tau must have shapes {self._shape} and {self._tau_shape} "
                             f"(fixed by the first step), got {G.shape} and {tau.shape}; "
                             "use a new RealTimeAllocator for another model")
        out = self._step(G, tau)
        self._counts[out.route] += 1
        return out

    def _step(self, G: np.ndarray, tau: np.ndarray) -> RealTimeAllocation:
        self._k += 1
        C = G @ G.T
        R, info = lapack.dpotrf(C)
        if info != 0:
            return self._exact(G, tau)
        rcond, info = lapack.dpocon(R, _dlange("1", C))
        if not rcond >= self._rcond_min:  # also catches NaN
            return self._exact(G, tau)
        self._C = C  # ‖G‖_F² = tr C, for the range test
        self._R = R
        anchor = self._anchor
        n, m = self._shape
        if n == m:
            N = self._N_empty
        elif anchor.N is None or self._k - anchor.step >= self._refresh:
            N = self._new_anchor(G, R)  # refresh: the lazy bases stay close to the anchor
        else:
            N = None  # computed only if the route or the user needs it
        method = self.method
        if n == m:
            out = self._fast_square(G, tau, R, N)
        elif method == "2":
            out = self._fast_2(G, tau, R, N)
        elif method == "2-min-force":
            out = self._fast_2_min_force(G, tau, R, N) if self._active is not None else None
        else:
            out = self._fast_lp(G, tau, N) if self._basis is not None else None
        if out is None:
            out = self._solve(G, tau, R, N)
        return out

    # ----------------------------------------------------------------------------------
    # the pieces
    # ----------------------------------------------------------------------------------
    def _new_anchor(self, G: np.ndarray, R: np.ndarray) -> np.ndarray:
        """The null-space basis of this step from the anchor's; it becomes the anchor."""
        anchor = self._anchor
        N = _null_space(G, R, anchor.N)
        anchor.N, anchor.step = N, self._k
        return N

    def _finish(self, G, tau, t, N, S, gap, route: str = "fast", margin: float | None = None,
                infeasible: bool = False) -> RealTimeAllocation:
        """Range test and status (as :func:`allocate`) and the result object of a fast step."""
        if not S < math.inf:  # a fast solve broke down (the inputs are finite): the exact path
            return self._exact(G, tau)
        r = tau - G @ t
        residual = math.sqrt(r @ r)
        bound = self._rr * math.sqrt(tau @ tau)
        # the range test of allocate; ‖G‖_F is only needed when the residual is not tiny
        if residual > bound and residual > bound + self._rr * math.sqrt(self._C.trace()) * self._fy_max:
            status = _OUT_OF_RANGE
        elif infeasible:
            status = _INFEASIBLE
        elif S > 1.0:
            status = _SATURATED
        else:
            status = _OK
        if margin is None:
            margin = float(_margin(t, self.yield_force))
        if N is None:
            lazy = _LazyNullSpace(G.copy(), self._R, self._anchor, self._k)
            return RealTimeAllocation(t, None, S, margin, status, residual, gap, route, None, lazy)
        return RealTimeAllocation(t, N.T @ t, S, margin, status, residual, gap, route, N)

    def _fast_square(self, G, tau, R, N) -> RealTimeAllocation:
        """ρ = 0: ``t = G⁻¹ τ`` is the only allocation."""
        y, _ = lapack.dpotrs(R, tau)
        t = G.T @ y
        S = float(np.abs(self._D * t - 1.0).max())
        slack = self.min_tension is not None and bool(_slack(t, self.min_tension, self._fy_max))
        return self._finish(G, tau, t, N, S, 0.0, infeasible=slack)

    def _fast_2(self, G, tau, R, N) -> RealTimeAllocation:
        """η₂*: ``t = t_d + Gᵀ C⁻¹ (τ − G t_d)`` (Corollary 2)."""
        td = self._td
        y, _ = lapack.dpotrs(R, tau - G @ td)
        t = td + G.T @ y
        S = float(np.abs(self._D * t - 1.0).max())
        return self._finish(G, tau, t, N, S, 0.0)

    def _fast_lp(self, G, tau, N) -> RealTimeAllocation | None:
        """Warm LP basis evaluated and certified in the tension space (module docstring, 3).

        A basis that fails the certificate but stays dual feasible (``λ ≥ 0``) is handed to
        :meth:`_pivot`; None sends the step to :meth:`_solve`.
        """
        B = self._basis
        vertex = self._vertex(G, tau, B)
        if vertex is None:
            return None
        ok, t, S, gap, lam = self._certify(G, tau, B, vertex)
        if ok:
            return self._finish(G, tau, t, N, S, max(gap, 0.0), "fast", float(vertex[2][2 * self._m:].min()))
        if lam.min() >= -CERT_RTOL:
            return self._pivot(G, tau, N, B, vertex, lam)
        return None

    def _vertex(self, G, tau, B: _Basis):
        """Basic solution of ``B``: ``M x = τ + G c̄``, ``Mᵀ ν = e_n``, ``y = Q x − off``
        (``y = [D t − 1; 1 − D t; t; f_y − t]``).

        Returns ``(x, ν, y, lu, piv)``, or None when ``M`` is singular or its reciprocal
        condition estimate is below ``_M_RCOND_MIN``.
        """
        n = self._n
        X = B.P @ G.T  # (n + 1, n): the columns of M, then G c̄
        M = X[:n].T  # Fortran order
        anorm = _dlange("1", M)
        lu, piv, info = lapack.dgetrf(M)
        if info != 0:
            return None
        rc, info = lapack.dgecon(lu, anorm)
        if not rc >= _M_RCOND_MIN:
            return None
        x, _ = lapack.dgetrs(lu, piv, tau + X[n])
        nu, _ = lapack.dgetrs(lu, piv, self._e_n, trans=1)
        return x, nu, B.Q @ x - B.off, lu, piv

    def _certify(self, G, tau, B: _Basis, vertex):
        """The optimality certificate of the exact solver (:data:`CERT_RTOL`) for a vertex.

        ``λ_j = g_{i_j}ᵀ ν / a_j`` (zero on the free tendons), the bound
        ``λᵀc_B + νᵀτ = (Gᵀν)ᵀ c̄ + νᵀτ``, the value ``θ(t)`` of the tensions. Returns
        ``(certified, t, S, gap, λ)``.
        """
        x, nu, y, _, _ = vertex
        m = self._m
        t = y[2 * m: 3 * m]
        u = G.T @ nu
        lam = u * B.inv_a
        bound = float(u @ B.cbar + nu @ tau)
        S = float(y[: 2 * m].max())  # ‖D t − 1‖∞
        if self.method == "inf":
            value, violation, scale = S, 0.0, 1.0 + S
        else:
            value = float(t.max())
            r = self.min_tension - t
            violation = max(float(r.max()), 0.0)
            scale = 1.0 + max(abs(value), float(np.abs(r).max()))
        gap = value - bound
        tol = CERT_RTOL * scale
        ok = gap <= tol and violation <= tol and lam.min() >= -CERT_RTOL
        return ok, t, S, gap, lam

    def _pivot(self, G, tau, N, B: _Basis, vertex, lam) -> RealTimeAllocation | None:
        """Dual simplex pivots from a dual-feasible basis that lost primal feasibility.

        The exchange step of :func:`~tens_ocp.allocation.minmax.epigraph_simplex` in the
        tension space: the most violated line ``j`` (tendon ``i``, ``a_j t_i + c_j ≤ w_j θ``)
        enters; its linear part is ``Σ_l d_l (a_l e_{i_l}, −w_l)`` plus a combination
        ``Gᵀμ`` of the rows of ``G``, which gives ``Mᵀ μ = r`` (``r`` is ``a_j`` at the
        column of ``i`` when ``i ∈ J``, and ``a_j (w/a)_i − w_j`` last) and
        ``d_l = (a_j [i_l = i] − g_{i_l}ᵀ μ) / a_l``; the ratio test
        ``min_{d_l > 0} λ_l / d_l`` picks the leaving line, and λ stays ≥ 0. Every new
        basis is factored afresh and certified as on the ``"fast"`` route. None (the exact
        solver then runs) after ``_MAX_PIVOTS`` pivots, for a basis with two lines on one
        tendon, an ill-conditioned ``M``, a lost dual feasibility or no positive pivot
        (``"inf-min-force"``: possibly infeasible, which the exact solver decides).
        """
        n, m = self._shape
        for _ in range(_MAX_PIVOTS):
            x, nu, y, lu, piv = vertex
            j = self._entering(y, x[n - 1])
            if j < 0:
                return None
            i = j % m
            a_j, w_j = self._line_coefficients(j)
            r = np.zeros(n)
            if B.pos[i] >= 0:
                r[B.pos[i]] = a_j
            r[n - 1] = a_j * B.wa[i] - w_j
            mu, _ = lapack.dgetrs(lu, piv, r, trans=1)
            d_full = (G.T @ mu) * B.inv_a
            d = a_j * B.inv_a[i] * (B.tendons == i) - d_full[B.tendons]
            pos = d > PIV_RTOL * float(np.abs(d).max())
            if not pos.any():
                return None
            ratio = np.divide(np.maximum(lam[B.tendons], 0.0), d, out=np.full(d.size, np.inf), where=pos)
            leave = int(ratio.argmin())
            lines = list(B.lines)
            lines[leave] = j
            B = self._make_basis(tuple(lines))
            if B is None:
                return None
            vertex = self._vertex(G, tau, B)
            if vertex is None:
                return None
            ok, t, S, gap, lam = self._certify(G, tau, B, vertex)
            if ok:
                self._basis = B
                self._warm_lines = np.array(B.lines, dtype=np.intp)[None, :]
                return self._finish(G, tau, t, N, S, max(gap, 0.0), "pivot", float(vertex[2][2 * m:].min()))
            if not lam.min() >= -CERT_RTOL:
                return None
        return None

    def _entering(self, y, theta: float) -> int:
        """The most violated line at a vertex (allocate's line numbering), −1 if none."""
        m = self._m
        if self.method == "inf":
            # y[:2m] holds the lines D_i t_i − 1 ≤ θ (i) and 1 − D_i t_i ≤ θ (m + i)
            j = int(y[: 2 * m].argmax())
            excess = y[j] - theta
        else:
            t = y[2 * m: 3 * m]  # lines t_i ≤ θ (i) and t_min,i − t_i ≤ 0 (m + i)
            r = self.min_tension - t
            hi, lo = int(t.argmax()), int(r.argmax())
            j, excess = (hi, t[hi] - theta) if t[hi] - theta >= r[lo] else (m + lo, r[lo])
        return j if excess > 0.0 else -1

    def _line_coefficients(self, j: int) -> tuple[float, float]:
        """``(a_j, w_j)`` of line ``j``: ``a_j t_i + c_j ≤ w_j θ`` (see :meth:`_make_basis`)."""
        m = self._m
        i = j % m
        if self.method == "inf":
            return (self._D[i], 1.0) if j < m else (-self._D[i], 1.0)
        return (1.0, 1.0) if j < m else (-1.0, 0.0)

    def _fast_2_min_force(self, G, tau, R, N) -> RealTimeAllocation | None:
        """η₂† from the previous active set, accepted when its KKT conditions hold."""
        A = self._active
        tmin = self.min_tension
        if A.any():
            F = ~A
            GF, GA = G[:, F], G[:, A]
            CF = GF @ GF.T
            RF, info = lapack.dpotrf(CF)
            if info != 0:
                return None
            rc, info = lapack.dpocon(RF, _dlange("1", CF))
            if not rc >= self._rcond_min:
                return None
            nu, _ = lapack.dpotrs(RF, tau - GA @ tmin[A])
            t = tmin.copy()
            t[F] = GF.T @ nu
            mu_min = float((tmin[A] - GA.T @ nu).min())
        else:
            nu, _ = lapack.dpotrs(R, tau)
            t = G.T @ nu
            mu_min = 0.0
        scale = 1.0 + float(np.abs(t).max())
        slack_min = float((t - tmin).min())
        if not (slack_min >= -KKT_RTOL * scale and mu_min >= -KKT_RTOL * scale):
            return None
        S = float(np.abs(self._D * t - 1.0).max())
        return self._finish(G, tau, t, N, S, 0.0)

    # ----------------------------------------------------------------------------------
    # slow routes
    # ----------------------------------------------------------------------------------
    def _solve(self, G, tau, R, N) -> RealTimeAllocation:
        """The exact solver of :func:`allocate` on the updated null space, warm-started."""
        n, m = self._shape
        if N is None:
            N = self._new_anchor(G, R)
        Y, _ = lapack.dpotrs(R, G)  # C⁻¹ G = (G⁺)ᵀ
        G_pinv = np.ascontiguousarray(Y.T)
        G_perp = clean_null_space(G, G_pinv, N)
        res = _core_single(G, tau, n, G_pinv, G_perp, self.yield_force, self.min_tension, self.method,
                           self._warm_lines, self._rr)
        t = res.tensions
        if not np.isfinite(t).all():
            return self._exact(G, tau)
        self._remember(res, N.shape[1])
        return RealTimeAllocation(t, N.T @ t, res.saturation, res.margin, res.status, res.range_residual,
                                  res.optimality_gap, "solve", N)

    def _exact(self, G, tau) -> RealTimeAllocation:
        """:func:`allocate` itself (validates the input: raises for non-finite entries)."""
        res = allocate(G, tau, self.yield_force, self.method, self.min_tension, range_rtol=self._rr)
        self._anchor.N = None  # the next well-conditioned step starts a fresh basis
        self._anchor.step = self._k
        self._remember(res, self._shape[1] - self._shape[0] if res.rank == self._shape[0] else -1)
        return RealTimeAllocation(res.tensions, res.eta, res.saturation, res.margin, res.status,
                                  res.range_residual, res.optimality_gap, "exact", res.G_perp)

    def _remember(self, res: AllocationResult, rho: int) -> None:
        """Keep the optimal basis / active set of an exact solve for the next step."""
        self._basis = None
        self._warm_lines = None
        self._active = None
        if rho < 0 or res.status is _INFEASIBLE:
            return
        if self.method == "2-min-force":
            tmin = self.min_tension
            self._active = res.tensions - tmin <= KKT_RTOL * (1.0 + float(np.abs(res.tensions).max()))
            if int((~self._active).sum()) < self._shape[0]:
                self._active = None
            return
        if self.method == "2" or len(res.active_set) != rho + 1 or rho == 0:
            return
        lines = res.active_set
        self._warm_lines = np.array(lines, dtype=np.intp)[None, :]
        self._basis = self._make_basis(lines)

    def _make_basis(self, lines: tuple[int, ...]) -> _Basis | None:
        """Tension-space data of an LP basis; None when two lines share a tendon."""
        n, m = self._shape
        ln = np.array(lines, dtype=np.intp)
        tendons = ln % m
        active = np.zeros(m, dtype=bool)
        active[tendons] = True
        if np.count_nonzero(active) != tendons.size:
            return None
        upper = ln < m
        if self.method == "inf":
            # ±(D_i t_i − 1) ≤ θ: a = ±D_i, c = ∓1, w = 1
            sigma = np.where(upper, 1.0, -1.0)
            a = sigma * self._D[tendons]
            c = -sigma
            w = np.ones(tendons.size)
        else:
            # t_i ≤ θ (a = 1, c = 0, w = 1) or t_min,i − t_i ≤ 0 (a = −1, c = t_min,i, w = 0)
            a = np.where(upper, 1.0, -1.0)
            c = np.where(upper, 0.0, self.min_tension[tendons])
            w = np.where(upper, 1.0, 0.0)
            if not upper.any():
                return None
        free = np.flatnonzero(~active)
        P = np.zeros((n + 1, m))
        P[np.arange(n - 1), free] = 1.0
        P[n - 1, tendons] = w / a
        P[n, tendons] = c / a
        T = P[:n].T
        cbar = P[n].copy()
        DT = self._D[:, None] * T
        Q = np.concatenate([DT, -DT, T, -T])
        dc = self._D * cbar + 1.0
        off = np.concatenate([dc, -dc, cbar, -cbar - self.yield_force])
        inv_a = np.zeros(m)
        inv_a[tendons] = 1.0 / a
        pos = np.full(m, -1, dtype=np.intp)
        pos[free] = np.arange(n - 1)
        return _Basis(tuple(int(j) for j in ln), tendons, P, Q, off, cbar, inv_a, P[n - 1].copy(), pos)
