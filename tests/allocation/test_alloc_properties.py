"""Property tests of the allocation on random full-row-rank G (seed §3–4).

Each optimum is checked against an *independent* formulation: scipy's HiGHS LP written in
the tension space (``min θ s.t. G t = τ, −θ ≤ D t − e ≤ θ``, no null-space basis), a cvxpy
QP (Clarabel), a dense grid search over η for ρ ≤ 2, and the closed-form projection for
least squares.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from scipy.stats import ortho_group

from tens_ocp.allocation import allocate, percent_saturation
from tens_ocp.allocation.core import _core_single
from tens_ocp.linalg import range_and_null_space

SETTINGS = dict(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# HiGHS run with tight feasibility tolerances: its vertex solution then agrees with the
# exact optimum to ~1e-12; 1e-8 relative leaves room for HiGHS's 1e-10 tolerances scaled
# by ‖G‖ (entries of order 1, tensions of order 10).
HIGHS_OPTIONS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
LP_RTOL = 1e-8
# Clarabel's default gap tolerances are 1e-8 on the objective ‖t‖²; the 2-norm then agrees
# to ~1e-8 relative. 1e-6 covers the interior-point solver's slight infeasibility.
QP_RTOL = 1e-6
# Round-off of G t against τ: t = G⁺τ + G⊥η is formed with O(m) flops from SVD factors
# accurate to ~eps·cond(G); cond(G) ≤ 1e3 below, so 1e-10 relative to ‖G‖‖t‖ + ‖τ‖.
EQ_RTOL = 1e-10


@st.composite
def problems(draw, max_m: int = 8, max_rho: int | None = None, uniform: bool | None = None, scale=None):
    """(G, τ, f_y): G standard normal n × m with cond ≤ 1e3, τ = G t₀ with t₀ ∈ [0, f_y]·scale."""
    m = draw(st.integers(2, max_m))
    lo = 1 if max_rho is None else max(1, m - max_rho)
    n = draw(st.integers(lo, m - 1))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    G = rng.standard_normal((n, m))
    assume(np.linalg.cond(G) < 1e3)
    uni = draw(st.booleans()) if uniform is None else uniform
    fy = 10.0 if uni else rng.uniform(5.0, 15.0, m)
    s = draw(st.sampled_from([0.5, 1.0, 1.5])) if scale is None else scale
    t0 = rng.uniform(0.0, 1.0, m) * fy * s
    return G, G @ t0, fy


def highs_minmax(G, tau, fy):
    """min ‖D t − e‖∞ s.t. G t = τ, in the tension space (variables t, θ)."""
    n, m = G.shape
    D = 2.0 / np.broadcast_to(fy, (m,))
    c = np.r_[np.zeros(m), 1.0]
    # D t − e ≤ θ and −(D t − e) ≤ θ
    A_ub = np.block([[np.diag(D), -np.ones((m, 1))], [-np.diag(D), -np.ones((m, 1))]])
    b_ub = np.r_[np.ones(m), -np.ones(m)]
    A_eq = np.c_[G, np.zeros((n, 1))]
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=tau, bounds=[(None, None)] * (m + 1),
                  method="highs", options=HIGHS_OPTIONS)
    assert res.status == 0, res.message
    return res.fun, res.x[:m]


def check_equation(G, tau, t):
    scale = np.linalg.norm(G) * np.linalg.norm(t) + np.linalg.norm(tau)
    np.testing.assert_allclose(G @ t, tau, atol=EQ_RTOL * scale, rtol=0)


@given(problems())
@settings(**SETTINGS)
@pytest.mark.parametrize("method", ["inf", "2"])
def test_tensions_solve_G_t_equals_tau(method, problem):
    """G t = τ (seed eq. 1) for t = G⁺τ + G⊥η, and S is eq. (3) of the returned tensions."""
    G, tau, fy = problem
    res = allocate(G, tau, fy, method)
    check_equation(G, tau, res.tensions)
    # τ = G t₀ is in the range: the residual of the range test is round-off as well
    assert res.range_residual <= EQ_RTOL * (np.linalg.norm(G) * np.linalg.norm(res.tensions) + np.linalg.norm(tau))
    # S is recomputed from its definition ‖D t − e‖∞ (float round-off only)
    D = 2.0 / np.broadcast_to(fy, G.shape[1:])
    assert res.saturation == pytest.approx(np.abs(D * res.tensions - 1).max(), rel=1e-14, abs=1e-14)


@given(problems())
@settings(**SETTINGS)
def test_minmax_is_optimal_against_highs(problem):
    """η∞* attains the optimum of the tension-space LP solved by HiGHS."""
    G, tau, fy = problem
    res = allocate(G, tau, fy, "inf")
    ref, _ = highs_minmax(G, tau, fy)
    assert res.saturation == pytest.approx(ref, rel=LP_RTOL, abs=LP_RTOL)
    # the certificate (primal − dual) is at round-off level: CERT_RTOL = 1e-9 is accepted
    assert res.optimality_gap <= 1e-9 * (1 + res.saturation)


@given(problems(max_m=5, max_rho=2))
@settings(**SETTINGS)
def test_minmax_beats_every_point_of_a_dense_grid(problem):
    """No η on a dense grid around η∞* has a lower S (ρ ≤ 2; S is convex in η, so a
    neighbourhood check is a global one)."""
    G, tau, fy = problem
    res = allocate(G, tau, fy, "inf")
    rho = res.nullity
    axis = np.linspace(-2.0, 2.0, 401 if rho == 1 else 81)
    grids = np.meshgrid(*([axis] * rho), indexing="ij")
    etas = res.eta + np.stack([g.ravel() for g in grids], axis=1)
    t = res.tensions[None, :] + (etas - res.eta) @ res.G_perp.T
    S_grid = percent_saturation(t, fy)
    # the grid contains η∞* itself (offset 0), so equality is attained; nothing is lower
    # beyond float round-off of forming t (1e-12 on S of order 1)
    assert S_grid.min() >= res.saturation - 1e-12


@given(problems())
@settings(**SETTINGS)
def test_least_squares_closed_form(problem):
    """η₂* = G⊥ᵀ t_d (seed §4) and t(η₂*) is the projection of t_d onto {t : G t = τ}."""
    G, tau, fy = problem
    res = allocate(G, tau, fy, "2")
    t_d = 0.5 * np.broadcast_to(fy, G.shape[1:])
    np.testing.assert_allclose(res.eta, res.G_perp.T @ t_d, rtol=0, atol=1e-12 * np.abs(t_d).max())
    # independent: t* = t_d − Gᵀ(GGᵀ)⁻¹(G t_d − τ) minimizes ‖t − t_d‖₂ on G t = τ
    t_star = t_d - G.T @ np.linalg.solve(G @ G.T, G @ t_d - tau)
    # cond(G) ≤ 1e3 ⇒ cond(GGᵀ) ≤ 1e6: 1e-9 relative covers the normal-equation round-off
    np.testing.assert_allclose(res.tensions, t_star, rtol=0, atol=1e-9 * (1 + np.abs(t_star).max()))


@given(problems())
@settings(**SETTINGS)
def test_minmax_saturation_never_above_least_squares(problem):
    """S(η∞*) ≤ S(η₂*): the min-max minimizer is at least as good (seed Fig. 3b,c)."""
    G, tau, fy = problem
    s_inf = allocate(G, tau, fy, "inf").saturation
    s_2 = allocate(G, tau, fy, "2").saturation
    assert s_inf <= s_2 + 1e-12  # float round-off of two O(1) values


def highs_min_max_force(G, tau, t_min):
    n, m = G.shape
    c = np.r_[np.zeros(m), 1.0]
    A_ub = np.c_[np.eye(m), -np.ones((m, 1))]  # t ≤ θ
    bounds = [(t_min, None)] * m + [(None, None)]
    return linprog(c, A_ub=A_ub, b_ub=np.zeros(m), A_eq=np.c_[G, np.zeros((n, 1))], b_eq=tau,
                   bounds=bounds, method="highs", options=HIGHS_OPTIONS)


def cvxpy_min_norm_force(G, tau, t_min):
    t = cp.Variable(G.shape[1])
    prob = cp.Problem(cp.Minimize(cp.sum_squares(t)), [G @ t == tau, t >= t_min])
    prob.solve(solver=cp.CLARABEL)
    return prob, t


def positive_null_problem(rng, n, m):
    """G with a strictly positive self-stress (so t ≥ t_min is feasible for every τ)."""
    G = rng.standard_normal((n, m))
    s = rng.uniform(0.5, 1.5, m)
    G -= np.outer(G @ s, s) / (s @ s)  # now G s = 0 with s > 0
    return G


@given(seed=st.integers(0, 2**32 - 1), m=st.integers(3, 8), t_min=st.sampled_from([0.1, 1.0]),
       feasible=st.booleans())
@settings(**SETTINGS)
def test_min_max_force_is_optimal(seed, m, t_min, feasible):
    """η∞† satisfies t ≥ t_min and attains HiGHS's min ‖t‖∞; infeasible ⇔ HiGHS infeasible."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, m - 1))
    G = positive_null_problem(rng, n, m) if feasible else rng.standard_normal((n, m))
    assume(np.linalg.cond(G) < 1e3)
    tau = G @ rng.uniform(0, 10, m)
    res = allocate(G, tau, 50.0, "inf-min-force", t_min)
    ref = highs_min_max_force(G, tau, t_min)
    if ref.status == 2:
        assert res.status == "infeasible"
        return
    assert ref.status == 0
    assert res.status in ("ok", "saturated")
    assert res.tensions.min() >= t_min - 1e-9 * (1 + np.abs(res.tensions).max())  # round-off
    assert res.tensions.max() == pytest.approx(ref.fun, rel=LP_RTOL, abs=LP_RTOL)
    check_equation(G, tau, res.tensions)


@given(seed=st.integers(0, 2**32 - 1), m=st.integers(3, 8), t_min=st.sampled_from([0.1, 1.0]),
       feasible=st.booleans())
@settings(**SETTINGS)
def test_min_norm_force_is_optimal(seed, m, t_min, feasible):
    """η₂† satisfies t ≥ t_min and attains cvxpy/Clarabel's min ‖t‖₂."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, m - 1))
    G = positive_null_problem(rng, n, m) if feasible else rng.standard_normal((n, m))
    assume(np.linalg.cond(G) < 1e3)
    tau = G @ rng.uniform(0, 10, m)
    res = allocate(G, tau, 50.0, "2-min-force", t_min)
    prob, t = cvxpy_min_norm_force(G, tau, t_min)
    if prob.status in ("infeasible", "infeasible_inaccurate"):
        assert res.status == "infeasible"
        return
    assert prob.status == "optimal"
    assert res.status in ("ok", "saturated")
    assert res.tensions.min() >= t_min - 1e-9 * (1 + np.abs(res.tensions).max())  # round-off
    ref = float(np.linalg.norm(t.value))
    assert np.linalg.norm(res.tensions) == pytest.approx(ref, rel=QP_RTOL)
    # ours is exact, so it cannot be worse than the interior-point solution beyond its tolerance
    assert np.linalg.norm(res.tensions) <= ref * (1 + QP_RTOL)
    check_equation(G, tau, res.tensions)


@given(problems(), st.integers(0, 2**32 - 1))
@settings(**SETTINGS)
@pytest.mark.parametrize("method,t_min", [("inf", None), ("2", None), ("inf-min-force", 0.1), ("2-min-force", 0.1)])
def test_tensions_do_not_depend_on_the_null_space_basis(method, t_min, problem, seed):
    """Rotating G⊥ by a random orthogonal Q (another orthonormal basis of null G) changes η
    but not t (the minimizers are unique for generic G)."""
    G, tau, fy = problem
    rank, G_pinv, G_perp = range_and_null_space(G)
    rho = G_perp.shape[1]
    Q = ortho_group.rvs(rho, random_state=seed) if rho > 1 else np.array([[-1.0]])
    fy_v = np.broadcast_to(np.asarray(fy, float), (G.shape[1],)).copy()
    tmin = None if t_min is None else np.full(G.shape[1], t_min)
    a = _core_single(G, tau, rank, G_pinv, G_perp, fy_v, tmin, method, None, 1e-9)
    b = _core_single(G, tau, rank, G_pinv, G_perp @ Q, fy_v, tmin, method, None, 1e-9)
    assert a.status == b.status
    # two exact solutions of the same problem: round-off of the two bases (cond ≤ 1e3)
    np.testing.assert_allclose(a.tensions, b.tensions, rtol=0, atol=1e-9 * (1 + np.abs(a.tensions).max()))
    np.testing.assert_allclose(Q @ b.eta, a.eta, rtol=0, atol=1e-9 * (1 + np.abs(a.eta).max()))
