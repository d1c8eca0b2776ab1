"""Symbolic model checks against independent references (seed §8).

References: the seed's Ψ-matrix mass formula, the element-wise Christoffel formula
(eq. 6), finite differences of the model's own lengths and equations of motion, the
ERRATA closed form of G for system 2, and conservation of energy.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tens_ocp.model import (
    Anchor,
    Bar,
    ModelSpec,
    Tendon,
    TendonModel,
    pulley_link,
    tensegrity_link,
)

RNG = np.random.default_rng(20261213)


def chain_3d(lengths: list[float], masses: list[float]) -> TendonModel:
    """A 3-D serial chain from the origin, with a few tendons (only to make a model)."""
    bars = []
    for i, (a, m) in enumerate(zip(lengths, masses)):
        base = "o" if i == 0 else f"b{i - 1}.tip"
        bars.append(Bar(f"b{i}", "serial", a, m, base=base))
    tendons = [Tendon(f"t{i}", "cable", 10.0, from_node=f"b{i}.tip", to_node="g") for i in range(len(bars))]
    spec = ModelSpec(3, (0.0, 0.0, -9.81), (Anchor("o", (0, 0, 0)), Anchor("g", (0.3, -0.2, 1.5))),
                     tuple(bars), tuple(tendons))
    return TendonModel(spec)


def mixed_3d() -> TendonModel:
    """Free bar + serial chain + fraction nodes + a joint tendon: exercises every feature."""
    spec = ModelSpec(
        3,
        (0.0, 0.0, -9.81),
        (Anchor("o", (0, 0, 0)), Anchor("p", (1.0, 0.5, 0.2)), Anchor("r", (-0.7, 0.9, 1.1))),
        (
            Bar("s1", "serial", 0.9, 1.3, base="o"),
            Bar("s2", "serial", 0.6, 0.7, base="s1@0.7"),
            Bar("f", "free", 0.8, 0.5),
        ),
        (
            Tendon("c1", "cable", 50.0, 300.0, from_node="s1.tip", to_node="p"),
            Tendon("c2", "cable", 50.0, 500.0, from_node="s2.tip", to_node="f.base"),
            Tendon("c3", "cable", 50.0, 700.0, from_node="f@0.25", to_node="r"),
            Tendon("c4", "cable", 50.0, 900.0, from_node="f.tip", to_node="s1@0.3"),
            Tendon("c5", "cable", 50.0, 400.0, from_node="o", to_node="f.tip"),
            Tendon("j1", "joint", 50.0, 800.0, bar="s2", angle="phi", radius_m=0.05, sign=-1,
                   relative_to="s1"),
        ),
    )
    return TendonModel(spec)


def random_q(model: TendonModel) -> np.ndarray:
    q = RNG.uniform(-1.2, 1.2, model.n)
    q[~model.angle_mask] = RNG.uniform(-0.5, 0.5, int((~model.angle_mask).sum())) + 1.0
    return q


# ---------------------------------------------------------------------------------------
def psi_mass_matrix(q: np.ndarray, a: list[float], m: list[float]) -> np.ndarray:
    """Seed §8: M = 𝓘 + Σ m_i Ψ_ciᵀ Ψ_ci for a serial chain (written from the paper)."""
    b = len(a)
    n = 2 * b
    M = np.zeros((n, n))
    dbeta = []
    for i in range(b):
        th, ph = q[2 * i], q[2 * i + 1]
        dth = np.array([-math.sin(th) * math.cos(ph), math.cos(th) * math.cos(ph), 0.0])
        dph = np.array([-math.cos(th) * math.sin(ph), -math.sin(th) * math.sin(ph), -math.cos(ph)])
        dbeta.append(np.column_stack([dth, dph]))
    for i in range(b):
        psi_c = np.zeros((3, n))
        for k in range(i):
            psi_c[:, 2 * k : 2 * k + 2] = a[k] * dbeta[k]  # J_k
        psi_c[:, 2 * i : 2 * i + 2] = (a[i] / 2.0) * dbeta[i]  # J_ci, a_ci = a_i / 2
        M += m[i] * psi_c.T @ psi_c
        ph = q[2 * i + 1]
        M[2 * i, 2 * i] += m[i] / 12.0 * (a[i] * math.cos(ph)) ** 2
        M[2 * i + 1, 2 * i + 1] += m[i] / 12.0 * a[i] ** 2
    return M


@pytest.mark.parametrize("a,m", [([0.7, 0.5], [1.0, 0.4]), ([1.0, 0.8, 0.3], [2.0, 1.1, 0.5])])
def test_serial_mass_matrix_matches_seed_psi_formula(a, m):
    model = chain_3d(a, m)
    for _ in range(5):
        q = random_q(model)
        # both are sums of a few products of O(1) terms: agreement to round-off
        np.testing.assert_allclose(np.array(model.M(q)), psi_mass_matrix(q, a, m), rtol=1e-12, atol=1e-12)


def test_tensegrity_link_G_matches_errata_closed_form():
    model = TendonModel(tensegrity_link())
    a, b = math.sqrt(3) / 2, 0.5
    e = b / a
    for th in np.linspace(0.01, math.pi - 0.01, 60):
        c1 = 1 + e * e + 2 * e * math.cos(th)
        c2 = 1 + e * e - 2 * e * math.cos(th)
        expected = a * e * math.sin(th) * np.array([c1**-0.5, -(c2**-0.5)])
        np.testing.assert_allclose(np.array(model.G(th)).ravel(), expected, rtol=1e-12, atol=1e-14)


def test_pulley_link_G_is_constant_r_plus_minus():
    model = TendonModel(pulley_link(pulley_radius_m=0.1))
    for th in (-1.0, 0.3, 2.5):
        np.testing.assert_allclose(np.array(model.G(th)).ravel(), [0.1, -0.1], rtol=0, atol=1e-15)


def test_pinned_bar_inertia_is_m_a2_over_3():
    model = TendonModel(tensegrity_link(bar_length_m=1.7, mass_kg=2.0))
    assert float(model.M(0.4)) == pytest.approx(2.0 * 1.7**2 / 3.0, rel=1e-13)


# ---------------------------------------------------------------------------------------
def christoffel_V(model: TendonModel, q: np.ndarray, qd: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Eq. (6) element by element, with ∂μ/∂q_i by central differences of M(q)."""
    n = model.n
    dM = np.zeros((n, n, n))  # dM[i] = ∂M/∂q_i
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        dM[i] = (np.array(model.M(q + e)) - np.array(model.M(q - e))) / (2 * h)
    V = np.zeros((n, n))
    for k in range(n):
        for j in range(n):
            V[k, j] = 0.5 * sum((dM[i][k, j] + dM[j][k, i] - dM[k][i, j]) * qd[i] for i in range(n))
    return V


@pytest.mark.parametrize("factory", [lambda: chain_3d([0.7, 0.5, 0.4], [1.0, 0.6, 0.3]), mixed_3d])
def test_V_matches_elementwise_christoffel_and_Mdot_minus_2V_is_skew(factory):
    model = factory()
    for _ in range(3):
        q, qd = random_q(model), RNG.normal(size=model.n)
        V = np.array(model.V(q, qd))
        # central differences with h = 1e-6 on O(1) entries: truncation ~1e-12, round-off ~1e-10
        np.testing.assert_allclose(V, christoffel_V(model, q, qd), atol=1e-8)
        h = 1e-6
        Mdot = (np.array(model.M(q + h * qd)) - np.array(model.M(q - h * qd))) / (2 * h)
        S = Mdot - 2 * V
        np.testing.assert_allclose(S, -S.T, atol=1e-8)  # same finite-difference error as above
        assert np.abs(S).max() > 1e-3  # the check is not vacuous: S itself is not zero


@pytest.mark.parametrize("factory", [lambda: chain_3d([0.7, 0.5], [1.0, 0.4]), mixed_3d])
def test_G_equals_HCtD_and_minus_length_gradient(factory):
    model = factory()
    for _ in range(5):
        q = random_q(model)
        G = np.array(model.G(q))
        h = 1e-6
        dl = np.zeros((model.m, model.n))
        for i in range(model.n):
            e = np.zeros(model.n)
            e[i] = h
            dl[:, i] = (np.array(model.lengths(q + e)) - np.array(model.lengths(q - e))).ravel() / (2 * h)
        # central differences of O(1) lengths: error ~1e-10
        np.testing.assert_allclose(G, -dl.T, atol=1e-8)
        H = np.array(model.H(q))
        D = np.array(model.D(q))
        HCD = H @ np.kron(model.C, np.eye(model.dimension)).T @ D
        # exact algebraic identity: round-off only
        np.testing.assert_allclose(G[:, list(model.cable_indices)], HCD, rtol=1e-12, atol=1e-12)


def test_fraction_nodes_that_print_alike_stay_distinct():
    """Cables at bar@0.1234567 and bar@0.1234571 (0.4 µm apart on a 1 m bar) were one node
    'bar@0.123457' (the name printed the fraction with 6 digits, and the node's position
    was rebuilt from that name): nodes() put both at 0.123457 m and H Cᵀ D differed from
    G by 2.8e-7. Reference: the node positions computed here from the bar's direction, and
    G (from the lengths' gradient, which always used the exact fractions) = H Cᵀ D."""
    fa, fb = 0.1234567, 0.1234571
    spec = ModelSpec(2, (0.0, 0.0), (Anchor("pin", (0, 0)), Anchor("a1", (-1, 1)), Anchor("a2", (1, 1))),
                     (Bar("bar", "serial", 1.0, 1.0, base="pin"),),
                     (Tendon("c1", "cable", 20.0, from_node=f"bar@{fa}", to_node="a1"),
                      Tendon("c2", "cable", 20.0, from_node=f"bar@{fb}", to_node="a2")))
    model = TendonModel(spec)
    q = np.array([1.2])
    beta = np.array([math.cos(1.2), math.sin(1.2)])
    P = np.array(model.nodes(q))
    for f in (fa, fb):
        names = [nm for nm in model.node_names if nm.startswith("bar@")]
        hits = [nm for nm in names if np.allclose(P[:, model.node_names.index(nm)], f * beta, rtol=0, atol=1e-15)]
        assert len(hits) == 1, (f, model.node_names)  # a node of its own, at the exact point (round-off)
    G = np.array(model.G(q))
    HCD = np.array(model.H(q)) @ np.kron(model.C, np.eye(2)).T @ np.array(model.D(q))
    np.testing.assert_allclose(G, HCD, rtol=1e-12, atol=1e-12)  # exact identity: round-off only


def test_passive_motion_conserves_energy():
    """t = 0, no gravity: T must stay constant (to integrator tolerance)."""
    spec = mixed_3d().spec
    model = TendonModel(ModelSpec(3, (0.0, 0.0, 0.0), spec.anchors, spec.bars, spec.tendons))
    q0, qd0 = random_q(model), RNG.normal(size=model.n)
    zero = np.zeros(model.m)

    def rhs(_t, x):
        q, qd = x[: model.n], x[model.n :]
        return np.concatenate([qd, model.accelerations(q, qd, zero)])

    sol = solve_ivp(rhs, (0.0, 2.0), np.concatenate([q0, qd0]), method="DOP853", rtol=1e-11, atol=1e-11,
                    dense_output=False, t_eval=np.linspace(0, 2.0, 21))
    assert sol.success
    E = [float(model.kinetic_energy(x[: model.n], x[model.n :])) for x in sol.y.T]
    # rtol 1e-11 per step over ~1e3 steps: drift well below 1e-7 relative
    assert np.ptp(E) / E[0] < 1e-7
    # and the motion was not trivial
    assert np.linalg.norm(sol.y[: model.n, -1] - q0) > 0.1


def test_gravity_energy_conservation_with_potential():
    """With gravity and t = 0, T + U is conserved (checks g = ∂U/∂q against M and V)."""
    model = chain_3d([0.7, 0.5, 0.4], [1.0, 0.6, 0.3])
    q0, qd0 = random_q(model), RNG.normal(size=model.n)
    zero = np.zeros(model.m)

    def rhs(_t, x):
        q, qd = x[: model.n], x[model.n :]
        return np.concatenate([qd, model.accelerations(q, qd, zero)])

    sol = solve_ivp(rhs, (0.0, 1.5), np.concatenate([q0, qd0]), method="DOP853", rtol=1e-11, atol=1e-11,
                    t_eval=np.linspace(0, 1.5, 16))
    E = [float(model.kinetic_energy(x[: model.n], x[model.n :]) + model.potential_energy(x[: model.n]))
         for x in sol.y.T]
    scale = max(abs(E[0]), 1.0)
    assert np.ptp(E) / scale < 1e-7  # integrator tolerance, as above


# ---------------------------------------------------------------------------------------
def test_linearize_matches_finite_differences_of_nonlinear_model():
    model = mixed_3d()
    q = random_q(model)
    t_bar = RNG.uniform(5.0, 20.0, model.m)
    u_bar = model.rest_lengths(q, t_bar)
    lin = model.linearize(q, u_bar)
    np.testing.assert_allclose(lin.tensions_n, t_bar, rtol=1e-12)

    def F(qq: np.ndarray, uu: np.ndarray) -> np.ndarray:
        """Static residual g(q) − G(q) S (ℓ(q) − u) of the nonlinear model (qd = 0)."""
        t = model.stiffness * (np.array(model.lengths(qq)).ravel() - uu)
        return np.array(model.g(qq)).ravel() - np.array(model.G(qq)) @ t

    h = 1e-6
    K_fd = np.zeros((model.n, model.n))
    for i in range(model.n):
        e = np.zeros(model.n)
        e[i] = h
        K_fd[:, i] = (F(q + e, u_bar) - F(q - e, u_bar)) / (2 * h)
    B_fd = np.zeros((model.n, model.m))
    for k in range(model.m):
        e = np.zeros(model.m)
        e[k] = h
        B_fd[:, k] = -(F(q, u_bar + e) - F(q, u_bar - e)) / (2 * h)
    # entries up to ~1e3 N/m·m; central differences: relative error ~1e-9
    scale = np.abs(K_fd).max()
    np.testing.assert_allclose(lin.K, K_fd, atol=1e-7 * scale)
    np.testing.assert_allclose(lin.B, B_fd, atol=1e-7 * np.abs(B_fd).max())
    np.testing.assert_allclose(lin.B, -np.array(model.G(q)) * model.stiffness, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(lin.M, np.array(model.M(q)), rtol=1e-14)
    A, B = lin.state_space()
    assert A.shape == (2 * model.n, 2 * model.n) and B.shape == (2 * model.n, model.m)


def test_linearize_rejects_wrong_shapes():
    model = TendonModel(tensegrity_link())
    with pytest.raises(ValueError, match="u_bar of length 2"):
        model.linearize([0.5], [1.0])


def test_rest_lengths_refuse_pushing_or_overstretching_tensions():
    """Hooke's law (seed eq. 7) has no rest length for t < 0 or for a stretch beyond the
    tendon's length; both used to be returned (a rest length of -1e8 m)."""
    from tens_ocp.problem import load_problem

    prob = load_problem("tensegrity-link")
    q = prob.path(0.5)
    ok = prob.model.rest_lengths(q, [5.0, 5.0])
    assert np.all(ok > 0)
    with pytest.raises(ValueError, match="tendons pull only"):
        prob.model.rest_lengths(q, [-1.0, 5.0])
    with pytest.raises(ValueError, match="rest length <= 0"):
        prob.model.rest_lengths(q, [1e12, 1e12])
