"""Tracking control of min-time trajectories (issue: computed torque, robust Lyapunov law).

Independent expectations used here:
- the exact-model computed-torque loop obeys the linear error dynamics
  z̈ + K_v ż + K_p z + K_i ν = 0 (seed §3), integrated by a matrix exponential;
- V₁ = ½ rᵀ M r decreases wherever the gain condition (5) holds (seed §6), and can grow
  where it does not;
- the total disturbance d_t of seed §6 written term by term (ERRATA: G G̃⊥ η) equals the
  basis-free form used by the code;
- the reference re-integrates the phase-plane profile: ṡ² = b(s) along it and its
  derivatives are consistent (finite differences).
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.linalg import expm

import tens_ocp
from tens_ocp.control import (
    ComputedTorque,
    Disturbance,
    RobustLyapunov,
    Uncertainty,
    gain_requirement,
    reference_from_solution,
    track,
)
from tens_ocp.errors import OptionError, TensOcpError

DELTA = 0.8  # plans keep a 20 % tension reserve for the feedback


@pytest.fixture(scope="module")
def plans():
    """Phase-plane references with δ = 0.8 (1-DOF and 2-DOF, the latter MVC-active)."""
    out = {}
    for name, grid in (("tensegrity-link", 400), ("two-link-pulley-arm", 1000)):
        prob = tens_ocp.load_problem(name).with_limits(delta=DELTA)
        sol = tens_ocp.solve(prob, method="phase-plane", grid=grid)
        assert sol.ok, sol.message
        out[name] = (prob, sol)
    return out


# --------------------------------------------------------------------------------------
# reference
# --------------------------------------------------------------------------------------
def test_reference_reintegrates_the_profile(plans):
    prob, sol = plans["two-link-pulley-arm"]
    ref = reference_from_solution(sol)
    # T of the re-integrated profile: the cubic Hermite b(s) is exact at the grid points
    # and the integration runs at rtol 1e-12; measured |ΔT|/T = 8e-10 at N = 1000
    assert abs(ref.T_mismatch_s) < 1e-7 * sol.T
    assert len(ref.switch_times) == len(sol.switching_points)
    # along the reference, ṡ² = b(s) is the solution's profile; compared with the linear
    # interpolant of the grid values b_k = ṡ_k², whose own error h² max|b″|/8 is ~1e-6 of
    # max b here (h = 1e-3; measured 5.7e-6 with the MVC arcs' curvature): 2e-5 bounds it
    times = np.linspace(0.0, ref.T, 301)
    st = np.array([ref.path_state(t) for t in times])
    b_grid = np.interp(st[:, 0], sol.s, sol.sd**2)
    h = float(np.diff(sol.s).max())
    smooth = np.all([np.abs(st[:, 0] - p.s) > 2 * h for p in sol.switching_points], axis=0)
    assert smooth.sum() > 250  # the kinks of b at the switches are left out
    assert np.abs(st[smooth, 1] ** 2 - b_grid[smooth]).max() < 2e-5 * (sol.sd**2).max()
    # q̇_d and q̈_d are the time derivatives of q_d (central differences, h = 1e-6 s:
    # truncation ~h² q⁗ and round-off ~1e-16/h, both below 1e-7 here)
    h = 1e-6  # s
    for t in np.linspace(0.05, ref.T - 0.05, 7):
        if min((abs(t - ts) for ts in ref.switch_times), default=1.0) < 10 * h:
            continue
        qm, vm, _ = ref.at(t - h)
        q0, v0, a0 = ref.at(t)
        qp, vp, _ = ref.at(t + h)
        assert np.allclose((qp - qm) / (2 * h), v0, atol=1e-7, rtol=1e-7)
        assert np.allclose((vp - vm) / (2 * h), a0, atol=1e-5, rtol=1e-6)


# --------------------------------------------------------------------------------------
# exact model: tracking at integrator tolerance, no saturation
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["tensegrity-link", "two-link-pulley-arm"])
@pytest.mark.parametrize("controller", ["computed-torque", "robust"])
def test_exact_model_tracks_to_integrator_tolerance(plans, name, controller):
    prob, sol = plans[name]
    res = track(prob, controller, reference=sol)
    assert res.ok, res.message
    m = res.metrics
    # DOP853 at rtol 1e-10: measured max |z| 2e-11 (1 DOF) and 1.2e-8 (2 DOF, where the
    # integrator crosses the kinks of the profile's slope at the grid points)
    assert m.max_error < 1e-7, m
    assert m.saturated_s == 0.0
    assert res.warnings == ()  # negative control of the warnings
    # commanded tensions stay in the plan's band (1 ± δ) f_y/2 up to the interpolation of
    # the profile, which converges with the grid (measured excess 0.06 % of f_y at
    # N = 300 and 0.015 % at N = 1000 for the 2-DOF arm)
    fy = prob.model.yield_forces
    lo, hi = (1 - DELTA) * fy / 2, (1 + DELTA) * fy / 2
    assert np.all(res.tensions_cmd >= lo - 1e-3 * fy)
    assert np.all(res.tensions_cmd <= hi + 1e-3 * fy)
    if controller == "robust":
        # exact model, no disturbance: the total disturbance d_t of (5) is round-off
        # (measured 9e-16 and 3e-15 N m on torques of order 1-100 N m), so k_d = 0 suffices
        assert res.gain.run_required_max < 1e-12 and res.gain.k_d == 0.0 and res.gain.holds


@pytest.mark.parametrize("name, z0", [("tensegrity-link", 0.01), ("two-link-pulley-arm", 0.004)])
def test_computed_torque_error_obeys_linear_dynamics(plans, name, z0):
    prob, sol = plans[name]
    law = ComputedTorque()
    res = track(prob, law, reference=sol, initial_error=z0)
    assert res.ok and res.metrics.saturated_s == 0.0  # the linear law holds only unsaturated
    kp, kv, ki = law.gains(sol.T)
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-ki, -kp, -kv]])  # x = (ν, z, ż)
    x0 = np.array([0.0, z0, 0.0])  # q̇(0) = q̇_d(0): ż(0) = 0
    z_lin = np.array([(expm(A * t) @ x0)[1] for t in res.t])
    # the loop runs at rtol 1e-10 on states of size ~1: measured deviation 2e-11..1e-8
    for i in range(prob.model.n):
        assert np.abs(res.error[:, i] - z_lin).max() < 1e-7


# --------------------------------------------------------------------------------------
# model errors and disturbance: the robust law
# --------------------------------------------------------------------------------------
def test_robust_beats_computed_torque_with_mass_error(plans):
    prob, sol = plans["tensegrity-link"]
    kw = dict(reference=sol, uncertainty=Uncertainty(mass=0.1), disturbance=Disturbance(0.05))
    ct = track(prob, "computed-torque", **kw)
    rb = track(prob, "robust", **kw)
    assert ct.ok and rb.ok
    assert ct.metrics.saturated_s == 0.0 and rb.metrics.saturated_s == 0.0
    # measured: computed torque 2.6e-3 rad, robust 1.1e-3 rad
    assert rb.metrics.max_error < ct.metrics.max_error, (rb.metrics.max_error, ct.metrics.max_error)
    g = rb.gain
    assert g.k_d < 0.0 and g.holds, g
    assert g.run_required_max <= abs(g.k_d)
    assert g.g_bar_max < 1e-12  # the mass error leaves G, so G G̃⁺ = 0


def _lyapunov_run(prob, sol, gain, disturbance, z0, phi):
    law = RobustLyapunov(boundary_layer=phi, gain=gain)
    return track(prob, law, reference=sol, uncertainty=Uncertainty(mass=0.1),
                 disturbance=Disturbance(disturbance), initial_error=z0, samples=4001)


def test_lyapunov_function_decreases_where_gain_condition_holds(plans):
    prob, sol = plans["tensegrity-link"]
    phi = 0.02  # rad/s: a layer thin against the initial r = Λ z₀ ≈ 0.16 rad/s
    res = _lyapunov_run(prob, sol, None, 0.05, 0.01, phi)
    assert res.ok and res.metrics.saturated_s == 0.0
    r = res.filtered_error
    # while every |r_i| > φ the boundary-layer law equals k_d sgn(r); where (5) holds
    # there V̇₁ ≤ −rᵀ K_r r < 0 (seed §6)
    outside = np.all(np.abs(r) > phi, axis=1)
    first_in = int(np.argmin(outside)) if not outside.all() else outside.size
    assert first_in > 50  # the run starts well outside the layer
    holds = np.abs(res.gain.k_d) >= res.required_gain  # condition (5), computed here
    V = res.lyapunov
    seg = slice(0, first_in)
    assert holds[seg].all() and res.gain_holds[seg].all()  # and the result's own flag agrees
    # V₁ is integrated at rtol 1e-10: allow round-off of its size only
    assert np.all(np.diff(V[seg]) <= 1e-9 * V[0]), np.diff(V[seg]).max()
    assert V[first_in - 1] < 0.1 * V[0]


def test_lyapunov_function_can_grow_without_the_robust_term(plans):
    """Negative control: with k_d = 0 under a disturbance (5) fails; after the initial
    decrease from the start error, V₁ grows again at samples where it fails."""
    prob, sol = plans["tensegrity-link"]
    res = _lyapunov_run(prob, sol, 0.0, 0.05, 0.01, 0.02)
    V = res.lyapunov
    low = int(np.argmax(V < 0.01 * V[0]))  # the start error has been worked off
    assert low > 0
    grows = np.diff(V) > 1e-9 * V[0]
    after = np.arange(V.size - 1) >= low
    fails = ~(np.abs(res.gain.k_d) >= res.required_gain)  # condition (5), computed here
    assert np.any(grows & after & fails[:-1])
    assert np.array_equal(~fails, res.gain_holds)  # the result's flag (round-off slack: none hit here)


def test_robust_law_with_geometry_errors_digital_loop(plans):
    """Length and anchor errors make Ĝ⁺ differ from G⁺ (ḡ > 0, the seed's pseudoinverse
    error); the robust law still beats computed torque, and (5), with the clipping of the
    tensions counted in d_t, holds on the run."""
    prob, sol = plans["two-link-pulley-arm"]
    kw = dict(reference=sol, uncertainty=Uncertainty(mass=0.1, length=0.05, anchor=0.02),
              disturbance=0.05, rate_hz=500.0)
    ct = track(prob, "computed-torque", **kw)
    rb = track(prob, "robust", **kw)
    assert ct.ok and rb.ok
    assert 1e-3 < rb.gain.g_bar_max < 1.0  # measured 0.048
    # measured: computed torque 1.27e-2 rad, robust 3.0e-3 rad (both clip briefly)
    assert rb.metrics.max_error < 0.5 * ct.metrics.max_error
    assert rb.gain.holds and rb.gain.run_required_max <= abs(rb.gain.k_d)


# --------------------------------------------------------------------------------------
# the gain condition (5)
# --------------------------------------------------------------------------------------
def test_total_disturbance_matches_the_seed_terms():
    """d_t = d_w + G G̃⁺τ + G G̃⊥η + G Ĝ⁺τ̃ (ERRATA §6) equals d_w + τ − G(Ĝ⁺τ̂ + Ĝ⊥η)."""
    rng = np.random.default_rng(3)
    G = np.array([[0.1, -0.1, 0.05]])  # a pulley pair and a third tendon
    G_hat = G * 1.1 + np.array([[0.0, 0.01, -0.02]])
    tau, tau_hat, eta, d_w = np.array([0.4]), np.array([0.35]), rng.standard_normal(2), np.array([0.02])

    def bases(A):
        U, S, Vt = np.linalg.svd(A)
        return np.linalg.pinv(A), Vt[A.shape[0]:].T

    Gp, Gn = bases(G)
    Ghp, Ghn = bases(G_hat)  # G G⊥ = 0 for any basis: no alignment of the two is needed
    seed = d_w + G @ (Gp - Ghp) @ tau + G @ (Gn - Ghn) @ eta + G @ Ghp @ (tau - tau_hat)
    t_nom = Ghp @ tau_hat + Ghn @ eta
    req, g_bar, d_inf = gain_requirement(G, Ghp, tau, t_nom, d_w)
    assert d_inf == pytest.approx(float(np.abs(seed).max()), rel=1e-12)
    assert g_bar == pytest.approx(float(abs(1.0 - (G @ Ghp)[0, 0])), rel=1e-12)
    assert req == pytest.approx(d_inf / (1.0 - g_bar), rel=1e-12)


def test_gain_condition_impossible_when_g_bar_reaches_one():
    G = np.array([[1.0, -1.0]])
    G_hat_pinv = np.array([[-0.5], [0.5]])  # estimated geometry with the opposite sign
    req, g_bar, _ = gain_requirement(G, G_hat_pinv, np.zeros(1), np.zeros(2), np.zeros(1))
    assert g_bar == pytest.approx(2.0) and req == float("inf")


# --------------------------------------------------------------------------------------
# model errors, options and bad input
# --------------------------------------------------------------------------------------
def test_uncertainty_changes_the_estimated_model():
    prob = tens_ocp.load_problem("tensegrity-link")
    spec = prob.model_spec
    est = Uncertainty(mass=0.1, length=-0.05, anchor=0.02, seed=4).apply(spec)
    for b, be in zip(spec.bars, est.bars):
        assert be.mass_kg == pytest.approx(1.1 * b.mass_kg)
        assert be.length_m == pytest.approx(0.95 * b.length_m)
    L = max(b.length_m for b in spec.bars)
    for a, ae in zip(spec.anchors, est.anchors):
        assert np.linalg.norm(np.subtract(ae.position_m, a.position_m)) == pytest.approx(0.02 * L)
    q = prob.path(0.3)
    G = np.array(prob.model.G(q))
    G_est = np.array(tens_ocp.TendonModel(est).G(q))
    assert np.abs(G - G_est).max() > 1e-3 * np.abs(G).max()
    assert Uncertainty().apply(spec) is spec


def test_bad_options_are_reported(plans):
    prob, sol = plans["tensegrity-link"]
    with pytest.raises(ValueError, match="sign law"):
        track(prob, RobustLyapunov(robust_input="sign"), reference=sol)
    with pytest.raises(ValueError, match="unknown controller"):
        track(prob, "pid", reference=sol)
    with pytest.raises(ValueError, match="initial_error"):
        track(prob, reference=sol, initial_error=np.zeros(3))
    with pytest.raises(ValueError, match="mass"):
        Uncertainty(mass=-1.0)
    with pytest.raises(ValueError, match="gain"):
        RobustLyapunov(gain=1.0)


def test_infeasible_reference_is_an_error():
    prob = tens_ocp.load_problem("two-link-arm").with_limits(allocation="2")
    with pytest.raises(TensOcpError, match="no reference to track"):
        track(prob)


def test_sign_law_runs_digitally_and_chatters(plans):
    prob, sol = plans["tensegrity-link"]
    kw = dict(reference=sol, uncertainty=0.1, disturbance=0.05, rate_hz=1000.0, settle_s=0.0)
    sign = track(prob, RobustLyapunov(robust_input="sign"), **kw)
    smooth = track(prob, RobustLyapunov(), **kw)
    assert sign.ok and smooth.ok and sign.mode == "digital 1000 Hz"
    assert sign.metrics.sign_switches_per_s > 10 * max(smooth.metrics.sign_switches_per_s, 1.0)
    assert sign.metrics.chattering_n_per_s > 10 * smooth.metrics.chattering_n_per_s


def test_digital_plant_integration_is_fourth_order(plans):
    """The plant between samples is classical RK4 with the held tensions: halving its step
    (``substeps``) at a fixed 40 Hz rate divides the change of the final error by 2⁴ = 16.
    Measured ratios 17.0 and 16.5 (substeps 2→4→8); the bounds [3.7, 4.3] on the observed
    order leave room for the pre-asymptotic first ratio, and round-off is far below (the
    differences are 1e-10..1e-12 on errors of 1e-5)."""
    prob, sol = plans["tensegrity-link"]
    z = [track(prob, "computed-torque", reference=sol, initial_error=0.01, rate_hz=40.0,
               substeps=k).error[-1, 0] for k in (2, 4, 8, 16)]
    d = np.abs(np.diff(z))
    order = np.log2(d[:-1] / d[1:])
    assert np.all((order > 3.7) & (order < 4.3)), order


def test_digital_loop_converges_to_the_continuous_loop(plans):
    """Zero-order hold: the digital loop differs from the continuous one (DOP853, rtol
    1e-10) by O(h), h = 1/rate. At the bang-bang switch q̈_d jumps by Δa, and the period
    holding it applies the old acceleration for the time δ ∈ [0, h) from the switch to
    the next sample: a velocity error Δa·δ whose size depends on where the switch falls
    in the period (at 2, 4, 8 and 16 kHz the switch is 5.06e-5 s before the sample
    0.6125 s, so the largest difference stays at 2.0e-5 over those rates, measured).
    With rates that put the switch on a sample, δ = 0 and the difference is the hold's
    own O(h): measured 8.0e-4, 2.0e-4 and 4.9e-5 at 500, 2000 and 8000 Hz (ratios 4.07,
    4.02 for h/4). Asserted: a ratio in [3, 5.3] (first order, 4) from 500 to 2000 Hz.
    The continuous run is interpolated at the digital sample times by a cubic spline on
    4001 samples (error ~ 1e-10, far below)."""
    from scipy.interpolate import CubicSpline

    prob, sol = plans["tensegrity-link"]
    t_switch = reference_from_solution(sol).switch_times[0]
    cont = track(prob, "computed-torque", reference=sol, initial_error=0.01, samples=4001)
    z_cont = CubicSpline(cont.t, cont.error[:, 0])
    gaps = []
    base = round(500.0 * t_switch) / t_switch  # ~500 Hz with the switch on a sample
    for rate in (base, 4.0 * base):
        dig = track(prob, "computed-torque", reference=sol, initial_error=0.01, rate_hz=rate)
        assert dig.ok and dig.metrics.saturated_s == 0.0
        assert np.min(np.abs(dig.t - t_switch)) < 1e-12
        gaps.append(np.abs(dig.error[:, 0] - z_cont(dig.t)).max())
    assert 3.0 < gaps[0] / gaps[1] < 5.3, gaps
    assert gaps[0] < 0.1 * 0.01  # and at 500 Hz it already follows it to 10 % of z(0)


def test_anti_windup_limits_the_damage_of_a_plan_without_reserve():
    """δ = 1 leaves no tension for feedback: the loop saturates; conditional integration
    keeps the integral from winding up (commanded tensions and errors much smaller)."""
    prob = tens_ocp.load_problem("tensegrity-link")
    sol = tens_ocp.solve(prob, method="phase-plane", grid=300)
    kw = dict(reference=sol, uncertainty=0.1, disturbance=0.05)
    plain = track(prob, ComputedTorque(), **kw)
    aw = track(prob, ComputedTorque(anti_windup=True), **kw)
    assert plain.metrics.saturated_fraction > 0.5 and aw.metrics.saturated_fraction > 0.5
    # measured: max error 0.86 rad vs 0.34 rad, |t| up to 7e6 N vs 4e2 N
    assert aw.metrics.max_error < 0.5 * plain.metrics.max_error
    assert np.abs(aw.tensions_cmd).max() < 1e-2 * np.abs(plain.tensions_cmd).max()
    # the run completes but ends 0.85 rad off a 2.09 rad turn: it did not follow the plan
    # (FOLLOW_RTOL), and the warnings say why and what to change
    assert plain.status == "failed" and "did not follow the plan" in plain.message
    assert any("saturated" in w and "no reserve" in w for w in plain.warnings)
    # 0.86 rad on a 2.09 rad turn: large, but not beyond the motion itself
    assert not any("exceeds the whole motion" in w for w in plain.warnings)


def test_full_range_plan_grazes_its_limits_without_counting_as_saturated():
    """δ = 1, exact model: the plan touches 0 and f_y; the tracked tensions graze them by
    the profile interpolation only (below SATURATION_RTOL), reported by max_clipped_n."""
    from tens_ocp.control.tracking import SATURATION_RTOL

    prob = tens_ocp.load_problem("tensegrity-link")
    sol = tens_ocp.solve(prob, method="phase-plane", grid=200)
    res = track(prob, reference=sol)
    fy = float(prob.model.yield_forces.max())
    assert 0.0 < res.metrics.max_clipped_n < SATURATION_RTOL * fy  # measured 1e-5 of f_y
    assert res.metrics.saturated_s == 0.0
    assert res.metrics.max_error < 1e-6  # clipping of 1e-4 N leaves the tracking intact


def test_plan_with_zero_inertia_ends_settles_at_rest(problem_file):
    """A clamped-spline plan ends with ṡ(T) > 0 but q̇ = q′ṡ = 0 (q′(1) = 0): the structure
    is at rest, so the run settles for T/4 after T with the reference holding q(1) (zero
    velocity and acceleration). With an initial error of 0.01 rad on the exact model the
    computed-torque loop ends at the integrator tolerance (measured 8e-11 rad)."""
    f = problem_file("pulley-link", ('kind = "joint-line"\nstart_deg = [30.0]\nend_deg = [150.0]',
                                     'kind = "joint-spline"\nwaypoints_deg = [[30.0], [90.0], [150.0]]\n'
                                     'end_condition = "clamped"'))
    prob = tens_ocp.load_problem(str(f)).with_limits(delta=DELTA)
    res = track(prob, "computed-torque", initial_error=0.01)
    assert res.ok, res.message
    assert res.t[-1] == pytest.approx(1.25 * res.T_reference_s, rel=1e-9)
    assert abs(res.error[-1, 0]) < 1e-8
    ref = reference_from_solution(tens_ocp.solve(prob, method="phase-plane"))
    assert ref.end_speed > 0 and ref.end_at_rest
    _q, qd, qdd = ref.at(1.1 * ref.T)
    assert np.all(qd == 0.0) and np.all(qdd == 0.0)


def test_warning_when_the_error_exceeds_the_motion():
    """The second warning, on synthetic metrics (a real run needs seconds: two-link-arm,
    robust law, δ = 1, 5 % disturbance, measured 2.03 rad error on a 1.40 rad motion)."""
    from types import SimpleNamespace

    from tens_ocp.control.tracking import _warnings

    rec = SimpleNamespace(q_ref=np.array([[0.0, 0.0], [1.0, 1.4]]))
    m = SimpleNamespace(saturated_fraction=0.0, max_clipped_n=0.0, max_error=2.03, worst_coordinate="fore.theta")
    (w,) = _warnings(m, rec, 1.0)
    assert "exceeds the whole motion of the reference (1.4)" in w
    assert _warnings(SimpleNamespace(**{**vars(m), "max_error": 1.3}), rec, 1.0) == ()


def test_digital_run_records_the_tensions_the_plant_received(plans, monkeypatch):
    """The plant's inputs, logged where it receives them (its right-hand side; each step
    holds one tension vector over its 4 RK4 stages), equal the recorded applied tensions.
    Before, the record re-evaluated the law after the run and the stateful allocator
    returned other minimizers of the non-unique min-max LP (same G t and saturation, up to
    80 N apart at 72 of 2698 samples here): a physical replay cannot see that, since only
    G t acts on the plant."""
    from tens_ocp.control import tracking

    received = []
    plant_call = tracking._Plant.__call__

    def logging_call(self, t, q, v, tensions):
        received.append(np.array(tensions))
        return plant_call(self, t, q, v, tensions)

    monkeypatch.setattr(tracking._Plant, "__call__", logging_call)
    prob, sol = plans["two-link-pulley-arm"]
    res = track(prob, "computed-torque", reference=sol, rate_hz=2000.0)
    held = np.array(received[::4])  # substeps = 1: four stages per control period
    assert held.shape == res.tensions_applied[:-1].shape
    np.testing.assert_array_equal(held, res.tensions_applied[:-1])


def test_control_period_longer_than_the_run_is_a_bad_option(plans):
    """0.01 Hz on the δ = 0.8 link plan (T = 1.225 s, settle T/4: a 1.53 s run): the
    period of 100 s would hold the first command through the whole run (before, the run
    was simulated for 100 s and reported 'ok'). Refused with an OptionError (a
    ValueError) that names rate_hz and the run; checked against T_reference_s of a run at
    the slowest accepted rate, 1/(1.25 T)."""
    from tens_ocp.errors import OptionError

    prob, sol = plans["tensegrity-link"]
    with pytest.raises(OptionError, match=r"^tensegrity-link.*: rate_hz \(--rate-hz\) = 0.01 Hz: its sample "
                                          r"period 100 s is longer than the run it controls, 1.53"):
        track(prob, reference=sol, rate_hz=0.01)
    slowest = 1.0 / (1.25 * reference_from_solution(sol).T)
    run = track(prob, reference=sol, rate_hz=slowest * (1 + 1e-9))
    assert run.t.size == 2 and run.T_reference_s == pytest.approx(1.0 / (1.25 * slowest))
    # 1.43 s: within the 1.53 s run, beyond T alone when there is no settling
    assert track(prob, reference=sol, rate_hz=0.7).t.size == 3
    with pytest.raises(OptionError, match="settle time 0 s"):
        track(prob, reference=sol, rate_hz=0.7, settle_s=0.0)


def test_digital_metrics_leave_out_the_final_command_that_is_never_applied(plans):
    """A 1 Hz loop on the δ = 0.8 link plan: samples at 0, 1 and 2 s; the command computed
    at t = 2 s, the end of the run, reaches no plant (measured: clipped by 5447 N, while
    the two applied ones are clipped by at most 535 N). The tension measures are checked
    against the recorded commands of the applied samples, and the effort against the
    zero-order hold Σ ‖t_app,k‖² (t_{k+1} − t_k). Before, max_clipped_n was 5447 N."""
    prob, sol = plans["tensegrity-link"]
    res = track(prob, reference=sol, rate_hz=1.0)
    m = res.metrics
    cmd, app = res.tensions_cmd[:-1], res.tensions_applied[:-1]
    assert res.t.size == 3
    assert np.abs(res.tensions_cmd[-1] - res.tensions_applied[-1]).max() > 5 * m.max_clipped_n  # has teeth
    assert m.max_clipped_n == np.abs(cmd - app).max()
    assert (m.max_tension_n, m.min_tension_n) == (cmd.max(), cmd.min())
    assert m.effort_n2_s == pytest.approx(np.sum((app ** 2).sum(axis=1) * np.diff(res.t)), rel=1e-12)
    assert m.chattering_n_per_s == pytest.approx(np.abs(np.diff(cmd, axis=0)).sum() / res.t[-1], rel=1e-12)


def test_arguments_the_run_cannot_use_are_named():
    """Each a ValueError naming the argument, before any simulation. Before: a
    two-link-arm solution tracked on tensegrity-link (other coordinates) raised numpy's
    'could not broadcast input array from shape (402,) into shape (201,)'; on
    two-link-pulley-arm (the same coordinates, other tendons) it ran and reported 'ok'
    with a 1.8 rad error; settle_s = nan and a nan disturbance amplitude both ended in
    the allocator's 'G must be finite (no NaN or inf)'. Checked against the names the
    messages must carry (the argument, and the differing coordinates or tendons)."""
    arm = tens_ocp.solve("two-link-arm", method="phase-plane", grid=200)
    with pytest.raises(ValueError, match=r"^reference: the solution of 'two-link-arm' has the coordinates "
                                         r"\(upper.theta, fore.theta\), 'tensegrity-link' has \(bar.theta\)"):
        track("tensegrity-link", reference=arm)
    with pytest.raises(ValueError, match=r"^reference: .* has the tendons \(upper-left, .*\), "
                                         r"'two-link-pulley-arm' has \(shoulder-ccw, "):
        track("two-link-pulley-arm", reference=arm)
    with pytest.raises(ValueError, match=r"^settle_s must be a finite number of seconds >= 0, got nan"):
        track("tensegrity-link", grid=100, settle_s=float("nan"))
    with pytest.raises(ValueError, match=r"^disturbance amplitude must be a sequence of finite numbers.*\(nan,\)"):
        Disturbance(amplitude=(float("nan"),))
    # control: the same structure in another problem (pulley-link's one angle and t1, t2)
    # is a path to follow like any other
    pulley = tens_ocp.solve("pulley-link", method="phase-plane", grid=200)
    assert track("tensegrity-link", reference=pulley, settle_s=0.0).ok


def test_a_run_that_ends_off_the_plan_has_failed():
    """FOLLOW_RTOL on synthetic records (a real failing run: tests/control/test_track_cli.py):
    a final error of 10 % of the reference's whole motion still follows it, just above
    does not; the coordinate named is the one with the largest final error."""
    from types import SimpleNamespace

    from tens_ocp.control.tracking import FOLLOW_RTOL, _off_plan

    q_ref = np.array([[0.0, 0.0], [1.0, 2.0]])  # motion 2 (the second coordinate's range)
    names = ("upper.theta", "fore.theta")
    at = SimpleNamespace(q_ref=q_ref, z=np.array([[0.0, 0.0], [0.05, -FOLLOW_RTOL * 2.0]]))
    assert FOLLOW_RTOL == 0.1 and _off_plan(at, names) is None
    off = SimpleNamespace(q_ref=q_ref, z=np.array([[0.0, 0.0], [-0.2001, 0.05]]))
    assert _off_plan(off, names) == ("the structure did not follow the plan: its final error 0.2 (upper.theta) "
                                     "is more than 10 % of the reference's whole motion 2 (rad or m)")


@pytest.mark.parametrize("law, says", [
    (ComputedTorque(kp=1e200), "kp = 1e+200"),
    (ComputedTorque(kv=1e151), "kv = 1e+151"),
    (RobustLyapunov(gain=-1e200), "|k_d| = 1e+200"),
    (RobustLyapunov(lambda_rad_s=1e80, kappa_per_s=1e80), "lambda_rad_s * kappa_per_s = 1e+160"),
    (RobustLyapunov(gain=-1e140, boundary_layer=1e-20), "|k_d| / boundary_layer = 1e+160"),
])
def test_explicit_gains_that_overflow_the_law_are_refused(plans, law, says):
    """Gains given to the library, not derived from the bandwidth (whose check names
    --bandwidth): the law multiplies errors by them and the allocation squares the torque,
    so each factor must be within 1e150 (the problem files' REPRESENTABLE). Before:
    ``ComputedTorque(kp=1e200)`` ran to "ok" with overflow warnings and 8e195 N commanded;
    ``RobustLyapunov(gain=-1e200)`` had not ended after 5 min. Checked against the values given."""
    prob, sol = plans["tensegrity-link"]
    with pytest.raises(OptionError, match=r"^tensegrity-link.*: controller gain " + re.escape(says)):
        track(prob, law, reference=sol)


def test_the_sign_law_has_no_boundary_layer_to_check(plans):
    """The sign law k_d sgn(r) never divides by φ, so a φ of 1e-300 given with it is no
    overflow (a reviewer's case: |k_d|/φ = 5e299 had been refused on a valid digital run);
    control: the run completes."""
    prob, sol = plans["tensegrity-link"]
    run = track(prob, RobustLyapunov(robust_input="sign", boundary_layer=1e-300), reference=sol,
                uncertainty=0.1, rate_hz=2000.0, settle_s=0.0)
    assert run.ok, run.message


def test_a_continuous_run_that_chatters_stops_at_its_evaluation_budget(plans):
    """A boundary-layer law with |k_d|/φ ~ 2e101 is a sign law: the continuous loop
    chatters and DOP853 crawls (on pulley-link it had not ended after 30 min). With a budget of 20 000 evaluations
    the run stops as "failed", naming the budget and the digital alternative, and the
    record ends before the maneuver's end; the same law with its designed gain needs
    fewer (5 874 measured on this plan; the named problems' worst is ~46 000)."""
    prob, sol = plans["tensegrity-link"]
    kw = dict(reference=sol, uncertainty=0.1, max_evaluations=20_000)
    designed = track(prob, RobustLyapunov(), **kw)
    assert designed.ok, designed.message
    stuck = track(prob, RobustLyapunov(gain=-1e100), **kw)
    assert stuck.status == "failed"
    assert "max_evaluations = 20000" in stuck.message and "rate_hz" in stuck.message
    reached = float(re.search(r"by t = (\S+) s of", stuck.message).group(1))
    assert reached < sol.T  # stopped inside the maneuver, not at its end
    with pytest.raises(ValueError, match="max_evaluations"):
        track(prob, reference=sol, max_evaluations=0)


def test_gain_condition_of_the_exact_model_holds_on_a_plan_that_grazes_its_limits():
    """tensegrity-link at δ = 1 (no reserve), robust law, exact model: between its samples
    the interpolated plan commands tensions a few 1e-6 N outside [0, f_y], and that
    clipping had entered the total disturbance d_t, so condition (5) with the designed
    k_d = 0 "failed" at 72 % of the samples (``tens-ocp track tensegrity-link --controller
    robust``). With the exact model d_t is zero in exact arithmetic (τ̂ is the true τ and
    G Ĝ⁺ = I, seed §6), so the requirement must be round-off: below 1e-9 of the peak
    torque; the grazing stays within the saturation tolerance, where it is not counted
    as saturation either."""
    from tens_ocp.control.tracking import SATURATION_RTOL

    prob = tens_ocp.load_problem("tensegrity-link")
    run = track(prob, "robust", grid=400)
    fy = float(prob.model.yield_forces.max())
    assert 0.0 < run.metrics.max_clipped_n < SATURATION_RTOL * fy  # grazing, not saturating
    assert run.gain.holds and run.gain.k_d == 0.0
    # the torque scale: f_y times G's entries, below 1 m here (G₂ = a e sin θ c^(−1/2), ERRATA)
    assert run.gain.run_required_max < 1e-9 * fy


def test_an_end_that_cannot_be_held_at_rest_is_named_when_the_hold_saturates():
    """A tube-mcmp structure with allocation "2" (``data/tube-end-not-held.toml``, stress
    round 14): its minimum-time profile arrives at the end at rest, decelerating, but at
    rest there the admissible s̈ is [−252, −93] 1/s², so the static hold after T needs
    tensions beyond the limits and the settling phase saturated 20 % of the run with the
    exact model; the warning blamed only the plan's lack of reserve. Checked against the
    closed form of Corollary 2's allocation at rest with s̈ = 0 (τ = v₀):
    t = f_c + G⁺(τ − G f_c), f_c the box centre, which leaves the box. Control: without
    the hold (settle_s = 0) there is no such warning."""
    from pathlib import Path

    from tens_ocp.mintime.common import path_dynamics

    prob = tens_ocp.load_problem(str(Path(__file__).parent / "data" / "tube-end-not-held.toml"))
    u, v2, v0, G = path_dynamics(prob).at(1.0)
    lo, hi = prob.tension_bounds()
    fc = 0.5 * (lo + hi)
    t_hold = fc + np.linalg.pinv(G) @ (v0 - G @ fc)
    assert np.any(t_hold > hi + 1e-9) or np.any(t_hold < lo - 1e-9)  # the hold is not admissible
    run = track(prob, "computed-torque", grid=200)
    said = [w for w in run.warnings if w.startswith("the end configuration cannot be held at rest")]
    assert len(said) == 1 and run.metrics.saturated_fraction > 0.0
    quiet = track(prob, "computed-torque", grid=200, settle_s=0.0)
    assert not any(w.startswith("the end configuration") for w in quiet.warnings)
