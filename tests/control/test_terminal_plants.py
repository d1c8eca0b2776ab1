"""Plants built from tendon models (seed eq. 7, §7): tensions, linearization, channels."""

from __future__ import annotations

import numpy as np
import pytest

from tens_ocp.control.terminal import design, lqg_design, modal_state_transform, plant_from_model, static_tensions
from tens_ocp.errors import InfeasibleError, ModelError
from tens_ocp.model import TendonModel, tensegrity_link

THETA = 1.2  # rad: an asymmetric configuration of the seed's Fig. 2 system 2


@pytest.fixture(scope="module")
def link() -> TendonModel:
    return TendonModel(tensegrity_link(plane="vertical"))


def _plant(model: TendonModel, **over):
    q = np.array([THETA])
    t = static_tensions(model, q)
    kw = dict(actuators=["t1"], sensors=["bar.tip"], outputs=[("bar.tip", 1)], sensor_noise_m2=1e-6,
              actuator_noise_m2=1e-6, forces=[("bar.tip", 1)], force_intensity_n2=1.0)
    kw.update(over)
    return q, t, plant_from_model(model, q, t, **kw)


def test_static_tensions_balance_gravity(link: TendonModel) -> None:
    q = np.array([THETA])
    t = static_tensions(link, q)
    G = np.array(link.G(q))
    g = np.array(link.g(q)).ravel()
    # SVD least squares: residual at rounding level of |G||t|
    assert np.linalg.norm(G @ t - g) <= 1e-12 * np.linalg.norm(G) * np.linalg.norm(t)
    assert np.all(t > 0)
    # closest to the default target (half the yield force) among all equilibria: the
    # deviation from the target is orthogonal to the null space of G
    _, _, Vt = np.linalg.svd(G)
    perp = Vt[1:].T
    assert np.abs(perp.T @ (t - 0.5 * link.yield_forces)).max() <= 1e-12 * np.abs(t).max()


def test_static_tensions_infeasible_target(link: TendonModel) -> None:
    with pytest.raises(InfeasibleError, match="tendon 't[12]'"):
        static_tensions(link, [THETA], target_n=[-50.0, -50.0])


def test_linear_plant_matches_finite_differences(link: TendonModel) -> None:
    q, t, mp = _plant(link)
    p = mp.plant
    u_bar = mp.rest_lengths_m
    S = link.stiffness

    def qdd(qv: np.ndarray, u: np.ndarray) -> np.ndarray:
        tens = S * (np.array(link.lengths(qv)).ravel() - u)  # Hooke's law (eq. 7)
        return link.accelerations(qv, np.zeros(1), tens)

    h = 1e-6  # central differences: truncation ~h², rounding ~1e-16/h → error ~1e-10
    dq = (qdd(q + h, u_bar) - qdd(q - h, u_bar)) / (2 * h)
    du = np.zeros_like(u_bar)
    du[0] = h
    dB = (qdd(q, u_bar + du) - qdd(q, u_bar - du)) / (2 * h)
    np.testing.assert_allclose(p.A[1, 0], dq[0], rtol=1e-6)
    np.testing.assert_allclose(p.A[0, 1], 1.0)
    np.testing.assert_allclose(p.Bu[1, 0], dB[0], rtol=1e-6)
    # sensors: both components of the tip displacement, Jacobian of model.nodes
    tip = link.node_names.index("bar.tip")
    dp = (np.array(link.nodes(q + h))[:, tip] - np.array(link.nodes(q - h))[:, tip]) / (2 * h)
    np.testing.assert_allclose(p.Cy[:, 0], dp, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(p.Cz[0, 0], dp[1], rtol=1e-6)
    # the force column: a unit vertical tip force gives q̈ = M⁻¹ J_tipᵀ e_y
    M = np.array(link.M(q))
    np.testing.assert_allclose(p.Bw[1, 1], dp[1] / M[0, 0], rtol=1e-6)
    # actuator noise enters where the actuator does
    np.testing.assert_allclose(p.Bw[:, 0], p.Bu[:, 0])
    assert mp.disturbance_labels == ("noise:t1", "force:bar.tip.y")
    assert mp.sensor_labels == ("bar.tip.x", "bar.tip.y")
    np.testing.assert_allclose(np.diag(p.W), [1e-6, 1.0])


def test_model_plant_design(link: TendonModel) -> None:
    _, _, mp = _plant(link)
    T, omega = modal_state_transform(mp.linear.M, mp.linear.K)
    assert omega[0] > 0
    Abar = np.linalg.solve(T, mp.plant.A @ T)
    # modal form [[0, ω], [−ω, 0]] (rounding of the eigen-solve)
    np.testing.assert_allclose(Abar, [[0, omega[0]], [-omega[0], 0]], atol=1e-9 * omega[0])
    # the undamped link needs control; a vertical tip std of 1 cm
    ref = lqg_design(mp.plant, 1e-4, state_transform=T)
    d = design(mp.plant, 1e-4, state_transform=T)
    assert ref.ok and d.ok
    assert d.energy == pytest.approx(ref.energy, rel=1e-5)  # SDP accuracy, see test_terminal.ENERGY_RTOL


@pytest.mark.parametrize(
    "over,match",
    [
        (dict(actuators=["t9"]), "actuator 't9' is not a tendon; tendons: t1, t2"),
        (dict(actuators=[]), "actuators must name at least one tendon"),
        (dict(sensors=["nowhere"]), "sensors: unknown node 'nowhere'; nodes: pin, left"),
        (dict(outputs=[("bar.tip", 2)]), "outputs: axis of node 'bar.tip' must be 0..1"),
        (dict(sensor_noise_m2=[1e-6]), r"sensor_noise_m2 must be a scalar or 2 values \(m²\)"),
        (dict(sensor_noise_m2=0.0), "sensor_noise_m2 must be > 0 m²"),
        (dict(actuator_noise_m2=None, forces=()), "the plant needs a disturbance"),
        (dict(forces=[("bar.tip",)]), "forces: .* is neither a node name nor a"),
    ],
)
def test_bad_plant_from_model(link: TendonModel, over, match) -> None:
    with pytest.raises(ValueError, match=match):
        _plant(link, **over)


def test_plant_from_model_rejects_non_equilibrium(link: TendonModel) -> None:
    with pytest.raises(ModelError, match="not a static equilibrium"):
        plant_from_model(link, [THETA], [1.0, 1.0], actuators=["t1"], sensors=["bar.tip"],
                         outputs=["bar.tip"], sensor_noise_m2=1e-6, actuator_noise_m2=1e-6)


@pytest.mark.parametrize("which", ["undetectable", "unstabilizable"])
def test_unstable_mode_no_controller_can_reach_is_infeasible_for_every_method(which):
    """An unstable mode (λ = 1) that the sensors cannot see, or the inputs cannot move,
    grows under every controller (Hautus). The LMI used to fail in its solver, the
    separated method raised and pointed to the LMI, lqg_design raised: now all three
    answer 'infeasible' with the reason (a black-box test found the three answers)."""
    from tens_ocp.control import terminal as T

    I2 = np.eye(2)
    if which == "undetectable":
        plant = T.Plant(A=np.diag([1.0, -1.0]), Bu=I2, Bw=I2, Cy=np.array([[0.0, 1.0]]),
                        Cz=np.array([[0.0, 1.0]]), W=I2, V=np.eye(1))
    else:
        plant = T.Plant(A=np.diag([1.0, -1.0]), Bu=np.array([[0.0], [1.0]]), Bw=I2, Cy=I2,
                        Cz=np.array([[0.0, 1.0]]), W=I2, V=I2)
    runs = [T.design(plant, 10.0), T.design(plant, 10.0, method="separated"), T.lqg_design(plant, 10.0)]
    for d in runs:
        assert d.status.value == "infeasible", d.message
        assert f"not {'detectable' if which == 'undetectable' else 'stabilizable'}" in d.message


def test_static_tensions_advice_is_a_target_that_works() -> None:
    """A two-link arm on six cables at (80°, 110°): a uniform target (60 N, and 150 N)
    leaves a cable slack (its null-space projection lowers it), though equilibria with
    every cable taut exist. The error's advice had been "more pretension"; it now names
    the equilibrium farthest inside the limits. Checked against an LP solved here (scipy,
    over t with G t = g: the largest margin m with m ≤ t ≤ f_y − m) and by feeding the
    printed target back: an equilibrium (G t = g to round-off) inside the limits."""
    import re
    from pathlib import Path

    from scipy.optimize import linprog

    from tens_ocp.problem import load_problem

    model = load_problem(str(Path(__file__).parent / "data" / "six-cable-arm.toml")).model
    q = np.radians([80.0, 110.0])
    G, g = np.array(model.G(q), float), np.array(model.g(q), float).ravel()
    fy = model.yield_forces
    m = G.shape[1]
    res = linprog(np.r_[np.zeros(m), -1.0], A_ub=np.vstack([np.hstack([-np.eye(m), np.ones((m, 1))]),
                                                            np.hstack([np.eye(m), np.ones((m, 1))])]),
                  b_ub=np.r_[np.zeros(m), fy], A_eq=np.hstack([G, np.zeros((2, 1))]), b_eq=g,
                  bounds=[(None, None)] * (m + 1), method="highs")
    assert res.status == 0 and res.x[-1] > 1.0  # N: taut equilibria exist (measured 28 N inside)
    for level in (60.0, 150.0):
        with pytest.raises(InfeasibleError, match="Equilibria with every tendon above 0 N") as err:
            static_tensions(model, q, target_n=np.full(6, level))
        text = str(err.value)
        assert "more pretension" not in text
        said = float(re.search(r"at best ([-0-9.e+]+) N inside", text).group(1))
        assert said == pytest.approx(res.x[-1], rel=1e-3)  # printed to 4 significant digits
        target = np.array([float(x) for x in re.findall(r"t\d: ([-0-9.e+]+)", text.split("target_n = ")[1])])
        t = static_tensions(model, q, target_n=target)
        assert t.min() > 0.0 and np.all(t < fy)
        np.testing.assert_allclose(G @ t, g, atol=1e-9 * np.abs(G).max() * np.abs(t).max())
