r"""Convex path-domain minimum-time transcription (Verscheure et al. 2009), solved by Ipopt.

With ``b(s) = ṡ²`` and ``a(s) = s̈`` the path-following dynamics of seed §5 (in the form
of ERRATA §5) are linear in (a, b),

.. math::  G(s)\,t = u(s)\,a + v_2(s)\,b + v_0(s), \qquad b' = 2a,

and the tendon saturation constraint (seed Theorem 1, ``‖D t − e‖∞ ≤ δ``) is the box
``t ∈ [lo, hi]``, ``lo, hi = (1 ∓ δ) f_y/2`` (or the min-force variant). On the uniform
grid ``0 = s_0 < … < s_{N−1} = 1`` the variables are ``b_k ≥ 0`` at the grid points
and the tensions ``t_j ∈ [lo, hi]`` at the N + 1 *check points*: the two ends and the
interval midpoints ``s_{k+½}``. Each interval has the constant acceleration
``a_k = (b_{k+1} − b_k)/(2Δs_k)`` (b′ = 2a, b linear in s there), substituted in

.. math::

    G(s_{k+½})\, t_{k+1} = u(s_{k+½})\, a_k + v_2(s_{k+½})\, \frac{b_k + b_{k+1}}{2} + v_0(s_{k+½})
    \quad (k < N-1),

``b_0 = ṡ_start²``, ``b_{N−1} = ṡ_end²``, and at the two ends ``G t = u a_e + v_2 b + v_0``
with a free acceleration ``a_e`` of the end state (the end state is admissible). At a
midpoint ``(b_k + b_{k+1})/2`` and ``a_k`` are the profile's exact state, so the
tensions are those of the profile there. Allocation ``"inf"`` (η free, seed
Theorem 2) leaves t free in the box, so the tendon constraint is exactly the path-
acceleration constraint ``f ≤ s̈ ≤ g`` with η = η∞* chosen by the optimizer; allocation
``"2"`` (η = η₂*, Corollary 2) replaces ``G t = τ`` by
``t = G⁺ τ + (I − G⁺G) t_c`` (``t_c`` the box centre), which implies it where
G has full row rank. Either way every constraint is linear.

With a_k constant on ``[s_k, s_{k+1}]``, ṡ is linear in time there and the interval takes
``2Δs_k/(√b_k + √b_{k+1})``: the exact duration of the profile is

.. math::  T = \sum_{k=0}^{N-2} \frac{2 Δs_k}{\sqrt{b_k} + \sqrt{b_{k+1}}},

a convex function of b (``√b_k + √b_{k+1}`` is concave and positive, ``1/x`` convex and
decreasing), the discrete form of the seed's ``J = ∫ ds/ṡ``. The NLP is convex, so
Ipopt's local optimum is the global one and "Infeasible_Problem_Detected" certifies
infeasibility. The tendon constraint holds at the check points: a midpoint rule for
``b′ = 2a(s, b)``, second order where the profile is smooth and 1.5 next to a rest end
(measured in ``tests/mintime/test_convex.py``). Rows at the grid points instead (each
a_k held from its interval's start, an explicit Euler step) were first order, with large
constants where ṡ² varies fast: 6.6 % fast at N = 1000 on a pulley link swung through
457°, where the midpoint rows are 3.8e-5 off.

**Scaling and accuracy.** Tensions are ``t = t_c + r ∘ w`` with ``|w| ≤ 1`` (see
:mod:`.ocp_common`); a and b are divided by a reference acceleration
``a_ref = median_k ‖G_k diag(r)‖_F / ‖u_k‖`` (an order of magnitude of what the tendon
range can give); every equality row is divided by its largest coefficient. An interior-
point method stops with a duality gap of about (number of bounds) × μ: with 2mN tension
bounds that biased T by ~1e-5 at N = 1000, so the objective is scaled by
``(number of bounds)/T(x₀)`` (Ipopt's ``obj_scaling_factor``), which brings T to ~1e-10
of the tol-1e-12 optimum for a few more iterations. Iterates stay strictly inside the
bounds (``bound_relax_factor = 0``) because the objective contains ``√b``.

**Iterations.** Ipopt starts from a strictly feasible point where one is cheap to build
(a slow profile ``b = β₀ + B·4s(1 − s)`` with minimum-norm tensions halfway between rest
and the limits, :func:`_feasible_start`) and uses the adaptive barrier update with an
affine-scaling (Mehrotra-type) corrector step. The cost of an iteration is one sparse
factorization of the KKT matrix (MUMPS); on helix-mcmp (12 coordinates, 21 tendons:
34 000 KKT rows at N = 1000) it is most of the run time. Measured there at
N = 1000: 20 instead of 25 iterations; the corrector costs one more back-solve per
iteration, so the instructions executed inside Ipopt fell by 10 % (6.7e9 to 6.0e9,
counted under valgrind), and the MUMPS pivot order made no difference to that count.

**Coarse start** (default for N ≥ ~800, :func:`coarse_grids`). The iteration count from
the slow profile grows with N (helix-mcmp: 18, 20, 21, 23 at N = 500, 1000, 2000, 4000),
which made the whole solve grow as N^1.1 while one iteration is linear in N. The grid
is therefore solved after coarser ones with 4 times fewer intervals, each started from
the one before (:func:`_transfer`: the solution and its multipliers interpolated, with the
barrier parameter small): the finer the grid, the closer the coarser solution, and the
fewer iterations it needs (18 + 18 at N = 1000, 18 + 18 + 14 at 4000 on helix-mcmp; the
coarse solves cost a quarter, a sixteenth, … of an iteration each). Not everywhere:
an infeasible maneuver costs a coarse infeasibility proof more, and a few paths take
more iterations warm than cold (a spline with a short uncontrollable stretch: 20 + 35
against 33). Measured there
(``benchmarks/bench_ocp.py``, two runs): 0.91–0.97, 0.83–0.84, 0.72–0.76 times the
slow-profile start's wall time at N = 1000, 2000, 4000; growth N^0.95 over N = 500…4000
against N^1.09. The
monotone barrier update of the warm solves ends ~5e-11 from the optimum in T on the
named problems, the adaptive one of the cold solve ~5e-12; the worst measured is 1.2e-8
either way (the warm start on that spline, where Ipopt's scaled error met ``tol`` with the
barrier parameter still at 1e-7; the cold start on a stress path), far inside the
discretization error (~1e-5 at N = 1000). A larger ``s_max`` for the warm solves fixed
the first (1.3e-12) for 14 more iterations there and 2 more on helix-mcmp at N = 4000.

**SOCP cross-check** (``solver="clarabel"``). With auxiliary variables
``c_k ≤ √b_k`` and ``d_k ≥ 1/(c_k + c_{k+1})`` (epigraph form) the problem is the
second-order cone program

.. math::

    \min \sum_k 2 Δs_k\, d_k \quad \text{s.t.} \quad
    \left\| (2 c_k,\; b_k - 1) \right\|_2 \le b_k + 1, \qquad
    \left\| (2,\; c_k + c_{k+1} - d_k) \right\|_2 \le c_k + c_{k+1} + d_k,

plus the same linear constraints and box. The first cone is
``4c_k² + (b_k − 1)² ≤ (b_k + 1)²``, i.e. ``c_k² ≤ b_k`` (``b_k + 1 ≥ 0`` follows); the
second is ``4 + (x − d)² ≤ (x + d)²`` with ``x = c_k + c_{k+1}``, i.e. ``x d ≥ 1`` with
``x + d ≥ 0``. The objective increases with every d_k and the smallest admissible d_k
decreases with c_k, so at the optimum ``d_k = 1/(c_k + c_{k+1})`` and ``c_k = √b_k``: the
optimum is the Ipopt problem's. The end values ``c_0 = √b_0`` and ``c_{N−1} = √b_{N−1}``
are constants (a cone ``c² ≤ 0`` at a rest end would have no interior). It is solved by
Clarabel through cvxpy, on the same grid and the same scaled constraints.

References
----------
D. Verscheure, B. Demeulenaere, J. Swevers, J. De Schutter, M. Diehl, "Time-optimal path
tracking for robots: a convex optimization approach", IEEE Trans. Automatic Control 54(10),
2009.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..dynamics import PathDynamicsGrid
from ..lp import INFEASIBLE, linprog
from ..problem import Problem
from ..solution import Solution, Status
from .common import end_acceleration, finish_solution, free_ends, grid_rank_loss, path_dynamics
from .ocp_common import (
    TensionBox,
    bare_region,
    decision_check,
    ipopt_options,
    not_solved,
    run_ipopt,
    sparse_dm,
    tension_box,
)

__all__ = ["ConvexOptions", "solve", "SOLVERS", "ConvexData", "build_data"]

log = logging.getLogger(__name__)

SOLVERS = ("ipopt", "clarabel")
DEFAULT_TOL = {"ipopt": 1e-9, "clarabel": 1e-8}


@dataclass(frozen=True)
class ConvexOptions:
    """Options of the convex transcription.

    Attributes
    ----------
    grid : int or None
        Grid points N (the problem's default if None).
    solver : {"ipopt", "clarabel"}
        Ipopt on the smooth convex NLP, or Clarabel (through cvxpy) on the equivalent SOCP.
    tol : float or None
        Ipopt's ``tol`` and ``constr_viol_tol`` (default 1e-9), or Clarabel's gap and
        feasibility tolerances (default 1e-8, Clarabel's own: tighter ones often end
        "inaccurate" on these problems).
    max_iter : int
        Iteration limit of either solver (of each Ipopt run, with ``coarse_start``).
    coarse_start : bool
        Ipopt only: first solve on coarser grids (:func:`coarse_grids`) and start each
        finer solve from the one before, primal and dual (:func:`_transfer`), instead of
        from the slow profile. An ok result is the same NLP's optimum on the N-point grid
        (T as close to it as the cold solve's: ~1e-10, up to 1.2e-8 measured with either
        start, on different problems). Where a coarse or warm-started solve does not
        succeed, the N-point grid is solved from the slow profile, so an infeasible or
        failed verdict is always that solve's; a warm start can still succeed where the
        slow profile would have failed (e.g. run out of ``max_iter``, which limits each
        Ipopt run).
    lp_first : bool
        With ``coarse_start``: where a coarse grid is infeasible, an LP of the N-point
        grid's constraints decides infeasibility before Ipopt runs there
        (:func:`_lp_infeasible`; a feasible LP leaves the solve to Ipopt from the slow
        profile, as before). False: Ipopt's restoration phase proves it (minutes on large
        grids).
    """

    grid: int | None = None
    solver: str = "ipopt"
    tol: float | None = None
    max_iter: int = 500
    coarse_start: bool = True
    lp_first: bool = True

    def __post_init__(self) -> None:
        if self.grid is not None and (not isinstance(self.grid, (int, np.integer)) or self.grid < 3):
            raise ValueError(f"grid must be an integer >= 3, got {self.grid!r}")
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {self.solver!r}")
        if self.tol is None:
            object.__setattr__(self, "tol", DEFAULT_TOL[self.solver])
        if not (0.0 < self.tol < 1e-3):
            raise ValueError(f"tol must lie in (0, 1e-3), got {self.tol}")
        if self.max_iter < 1:
            raise ValueError(f"max_iter must be >= 1, got {self.max_iter}")


def at_checks(x: np.ndarray) -> np.ndarray:
    """Grid-point values (N) at the N + 1 check points, for a quantity linear in s on each
    interval (s itself, or b where a is constant): the two ends, and on each interval the
    mean of its ends. ``at_checks(s)`` are the check points themselves."""
    return np.concatenate([x[:1], 0.5 * (x[:-1] + x[1:]), x[-1:]])


def check_points(s: np.ndarray) -> np.ndarray:
    """Where the tendon rows live: ``s_0``, the N − 1 interval midpoints, ``s_{N−1}`` (N + 1)."""
    return at_checks(s)


def sample_points(N: int) -> np.ndarray:
    """The path points a convex Solution on an N-point grid is sampled at (its check
    points), also when it is refused before it runs (:func:`tens_ocp.solve`)."""
    return check_points(np.linspace(0.0, 1.0, N))


def interleaved(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The grid and its midpoints in path order (2N − 1 points), and the indices of the
    :func:`check_points` among them."""
    pts = np.empty(2 * s.size - 1)
    pts[0::2], pts[1::2] = s, 0.5 * (s[:-1] + s[1:])
    return pts, np.concatenate([[0], np.arange(1, pts.size, 2), [pts.size - 1]])


def _interval_accelerations(b: np.ndarray, ds: np.ndarray) -> np.ndarray:
    """``(b_{k+1} − b_k)/(2Δs_k)`` at the check points: each interval's at its midpoint,
    the first and last interval's at the ends (the profile's one-sided values there)."""
    a = np.diff(b) / (2.0 * ds)
    return np.concatenate([a[:1], a, a[-1:]])


@dataclass(frozen=True)
class ConvexData:
    """The linear part of the transcription, in scaled variables.

    The decision vector is ``x = [b̂ (free entries), ê_0, ê_1, w_0 … w_N]`` (``b = a_ref
    b̂``, ``a = a_ref â``, ``t_j = t_c + r ∘ w_j``, ``w_j`` of length m): b̂ at the N grid
    points, w at the N + 1 :func:`check_points`. An interval's acceleration is not a
    variable: ``â_k = (b̂_{k+1} − b̂_k)/(2Δs_k)`` is substituted into its midpoint's rows,
    which leaves no interval relation to impose (a smaller KKT system: measured 15–20 %
    less Ipopt time on helix-mcmp at N = 1000, the same iterates). ``ê_0``, ``ê_1`` are
    free accelerations of the start and end states (fixed to 0 at a zero-inertia end,
    where u = 0 and they act nowhere). ``b̂_1 … b̂_{N−2}`` are free; ``b̂_0`` and
    ``b̂_{N−1}`` are the fixed boundary values, or free at a zero-inertia end (``q′ = 0``,
    :func:`.common.free_ends`: there q̇ = q′ṡ = 0 whatever ṡ, and the tendon row of that
    point bounds ṡ² alone).

    Attributes
    ----------
    grid : ndarray, shape (N,)
    ds : ndarray, shape (N − 1,)
    a_ref : float
    b_ends : tuple of float
        ``(b̂_0, b̂_{N−1})`` where fixed (ignored at a free end).
    A : scipy.sparse.csc_matrix, shape (rows, nx)
        Equality constraints ``A x = rhs``: the tendon equations of every check point,
        rows scaled to unit largest coefficient.
    rhs : ndarray, shape (rows,)
    m : int
    box : TensionBox
    start : ndarray, shape (nx,) or None
        A point that satisfies every constraint with the tensions strictly inside the box
        (:func:`_feasible_start`), or None if the construction found none.
    free : tuple of bool
        Is ``b̂_0`` / ``b̂_{N−1}`` a decision variable?
    row_scale : ndarray, shape (rows,) or None
        The largest coefficient of each equality row before scaling (``A`` and ``rhs``
        are divided by it): a row's multiplier is this times the unscaled row's.
    """

    grid: np.ndarray
    ds: np.ndarray
    a_ref: float
    b_ends: tuple[float, float]
    A: sp.csc_matrix
    rhs: np.ndarray
    m: int
    box: TensionBox
    start: np.ndarray | None = None
    free: tuple[bool, bool] = (False, False)
    row_scale: np.ndarray | None = None

    @property
    def N(self) -> int:
        return int(self.grid.size)

    @property
    def K(self) -> int:
        """Number of check points (N + 1)."""
        return self.N + 1

    @property
    def nb(self) -> int:
        """Number of free speeds² b̂ (the first entries of x)."""
        return self.N - 2 + int(self.free[0]) + int(self.free[1])

    @property
    def nx(self) -> int:
        return self.nb + 2 + self.K * self.m

    @property
    def fixed_accelerations(self) -> list[int]:
        """Which of ``ê_0``, ``ê_1`` are fixed to 0 (the end accelerations at zero-inertia ends)."""
        return [j for j, f in ((0, self.free[0]), (1, self.free[1])) if f]

    def with_ends(self, free_values, fixed: tuple, join):
        """The N point values from the ``nb`` of the free speeds² (numpy, CasADi or cvxpy
        entries alike) with ``fixed[0]``, ``fixed[1]`` at fixed ends, joined by ``join``."""
        (f0, f1), nb = self.free, self.nb
        return join([free_values[:1] if f0 else fixed[0], free_values[int(f0): nb - int(f1)],
                     free_values[nb - 1:] if f1 else fixed[1]])

    def full_b(self, bfree: np.ndarray, fixed: tuple[float, float] | None = None) -> np.ndarray:
        """All N values from the ``nb`` free ones: the scaled speeds² with the fixed ends'
        boundary values filled in, or ``fixed`` there (e.g. the bound multipliers, 0)."""
        f0, f1 = self.b_ends if fixed is None else fixed
        return self.with_ends(bfree, ([f0], [f1]), lambda parts: np.concatenate([np.asarray(p, float) for p in parts]))

    def unpack(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(b, a, t)`` in physical units from a decision vector: b at the N grid points,
        a and t at the N + 1 check points, shapes (N,), (N + 1,), (N + 1, m)."""
        K, m, nb = self.K, self.m, self.nb
        bh = self.full_b(x[:nb])
        ah = _interval_accelerations(bh, self.ds)
        ah[0], ah[-1] = x[nb], x[nb + 1]
        w = x[nb + 2:].reshape(K, m)
        return self.a_ref * np.maximum(bh, 0.0), self.a_ref * ah, self.box.centre + self.box.radius * w


def build_data(problem: Problem, s: np.ndarray, g: PathDynamicsGrid, box: TensionBox) -> ConvexData:
    """Assemble the scaled linear constraints of the transcription on the grid ``s``.

    ``g`` holds the path dynamics at ``check_points(s)``. All coefficients are numbers;
    the sparse matrix is assembled from index arrays, without a loop over the grid.
    """
    N, n = s.size, g.u.shape[1]
    K = N + 1
    m = g.G.shape[2]
    if g.s.shape != (K,) or not np.allclose(g.s, check_points(s), rtol=0, atol=1e-14):
        raise ValueError(f"build_data: the dynamics must be given at the {K} check points of the grid")
    ds = np.diff(s)
    r, tc = box.radius, box.centre
    # reference acceleration (conditioning only): tendon range / inertia
    Gr = np.linalg.norm(g.G * r[None, None, :], axis=(1, 2))
    un = np.linalg.norm(g.u, axis=1)
    ratio = Gr[un > 0] / un[un > 0]
    a_ref = float(np.median(ratio)) if ratio.size else 1.0
    if not np.isfinite(a_ref) or a_ref <= 0:
        a_ref = 1.0
    free_ends_ = free_ends(problem)
    u_rows = g.u.copy()
    # at a zero-inertia end q′ = 0 exactly, so u = M q′ = 0: the round-off left in u would
    # let the end's free acceleration grow to ~1e19 and fake a torque u a there, allowing
    # a speed above the end's velocity limit
    u_rows[[j for j, f in ((0, free_ends_[0]), (K - 1, free_ends_[1])) if f]] = 0.0
    b_ends = tuple(0.0 if f else v ** 2 / a_ref for f, v in
                   zip(free_ends_, (problem.boundary.start_speed_per_s, problem.boundary.end_speed_per_s)))
    ib = np.full(N, -1)  # column of b̂_i (-1: fixed boundary value)
    is_free = np.ones(N, bool)
    is_free[0], is_free[-1] = free_ends_
    nb = int(is_free.sum())
    ib[is_free] = np.arange(nb)
    ie = nb + np.arange(2)  # the end states' accelerations
    iw = (nb + 2) + np.arange(K * m).reshape(K, m)
    bfix = np.zeros(N)
    bfix[0], bfix[-1] = b_ends
    k = np.arange(N - 1)
    rows, cols, vals = [], [], []
    # tendon rows: E_j w_j − F_j (u_j â_j + v2_j b̂_j) a_ref = F_j (v0_j − G_j t_c), with
    # â_j, b̂_j the check point's acceleration and speed² (below)
    if problem.limits.allocation == "2":
        Fs = np.linalg.pinv(g.G)  # G⁺, (K, m, n); full row rank was checked (grid_rank_loss)
        E = np.broadcast_to(np.diag(r), (K, m, m))
        p = m
    else:
        Fs = np.broadcast_to(np.eye(n), (K, n, n))
        E = g.G * r[None, None, :]
        p = n
    Fu = np.einsum("kpn,kn->kp", Fs, u_rows) * a_ref
    Fv = np.einsum("kpn,kn->kp", Fs, g.v2) * a_ref
    rhs_dyn = np.einsum("kpn,kn->kp", Fs, g.v0 - np.einsum("knm,m->kn", g.G, tc))
    row0 = np.arange(K)[:, None] * p + np.arange(p)[None, :]  # (K, p)
    # w block
    rows.append(np.repeat(row0[:, :, None], m, axis=2).ravel())
    cols.append(np.repeat(iw[:, None, :], p, axis=1).ravel())
    vals.append(np.asarray(E).ravel())
    # the end states' accelerations ê
    for j, col in ((0, ie[0]), (K - 1, ie[1])):
        rows.append(row0[j]); cols.append(np.full(p, col)); vals.append(-Fu[j])
    # b̂_i in the rows of check point j: −Fv b̂ at the ends; at interval k's midpoint
    # â_k = (b̂_{k+1} − b̂_k)/(2Δs_k) and b̂ = (b̂_k + b̂_{k+1})/2, so b̂_k enters with
    # Fu/(2Δs_k) − Fv/2 and b̂_{k+1} with −Fu/(2Δs_k) − Fv/2; fixed ends go to the
    # right-hand side
    jj = np.concatenate([[0], k + 1, k + 1, [K - 1]])
    ii = np.concatenate([[0], k, k + 1, [N - 1]])
    cu = np.concatenate([[0.0], 1.0 / (2 * ds), -1.0 / (2 * ds), [0.0]])
    cvb = np.concatenate([[-1.0], np.full(2 * (N - 1), -0.5), [-1.0]])
    C = cu[:, None] * Fu[jj] + cvb[:, None] * Fv[jj]  # (entries, p)
    free = ib[ii] >= 0
    rows.append(row0[jj[free]].ravel()); cols.append(np.repeat(ib[ii[free]], p)); vals.append(C[free].ravel())
    rhs_free = rhs_dyn.copy()  # the rows with every b̂ a variable (the feasible start's form)
    np.add.at(rhs_dyn, jj[~free], -C[~free] * bfix[ii[~free]][:, None])

    start = _feasible_start(s, b_ends, E, Fu, Fv, rhs_free, free_ends_)
    if start is not None:
        # keep the free b̂ and the end accelerations (the interval ones are substituted)
        start = np.concatenate([start[:N][is_free], start[[N, N + K - 1]], start[N + K:]])
    nrows = K * p
    A = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(nrows, nb + 2 + K * m)).tocsr()
    A.eliminate_zeros()
    rhs = rhs_dyn.ravel()
    rmax = np.asarray(abs(A).max(axis=1).todense()).ravel()
    rmax[rmax == 0] = 1.0
    D = sp.diags(1.0 / rmax)
    return ConvexData(s, ds, a_ref, b_ends, (D @ A).tocsc(), rhs / rmax, m, box, start, free_ends_, rmax)


#: Rest states whose tensions are closer than this to a limit (in |w|, the offset from the
#: box centre over the half-range) get no feasible start: the barrier would start pinned.
START_MAX_REST = 0.99


def _min_norm(E: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``E_kᵀ (E_k E_kᵀ)⁻¹ r_k`` for every k: (N, p, m), (N, p) -> (N, m)."""
    y = np.linalg.solve(np.einsum("kpm,kqm->kpq", E, E), r[:, :, None])[:, :, 0]
    return np.einsum("kpm,kp->km", E, y)


def _profile_shape(s: np.ndarray, b_ends: tuple[float, float],
                   free: tuple[bool, bool] = (False, False)) -> tuple[np.ndarray, ...]:
    """``b̂ = β₀ + B β₁`` at the grid points with ``β₀ = b̂_0 (1 − s) + b̂_{N−1} s``,
    ``β₁ = 4 s (1 − s)`` (the factor s, or 1 − s, dropped at a free end, so that b̂ > 0
    there), and the accelerations at the check points (:func:`_interval_accelerations`,
    0 at a free end, whose acceleration is fixed) likewise split, ``â = α₀ + B α₁``:
    returns ``β₀, β₁, α₀, α₁``."""
    beta0 = b_ends[0] * (1 - s) + b_ends[1] * s
    beta1 = np.ones_like(s) * (1.0 if free[0] else 2.0 * s) * (1.0 if free[1] else 2.0 * (1 - s))
    ds = np.diff(s)

    def acc(beta: np.ndarray) -> np.ndarray:
        a = _interval_accelerations(beta, ds)
        a[[j for j, f in ((0, free[0]), (a.size - 1, free[1])) if f]] = 0.0
        return a

    return beta0, beta1, acc(beta0), acc(beta1)


def _feasible_start(s: np.ndarray, b_ends: tuple[float, float], E: np.ndarray, Fu: np.ndarray,
                   Fv: np.ndarray, rhs_dyn: np.ndarray,
                   free: tuple[bool, bool] = (False, False)) -> np.ndarray | None:
    """A strictly feasible starting point of the transcription, or None.

    The profile ``b̂ = β₀ + B β₁`` (:func:`_profile_shape`) meets the boundary speeds for
    every B, and its interval accelerations are its differences; the tendon rows
    ``E_j w_j = r_j(B)`` (before row scaling) are affine in B,
    ``r_j = rhs_j + Fu_j â_j + Fv_j b̂(check j) = r⁰_j + B r¹_j``.
    The start is the minimum-norm solution ``w_j = E_jᵀ(E_j E_jᵀ)⁻¹ r_j = w⁰_j + B w¹_j``
    (E_j has full row rank, checked by :func:`.common.grid_rank_loss`; for allocation "2"
    it is the only solution), and B the largest value that keeps every ``|w|`` below
    ``θ = (1 + ‖w⁰‖∞)/2``, halfway between the rest tensions and the limits. None if
    ``‖w⁰‖∞ ≥`` :data:`START_MAX_REST` or no B > 0 exists; then :func:`_initial_guess`
    is used. Starting feasible skips the iterations Ipopt otherwise spends reaching the
    constraint set: measured at N = 1000 (with the affine corrector) helix-mcmp "2" in 13
    instead of 16 iterations, pulley-link 10 instead of 13; no problem needed more than
    one more iteration, and T moved by at most 2e-11 (solver tolerance).

    Parameters
    ----------
    s : ndarray, shape (N,)
    b_ends : tuple of float
        Scaled boundary values ``b̂_0``, ``b̂_{N−1}``.
    E : ndarray, shape (N + 1, p, m)
        Tension block of the tendon rows (at the check points).
    Fu, Fv, rhs_dyn : ndarray, shape (N + 1, p)
        Coefficients of a check point's â and b̂, and the right-hand side before the fixed
        end values are moved to it (see :func:`build_data`).
    free : tuple of bool
        Free ends (zero-inertia): b̂ there is B β₁ > 0 instead of the boundary value.

    Returns
    -------
    ndarray or None
        ``[b̂ at all N points, â at the N + 1 check points, w]``; :func:`build_data` keeps
        the free b̂ and the end accelerations.
    """
    beta0, beta1, alpha0, alpha1 = _profile_shape(s, b_ends, free)
    E = np.asarray(E)
    r0 = rhs_dyn + Fu * alpha0[:, None] + Fv * at_checks(beta0)[:, None]
    r1 = Fu * alpha1[:, None] + Fv * at_checks(beta1)[:, None]
    w0 = _min_norm(E, r0)
    rest = float(np.max(np.abs(w0), initial=0.0))
    if not rest < START_MAX_REST:
        return None
    w1 = _min_norm(E, r1)
    theta = 0.5 * (1.0 + rest)
    # |w0 + B w1| <= θ for B >= 0: B <= (θ - sign(w1) w0)/|w1|
    moving = np.abs(w1) > 0
    limits = (theta - np.sign(w1[moving]) * w0[moving]) / np.abs(w1[moving])
    B = float(np.min(limits, initial=np.inf))
    if not (np.isfinite(B) and B > 0):
        return None
    bh, ah = beta0 + B * beta1, alpha0 + B * alpha1
    return np.concatenate([bh, ah, (w0 + B * w1).ravel()])  # all N speeds² (the caller keeps the free ones)


def _initial_guess(data: ConvexData) -> np.ndarray:
    """A positive, interval-consistent starting point (the problem is convex: any will do)."""
    N, s = data.N, data.grid
    beta0, beta1, alpha0, alpha1 = _profile_shape(s, data.b_ends, data.free)
    keep = np.ones(N, bool)
    keep[0], keep[-1] = data.free
    al = alpha0 + 0.1 * alpha1
    return np.concatenate([(beta0 + 0.1 * beta1)[keep], al[[0, -1]], np.zeros(data.K * data.m)])


def _time(data: ConvexData, x: np.ndarray) -> float:
    """T of a decision vector (the objective, in seconds)."""
    b = data.unpack(x)[0]
    sq = np.sqrt(b)
    return float(np.sum(2.0 * data.ds / np.maximum(sq[:-1] + sq[1:], 1e-300)))


@dataclass(frozen=True)
class _Run:
    """One solver run: the decision vector, the solver's stats, a failed or infeasible
    status with its message (None, "" on success) and, from Ipopt, the multipliers of the
    bounds and of the equality rows (for a warm start of a finer grid)."""

    x: np.ndarray
    stats: dict
    bad: Status | None
    message: str
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None


#: Ipopt options of a solve started from a coarser grid's solution (:func:`_transfer`):
#: its primal and dual point, a barrier parameter near where that solve ended and the
#: monotone (Fiacco–McCormick) update, which does not first raise it again as the adaptive
#: update's oracle does. Measured on helix-mcmp (ratio 4, the final grid's iterations):
#: N = 1000, 2000, 4000 in 18, 16, 14 instead of 20, 21, 23 cold; with the adaptive update
#: (mu_init 1e-4 to 1e-7, bound pushes 1e-9 or 1e-6) they took 9 to 25, unevenly.
WARM_IPOPT = {"warm_start_init_point": "yes", "mu_strategy": "monotone", "mu_init": 1e-7,
              "warm_start_bound_push": 1e-6, "warm_start_mult_bound_push": 1e-6}


def _solve_ipopt(data: ConvexData, opts: ConvexOptions,
                 warm: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> _Run:
    """Ipopt on the transcription, from the slow profile or, with ``warm = (x0, lam_x0,
    lam_g0)`` (:func:`_transfer`), from that point with :data:`WARM_IPOPT`."""
    N, K, nb = data.N, data.K, data.nb
    x = ca.MX.sym("x", data.nx)
    # a free end's √b̂ is an expression, a fixed one a constant (√0 has no derivative)
    sq = data.with_ends(ca.sqrt(x[:nb]), tuple(np.sqrt(data.b_ends)), lambda parts: ca.vertcat(*parts))
    T = ca.sum1(2.0 * data.ds / (sq[:-1] + sq[1:])) / np.sqrt(data.a_ref)
    A = sparse_dm(data.A)
    g = ca.mtimes(A, x)
    cold = data.start if data.start is not None else _initial_guess(data)
    n_bounds = nb + 2 * K * data.m
    ipopt = ipopt_options(opts.tol, opts.max_iter, linear=True, exact_bounds=True, expand=False)
    ipopt["ipopt"].update(
        obj_scaling_factor=n_bounds / _time(data, cold),  # against the barrier's duality gap
        mu_strategy="adaptive",  # convex: measured 25-30 % fewer iterations than "monotone"
        corrector_type="affine",  # Mehrotra-type corrector: helix-mcmp N = 1000 in 20 iterations, not 25
        # QAMD ordering (an earlier wall-time measurement favoured it; under valgrind the
        # orders 2, 4, 5 and 6 execute the same instruction count on helix-mcmp)
        mumps_pivot_order=6,
        # MUMPS's column permutation by a maximum-cardinality matching only (MC64 job 1),
        # not the default's weighted matching and scaling: its analysis had grown ×13 from
        # N = 1000 to 4000 on helix-mcmp (0.10 → 1.27 s), and the factorizations are
        # faster too; the time per Ipopt iteration is then linear in N (16.2, 130 ms at
        # N = 500, 4000), the same iterates (T to 1e-15)
        mumps_permuting_scaling=1,
    )
    if warm is not None:
        ipopt["ipopt"].update(WARM_IPOPT)
    # the constraint Jacobian is the constant A: handing it over saves CasADi deriving its
    # sparsity through the product (measured 0.07 -> 0.03 s of solver construction on
    # helix-mcmp at N = 1000, 117 000 nonzeros)
    p = ca.MX.sym("p", 0)
    ipopt["jac_g"] = ca.Function("jac_g", [x, p], [g, ca.MX(A)], ["x", "p"], ["g", "jac_g_x"])
    solver = ca.nlpsol("convex_mintime", "ipopt", {"x": x, "f": T, "g": g}, ipopt)
    lbx, ubx = _variable_bounds(data)
    args = dict(x0=cold, lbx=lbx, ubx=ubx, lbg=data.rhs, ubg=data.rhs)
    if warm is not None:
        args.update(x0=warm[0], lam_x0=warm[1], lam_g0=warm[2])
    res, out = run_ipopt(solver, **args)
    xs, lam_x, lam_g = (np.array(res[k]).ravel() for k in ("x", "lam_x", "lam_g"))
    stats = out.stats()
    if out.success:
        return _Run(xs, stats, None, "", lam_x, lam_g)
    if out.infeasible:
        return _Run(xs, stats, Status.INFEASIBLE, (
            f"no admissible profile on the grid: Ipopt reports {out.return_status} after {out.iterations} "
            "iterations (all constraints are linear, so its point of least violation certifies it)"))
    return _Run(xs, stats, Status.FAILED,
                f"Ipopt did not converge: {out.return_status} after {out.iterations} iterations")


def _variable_bounds(data: ConvexData) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` of the decision vector: b̂ ≥ 0, the end accelerations free (fixed
    to 0 at a zero-inertia end, where u = 0 and they act nowhere), |w| ≤ 1."""
    nb, Km = data.nb, data.K * data.m
    lbx = np.concatenate([np.zeros(nb), np.full(2, -np.inf), -np.ones(Km)])
    ubx = np.concatenate([np.full(nb, np.inf), np.full(2, np.inf), np.ones(Km)])
    fixed = nb + np.asarray(data.fixed_accelerations, int)
    lbx[fixed] = ubx[fixed] = 0.0
    return lbx, ubx


def _lp_infeasible(data: ConvexData) -> tuple[_Run | None, dict]:
    """The transcription's infeasibility proved by a linear program (a run, or None), and
    the LP's stats (``lp_feasibility_s``, its wall time; ``lp_status``, scipy's code).

    Every constraint is linear, so the NLP is infeasible exactly where the LP of its
    constraints with a zero objective is (HiGHS, through scipy). It is asked where a
    coarse grid of :func:`_solve_sequence` was infeasible, because Ipopt proves
    infeasibility only through its restoration phase: on two stress files (four and six
    coordinates, allocation "2") the N-point grid's proof took 306 iterations and 314 s at
    N = 2000, and 272 iterations and 216 s at N = 1000; this LP took 3.6 and 0.02 s, with
    the same verdict. Not where the slow profile only finds no strictly feasible start:
    that is so on many feasible problems too (two-link-arm; 16 of the 48 files of that
    round), where this LP took up to 1.4 s at N = 1000, as long as Ipopt's solve. HiGHS's
    feasibility tolerance
    (1e-7 on rows scaled to a unit largest coefficient) is looser than Ipopt's
    ``constr_viol_tol`` (1e-9), so a grid it calls infeasible Ipopt cannot solve either.
    None where the LP finds a point or does not conclude: Ipopt then runs as before.
    """
    lbx, ubx = _variable_bounds(data)
    t0 = time.perf_counter()
    res = linprog(np.zeros(data.nx), A_eq=data.A, b_eq=data.rhs, bounds=np.column_stack([lbx, ubx]),
                  method="highs")
    stats = {"lp_feasibility_s": time.perf_counter() - t0, "lp_status": int(res.status)}
    if res.status != INFEASIBLE:
        return None, stats
    stats.update(solver="highs", return_status="Infeasible", iterations=int(getattr(res, "nit", 0) or 0))
    return _Run(np.zeros(data.nx), dict(stats), Status.INFEASIBLE,
                "no admissible profile on the grid: its constraints, all linear, are infeasible (a HiGHS LP)"), stats


#: Grid sequence of ``coarse_start``: each grid has about this many times fewer intervals
#: than the next, and the coarsest at least :data:`COARSE_MIN_POINTS` points.
COARSE_RATIO = 4
COARSE_MIN_POINTS = 200
"""Fewest points of a coarse grid: below 4·200 points a grid is solved from the slow profile
alone (the coarse solves' own set-up, ~10 ms each, is then most of what they would save)."""


def coarse_grids(N: int) -> list[int]:
    """The grids solved in turn for an N-point solve with ``coarse_start``, ending with N:
    ``N_{i−1} − 1 = round((N_i − 1)/COARSE_RATIO)`` intervals while that leaves at least
    :data:`COARSE_MIN_POINTS` points (``[N]`` for N < ~800)."""
    grids = [int(N)]
    while (grids[-1] - 1) / COARSE_RATIO + 1 >= COARSE_MIN_POINTS:
        grids.append(int(round((grids[-1] - 1) / COARSE_RATIO)) + 1)
    return grids[::-1]


def _transfer(coarse: ConvexData, run: _Run, fine: ConvexData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A warm start of ``fine`` from the solution ``run`` of ``coarse``: ``(x0, lam_x0,
    lam_g0)``.

    The speeds² b (in physical units: the grids' ``a_ref`` differ) and the scaled tensions
    w are interpolated linearly in s, b between grid points, w between check points (both
    grids' check points include the ends); the end accelerations are carried over. The
    multipliers of the interior check points' rows and tension bounds are interpolated too,
    times ``Δs_fine/Δs_coarse``: T is a sum over intervals, so the multiplier of a midpoint's
    constraint is a density times its interval's length. Row multipliers are unscaled with
    the coarse ``row_scale`` and rescaled with the fine one. The ends' rows and bounds keep
    theirs (one state each on both grids; at a zero-inertia end, whose multipliers shrink
    with the grid, this start is ~Δs_coarse/Δs_fine too large there: rescaling it changed
    no iteration count). The end accelerations have no bounds and a fixed end speed is no
    variable (multipliers 0).
    """
    Kc, Kf, m = coarse.K, fine.K, coarse.m
    sc, sf = check_points(coarse.grid), check_points(fine.grid)
    ratio = fine.ds[0] / coarse.ds[0]  # uniform grids
    density = np.ones(Kf)
    density[1:-1] = ratio

    # linear interpolation weights from the coarse check points to the fine ones (both
    # increasing from 0 to 1), shared by every column
    j = np.clip(np.searchsorted(sc, sf, side="right") - 1, 0, Kc - 2)
    frac = ((sf - sc[j]) / (sc[j + 1] - sc[j]))[:, None]

    def at_fine(values: np.ndarray, weight: np.ndarray | None = None) -> np.ndarray:
        """Check-point values (Kc, k) at the fine check points (Kf, k)."""
        out = (1.0 - frac) * values[j] + frac * values[j + 1]
        return out if weight is None else out * weight[:, None]

    nbc = coarse.nb
    keep = np.ones(fine.N, bool)
    keep[0], keep[-1] = fine.free
    b = np.interp(fine.grid, coarse.grid, coarse.a_ref * coarse.full_b(run.x[:nbc])) / fine.a_ref
    e = run.x[nbc:nbc + 2] * (coarse.a_ref / fine.a_ref)
    w = at_fine(run.x[nbc + 2:].reshape(Kc, m))
    x0 = np.concatenate([b[keep], e, w.ravel()])
    # bound multipliers: of b̂ ≥ 0 (per unit of physical b, then of the fine b̂), and of |w| ≤ 1
    zb_coarse = coarse.full_b(run.lam_x[:nbc], fixed=(0.0, 0.0))  # a fixed end: no bound, no multiplier
    zb = np.interp(fine.grid, coarse.grid, zb_coarse / coarse.a_ref) * ratio * fine.a_ref
    zw = at_fine(run.lam_x[nbc + 2:].reshape(Kc, m), density)
    lam_x0 = np.concatenate([zb[keep], np.zeros(2), zw.ravel()])
    p = coarse.rhs.size // Kc  # rows per check point
    unscaled = (run.lam_g / coarse.row_scale).reshape(Kc, p)
    lam_g0 = at_fine(unscaled, density).ravel() * fine.row_scale
    return x0, lam_x0, lam_g0


def _level(N: int, run: _Run, warm: bool) -> dict:
    """One grid of a ``coarse_start`` sequence, for ``stats["levels"]``."""
    return {"grid": N, "start": "coarser grid" if warm else "slow profile",
            "iterations": run.stats.get("iterations"), "return_status": run.stats.get("return_status"),
            "ipopt_wall_s": run.stats.get("ipopt_wall_s")}


def _solve_sequence(problem: Problem, data: ConvexData, box: TensionBox,
                    opts: ConvexOptions) -> _Run:
    """``data`` (the N-point grid) solved after the coarser grids of :func:`coarse_grids`,
    each started from the one before; from the slow profile if any of them does not
    succeed (or cannot be built), except where one of them is infeasible and the N-point
    grid's LP proves it infeasible too (:func:`_lp_infeasible`, with ``lp_first``).
    Returns the N-point run, its stats with the levels' records and totals (``levels``,
    ``iterations_total``, ``ipopt_wall_total_s``)."""
    levels: list[dict] = []
    infeasible = False  # did a coarse or warm-started Ipopt run prove its grid infeasible?
    prev: tuple[ConvexData, _Run] | None = None
    for Nc in coarse_grids(data.N)[:-1]:
        grid = np.linspace(0.0, 1.0, Nc)
        try:
            coarse = build_data(problem, grid, path_dynamics(problem).evaluate(check_points(grid)), box)
        except (np.linalg.LinAlgError, ValueError) as exc:  # a coarse check point where G loses rank
            log.info("convex coarse grid %d not built (%s): solving the %d-point grid from the slow profile",
                     Nc, exc, data.N)
            prev = None
            break
        run = _solve_ipopt(coarse, opts, None if prev is None else _transfer(*prev, coarse))
        levels.append(_level(Nc, run, prev is not None))
        if run.bad is not None:
            prev, infeasible = None, run.bad is Status.INFEASIBLE
            break
        prev = (coarse, run)
    run = None
    if prev is not None:
        run = _solve_ipopt(data, opts, _transfer(*prev, data))
        levels.append(_level(data.N, run, True))
        infeasible = run.bad is Status.INFEASIBLE
    lp_stats: dict = {}
    if (run is None or run.bad is not None) and infeasible and opts.lp_first:
        lp, lp_stats = _lp_infeasible(data)  # the N-point grid's LP decides before its cold solve
        if lp is not None:
            return _with_levels(lp, levels)
    if run is None or run.bad is not None:
        run = _solve_ipopt(data, opts)
        levels.append(_level(data.N, run, False))
        if run.bad is Status.INFEASIBLE and lp_stats.get("lp_status") == 0:  # the two disagree: no verdict
            run = _Run(run.x, run.stats, Status.FAILED, f"{run.message}, but an LP (HiGHS) found the constraints "
                       "feasible to its tolerance (1e-7): the grid is too close to infeasible to tell")
    return _with_levels(run, levels, **lp_stats)


def _with_levels(run: _Run, levels: list[dict], **extra) -> _Run:
    """``run`` with the levels' records and totals in its stats (:func:`_solve_sequence`)."""
    run.stats.update(levels=levels, iterations_total=sum(lv["iterations"] for lv in levels),
                     ipopt_wall_total_s=sum(lv["ipopt_wall_s"] for lv in levels), **extra)
    return run


def _solve_clarabel(data: ConvexData, opts: ConvexOptions) -> _Run:
    import cvxpy as cp

    N, K, m, nb = data.N, data.K, data.m, data.nb
    bi = cp.Variable(nb)
    ah = cp.Variable(2)
    w = cp.Variable(K * m)
    ci = cp.Variable(nb)  # c_k <= √b_k at the free points; fixed ends are the constants √b̂
    d = cp.Variable(N - 1)
    x = cp.hstack([bi, ah, w])
    c = data.with_ends(ci, (np.sqrt([data.b_ends[0]]), np.sqrt([data.b_ends[1]])), cp.hstack)
    xc = c[:-1] + c[1:]
    cons = [
        data.A @ x == data.rhs,
        w >= -1, w <= 1,
        *[ah[j] == 0 for j in data.fixed_accelerations],  # act nowhere (see _solve_ipopt)
        cp.SOC(bi + 1, cp.vstack([2 * ci, bi - 1]), axis=0),
        cp.SOC(xc + d, cp.vstack([2 * np.ones(N - 1), xc - d]), axis=0),
    ]
    prob = cp.Problem(cp.Minimize((2.0 * data.ds / np.sqrt(data.a_ref)) @ d), cons)
    t0 = time.perf_counter()
    try:
        prob.solve(solver=cp.CLARABEL, max_iter=opts.max_iter, tol_gap_abs=opts.tol, tol_gap_rel=opts.tol,
                   tol_feas=opts.tol)
    except cp.error.SolverError as exc:
        return _Run(np.zeros(data.nx), {"solver": "clarabel", "wall_clarabel_s": time.perf_counter() - t0},
                    Status.FAILED, f"Clarabel failed: {exc}")
    st = prob.solver_stats
    stats = {"solver": "clarabel", "return_status": str(prob.status),
             "iterations": int(st.num_iters) if st.num_iters is not None else -1,
             "clarabel_wall_s": float(st.solve_time) if st.solve_time is not None else float("nan"),
             "cvxpy_wall_s": time.perf_counter() - t0}
    if prob.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        return _Run(np.zeros(data.nx), stats, Status.INFEASIBLE, f"no admissible profile: Clarabel reports {prob.status}")
    if prob.status != cp.OPTIMAL or x.value is None:
        return _Run(np.zeros(data.nx), stats, Status.FAILED, f"Clarabel did not converge: {prob.status}")
    return _Run(np.asarray(x.value, float), stats, None, "")


def solve(problem: Problem, options: ConvexOptions | None = None) -> Solution:
    """Globally minimum time of ``problem`` on a path grid (convex transcription).

    Parameters
    ----------
    problem : Problem
    options : ConvexOptions, optional

    Returns
    -------
    Solution
        ``T`` is the exact time of the piecewise-constant-acceleration profile on the
        N-point grid. The samples (``s``, ``t``, ``sd``, ``sdd``, ``tensions``) are its
        N + 1 :func:`check_points`, where the tendon limits are imposed (failed and
        infeasible solves report them too): ``sdd`` is each interval's acceleration at its
        midpoint and, at an end, the admissible value nearest to the first or last
        interval's (:func:`.common.end_acceleration`; that interval's own at a
        zero-inertia end, where the tensions do not depend on it);
        ``tensions`` are the project's allocation along the profile, checked by
        :func:`.common.finish_solution`. ``stats``: ``solver``, ``iterations``,
        ``return_status``, the solver's wall time, ``build_s``; with the coarse start also
        ``levels`` (each grid's ``grid``, ``start``, ``iterations``, ``return_status``,
        ``ipopt_wall_s``), ``iterations_total`` and ``ipopt_wall_total_s`` (all grids; the
        other solver fields are the N-point grid's run); the profile at the grid
        points ``node_s``, ``node_t``, ``node_sd`` (N); the NLP's own tensions
        ``decision_tensions`` (N + 1, m) and accelerations ``decision_sdd`` with
        ``decision_index`` (their rows of ``s``), their largest limit violation
        ``decision_violation`` and tendon-equation residual ``decision_residual``
        (newtons and N·m); where a coarse grid was infeasible, ``lp_feasibility_s`` and
        ``lp_status`` of the N-point grid's LP (:func:`_lp_infeasible`; its infeasible
        verdict has ``solver`` "highs").
        ``mvc`` is not formed (nan). Infeasible or failed solves carry the solver's
        message and no time.
    """
    opts = options or ConvexOptions()
    t0 = time.perf_counter()
    N = opts.grid or problem.solver.grid
    grid = np.linspace(0.0, 1.0, N)
    box = tension_box(problem)
    pts, chk = interleaved(grid)
    g_all = path_dynamics(problem).evaluate(pts)
    stats: dict = {}
    lost = grid_rank_loss(g_all)  # at the grid points and the midpoints
    if lost:
        loss = lost[0][1]
        stats["wall_s"] = time.perf_counter() - t0
        return not_solved(problem, "convex", Status.INFEASIBLE, loss.message, box, stats, s=sample_points(N),
                          infeasible_at=loss.s)
    g = g_all.take(chk)
    data = build_data(problem, grid, g, box)
    stats["build_s"] = time.perf_counter() - t0
    if opts.solver == "clarabel":
        run = _solve_clarabel(data, opts)
    elif opts.coarse_start and len(coarse_grids(N)) > 1:
        run = _solve_sequence(problem, data, box, opts)
    else:
        run = _solve_ipopt(data, opts)
    xs, bad, msg = run.x, run.bad, run.message
    stats.update(run.stats)
    if bad is not None:
        stats["wall_s"] = time.perf_counter() - t0
        log.info("convex (%s) on %s: %s", opts.solver, problem.name, msg)
        return not_solved(problem, "convex", bad, msg, box, stats, s=sample_points(N))
    b, a, t = data.unpack(xs)
    sqb = np.sqrt(b)
    dt = 2.0 * data.ds / np.maximum(sqb[:-1] + sqb[1:], 1e-300)
    t_node = np.concatenate([[0.0], np.cumsum(dt)])
    T = float(t_node[-1])
    sd = np.sqrt(at_checks(b))
    # a midpoint is reached from its interval's start at constant acceleration
    t_mid = t_node[:-1] + data.ds / np.maximum(sqb[:-1] + sd[1:-1], 1e-300)
    t_chk = np.concatenate([[0.0], t_mid, [T]])
    viol, resid = decision_check(g, t, sd, a, box)
    stats.update(decision_tensions=t, decision_sdd=a, decision_index=np.arange(data.K), decision_violation=viol,
                 decision_residual=resid, a_ref=data.a_ref, node_s=grid, node_t=t_node, node_sd=sqb)
    stats["wall_s"] = time.perf_counter() - t0
    # the NLP's end accelerations are free variables of the end states; the profile's
    # accelerations there are the first and last interval's, which the NLP constrains at
    # their midpoints only: the admissible one nearest to each is reported
    # (end_acceleration), so that every returned tension, the ends' too, is checked.
    region = bare_region(problem, box)
    a_profile = _interval_accelerations(b, data.ds)
    for j, i, f in ((0, 0, data.free[0]), (data.K - 1, N - 1, data.free[1])):
        if not f:  # at a zero-inertia end the tensions do not depend on s̈
            # (the NLP's own end acceleration, admissible, where round-off leaves none)
            a_profile[j] = end_acceleration(region, float(g.s[j]), float(b[i]), float(a_profile[j]),
                                            fallback=float(a[j]))
    return finish_solution(problem, "convex", g.s, g, t_chk, sd, a_profile, T, np.full(data.K, np.nan), [],
                           stats, region)
