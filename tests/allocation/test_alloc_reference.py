"""Reference problems with known answers, the seed's two example systems, and the solvers'
internals (closed form for ρ = 1, simplex pivot rules, warm starts, certificates)."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest
from scipy.optimize import linprog

from tens_ocp.allocation import allocate, allocate_batch, batch_range_and_null_space, chebyshev_batch
from tens_ocp.allocation import minmax
from tens_ocp.linalg import numerical_rank, range_and_null_space
from tens_ocp.model import TendonModel, pulley_link, tensegrity_link

A_SEED = math.sqrt(3) / 2  # bar length a (seed Example)
B_SEED = 0.5  # anchor offset b
R_SEED = 0.1  # pulley radius r
FY = 10.0  # yield force f_y, N


# --------------------------------------------------------------------------------------
# named reference problems (answer derived by hand in the comment)
# --------------------------------------------------------------------------------------
REFERENCE = [
    # G = [1, −1]: t = (5 + τ/2, 5 − τ/2) ⇒ S = |τ| / f_y
    ("antagonistic pair", [[1.0, -1.0]], [3.0], 10.0, 0.3),
    # G = [1, 1, −1, −1]: by symmetry t = 5 + s(1, 1, −1, −1), 4s = τ ⇒ S = 2|s|/10 = |τ|/20
    ("two pairs (degenerate reference)", [[1.0, 1.0, -1.0, -1.0]], [4.0], 10.0, 0.2),
    # f_y = (10, 20), G = [1, −1]: t₁ = 5(1+u₁), t₂ = 10(1+u₂), 5u₁ − 10u₂ = τ + 5,
    # optimum u₁ = −u₂ ⇒ S = |τ + 5| / 15
    ("non-uniform yield", [[1.0, -1.0]], [1.0], [10.0, 20.0], 6.0 / 15.0),
    # G = 0 and τ = 0: t is free, t = t_d ⇒ S = 0
    ("zero coupling", [[0.0, 0.0, 0.0]], [0.0], 10.0, 0.0),
    # two decoupled antagonistic pairs: S = max(|τ₁|, |τ₂|)/f_y
    ("two joints", [[1.0, -1.0, 0.0, 0.0], [0.0, 0.0, 1.0, -1.0]], [2.0, -7.0], 10.0, 0.7),
    # rank-deficient G (second row = 2 × first) with τ in its range: S as for one pair
    ("rank-deficient, in range", [[1.0, -1.0, 0.0], [2.0, -2.0, 0.0]], [2.0, 4.0], 10.0, 0.2),
]


@pytest.mark.parametrize("name,G,tau,fy,S", REFERENCE, ids=[r[0] for r in REFERENCE])
@pytest.mark.parametrize("batch", [False, True])
def test_reference_problems(name, G, tau, fy, S, batch):
    G, tau = np.array(G), np.array(tau)
    res = allocate_batch(G[None], tau[None], fy)[0] if batch else allocate(G, tau, fy)
    assert res.status == "ok"
    assert res.saturation == pytest.approx(S, abs=1e-14)  # exact answers, float round-off only
    np.testing.assert_allclose(G @ res.tensions, tau, atol=1e-13)


def test_degenerate_parallel_tendons_against_highs():
    """Integer G with repeated columns (many tied references) still reaches the LP optimum."""
    rng = np.random.default_rng(7)
    for _ in range(50):
        n, m = 2, 7
        G = rng.integers(-2, 3, (n, m)).astype(float)
        G[:, 3] = G[:, 0]
        G[:, 5] = -G[:, 1]
        if numerical_rank(G) < n:
            continue
        tau = G @ rng.integers(0, 11, m).astype(float)
        res = allocate(G, tau, FY)
        rank, Gp, Gq = range_and_null_space(G)
        A = 0.2 * Gq
        b = 0.2 * (Gp @ tau) - 1
        rho = Gq.shape[1]
        ref = linprog(np.r_[np.zeros(rho), 1.0], A_ub=np.block([[A, -np.ones((m, 1))], [-A, -np.ones((m, 1))]]),
                      b_ub=np.r_[-b, b], bounds=[(None, None)] * (rho + 1), method="highs")
        # HiGHS default tolerances (1e-7) on a problem with O(1) values
        assert res.saturation == pytest.approx(ref.fun, abs=1e-7)


# --------------------------------------------------------------------------------------
# the seed's systems 1 and 2 (Example, Fig. 2)
# --------------------------------------------------------------------------------------
def G2_closed_form(theta: np.ndarray) -> np.ndarray:
    """ERRATA §2–4: G₂ = a e sin θ [c₁^(−1/2), −c₂^(−1/2)], e = b/a."""
    e = B_SEED / A_SEED
    c1 = 1 + e**2 + 2 * e * np.cos(theta)
    c2 = 1 + e**2 - 2 * e * np.cos(theta)
    return A_SEED * e * np.sin(theta)[:, None] * np.stack([c1**-0.5, -(c2**-0.5)], axis=1)


THETA = np.deg2rad(np.linspace(2.0, 178.0, 45))


def model_G(model: TendonModel, theta: np.ndarray) -> np.ndarray:
    return np.array(model.G.map(theta.size)(theta.reshape(1, -1))).reshape(theta.size, 1, model.m)


def test_system2_coupling_matches_errata_closed_form():
    G = model_G(TendonModel(tensegrity_link()), THETA)
    # same trigonometric expression evaluated two ways: float round-off
    np.testing.assert_allclose(G[:, 0, :], G2_closed_form(THETA), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("tau", [-1.5, -1.0, -0.3, 0.0, 0.42, 1.0, 2.5])
def test_system1_saturation_is_tau_over_r_fy(tau):
    """System 1: G₁ = r[1, −1] ⇒ t = f_y/2 ± τ/(2r), S(η∞*) = S(η₂*) = |τ|/(r f_y) for all θ."""
    model = TendonModel(pulley_link())
    G = model_G(model, THETA)
    taus = np.full((THETA.size, 1), tau)
    for method in ("inf", "2"):
        res = allocate_batch(G, taus, model.yield_forces, method)
        # closed form, float round-off of O(10) tensions
        np.testing.assert_allclose(res.saturation, abs(tau) / (R_SEED * FY), rtol=0, atol=1e-13)
        np.testing.assert_allclose(res.tensions, np.tile([FY / 2 + tau / (2 * R_SEED), FY / 2 - tau / (2 * R_SEED)],
                                                         (THETA.size, 1)), rtol=0, atol=1e-12)
    expected = "ok" if abs(tau) <= R_SEED * FY else "saturated"
    assert set(res.status) == {expected}


@pytest.mark.parametrize("tau", [-4.0, -1.0, 0.0, 0.7, 3.0])
def test_system2_minmax_saturation_closed_form(tau):
    """System 2, G = [g₁, −g₂]: with u = t − t_d, g₁u₁ − g₂u₂ = τ − (f_y/2)(g₁ − g₂) and the
    min-max optimum u₁ = −u₂ give S(η∞*) = (2/f_y)|τ − (f_y/2)(g₁ − g₂)| / (g₁ + g₂)."""
    model = TendonModel(tensegrity_link())
    G = model_G(model, THETA)
    g1, g2 = G2_closed_form(THETA)[:, 0], -G2_closed_form(THETA)[:, 1]
    res = allocate_batch(G, np.full((THETA.size, 1), tau), model.yield_forces, "inf")
    S = (2 / FY) * np.abs(tau - FY / 2 * (g1 - g2)) / (g1 + g2)
    np.testing.assert_allclose(res.saturation, S, rtol=1e-12, atol=1e-14)  # closed form, round-off


# --------------------------------------------------------------------------------------
# solver internals
# --------------------------------------------------------------------------------------
def random_chebyshev(rng, N, m, p):
    Q = np.linalg.qr(rng.standard_normal((N, m, m)))[0][:, :, :p]
    return 0.2 * Q, rng.standard_normal((N, m))


def highs_chebyshev(A, b):
    m, p = A.shape
    res = linprog(np.r_[np.zeros(p), 1.0], A_ub=np.block([[A, -np.ones((m, 1))], [-A, -np.ones((m, 1))]]),
                  b_ub=np.r_[-b, b], bounds=[(None, None)] * (p + 1), method="highs",
                  options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10})
    return res.fun


@pytest.mark.parametrize("m", [2, 3, 7, 20])
def test_closed_form_rho1_against_highs(m):
    rng = np.random.default_rng(m)
    A, b = random_chebyshev(rng, 40, m, 1)
    sol = minmax.chebyshev_1d(A, b)
    assert (sol.status == minmax.OPTIMAL).all()
    for i in range(40):
        # HiGHS with 1e-10 feasibility tolerances on O(1) values
        assert sol.value[i] == pytest.approx(highs_chebyshev(A[i], b[i]), abs=1e-9)
    # the pair value is a lower bound that the returned η attains (certificate)
    assert np.all(sol.value - sol.bound <= 1e-12 * (1 + sol.value))  # round-off of a 2×2 formula


def test_closed_form_rho1_with_a_zero_coefficient():
    """A tendon outside the null space (c_i = 0) contributes the constant |b_i|."""
    A = np.array([[[0.0], [1.0], [-1.0]]])
    b = np.array([[0.9, 0.0, 0.0]])  # min max(0.9, |η|, |η|) = 0.9
    sol = minmax.chebyshev_1d(A, b)
    assert sol.value[0] == pytest.approx(0.9, abs=1e-15)


@pytest.mark.parametrize("m,p", [(4, 2), (9, 3), (18, 6)])
def test_bland_rule_and_iteration_limit_give_the_same_optimum(m, p, caplog):
    """The anti-cycling rule (Bland from the first pivot) and the HiGHS fallback (after an
    iteration limit of 1) reach the same optimum as the default largest-violation rule."""
    rng = np.random.default_rng(m)
    A, b = random_chebyshev(rng, 30, m, p)
    S, k, w = minmax._chebyshev_lines(A, b)
    basis = minmax._cold_chebyshev_basis(A, b)
    ref = minmax.epigraph_simplex(S, k, w, basis)
    bland = minmax.epigraph_simplex(S, k, w, basis, bland_after=0)
    with caplog.at_level(logging.INFO, logger="tens_ocp.allocation.minmax"):
        limited = minmax.epigraph_simplex(S, k, w, basis, max_iter=1)
    assert (ref.status == minmax.OPTIMAL).all() and (bland.status == minmax.OPTIMAL).all()
    assert (limited.status == minmax.OPTIMAL).all()
    assert "re-solving them with HiGHS" in caplog.text
    # exact vertex solutions agree to round-off; HiGHS to its 1e-7 default tolerance
    np.testing.assert_allclose(bland.value, ref.value, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(limited.value, ref.value, rtol=0, atol=1e-7)


def test_single_and_batched_simplex_agree():
    rng = np.random.default_rng(3)
    A, b = random_chebyshev(rng, 25, 12, 5)
    batch = chebyshev_batch(A, b)
    for i in range(25):
        one = chebyshev_batch(A[i : i + 1], b[i : i + 1])
        assert one.value[0] == pytest.approx(batch.value[i], rel=1e-12)  # two exact runs


def test_warm_start_from_the_optimal_basis_needs_no_pivot():
    rng = np.random.default_rng(11)
    n, m = 12, 20
    G = rng.standard_normal((n, m))
    tau = G @ rng.uniform(0, FY, m)
    cold = allocate(G, tau, FY)
    warm = allocate(G, tau, FY, warm_start=cold)
    assert warm.saturation == pytest.approx(cold.saturation, rel=1e-12)  # same vertex
    np.testing.assert_allclose(warm.tensions, cold.tensions, atol=1e-10)
    rank, Gp, Gq = range_and_null_space(G)
    sol = chebyshev_batch((0.2 * Gq)[None], (0.2 * (Gp @ tau) - 1)[None], warm_basis=np.array(cold.active_set)[None])
    assert sol.iterations[0] == 0
    # a warm start from an unrelated problem is still correct (or replaced by a cold start)
    G2 = rng.standard_normal((n, m))
    tau2 = G2 @ rng.uniform(0, FY, m)
    assert allocate(G2, tau2, FY, warm_start=cold).saturation == pytest.approx(
        allocate(G2, tau2, FY).saturation, rel=1e-10)  # two certified optima of one LP


def test_batched_null_space_matches_the_linalg_helper():
    rng = np.random.default_rng(5)
    G = rng.standard_normal((30, 3, 6))
    G[::4, 2] = G[::4, 0] + G[::4, 1]  # some rank-2 matrices
    ns = batch_range_and_null_space(G)
    for i in range(30):
        rank, Gp, Gq = range_and_null_space(G[i])
        assert ns.rank[i] == rank == numerical_rank(G[i])
        np.testing.assert_allclose(ns.G_pinv[i], Gp, atol=1e-12)  # the same SVD, round-off
        rho = 6 - rank
        np.testing.assert_allclose(ns.G_perp[i, :, :rho], Gq, atol=1e-12)
        assert np.all(ns.G_perp[i, :, rho:] == 0)


@pytest.mark.slow
@pytest.mark.parametrize("n,m", [(18, 30), (10, 40), (30, 36)])
def test_large_sizes_against_highs(n, m):
    """Control-size problems (ρ up to 30), feasible and saturated, batch and warm-started
    single calls, against HiGHS in the tension space."""
    rng = np.random.default_rng(n * m)
    N = 60
    G = rng.standard_normal((N, n, m))
    tau = np.einsum("nij,nj->ni", G, rng.uniform(-0.25 * FY, 1.25 * FY, (N, m)))
    batch = allocate_batch(G, tau, FY)
    prev = None
    for i in range(N):
        c = np.r_[np.zeros(m), 1.0]
        D = 2.0 / FY
        A_ub = np.block([[D * np.eye(m), -np.ones((m, 1))], [-D * np.eye(m), -np.ones((m, 1))]])
        ref = linprog(c, A_ub=A_ub, b_ub=np.r_[np.ones(m), -np.ones(m)], A_eq=np.c_[G[i], np.zeros((n, 1))],
                      b_eq=tau[i], bounds=[(None, None)] * (m + 1), method="highs",
                      options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10})
        # HiGHS with 1e-10 tolerances; O(1) values, entries of G of order 1
        assert batch.saturation[i] == pytest.approx(ref.fun, rel=1e-8)
        prev = allocate(G[i], tau[i], FY, warm_start=prev)
        assert prev.saturation == pytest.approx(batch.saturation[i], rel=1e-10)  # two certified optima


def test_min_norm_min_force_on_tensions_far_above_yield_against_a_qp():
    """A random network (found by a black-box test) whose η₂† needs tensions ~60× f_y:
    the NNLS dual left a duality gap 2.3e-9 relative (> 1e-9) and the allocation raised.
    The active-set polish meets the KKT check; the tensions equal an independent QP,
    min ‖t − G⁺τ‖² s.t. G t = τ, t ≥ t_min (cvxpy/Clarabel at 1e-12), to 1e-10 relative
    (measured 5e-15 here, at most 1.5e-13 on the 9 cases found)."""
    import cvxpy as cp

    G = np.array([[-1.4357106671446511, 0.007086872011188627, 0.0133763996083999, -0.23312522039633063],
                  [2.0116995236763278, -0.042696361885869526, 0.13899729401039393, -1.6149331955839672]])
    tau = np.array([-0.058710406857216874, 0.012403057213202623])
    fy = np.array([23.067333933995712, 37.39097254279452, 49.392914780358566, 48.17717123880664])
    tmin = np.array([18.861050235038583, 8.249089309920679, 37.26693062616334, 32.25869664885957])
    res = allocate(G, tau, fy, method="2-min-force", min_tension=tmin)
    t = cp.Variable(4)
    ref = cp.Problem(cp.Minimize(cp.sum_squares(t - np.linalg.pinv(G) @ tau)), [G @ t == tau, t >= tmin])
    ref.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    assert ref.status == cp.OPTIMAL
    assert res.tensions.max() > 50 * fy.max()
    assert res.status == "saturated"  # min-force met, far above the yield forces
    np.testing.assert_allclose(res.tensions, t.value, rtol=0, atol=1e-10 * np.abs(t.value).max())
