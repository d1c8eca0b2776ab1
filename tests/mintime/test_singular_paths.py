"""Singular paths every method must treat alike: G losing rank between grid points, and
zero-inertia ends (q′ = 0) where the boundary path speed is no condition on the motion.

Independent references: the singular configuration θ = 180° of the tensegrity link
(G ∝ sin θ, seed Fig. 2 / ERRATA), located in closed form on the path; and the clamped
spline's geometric path, the same as pulley-link's straight 30° → 150° sweep, whose
minimum time is the bang-bang closed form 2√(Δθ I / (r f_y)) (seed §5).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from tens_ocp.mintime import METHODS, solve
from tens_ocp.mintime.common import rank_loss
from tens_ocp.problem import load_problem, problem_from_dict
from tens_ocp.solution import Status


@pytest.mark.parametrize("method", list(METHODS))
def test_rank_loss_between_grid_points_is_found_by_every_method(problem_file, method):
    """30° → 187°: θ = 180° (G = 0) at s* = 150/157, on none of the methods' grids nor the
    check's 401 samples. Every method reports it infeasible at s*; the refinement is a
    golden-section search on the V-shaped σ_min (measured |s − s*| = 0), 1e-8 is loose."""
    prob = load_problem(problem_file("tensegrity-link", ("end_deg = [150.0]", "end_deg = [187.0]")))
    sol = solve(prob, method=method, grid=100)
    assert sol.status is Status.INFEASIBLE, sol.message
    assert sol.infeasible_at == pytest.approx(150 / 157, abs=1e-8)
    assert "G loses rank" in sol.message


@pytest.mark.parametrize("k", [20, 40, 80])
def test_first_rank_loss_of_a_fast_turning_path_is_found(problem_file, k):
    """The bar spun from 30° through many turns, sized so that θ = 180° (G = 0, the
    first singular configuration) falls halfway between the check's samples k and k + 1
    (s* = 150/(θ_end − 30) = (k + ½)/400): the samples beside it are 3.7°, 1.9° and 0.9°
    from it, where σ_min is 12.7 %, 6.5 % and 3.3 % of the largest singular value. The
    first two lie above the 5 % dip threshold, so only the scale-free rule (a minimum at
    most twice its change to a neighbour) refines them: before it, the check reported
    the next singular configuration, θ = 360°, as the first. k = 80 is the control that
    both rules catch. Against the closed form s*; 1e-8 as above."""
    end = 30.0 + 60000.0 / (k + 0.5)
    prob = load_problem(problem_file("tensegrity-link", ("end_deg = [150.0]", f"end_deg = [{end!r}]")))
    loss = rank_loss(prob)
    assert loss is not None and loss.s == pytest.approx((k + 0.5) / 400, abs=1e-8)
    sol = solve(prob, method="phase-plane", grid=100)
    assert sol.status is Status.INFEASIBLE and sol.infeasible_at == pytest.approx(loss.s, abs=1e-12)


@pytest.mark.parametrize("start, end, zero", [
    (30.0, 180.0003, 180.0),   # 2e-6 before the end: between the last two samples
    (150.0, -0.01, 0.0),       # θ = 0 in the last interval
    (180.0003, 30.0, 180.0),   # 2e-6 after the start
])
def test_rank_loss_next_to_a_path_end_is_found(problem_file, start, end, zero):
    """A singular configuration (G ∝ sin θ = 0) inside the first or last sample interval:
    the end sample is the sampled minimum, with no bracket around it. Before, it was
    refined by a search whose tolerance in s (~1.5e-8 · |s|) left σ_min far above the
    zero threshold next to s = 1, and every method returned a maneuver through it (the
    convex T 40 % below the phase-plane one); next to s = 0 that tolerance was small
    enough already (the third case, a control). Against the closed form
    s* = (θ* − θ₀)/(θ₁ − θ₀); 1e-10 is the search's reach in s (~1e-14) with margin."""
    prob = load_problem(problem_file("tensegrity-link", ("start_deg = [30.0]", f"start_deg = [{start!r}]"),
                                     ("end_deg = [150.0]", f"end_deg = [{end!r}]")))
    loss = rank_loss(prob)
    assert loss is not None and loss.s == pytest.approx((zero - start) / (end - start), abs=1e-10)


def test_no_rank_loss_on_the_named_problems():
    """Negative control: every shipped problem keeps G of full row rank (they all solve)."""
    from tens_ocp.problem import list_problems

    for name in list_problems():
        assert rank_loss(load_problem(name)) is None, name


CLAMPED = ('kind = "joint-line"\nstart_deg = [30.0]\nend_deg = [150.0]',
           'kind = "joint-spline"\nwaypoints_deg = [[30.0], [90.0], [150.0]]\nend_condition = "clamped"')


def _pulley_constants() -> tuple[float, float, float, float]:
    """``(I, r, f_y, Δθ)`` of problems/pulley-link.toml (δ = 1, constant inertia I = m a²/3
    from its model, the pulley radius and yield force of its tendons, 30° → 150°)."""
    prob = load_problem("pulley-link")
    return (float(prob.model.M(0.0)), prob.model_spec.tendons[0].radius_m, float(prob.model.yield_forces[0]),
            float(prob.path(1.0)[0] - prob.path(0.0)[0]))


def _pulley_closed_form() -> float:
    """Bang-bang time of the pulley link over 30° → 150°: 2√(Δθ I / (r f_y)) (seed §5)."""
    I, r, fy, dth = _pulley_constants()
    return 2.0 * np.sqrt(dth * I / (r * fy))


@pytest.mark.parametrize("start_speed", [0.0, 0.5])
def test_clamped_spline_phase_plane_is_the_closed_form(problem_file, start_speed):
    """pulley-link on a clamped spline through 30°, 90°, 150°: a monotone reparametrization
    of the straight sweep, so the same minimum time. q′ = 0 at both ends makes them
    zero-inertia points: the requested path speed there (0 or 0.5 1/s) is no condition on
    q̇ = q′ṡ = 0, and the profile arrives at the velocity limit. Measured agreement
    6e-13; 1e-9 covers the O(ε²) end pieces and the integration tolerance 1e-10."""
    prob = load_problem(problem_file("pulley-link", CLAMPED,
                                     ("start_speed_per_s = 0.0", f"start_speed_per_s = {start_speed}")))
    sol = solve(prob, method="phase-plane", grid=400)
    assert sol.ok, sol.message
    assert sol.T == pytest.approx(_pulley_closed_form(), rel=1e-9)
    assert np.all(np.isfinite(sol.sdd)) and sol.max_violation == 0.0
    assert sol.sd[0] > 0 and sol.sd[-1] > 0  # arrives and leaves at the end velocity limits


def test_clamped_two_dof_phase_plane_equals_the_straight_path(arm_clamped, reference_T):
    """The clamped spline (tests/conftest.py) is the shipped straight path re-timed, so the
    same minimum time. Measured 8e-12 (both at the integration tolerance, rtol 1e-10)."""
    prob, T_line = arm_clamped, reference_T("two-link-arm")
    sol = solve(prob, method="phase-plane", grid=400)
    assert sol.ok, sol.message
    assert sol.T == pytest.approx(T_line, rel=1e-9)


@pytest.mark.parametrize("method, grids", [("convex", (250, 1000)), ("toppra", (250, 1000)),
                                           ("collocation", (50, 100))])
def test_clamped_two_dof_grid_methods_converge_to_the_straight_path(arm_clamped, reference_T, method, grids):
    """The grid methods free the end speeds too and converge to the same time. Measured
    errors (coarse, fine): convex 5.2e-6, 2.4e-7; toppra 1.2e-2, 2.9e-3; collocation 5.5e-4,
    3.0e-4: observed orders 2.2, 1.00, 0.86 (convex's midpoint rows, toppra's first-order
    scheme, and collocation limited by the singular ends; convex's rows at the grid points
    had measured 1.5e-3, 3.8e-4). Asserted: the fine-grid error below about twice the
    measured one, the order at least the measured one less 0.25 (convex 1.9, the others
    0.75), and the limits hold (the tolerance of finish_solution)."""
    prob, T_line = arm_clamped, reference_T("two-link-arm")
    errs = []
    for N in grids:
        sol = solve(prob, method=method, grid=N)
        assert sol.ok, sol.message
        errs.append(abs(sol.T - T_line) / T_line)
    order = np.log(errs[0] / errs[1]) / np.log(grids[1] / grids[0])
    fine_bound = {"convex": 5e-7, "toppra": 6e-3, "collocation": 1e-3}[method]
    min_order = {"convex": 1.9, "toppra": 0.75, "collocation": 0.75}[method]
    assert errs[1] < fine_bound and order >= min_order, (errs, order)


def test_clamped_convex_ipopt_and_socp_agree_and_respect_the_end_limit(arm_clamped, reference_T):
    """At a free end the last acceleration acts on nothing: with the round-off left in
    u = M q′ Ipopt once drove it to ~1e19 and faked a torque there (T 1.1e-3 below the
    phase plane, end tensions −148..348 N against 0..200 N, hidden by the unchecked last
    node). Now u is exactly 0 there: Ipopt and the SOCP (Clarabel, an independent solver)
    agree (1e-6, both at tolerance 1e-8..1e-9), every check point's tensions are checked,
    and the time lies above the exact one (measured +5.2e-6)."""
    prob, T_line = arm_clamped, reference_T("two-link-arm")
    a = solve(prob, method="convex", grid=250)
    b = solve(prob, method="convex", grid=250, solver="clarabel")
    assert a.ok and b.ok
    assert a.T == pytest.approx(b.T, rel=1e-6)
    assert a.T > T_line
    assert a.stats["decision_violation"] <= 1e-6 and a.max_violation <= 1e-6
    assert np.all(np.abs(a.stats["decision_sdd"]) < 1e6)


@pytest.mark.parametrize("method", list(METHODS))
def test_fewer_tendons_than_coordinates_is_rank_loss(method):
    """two-link-pulley-arm with its elbow tendons removed: 2 tendons for 2 coordinates
    would still have full rank, so keep one: m = 1 < n = 2, rank lost everywhere (the SVD
    returns only min(n, m) singular values, so this must not depend on them)."""
    data = tomllib.loads(open(load_problem("two-link-pulley-arm").source).read())
    data["model"]["tendons"] = data["model"]["tendons"][:1]
    prob = problem_from_dict(data, name="one-tendon")
    assert (prob.model.m, prob.model.n) == (1, 2)
    sol = solve(prob, method=method, grid=50)
    assert sol.status is Status.INFEASIBLE and sol.infeasible_at == 0.0
    assert "1 tendon for 2 coordinates" in sol.message


@pytest.mark.parametrize("method", ["convex", "collocation", "toppra"])
def test_unstoppable_start_speed_is_located_by_every_method(problem_file, method):
    """pulley-link starting at 3 1/s: admissible at s = 0, but too fast to stop by s = 1
    (the largest start speed² from which the end can be reached is 2 r f_y/(I Δθ) =
    3.81972 1/s², full deceleration over the whole path, I = m a²/3 = 0.25 kg m²). The grid methods only say that their
    NLP/LP has no solution; the answer carries the phase-plane verdict and its path point."""
    prob = load_problem(problem_file("pulley-link", ("start_speed_per_s = 0.0", "start_speed_per_s = 3.0")))
    sol = solve(prob, method=method, grid=100)
    assert sol.status is Status.INFEASIBLE and sol.infeasible_at == 0.0
    # the phase plane's verdict (toppra's own controllable-set point is only a failure of
    # its discretization, added to the message)
    assert "exceeds the largest one from which the end can still be reached" in sol.message
    I, r, fy, dth = _pulley_constants()
    assert f"{2 * r * fy / (I * dth):.6g}" in sol.message  # the closed form


def test_a_method_failure_says_that_a_maneuver_exists(reference_T):
    """Ipopt stopped after 2 iterations: 'failed', and the message reports the phase-plane
    time, so the user knows the method failed and not the problem."""
    sol = solve(load_problem("two-link-arm"), method="collocation", grid=30, max_iter=2)
    assert sol.status is Status.FAILED
    assert f"a maneuver exists: the phase-plane method finds T = {reference_T('two-link-arm'):.6g} s" in sol.message


ARM_REVERSAL = ('kind = "joint-line"\nstart_deg = [20.0, 40.0]\nend_deg = [70.0, 120.0]',
                'kind = "joint-spline"\nwaypoints_deg = [[20.0, 40.0], [60.0, 100.0], [20.0, 40.0]]\n'
                'end_condition = "natural"')


@pytest.mark.parametrize("method", list(METHODS))
def test_a_path_at_rest_inside_is_refused_by_every_method(problem_file, method):
    """two-link-arm out along a joint line and back (q′(0.5) = 0). Every method used to
    pass s = 0.5 at speed (a velocity jump of the arm): the phase plane returned
    T = 0.3663 s or failed depending on grid and rtol, while the arm must stop there, so
    T ≥ 2 × 0.19728 s (the rest-to-rest time of each half, the same straight line).
    Now: failed before any method runs, at s = 0.5, saying to split the path there."""
    from tens_ocp.mintime.common import interior_rest

    prob = load_problem(problem_file("two-link-arm", ARM_REVERSAL))
    assert interior_rest(prob) == pytest.approx(0.5, abs=1e-12)
    sol = solve(prob, method=method, grid=100)
    assert sol.status is Status.FAILED and not sol.ok
    assert sol.infeasible_at == pytest.approx(0.5, abs=1e-12)
    assert "at rest in the coordinates at s = 0.5" in sol.message and "Split the path" in sol.message


def test_interior_rest_between_samples_is_located_on_the_path(problem_file):
    """pulley-link through 30°, 90°, 60°, 150° (natural spline): θ turns back twice, at
    points on none of the 401 samples. The first is located where q′ changes sign,
    checked on the path itself: |q′(s*)| ≤ 1e-9 max|q′| and opposite signs 1e-6 either
    side. Negative controls: the shipped problems and a clamped spline (q′ = 0 at its
    ends only) have none."""
    from tens_ocp.mintime.common import interior_rest
    from tens_ocp.problem import list_problems

    prob = load_problem(problem_file("pulley-link", (CLAMPED[0], 'kind = "joint-spline"\nwaypoints_deg = '
                                                      '[[30.0], [90.0], [60.0], [150.0]]\nend_condition = "natural"'),
                                     name="wiggle"))
    s = interior_rest(prob)
    assert s is not None and 0.0 < s < 1.0
    dq = prob.path.evaluate(np.array([s - 1e-6, s, s + 1e-6]))[1][:, 0]
    scale = np.abs(prob.path.evaluate(np.linspace(0, 1, 2001))[1]).max()
    assert abs(dq[1]) <= 1e-9 * scale and dq[0] * dq[2] < 0
    for name in list_problems():
        assert interior_rest(load_problem(name)) is None, name
    clamped = load_problem(problem_file("pulley-link", CLAMPED, name="clamped"))
    assert interior_rest(clamped) is None


ONE_SIDED = ('name = "shoulder-cw"\nkind = "joint"\nbar = "upper"\nradius_m = 0.05\nsign = -1',
             'name = "shoulder-cw"\nkind = "joint"\nbar = "upper"\nradius_m = 0.05\nsign = 1')


@pytest.mark.parametrize("method", list(METHODS))
def test_tendons_that_cannot_decelerate_cannot_end_at_rest(problem_file, method):
    """two-link-pulley-arm with both shoulder tendons pulling the same way (a sign typo).
    Independent argument: the shoulder row of G is r (t₁ + t₂) ≥ 0 and the elbow tendons
    act equally and oppositely on both angles, so the total angular momentum 1ᵀM q̇ never
    decreases; 1ᵀM q′ ≠ 0 at the ends, so a rest-to-rest maneuver is impossible. At the
    end the smallest path acceleration at rest is 0 (computed as ~-5e-16): before the
    round-off tolerance the phase plane returned T ≈ 1.7e149 s as a maneuver."""
    prob = load_problem(problem_file("two-link-pulley-arm", ONE_SIDED))
    for s in np.linspace(0.0, 1.0, 5):  # the premise: 1ᵀG ≥ 0 (tensions ≥ 0), no gravity
        q = np.asarray(prob.path(s), float).ravel()
        assert np.all(np.ones(2) @ np.asarray(prob.model.G(q), float) >= 0.0)
        assert np.all(np.asarray(prob.model.g(q), float) == 0.0)
    q1 = np.asarray(prob.path(1.0, 1), float).ravel()
    M1 = np.asarray(prob.model.M(np.asarray(prob.path(1.0), float).ravel()), float)
    assert abs(np.ones(2) @ M1 @ q1) > 0.1  # the momentum the end at rest would have to lose
    sol = solve(prob, method=method, grid=100)
    assert sol.status is Status.INFEASIBLE and sol.infeasible_at == 1.0
    assert "cannot come to rest" in sol.message


def test_a_curve_that_stalls_at_the_end_is_infeasible_for_every_method():
    """A hanging tensegrity link that must arrive at ṡ = 0.51/s, where even the largest
    deceleration still speeds it up (a_lo > 0): integrated back from the end, the curve
    reaches b = 0 about b₁/(2 a_lo) before s = 1 (the local closed form of b′ = 2 a_lo,
    3.5e-4). The phase plane's margin event (its velocity row b ≥ 0) fired with the stall
    in one step, and the solvers crashed on a non-finite start (found by a stress round);
    now every method says infeasible there (collocation, which has no admissible profile
    to start from, takes the phase plane's verdict instead of 27 s of Ipopt), and the CLI
    exits 1."""
    from tens_ocp.cli import main
    from tens_ocp.mintime.common import region_of

    f = Path(__file__).parent / "data" / "tensegrity-vertical-end-stall.toml"
    prob = load_problem(str(f))
    b1 = prob.boundary.end_speed_per_s ** 2
    a_lo = region_of(prob).halfplanes(1.0).accel_bounds(b1)[0]
    assert a_lo > 0
    expected = 1.0 - b1 / (2.0 * a_lo)
    for method in ("phase-plane", "convex", "collocation", "toppra"):
        sol = solve(prob, method=method, grid=200)
        assert sol.status is Status.INFEASIBLE, (method, sol.message)
        # the phase plane's point, to its integration (the local form's curvature: 1e-5),
        # for every method (toppra's own is a failure of its discretization, in its stats)
        assert sol.infeasible_at == pytest.approx(expected, abs=1e-5), method
    assert main(["solve", str(f), "--grid", "50"]) == 1


def test_a_reversal_beside_a_rest_end_is_found():
    """A pulley link on a clamped spline (q′ = 0 at both ends) through 161.08°, 152.4°,
    126.2°: the spline overshoots its first waypoint and reverses at s ≈ 0.0019, where
    |q′| is 1.4e-8 of its largest, inside the first of the 401 samples and hidden by the
    end's own zero. It was missed: the solvers crashed or took a minute. Now every method
    refuses the path there; checked against the largest q on 2e5 points of [0, 0.01]
    (where the angle turns back), to the sampling step."""
    f = Path(__file__).parent / "data" / "pulley-clamped-overshoot.toml"
    prob = load_problem(str(f))
    s = np.linspace(0.0, 0.01, 200_001)
    peak = float(s[np.argmax(prob.path.evaluate(s)[0][:, 0])])
    for method in ("phase-plane", "convex"):
        sol = solve(prob, method=method, grid=200)
        assert sol.status is Status.FAILED, (method, sol.message)
        assert sol.infeasible_at == pytest.approx(peak, abs=1e-7)
        assert "at rest in the coordinates" in sol.message


TUBE_STALL = Path(__file__).parent / "data" / "tube-guys-at-the-tube.toml"


def _rest_accel_range(prob, s: float) -> tuple[float, float]:
    """Smallest and largest s̈ at rest at path point s, from an LP written here (scipy HiGHS
    on G t = u s̈ + v₀, 0 ≤ t ≤ f_y), not from the project's polygons."""
    from scipy.optimize import linprog

    model = prob.model
    q = np.asarray(prob.path(s), float).ravel()
    G = np.asarray(model.G(q), float)
    u = np.asarray(model.M(q), float) @ np.asarray(prob.path(s, 1), float).ravel()
    g = np.asarray(model.g(q), float).ravel()
    out = []
    for sense in (1.0, -1.0):  # min s̈, then max s̈
        res = linprog(np.r_[sense, np.zeros(model.m)], A_eq=np.column_stack([-u, G]), b_eq=g,
                      bounds=[(None, None)] + [(0.0, f) for f in model.yield_forces], method="highs")
        assert res.status == 0
        out.append(float(res.x[0]))
    return out[0], out[1]


@pytest.mark.parametrize("method", list(METHODS))
def test_an_end_held_by_zero_tensions_is_admissible(method):
    """No gravity: at rest t = 0 holds the structure at both ends. At s = 1 the polygon's
    section at rest is the single point s̈ = 0, computed as [2.6e-12, -1.0e-12]; every method
    said "the end state ... is not admissible: no tensions within the limits hold the
    structure there" at s = 1. What fails first is the start: from rest the tendons cannot
    move it forward at s = 0 (largest s̈ 0, the LP here)."""
    prob = load_problem(str(TUBE_STALL))
    assert not any(prob.model_spec.gravity_m_per_s2)  # the premise: t = 0 holds it at rest
    lo0, hi0 = _rest_accel_range(prob, 0.0)
    lo1, hi1 = _rest_accel_range(prob, 1.0)
    # HiGHS' primal feasibility tolerance 1e-7 on tensions of 50 N: bounds of ~1e-5 1/s² are 0
    assert abs(hi0) < 1e-5 and abs(lo1) < 1e-5 and lo1 <= hi1
    sol = solve(prob, method=method, grid=50)
    assert sol.status is Status.INFEASIBLE and sol.infeasible_at == 0.0, sol.message
    assert "cannot start from rest" in sol.message


def test_rank_loss_of_the_coordinates_is_told_apart_from_the_network(problem_file):
    """A 3-D serial bar swung through φ = 90° (``data/bar3d-polar-coordinates.toml``):
    its direction [cθ cφ, sθ cφ, −sφ] does not depend on θ there (closed form), so the
    tendons' lengths do not either (G's θ row is zero) and neither does the kinetic
    energy (M's θθ entry is zero): a singularity of the angles, which the message now
    names, not of the tendon network. Controls, where M is regular and G alone loses
    rank, keep the plain reason: a two-link arm with its cables on the forearm tip only,
    passing straight at s = 0.37 (``data/arm-straight-rank-loss.toml``; M of a straight
    two-link arm is positive definite, its determinant m₁m₂-type terms > 0), and the
    tensegrity link through θ = 180° (one coordinate, M = m a²/3)."""
    prob = load_problem(str(Path(__file__).parent / "data" / "bar3d-polar-coordinates.toml"))
    sol = solve(prob, grid=100)
    assert sol.status is Status.INFEASIBLE and sol.infeasible_at == pytest.approx(0.5, abs=1e-8)
    assert "G loses rank" in sol.message and "the coordinates are singular there" in sol.message
    q = prob.path(0.5)
    assert np.degrees(q[1]) == pytest.approx(90.0, abs=1e-6)
    assert np.asarray(prob.model.M(q), float)[0, 0] == pytest.approx(0.0, abs=1e-12)
    for control in (load_problem(str(Path(__file__).parent / "data" / "arm-straight-rank-loss.toml")),
                    load_problem(problem_file("tensegrity-link", ("end_deg = [150.0]", "end_deg = [187.0]")))):
        plain = solve(control, grid=100)
        assert "G loses rank" in plain.message and "coordinates are singular" not in plain.message
        q = control.path(plain.infeasible_at)
        assert np.linalg.eigvalsh(np.asarray(control.model.M(q), float))[0] > 1e-3  # kg m², regular
