"""Direct collocation of the free-final-time minimum-time problem, solved by Ipopt.

The time-domain optimal control problem (seed §5, "Minimum-time solution", with the
path-following dynamics in the form of ERRATA §5) is

.. math::

    \\min_{T,\\, s(\\cdot),\\, t(\\cdot)} T \\quad \\text{s.t.} \\quad
    \\frac{d}{dt}\\begin{bmatrix} s \\\\ \\dot s \\end{bmatrix} =
    \\begin{bmatrix} \\dot s \\\\ \\ddot s \\end{bmatrix}, \\qquad
    G(s)\\, t = u(s)\\, \\ddot s + v_2(s)\\, \\dot s^2 + v_0(s), \\qquad
    t \\in [lo, hi],

with ``s(0) = 0``, ``s(T) = 1``, ``ṡ(0)``, ``ṡ(T)`` from the problem file, ``ṡ ≥ 0``
and the tendon box of seed Theorem 1 (``lo, hi = (1 ∓ δ) f_y/2`` or the min-force
variant). Allocation ``"inf"`` (η free, seed Theorem 2) leaves t free in the box;
allocation ``"2"`` (η = η₂*, Corollary 2) adds ``t − t_c = G(s)ᵀ λ``, which with
``G t = τ`` is exactly ``t = G⁺τ + (I − G⁺G) t_c`` (the minimum-norm deviation from the
box centre ``t_c``) without forming a symbolic pseudo-inverse.

**Transcription.** N intervals of equal length ``h = T/N``. On interval i the state
``x = (s, ṡ)`` is the polynomial of degree d through ``x_{i,0}`` (the interval start) and
the values ``x_{i,r}`` at the collocation points ``τ_r ∈ (0, 1]`` of
``casadi.collocation_points(d, scheme)`` (Legendre–Gauss–Radau, the default, or
Legendre–Gauss). With the Lagrange basis ``ℓ_j`` on ``τ_0 = 0, τ_1 … τ_d``:

.. math::

    \\sum_{j=0}^{d} ℓ_j'(τ_r)\\, x_{i,j} = h\\, f(x_{i,r}, \\ddot s_{i,r}), \\qquad
    x_{i+1,0} = \\sum_{j=0}^{d} ℓ_j(1)\\, x_{i,j},

and the control ``s̈_{i,r}`` and the tensions ``t_{i,r}`` are decision variables at every
collocation point, where the tendon equation and the box are imposed. The path dynamics
Function is evaluated on the symbolic ``s_{i,r}`` through one mapped CasADi Function, so
Ipopt sees exact first and second derivatives of ``q(s)``, u, v₂, v₀ and G.

The optimal ``s̈`` is bang-bang (seed Theorem 2): a switch inside an interval limits the
accuracy, and T converges at about first order in h whatever the degree (measured in
``tests/mintime/test_collocation.py``).

**Derivatives.** The only nonlinear part of the constraints is ``s ↦ (u, v₂, v₀, G)``, one
mapped CasADi Function of the scalar s; the tendon equations are written at the top level
of the graph (bilinear in G and t), so exact Jacobians and Hessians need one derivative
direction per point whatever the number of tendons. The objective is scaled by the number
of bounds: an interior-point method stops with a duality gap of about (bounds × μ), which
would otherwise bias T at the 1e-6 level.

**Path model** (option ``path_model``). ``"exact"`` puts the path-dynamics Function itself
into the NLP graph. For a large model its derivatives dominate the cost (helix-mcmp:
11 500 nodes, 4 800 since the path dynamics merge common subexpressions; q(s) from a Frenet
tube and inverse kinematics; with the exact Function the
constraint Jacobian took 80 % of a 6 s solve at N = 100 even with an L-BFGS Hessian).
``"spline"`` replaces ``(u, v₂, v₀, vec G)(s)`` inside the NLP by one vector-valued
B-spline of degree :data:`SPLINE_DEGREE` (``casadi.interpolant``, ``"bspline"``) that
interpolates the exact values on a uniform knot grid extended by :data:`SPLINE_MARGIN`
knot spacings beyond ``[0, 1]`` (Ipopt may step a bound-relaxation of ~1e-8 outside;
beyond its knots a B-spline is not defined). Its first and second derivatives are exact
derivatives of the spline, so the Hessian is exact for the interpolated problem and cheap.
The fit is accepted only if, at the quarter, mid and three-quarter points of every knot
interval in ``[0, 1]``, each block (u, v₂, v₀, G) is within :data:`SPLINE_RTOL` of the
exact Function relative to the block's largest magnitude along the path; the knots are
doubled from :data:`SPLINE_INTERVALS` until it is, else the exact Function is used.
Everything after the solve is exact: the tendon-equation residual ``decision_residual``,
the tensions and the limit check of the Solution use the exact path dynamics at the
solved s. Measured on helix-mcmp at N = 100 (64 intervals, largest block error 3.3e-13
of its scale): T = 0.0951185268250 s, the same to 1e-15 as the exact-Function NLP with the
exact Hessian and within 2.3e-11 (solver tolerance) of the exact Function with L-BFGS;
the exact residual of the NLP's tensions is 2.7e-8 N·m either way (Ipopt's constraint
tolerance on scaled rows), and the solve takes ~1 s instead of ~6 s. ``"auto"`` takes
the spline for graphs of more than :data:`LARGE_PATH_NODES` nodes (the small models keep
the exact Function and their results are unchanged).

**Hessian** (option ``hessian``). ``"auto"`` is exact except for an exact path Function
of more than :data:`LARGE_PATH_NODES` nodes, where L-BFGS is cheaper than its exact
second derivatives (measured on helix-mcmp, N = 100: 11 s instead of 30 s).

**Scaling and initial guess.** Time is scaled by the guess duration ``T₀`` (``ṡ = ṡ̂/T₀``,
``s̈ = s̈̂/T₀²``, ``T = T₀ T̂``) and tensions by the box (``t = t_c + r ∘ w``). The default
guess is a slow admissible profile: ``ṡ² = b(s) = b₀(1 − s) + b₁ s + 4B s(1 − s)``
(constant acceleration near rest ends) with the largest B (within a factor 2) for which
the project's allocation finds admissible tensions on a check grid; or the phase-plane or
convex solution (``warm_start``). Where no slow profile is admissible the phase-plane
solution is the start; where there is none either and the phase plane locates why
(infeasible, with its path point), that verdict is returned and the NLP not solved: from
an inadmissible start Ipopt can only end at a point of local infeasibility, no proof,
after up to half a minute.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..dynamics import PathDynamics, PathDynamicsGrid
from ..gridmap import map_eval
from ..problem import Problem
from ..solution import Solution, Status
from .common import (allocate_profile, end_speed_band, finish_solution, free_ends, grid_rank_loss, path_dynamics,
                     violation_tolerance)
from .ocp_common import (
    TensionBox,
    bare_region,
    decision_check,
    ipopt_options,
    not_solved,
    run_ipopt,
    tension_box,
)

__all__ = ["CollocationOptions", "solve", "SCHEMES", "WARM_STARTS", "PATH_MODELS", "lagrange_coefficients"]

log = logging.getLogger(__name__)

SCHEMES = ("radau", "legendre")
WARM_STARTS = ("slow", "phase-plane", "convex")
HESSIANS = ("auto", "exact", "limited-memory")
PATH_MODELS = ("auto", "exact", "spline")
DEFAULT_INTERVALS = 100
#: Path-dynamics graph size above which ``path_model="auto"`` interpolates the path
#: dynamics and ``hessian="auto"`` with the exact Function uses L-BFGS (helix-mcmp: 4 800
#: nodes; the planar models have at most a few hundred).
LARGE_PATH_NODES = 2000
LBFGS_NODES = LARGE_PATH_NODES
#: Degree of the path-dynamics B-spline (``path_model="spline"``).
SPLINE_DEGREE = 5
#: Largest accepted spline error, relative to each block's largest magnitude along the path.
#: With tensions ≤ f_y (50 N on the helix) and |G| ≤ 1 this bounds the tendon-equation error
#: it adds to ~5e-9 N·m, below Ipopt's constraint tolerance (rows scaled by torque ranges).
SPLINE_RTOL = 1e-10
#: Knot intervals on [0, 1] tried in turn (the first accurate fit is used).
SPLINE_INTERVALS = (64, 128, 256, 512, 1024)
#: Knot spacings the spline extends beyond each end of [0, 1].
SPLINE_MARGIN = 3


@dataclass(frozen=True)
class CollocationOptions:
    """Options of the direct-collocation transcription.

    Attributes
    ----------
    grid : int or None
        Number of collocation intervals N (``--grid`` on the command line); 100 if None.
        The solution has ``N d + 1`` points (``N (d + 1) + 1`` for Legendre).
    degree : int
        Collocation degree d (state polynomials of degree d), 1 to 9.
    scheme : {"radau", "legendre"}
        Collocation points: Legendre–Gauss–Radau (the interval end is a collocation
        point) or Legendre–Gauss.
    warm_start : {"slow", "phase-plane", "convex"}
        Initial guess: a slow admissible profile, or the phase-plane / convex solution
        (their own default grids) interpolated in time.
    hessian : {"auto", "exact", "limited-memory"}
        Ipopt's Hessian of the Lagrangian: exact second derivatives (CasADi AD through the
        path model) or L-BFGS. ``"auto"`` takes L-BFGS only for an exact path Function of
        more than :data:`LARGE_PATH_NODES` nodes: measured on helix-mcmp (11 500 nodes then,
        N = 100) 11 s instead of 30 s for the same T, while on the small models (≤ 300
        nodes) and with the spline path model the exact Hessian is faster.
    path_model : {"auto", "exact", "spline"}
        What the NLP evaluates at its s variables (module docstring, "Path model"): the
        exact path-dynamics Function, or its verified B-spline interpolant. ``"auto"``:
        the spline for graphs of more than :data:`LARGE_PATH_NODES` nodes. ``"spline"``
        falls back to the exact Function (with a warning) if no fit meets
        :data:`SPLINE_RTOL`.
    tol : float
        Ipopt's ``tol`` and ``constr_viol_tol``.
    max_iter : int
        Ipopt's iteration limit.
    """

    grid: int | None = None
    degree: int = 3
    scheme: str = "radau"
    warm_start: str = "slow"
    hessian: str = "auto"
    path_model: str = "auto"
    tol: float = 1e-9
    max_iter: int = 1000

    def __post_init__(self) -> None:
        if self.grid is not None and (not isinstance(self.grid, (int, np.integer)) or self.grid < 2):
            raise ValueError(f"grid (number of intervals) must be an integer >= 2, got {self.grid!r}")
        if not isinstance(self.degree, (int, np.integer)) or not 1 <= self.degree <= 9:
            raise ValueError(f"degree must be an integer in 1..9, got {self.degree!r}")
        if self.scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {SCHEMES}, got {self.scheme!r}")
        if self.warm_start not in WARM_STARTS:
            raise ValueError(f"warm_start must be one of {WARM_STARTS}, got {self.warm_start!r}")
        if self.hessian not in HESSIANS:
            raise ValueError(f"hessian must be one of {HESSIANS}, got {self.hessian!r}")
        if self.path_model not in PATH_MODELS:
            raise ValueError(f"path_model must be one of {PATH_MODELS}, got {self.path_model!r}")
        if not (0.0 < self.tol < 1e-3):
            raise ValueError(f"tol must lie in (0, 1e-3), got {self.tol}")
        if self.max_iter < 1:
            raise ValueError(f"max_iter must be >= 1, got {self.max_iter}")


# ---------------------------------------------------------------------------------------
# collocation coefficients
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Coefficients:
    """Lagrange-basis coefficients on ``τ = [0, τ_1 … τ_d]``.

    Attributes
    ----------
    tau : ndarray, shape (d + 1,)
    C : ndarray, shape (d, d + 1)
        ``C[r−1, j] = ℓ_j′(τ_r)``: derivative of the interpolant at collocation point r.
    D : ndarray, shape (d + 1,)
        ``ℓ_j(1)``: the interpolant at the interval end.
    dstart, dend : ndarray, shape (d + 1,)
        ``ℓ_j′(0)`` and ``ℓ_j′(1)``.
    """

    tau: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dstart: np.ndarray
    dend: np.ndarray


def lagrange_coefficients(degree: int, scheme: str = "radau") -> Coefficients:
    """Collocation coefficients of degree ``degree`` for ``scheme`` (see :class:`Coefficients`)."""
    tau = np.concatenate([[0.0], np.asarray(ca.collocation_points(int(degree), scheme), float)])
    L, dL = _lagrange(tau, np.concatenate([tau[1:], [0.0, 1.0]]))
    d = int(degree)
    return Coefficients(tau, dL[:d], L[d + 1], dL[d], dL[d + 1])


def _lagrange(tau: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The Lagrange basis on the nodes ``tau`` and its derivative at the points ``x``:
    arrays (len(x), len(tau)) with ``[i, j] = ℓ_j(x_i)`` and ``ℓ_j′(x_i)``."""
    L = np.empty((len(x), len(tau)))
    dL = np.empty_like(L)
    for j in range(len(tau)):
        others = np.delete(tau, j)
        ell = np.polynomial.Polynomial.fromroots(others) / np.prod(tau[j] - others)
        L[:, j], dL[:, j] = ell(x), ell.deriv()(x)
    return L, dL


# ---------------------------------------------------------------------------------------
# initial guesses: a profile in time
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Profile:
    """A guess profile sampled in time: t (increasing), s, ṡ, s̈ of equal length."""

    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    source: str

    @property
    def T(self) -> float:
        return float(self.t[-1])

    def at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return (np.interp(times, self.t, self.s), np.interp(times, self.t, self.sd),
                np.interp(times, self.t, self.sdd))


def _profile_from_path_speed(s: np.ndarray, b: np.ndarray, a: np.ndarray, source: str) -> _Profile:
    """Time samples of a path-domain profile ``b(s) = ṡ²`` (piecewise-constant s̈ timing)."""
    sq = np.sqrt(np.maximum(b, 0.0))
    dt = 2.0 * np.diff(s) / np.maximum(sq[:-1] + sq[1:], 1e-300)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    return _Profile(t, s, sq, a, source)


def _slow_profile(problem: Problem, check: PathDynamicsGrid) -> tuple[_Profile, bool]:
    """The slow admissible guess of the module docstring; False if none was admissible.
    It starts (ends) at rest at a free, zero-inertia end."""
    free0, free1 = free_ends(problem)
    b0 = 0.0 if free0 else problem.boundary.start_speed_per_s ** 2
    b1 = 0.0 if free1 else problem.boundary.end_speed_per_s ** 2
    s = check.s
    hi = problem.tension_bounds()[1]
    tol = violation_tolerance(hi)
    alloc = problem.limits.allocation

    def admissible(B: float) -> bool:
        b = b0 * (1 - s) + b1 * s + 4.0 * B * s * (1 - s)
        a = 0.5 * (b1 - b0 + 4.0 * B * (1 - 2 * s))
        _, viol = allocate_profile(problem, check, np.sqrt(b), a, alloc)
        return viol <= tol

    B, ok = 1.0, admissible(1.0)
    if ok:  # grow while admissible
        for _ in range(30):
            if not admissible(2.0 * B):
                break
            B *= 2.0
    else:  # shrink until admissible
        for _ in range(30):
            B *= 0.5
            if admissible(B):
                ok = True
                break
    fine = np.linspace(0.0, 1.0, 2001)
    b = b0 * (1 - fine) + b1 * fine + 4.0 * B * fine * (1 - fine)
    a = 0.5 * (b1 - b0 + 4.0 * B * (1 - 2 * fine))
    return _profile_from_path_speed(fine, b, a, f"slow (B = {B:.4g})"), ok


def _solved_by(problem: Problem, method: str) -> Solution:
    """``problem`` solved by another method (a warm start)."""
    from . import solve as solve_method

    return solve_method(problem, method=method)


def _profile_of(sol: Solution) -> _Profile:
    """The time profile of a solved Solution, as a guess."""
    return _Profile(np.asarray(sol.t, float), np.asarray(sol.s, float), np.asarray(sol.sd, float),
                    np.asarray(sol.sdd, float), sol.method)


def _guess(problem: Problem, opts: CollocationOptions, check: PathDynamicsGrid) -> tuple[_Profile, str]:
    """Initial profile and a note for the stats."""
    if opts.warm_start != "slow":
        ref = _solved_by(problem, opts.warm_start)
        if ref.ok:
            return _profile_of(ref), f"{opts.warm_start} (T = {ref.T:.6g} s)"
        log.warning("collocation: the %s warm start failed (%s); using a slow profile", opts.warm_start,
                    ref.message)
        prof, ok = _slow_profile(problem, check)
        return prof, (f"{prof.source}{'' if ok else ' (not admissible)'} ({opts.warm_start} failed: "
                      f"{ref.message})")
    prof, ok = _slow_profile(problem, check)
    if ok:
        return prof, prof.source
    # no admissible slow profile (e.g. a raised lower tension limit that only speed can
    # meet): the phase-plane solution, if there is one, is an admissible start
    ref = _solved_by(problem, "phase-plane")
    if ref.ok:
        return _profile_of(ref), f"phase-plane (T = {ref.T:.6g} s; no slow profile was admissible)"
    if ref.status is Status.INFEASIBLE:
        raise _NoStart(ref)
    return prof, f"{prof.source} (not admissible; nor is there a phase-plane solution to start from)"


class _NoStart(Exception):
    """No admissible profile to start from, and the phase plane locates why: the NLP is not
    run (Ipopt ground 27 s from an inadmissible slow profile to fail on a hanging link whose
    end speed cannot be reached, which ``tens_ocp.solve`` then explained by the same
    verdict)."""

    def __init__(self, ref: Solution) -> None:
        super().__init__(ref.message)
        self.ref = ref


# ---------------------------------------------------------------------------------------
# the NLP
# ---------------------------------------------------------------------------------------
class _Layout:
    """Slices of the decision vector (all in scaled units)."""

    def __init__(self, N: int, d: int, n: int, m: int, with_lambda: bool) -> None:
        K = N * d
        # w0, lam0: the tensions (and multipliers) at the start node, where the tendon
        # equation holds with s̈ the derivative of the first interval's ṡ polynomial
        sizes = [("T", 1), ("s", N + 1), ("sd", N + 1), ("sc", K), ("sdc", K), ("a", K), ("w", m * K),
                 ("lam", n * K if with_lambda else 0), ("w0", m), ("lam0", n if with_lambda else 0)]
        self.slices: dict[str, slice] = {}
        i = 0
        for name, size in sizes:
            self.slices[name] = slice(i, i + size)
            i += size
        self.size = i
        self.N, self.d, self.n, self.m, self.K = N, d, n, m, K

    def __getitem__(self, name: str) -> slice:
        return self.slices[name]


def _path_function(dyn: PathDynamics) -> ca.Function:
    """``s -> [u; v₂; v₀; vec(G)]`` (3n + n m): the only nonlinear part of the constraints.

    Everything else (the tendon equation is bilinear in G(s) and t, linear in s̈ and ṡ²)
    is written at the top level of the NLP graph, so the Jacobian and Hessian of the
    mapped path Function need one derivative direction per point (s is a scalar) whatever
    the number of tensions.
    """
    s = ca.SX.sym("s")
    _q, _dq, _ddq, u, v2, v0, G = dyn.function(s)
    return ca.Function("path_uvG", [s], [ca.vertcat(u, v2, v0, ca.vec(G))], ["s"], ["uvG"])


@dataclass(frozen=True)
class _PathModel:
    """What the NLP evaluates at its s variables: a Function ``s -> [u; v₂; v₀; vec(G)]``.

    Attributes
    ----------
    function : casadi.Function
    kind : {"exact", "spline"}
    intervals : int
        Knot intervals on [0, 1] of the spline (0 for the exact Function).
    error : float
        Largest block-relative spline error at the check points (0 for the exact Function).
    note : str
        For ``stats["path_model"]``.
    """

    function: ca.Function
    kind: str
    intervals: int = 0
    error: float = 0.0
    note: str = "exact"


def _block_scales(vals: np.ndarray, n: int) -> np.ndarray:
    """Per-output scale: the largest magnitude of its block (u, v₂, v₀ or G) over ``vals``.

    ``vals`` is (points, 3n + n m). A block that vanishes along the path gets scale 1, so
    its spline error is judged in absolute terms.
    """
    bounds = [0, n, 2 * n, 3 * n, vals.shape[1]]
    scales = np.empty(vals.shape[1])
    for a, b in zip(bounds[:-1], bounds[1:]):
        big = float(np.max(np.abs(vals[:, a:b]), initial=0.0))
        scales[a:b] = big if big > 0 else 1.0
    return scales


def _spline_fit(exact: ca.Function, intervals: int, n: int) -> tuple[ca.Function, float] | None:
    """B-spline of ``exact`` on ``intervals`` uniform knot intervals of [0, 1] and its error.

    The knots extend :data:`SPLINE_MARGIN` spacings beyond each end. The error is the
    largest block-relative deviation from ``exact`` at the quarter, mid and three-quarter
    points of every knot interval in [0, 1]. None if the path dynamics are not finite on
    the extended knots.
    """
    h = 1.0 / intervals
    knots = np.linspace(-SPLINE_MARGIN * h, 1.0 + SPLINE_MARGIN * h, intervals + 2 * SPLINE_MARGIN + 1)
    vals = map_eval(exact, knots)[0][:, :, 0]  # (knots, 3n + n m)
    if not np.all(np.isfinite(vals)):
        return None
    # values ordered point by point, the output index fastest (casadi.interpolant's layout)
    spline = ca.interpolant("path_uvG_spline", "bspline", [knots.tolist()], vals.ravel().tolist(),
                            {"degree": [SPLINE_DEGREE]})
    probe = ((np.arange(intervals)[:, None] + np.array([0.25, 0.5, 0.75])[None, :]) * h).ravel()
    ref = map_eval(exact, probe)[0][:, :, 0]
    approx = np.array(spline.map(probe.size)(probe[None, :])).T
    scales = _block_scales(vals[SPLINE_MARGIN: SPLINE_MARGIN + intervals + 1], n)
    return spline, float(np.max(np.abs(approx - ref) / scales[None, :]))


def _path_model(dyn: PathDynamics, mode: str) -> _PathModel:
    """The path model for option ``path_model`` (see the module docstring)."""
    exact = _path_function(dyn)
    if mode == "exact" or (mode == "auto" and exact.n_nodes() <= LARGE_PATH_NODES):
        return _PathModel(exact, "exact")
    worst = float("nan")
    for intervals in SPLINE_INTERVALS:
        fit = _spline_fit(exact, intervals, dyn.model.n)
        if fit is None:
            break
        spline, worst = fit
        if worst <= SPLINE_RTOL:
            return _PathModel(spline, "spline", intervals, worst,
                              f"spline (degree {SPLINE_DEGREE}, {intervals} intervals, rel. error {worst:.1e})")
    log.warning("collocation: no path-dynamics spline within %.0e (last %.2e); using the exact Function",
                SPLINE_RTOL, worst)
    return _PathModel(exact, "exact", note=f"exact (no spline within {SPLINE_RTOL:.0e}: {worst:.2e})")


def _constraints(P: ca.MX, sd: ca.MX, sdd: ca.MX, t: ca.MX, lam: ca.MX | None, n: int, m: int,
                 box: TensionBox, torque_scale: np.ndarray, lam_scale: float) -> list[ca.MX]:
    """Scaled tendon constraints at all K collocation points, vectorized over the points.

    ``P`` is the mapped :func:`_path_function` (3n + n m, K), ``sd``, ``sdd`` (1, K) in
    physical units, ``t`` (m, K) tensions in newtons. Returns the rows of
    ``(G t − u s̈ − v₂ ṡ² − v₀)/τ_scale`` (n, K) and, for allocation "2",
    ``(t − t_c − Gᵀ λ)/r`` (m, K).
    """
    u, v2, v0 = P[:n, :], P[n:2 * n, :], P[2 * n:3 * n, :]
    Gcol = [P[3 * n + j * n: 3 * n + (j + 1) * n, :] for j in range(m)]  # column j of G, (n, K)
    K = t.shape[1]
    Gt = sum(Gcol[j] * ca.repmat(t[j, :], n, 1) for j in range(m))
    scale = ca.repmat(ca.DM(1.0 / torque_scale), 1, K)
    out = [(Gt - u * ca.repmat(sdd, n, 1) - v2 * ca.repmat(sd**2, n, 1) - v0) * scale]
    if lam is not None:
        GTl = ca.vertcat(*[ca.sum1(Gcol[j] * lam) * lam_scale for j in range(m)])  # (m, K)
        rad = np.where(box.radius > 0, box.radius, 1.0)
        out.append((t - ca.repmat(ca.DM(box.centre), 1, K) - GTl) * ca.repmat(ca.DM(1.0 / rad), 1, K))
    return out


BETWEEN_SAMPLES = 8
"""Points per interval, between its nodes, at which a collocation solution is checked."""


def _between_points(co: Coefficients, sn, sc, sdn, sdc, h: float) -> tuple[np.ndarray, ...]:
    """(s, ṡ, s̈) of the collocation polynomials at ``BETWEEN_SAMPLES`` points inside each
    interval (the interpolants of s and ṡ on ``[0, τ_1 … τ_d]``; s̈ the derivative of ṡ's)."""
    x = (np.arange(BETWEEN_SAMPLES) + 0.5) / BETWEEN_SAMPLES
    L, dL = _lagrange(co.tau, x)
    S = np.concatenate([np.asarray(sn)[:-1, None], sc], axis=1)  # (N, d + 1)
    SD = np.concatenate([np.asarray(sdn)[:-1, None], sdc], axis=1)
    return (S @ L.T).ravel(), (SD @ L.T).ravel(), (SD @ dL.T).ravel() / h


UNRESOLVED_SPAN = 0.25
"""An interval covering more than this fraction of the path (or 4/N on a grid of N < 16
intervals), with its tensions off their limits between its collocation points, does not
resolve the path (see :func:`_between_check`)."""

BETWEEN_MAX_RANGES = 5.0
"""Tensions between the collocation points beyond their limits by more than this many
tension ranges (the largest ``hi − lo``): the intervals do not resolve the path (see
:func:`_between_check`)."""


def _between_check(problem: Problem, dyn: PathDynamics, between: tuple[np.ndarray, ...], N: int,
                   alloc: str) -> tuple[float, str | None]:
    """Is a converged collocation solution a motion along the path between its nodes?

    Returns the largest tendon-limit violation (N) of the allocation along the
    polynomials between the nodes (:func:`_between_points`) and None, or a reason the
    solution is spurious: s leaves [0, 1] or runs backwards there, or one interval covers
    more than :data:`UNRESOLVED_SPAN` of the path (4/N on coarse grids) while its tensions
    leave their limits between the points (the constraints hold only at the collocation
    points: such an interval can jump over a stretch of the path where no tensions exist).
    Bang-bang switches inside an interval violate the limits between the points too, by
    up to ~15 % of f_y at N = 100 on the named problems, but within intervals that span a
    few 1/N. A violation of more than :data:`BETWEEN_MAX_RANGES` tension ranges anywhere
    is spurious too: on 121 stress paths at N = 100 the solutions within 0.3 % of the
    phase plane violated by at most 2.9 ranges (0.9 but for two), while 7.7 to 2150
    ranges came with times 0.1 % to 36 % off, below the minimum as well as above it
    (intervals of high speed passing where the tensions cannot hold the motion); 5 lies
    between, a factor 1.7 from the one and 1.5 from the other. The named problems stay
    below 1.3 ranges at every grid and degree tried (N = 3 … 100, degrees 1 … 5).
    """
    s, sd, sdd = between
    # well beyond an interpolant's dip near a node at rest (the named problems' polynomials
    # keep ṡ ≥ 3e-4 max ṡ between the nodes at N = 8, 20 and 100)
    back = sd < -1e-3 * max(1e-300, float(np.max(np.abs(sd))))
    out = (s < -1e-6) | (s > 1 + 1e-6)
    if np.any(back | out):
        k = int(np.argmax(back | out))
        return np.inf, (f"the solution's s(t) {'leaves [0, 1]' if out[k] else 'runs backwards'} between its "
                        f"collocation points (interval {k // BETWEEN_SAMPLES + 1} of {N}, s = {s[k]:.6g}): a "
                        "spurious point of the NLP")
    g = dyn.evaluate(np.clip(s, 0.0, 1.0))
    lo, hi = problem.tension_bounds()
    t, _ = allocate_profile(problem, g, np.maximum(sd, 0.0), sdd, alloc)
    excess = np.maximum(np.maximum(lo - t, t - hi).max(axis=1), 0.0).reshape(N, BETWEEN_SAMPLES)
    span = np.ptp(s.reshape(N, BETWEEN_SAMPLES), axis=1)
    worst = excess.max(axis=1)
    tension_range = float(np.max(hi - lo))
    bad = (span > max(UNRESOLVED_SPAN, 4.0 / N)) & (worst > violation_tolerance(hi))
    too_far = worst > BETWEEN_MAX_RANGES * tension_range
    if bad.any() or too_far.any():
        k = int(np.argmax(bad)) if bad.any() else int(np.argmax(worst))
        return float(excess.max()), (
            f"interval {k + 1} of {N} covers s from {s[k * BETWEEN_SAMPLES:(k + 1) * BETWEEN_SAMPLES].min():.6g} "
            f"to {s[k * BETWEEN_SAMPLES:(k + 1) * BETWEEN_SAMPLES].max():.6g}, and between its collocation "
            f"points the tensions leave their limits by up to {worst[k]:.3g} N "
            f"({worst[k] / tension_range:.3g} tension ranges): the solution does not "
            "resolve the path (the constraints hold only at the points)")
    return float(excess.max()), None


UNSATURATED_MAX_SPAN = 0.05
"""Longest stretch, as a fraction of T (or 8/N of it on grids of N < 160 intervals), over
which a solution may have no tendon at a limit at its collocation points (see
:func:`_unsaturated_stretch`)."""

SATURATION_SLACK = 1e-3
"""A tension more than this fraction of its range inside both limits is not at a limit
(Ipopt's interior-point iterates end ~1e-8 of the range from an active bound)."""


def _unsaturated_stretch(tensions: np.ndarray, t: np.ndarray, lo: np.ndarray, hi: np.ndarray, T: float,
                         N: int) -> tuple[int, int] | None:
    """A stretch of the solution too long to be a minimum-time profile: no tendon at a limit.

    On a minimum-time profile some tendon is at a limit at every instant but the switches
    (seed Theorem 2: s̈ is the largest or least admissible value, or ṡ rides the MVC, and
    each of these puts the path torque on the boundary of the admissible set ``G·box``,
    which only tensions on the box's boundary reach since G has full row rank). A
    stretch without one could be run faster. A converged collocation NLP can still end
    there: on a stress path (a two-link pulley arm swung through 416° along a spline) the
    slow-profile start ended at a local optimum 36 % slow with no tendon at a limit over
    85 % of the time; on another, whose minimum time is a crawl, 0.43 % *below* the
    minimum (tensions beyond the limits between the points) with 48 %. Of 317 "ok"
    solutions on stress paths at N = 100 (the stress rounds' files, 343 with a maneuver),
    the 311 within 0.3 % of the phase plane had no such stretch longer than 1 % of T (one
    collocation point at a switch); longer ones came with 4 solutions 0.43 % below to 36 %
    above the minimum (7 % on a third path), and 5 % lies between. A switch spans one or
    two intervals, up to 4.3/N of T measured at degrees 1–3 and N = 10…100 on the named
    problems (0.43 at N = 10), hence 8/N on coarse grids. Degree 1 (first order) can leave
    long stretches unsaturated by its discretization alone: 58 % at N = 60 on a two-link
    arm whose MVC has a corner, T +0.38 % off, refused (the one such case measured).

    Returns the saturated decision points just before and after (indices into
    ``tensions``, rows in time order at the times ``t``) the first stretch of unsaturated
    ones that they bound over more than :data:`UNSATURATED_MAX_SPAN` of T, or None.
    """
    slack = np.min(np.minimum(tensions - lo, hi - tensions) / (hi - lo), axis=1)
    free = slack > SATURATION_SLACK
    limit = max(UNSATURATED_MAX_SPAN, 8.0 / N) * T
    k = 0
    while k < free.size:
        if not free[k]:
            k += 1
            continue
        j = k
        while j + 1 < free.size and free[j + 1]:
            j += 1
        a, b = max(k - 1, 0), min(j + 1, free.size - 1)
        if t[b] - t[a] > limit:
            return a, b
        k = j + 1
    return None


def solve(problem: Problem, options: CollocationOptions | None = None) -> Solution:
    """Minimum time of ``problem`` by direct collocation (see the module docstring).

    Parameters
    ----------
    problem : Problem
    options : CollocationOptions, optional

    Returns
    -------
    Solution
        On the collocation nodes (interval starts and collocation points, in time order):
        ``T`` (the optimal free final time), ``t``, ``s``, ``sd``, ``sdd``; ``tensions`` from
        the project's allocation along that profile, checked at the collocation points and
        the start node (where the NLP imposes the limits; for Legendre, the interval ends
        are not collocation points). ``stats``: ``iterations``, ``return_status``,
        ``ipopt_wall_s``, ``build_s``, ``warm_start``, ``hessian``, ``path_model``, and the
        NLP's own tensions ``decision_tensions`` (K + 1, m: the start node's first) at the
        rows ``decision_index`` of ``s``, with their
        largest limit violation ``decision_violation`` and tendon-equation residual
        ``decision_residual`` (N), and ``between_violation`` (N), the largest violation
        of the tendon limits along the polynomials between the nodes; a solution that
        :func:`_between_check` finds spurious there (s leaves [0, 1] or runs backwards,
        an unresolving interval jumps over part of the path, or the tensions between the
        nodes break the limits by more than :data:`BETWEEN_MAX_RANGES` tension ranges) is
        a failed Solution.
        ``mvc`` is not formed (nan). An Ipopt failure is a
        failed Solution with Ipopt's status and no time (the NLP is not convex, so a
        reported local infeasibility is not called a proof). A Solution without a time
        (infeasible or failed) reports the requested grid: ``s`` is N uniform points for
        N intervals, so that ``grid`` is N, as :func:`tens_ocp.solve` reports for a
        problem it refuses before any method runs.
    """
    opts = options or CollocationOptions()
    t_start = time.perf_counter()
    N = int(opts.grid or DEFAULT_INTERVALS)
    d = int(opts.degree)
    dyn = path_dynamics(problem)
    box = tension_box(problem)
    alloc = problem.limits.allocation
    n, m = problem.model.n, problem.model.m
    with_lambda = alloc == "2"
    stats: dict[str, Any] = {"intervals": N, "degree": d, "scheme": opts.scheme}
    requested = np.linspace(0.0, 1.0, N)  # the grid a Solution without a time reports

    def unsolved(status: Status, message: str, infeasible_at: float | None = None) -> Solution:
        stats["wall_s"] = time.perf_counter() - t_start
        return not_solved(problem, "collocation", status, message, box, stats, s=requested,
                          infeasible_at=infeasible_at)

    check = dyn.evaluate(np.linspace(0.0, 1.0, max(101, 2 * N + 1)))
    lost = grid_rank_loss(check)
    if lost:
        loss = lost[0][1]
        return unsolved(Status.INFEASIBLE, loss.message, loss.s)

    try:
        prof, note = _guess(problem, opts, check)
    except _NoStart as no:
        return unsolved(Status.INFEASIBLE, f"{no.ref.message} (phase-plane check; collocation: no admissible "
                                           "profile to start from, the NLP was not solved)", no.ref.infeasible_at)
    stats["warm_start"] = note
    T0 = prof.T
    if not (np.isfinite(T0) and T0 > 0):
        return unsolved(Status.FAILED, f"no usable initial guess ({note})")

    co = lagrange_coefficients(d, opts.scheme)
    L = _Layout(N, d, n, m, with_lambda)
    K = L.K
    # guess at the nodes and collocation points
    t_nodes = np.arange(N + 1) * (T0 / N)
    t_col = ((np.arange(N)[:, None] + co.tau[None, 1:]) * (T0 / N)).ravel()  # interval-major
    s_n, sd_n, _ = prof.at(t_nodes)
    s_c, sd_c, sdd_c = prof.at(t_col)
    s_n[0], s_n[-1] = 0.0, 1.0
    g_c = dyn.evaluate(s_c)
    t_guess, _ = allocate_profile(problem, g_c, sd_c, sdd_c, alloc)
    rad = np.where(box.radius > 0, box.radius, 1.0)
    w_guess = np.clip((t_guess - box.centre) / rad, -1.0, 1.0)
    # row scales: the torque half-range of each coordinate along the path (check grid)
    torque_scale = np.max(np.abs(check.G) @ box.radius, axis=0)
    torque_scale = np.where(torque_scale > 0, torque_scale, 1.0)
    Gmax = float(np.max(np.abs(check.G)))
    lam_scale = float(np.max(box.radius) / Gmax) if Gmax > 0 else 1.0

    x0 = np.zeros(L.size)
    x0[L["T"]] = 1.0
    x0[L["s"]] = s_n
    x0[L["sd"]] = sd_n * T0
    x0[L["sc"]] = s_c
    x0[L["sdc"]] = sd_c * T0
    x0[L["a"]] = sdd_c * T0**2
    x0[L["w"]] = w_guess.ravel()  # point-major: w of point k at [k m, (k + 1) m)
    x0[L["w0"]] = w_guess[0]  # the start's tensions: the first collocation point's
    if with_lambda:
        lam = np.einsum("knm,km->kn", np.linalg.pinv(np.transpose(g_c.G, (0, 2, 1))), t_guess - box.centre)
        x0[L["lam"]] = (lam / lam_scale).ravel()
        x0[L["lam0"]] = lam[0] / lam_scale

    # ------------------------------------------------------------- symbolic NLP
    X = ca.MX.sym("x", L.size)
    Th = X[L["T"]]
    Sn = X[L["s"]]
    SDn = X[L["sd"]]
    Sc = ca.reshape(X[L["sc"]], d, N)  # column i: interval i
    SDc = ca.reshape(X[L["sdc"]], d, N)
    Ac = ca.reshape(X[L["a"]], d, N)
    W = ca.reshape(X[L["w"]], m, K)
    Sall = ca.vertcat(Sn[:N].T, Sc)  # (d + 1, N)
    SDall = ca.vertcat(SDn[:N].T, SDc)
    Cm = ca.DM(co.C)
    Dv = ca.DM(co.D).T
    cons = [
        ca.vec(ca.mtimes(Cm, Sall) - Th * SDc / N),  # ds/dτ = h ṡ (scaled)
        ca.vec(ca.mtimes(Cm, SDall) - Th * Ac / N),  # dṡ/dτ = h s̈ (scaled)
        (ca.mtimes(Dv, Sall) - Sn[1:].T).T,  # continuity
        (ca.mtimes(Dv, SDall) - SDn[1:].T).T,
    ]
    model = _path_model(dyn, opts.path_model)
    stats["path_model"] = model.note
    P = model.function.map(K, "serial")(ca.vec(Sc).T)
    Tn = ca.repmat(ca.DM(box.centre), 1, K) + ca.repmat(ca.DM(box.radius), 1, K) * W
    lam = ca.reshape(X[L["lam"]], n, K) if with_lambda else None
    cons += [ca.vec(c) for c in _constraints(P, ca.vec(SDc).T / T0, ca.vec(Ac).T / T0**2, Tn, lam, n, m, box,
                                              torque_scale, lam_scale)]
    # the start node is no collocation point (Radau's points are (0, 1]); the tendon
    # equation and the box hold there too, with s̈ the first ṡ polynomial's derivative
    # (the profile's own s̈ at s = 0, which is reported there): unconstrained, its
    # tensions came out up to 1e-4 N beyond a limit with a start speed
    sdd0 = ca.mtimes(ca.DM(co.dstart).T, SDall[:, 0]) * N / (Th * T0**2)
    tens0 = ca.DM(box.centre) + ca.DM(box.radius) * X[L["w0"]]  # the start node's tensions (N)
    lam0 = X[L["lam0"]] if with_lambda else None
    cons += [ca.vec(c) for c in _constraints(model.function(Sn[0]), SDn[0] / T0, sdd0, tens0, lam0, n, m, box,
                                              torque_scale, lam_scale)]
    g = ca.vertcat(*cons)
    n_bounds = 2 * m * (K + 1) + 2 * (N + 1 + K) + K
    hessian = opts.hessian
    if hessian == "auto":
        big = model.kind == "exact" and model.function.n_nodes() > LBFGS_NODES
        hessian = "limited-memory" if big else "exact"
    stats["hessian"] = hessian
    # MX graph (not expanded): expanding K copies of the path dynamics costs more to build
    # than it saves in evaluations
    ipopt = ipopt_options(opts.tol, opts.max_iter, expand=False)
    # the barrier's duality gap (~ bounds × μ) would otherwise bias T at the 1e-6 level
    ipopt["ipopt"]["obj_scaling_factor"] = float(n_bounds)
    if hessian == "limited-memory":
        ipopt["ipopt"]["hessian_approximation"] = "limited-memory"
    solver = ca.nlpsol("collocation_mintime", "ipopt", {"x": X, "f": Th, "g": g}, ipopt)

    lbx = np.full(L.size, -np.inf)
    ubx = np.full(L.size, np.inf)
    lbx[L["T"]] = 1e-6
    for name in ("s", "sc"):
        lbx[L[name]], ubx[L[name]] = 0.0, 1.0
    for name in ("sd", "sdc"):
        lbx[L[name]] = 0.0
    lbx[L["w"]], ubx[L["w"]] = -1.0, 1.0
    lbx[L["w0"]], ubx[L["w0"]] = -1.0, 1.0
    i_s, i_sd = L["s"].start, L["sd"].start
    sd0, sd1 = problem.boundary.start_speed_per_s * T0, problem.boundary.end_speed_per_s * T0
    lbx[i_s] = ubx[i_s] = 0.0
    lbx[i_s + N] = ubx[i_s + N] = 1.0
    # zero-inertia ends: ṡ is no condition on q̇ = q′ṡ = 0 there, but the end node is no
    # collocation point, so its speed band (the tendon rows at u = 0) is imposed directly
    for free, i, sd_given, s_end in zip(free_ends(problem), (i_sd, i_sd + N), (sd0, sd1), (0.0, 1.0)):
        if not free:
            lbx[i] = ubx[i] = sd_given
            continue
        b_lo, b_hi = end_speed_band(problem, s_end)
        if b_lo > b_hi:
            return unsolved(Status.INFEASIBLE, f"no admissible speed at the zero-inertia end s = {s_end:g}", s_end)
        lbx[i], ubx[i] = np.sqrt(b_lo) * T0, np.sqrt(b_hi) * T0
    x0 = np.clip(x0, lbx, ubx)
    stats["build_s"] = time.perf_counter() - t_start
    sol, out = run_ipopt(solver, x0=x0, lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0)
    stats.update(out.stats())
    if not out.success:
        why = ("Ipopt converged to a point of local infeasibility (the NLP is not convex: this is not a proof "
               "of infeasibility)" if out.infeasible else "Ipopt did not converge")
        return unsolved(Status.FAILED,
                        f"{why}: {out.return_status} after {out.iterations} iterations; initial guess {note}")

    # ------------------------------------------------------------- unpack
    x = np.array(sol["x"]).ravel()
    T = float(x[L["T"]][0]) * T0
    h = T / N
    sn = x[L["s"]]
    sdn = x[L["sd"]] / T0
    sc = x[L["sc"]].reshape(N, d)
    sdc = x[L["sdc"]].reshape(N, d) / T0
    ac = x[L["a"]].reshape(N, d) / T0**2
    tens = box.centre + box.radius * np.vstack([x[L["w0"]][None, :], x[L["w"]].reshape(K, m)])  # start first
    # s̈ at the nodes that are not collocation points: derivative of the ṡ interpolant
    sd_all = np.concatenate([sdn[:N, None], sdc], axis=1)  # (N, d + 1)
    sdd_start = sd_all @ co.dstart / h
    sdd_end = sd_all @ co.dend / h
    t_node = np.arange(N + 1) * h
    t_c = (np.arange(N)[:, None] + co.tau[None, 1:]) * h
    # output nodes in time order: the start, then per interval its collocation points
    # (for Legendre also the interval end, which is not a collocation point)
    per = d if opts.scheme == "radau" else d + 1
    S, SD, SDD, TT = (np.zeros((N, per)) for _ in range(4))
    COL = np.zeros((N, per), bool)
    S[:, :d], SD[:, :d], SDD[:, :d], TT[:, :d], COL[:, :d] = sc, sdc, ac, t_c, True
    if per > d:
        S[:, d], SD[:, d], SDD[:, d], TT[:, d] = sn[1:], sdn[1:], sdd_end, t_node[1:]
    s_out = np.concatenate([sn[:1], S.ravel()])
    sd_out = np.concatenate([sdn[:1], SD.ravel()])
    sdd_out = np.concatenate([sdd_start[:1], SDD.ravel()])
    t_out = np.concatenate([[0.0], TT.ravel()])
    checked = np.concatenate([[True], COL.ravel()])  # the start node is constrained too
    t_out[-1] = T
    s_out = np.clip(s_out, 0.0, 1.0)
    g_out = dyn.evaluate(s_out)
    idx = np.nonzero(checked)[0]
    g_dec = dyn.evaluate(s_out[idx])
    viol, resid = decision_check(g_dec, tens, sd_out[idx], sdd_out[idx], box)
    stats.update(decision_tensions=tens, decision_index=idx, decision_violation=viol, decision_residual=resid,
                 T_guess=T0)
    stats["between_violation"], spurious = _between_check(problem, dyn, _between_points(co, sn, sc, sdn, sdc, h),
                                                          N, alloc)
    if spurious is not None:
        return unsolved(Status.FAILED, f"Ipopt converged ({out.iterations} iterations, T = {T:.6g} s), but {spurious}; "
                                       f"initial guess {note}")
    slack = _unsaturated_stretch(tens, t_out[idx], box.lower, box.upper, T, N)
    if slack is not None:
        a, b = (int(idx[k]) for k in slack)
        return unsolved(Status.FAILED, (
            f"Ipopt converged ({out.iterations} iterations, T = {T:.6g} s), but no tendon is at a limit between "
            f"t = {t_out[a]:.6g} s and {t_out[b]:.6g} s (s = {s_out[a]:.6g} to {s_out[b]:.6g}, "
            f"{(t_out[b] - t_out[a]) / T:.0%} of T): a minimum-time profile saturates a tendon at every "
            "instant (seed Theorem 2), so this is not the minimum time (a local optimum of the NLP, or a "
            "solution its collocation points do not resolve); "
            f"initial guess {note}"))
    stats["wall_s"] = time.perf_counter() - t_start
    return finish_solution(problem, "collocation", s_out, g_out, t_out, np.maximum(sd_out, 0.0), sdd_out, T,
                           np.full(s_out.size, np.nan), [], stats, bare_region(problem, box), checked=checked)
