"""Direct collocation (free final time, tensions as decision variables) solved by Ipopt.

References: the phase-plane solver (T exact to ~1e-11, seed §5 Theorem 2), the closed-form
bang-bang time of the pulley link, and the tendon limits checked on the NLP's own tension
variables at every collocation point.

Measured errors |T_N − T_pp|/T_pp (Radau, degree 3, N intervals):

=========================  ========  ========  ========
problem                    N = 100   N = 200   N = 400
=========================  ========  ========  ========
pulley-link                4.6e-10   4.6e-10   4.7e-10
pulley-link-vertical       7.0e-10   7.0e-10   7.0e-10
tensegrity-link            7.7e-10   7.7e-10   7.7e-10
tensegrity-link-vertical   9.2e-10   9.2e-10   8.1e-10
two-link-arm               4.8e-6    7.0e-6    3.3e-7
two-link-pulley-arm        5.1e-5    3.3e-6    3.7e-6
helix-mcmp                 1.3e-7    n/m       n/m
=========================  ========  ========  ========

(n/m: not measured, 20–30 s per solve.)

The optimal s̈ is bang-bang, so the error comes from switches inside an interval. The
one-link problems are symmetric in time with one switch at T/2, which is an interval
boundary for even N: their T is exact to the solver tolerance (~1e-9). For odd N the
switch sits mid-interval and the error is 0.52/N² whatever the degree (order 2.00 measured
for d = 2, 3, 5 and Legendre). On the two-link problems the switch positions relative to the
time grid change with N, so the error is erratic in N but bounded by about 0.5/N².
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tens_ocp.cli import main
from tens_ocp.mintime import METHODS, solve
from tens_ocp.mintime.collocation import CollocationOptions, lagrange_coefficients
from tens_ocp.problem import list_problems, load_problem
from tens_ocp.solution import Status

PROBLEMS = ["pulley-link", "pulley-link-vertical", "tensegrity-link", "tensegrity-link-vertical",
            "two-link-arm", "two-link-pulley-arm"]
HELIX = "helix-mcmp"
# a few seconds (phase-plane reference, collocation N = 100 ~1 s with the spline path model)
helix_case = pytest.param(HELIX, marks=[
    pytest.mark.skipif(HELIX not in list_problems(), reason="helix-mcmp problem not available"),
])


def pulley_time(prob) -> float:
    """Closed-form rest-to-rest time of the pulley link: T = 2 √(Δθ I / (r f_y))."""
    I = float(prob.model.M(0.0))
    r = prob.model_spec.tendons[0].radius_m
    fy = prob.model.yield_forces[0]
    return 2.0 * math.sqrt(float(prob.path(1.0)[0] - prob.path(0.0)[0]) * I / (r * fy))


def check_collocation_tensions(check_decision_tensions, prob, sol) -> None:
    """The shared check (conftest) at exactly the N d collocation points."""
    assert sol.stats["decision_index"].size == sol.stats["intervals"] * sol.stats["degree"] + 1  # + the start
    check_decision_tensions(prob, sol)


# ---------------------------------------------------------------------------------------
def test_registered_method():
    assert METHODS["collocation"] == ("tens_ocp.mintime.collocation", "CollocationOptions")


@pytest.mark.parametrize("name", PROBLEMS + [helix_case])
def test_time_matches_phase_plane_at_N_100(name, reference_T, check_decision_tensions):
    """Acceptance asks for 0.5 % at N = 100. The measured errors (module table) are at most
    5.1e-5, consistent with the 0.52/N² switch error; 5e-4 is ten times the worst."""
    prob = load_problem(name)
    sol = solve(prob, method="collocation", grid=100)
    assert sol.status is Status.OK, sol.message
    assert abs(sol.T - reference_T(name)) / reference_T(name) < 5e-4
    assert sol.stats["return_status"] == "Solve_Succeeded" and sol.stats["iterations"] > 0
    check_collocation_tensions(check_decision_tensions, prob, sol)
    assert sol.max_violation <= 1e-6  # the project's allocation along the profile agrees
    # path_model="auto": only the helix's path dynamics (4 800 nodes) are interpolated
    assert sol.stats["path_model"].startswith("spline" if name == HELIX else "exact")


def test_switch_on_an_interval_boundary_gives_the_exact_time():
    """Pulley link, N even: the bang-bang switch at T/2 is a node, every interval has constant
    s̈ and the polynomials are exact, so T is the closed form to the solver tolerance (Ipopt
    tol 1e-9 with the objective scaled against the barrier's gap; measured 4.6e-10)."""
    prob = load_problem("pulley-link")
    for N in (10, 40):
        assert solve(prob, method="collocation", grid=N).T == pytest.approx(pulley_time(prob), rel=1e-8)


def test_observed_order_with_a_switch_inside_an_interval(record_property):
    """Pulley link, N odd (101, 201, 401: the acceptance's 100, 200, 400 made odd, because for
    even N the switch is a node and T is exact): the switch sits mid-interval and the error
    is second order (measured 2.00 for degrees 2, 3, 5 and for Legendre). Asserted: order
    within 0.1 of 2 (the fit of three exact power-law points; 0.1 allows for the 1e-9
    solver tolerance against errors ≥ 3e-6)."""
    prob = load_problem("pulley-link")
    Ns = np.array([101, 201, 401])
    errs = np.array([abs(solve(prob, method="collocation", grid=int(N)).T / pulley_time(prob) - 1) for N in Ns])
    order = -np.polyfit(np.log(Ns), np.log(errs), 1)[0]
    record_property("observed_order", float(order))
    print(f"pulley-link: errors {errs} for N = {Ns}; observed order {order:.3f}")
    assert abs(order - 2.0) < 0.1


def test_observed_order_on_a_two_link_arm(record_property, reference_T):
    """two-link-pulley-arm at N = 100, 200, 400: the switches move relative to the time grid,
    so the errors are not monotone (5.1e-5, 3.3e-6, 3.7e-6), but the fitted order is about 2
    (measured 1.9). Asserted: at least first order, and a smaller error at N = 400 than at
    N = 100."""
    prob = load_problem("two-link-pulley-arm")
    ref = reference_T("two-link-pulley-arm")
    Ns = np.array([100, 200, 400])
    errs = np.array([abs(solve(prob, method="collocation", grid=int(N)).T - ref) / ref for N in Ns])
    order = -np.polyfit(np.log(Ns), np.log(errs), 1)[0]
    record_property("observed_order", float(order))
    print(f"two-link-pulley-arm: errors {errs} for N = {Ns}; observed order {order:.2f}")
    assert order > 1.0
    assert errs[-1] < errs[0]


@pytest.mark.parametrize("kwargs", [{"scheme": "legendre"}, {"degree": 2}, {"degree": 5, "grid": 40}])
def test_other_schemes_and_degrees(kwargs, reference_T, check_decision_tensions):
    """Legendre–Gauss points and other degrees converge to the same time (measured ≤ 1.3e-4
    at N = 100 for degree 2, ≤ 6e-5 for degree 5 at N = 40: within 5e-4 as above)."""
    opts = {"grid": 100, **kwargs}
    prob = load_problem("two-link-arm")
    sol = solve(prob, method="collocation", **opts)
    assert sol.ok, sol.message
    assert abs(sol.T - reference_T("two-link-arm")) / reference_T("two-link-arm") < 5e-4
    check_collocation_tensions(check_decision_tensions, prob, sol)
    d = sol.stats["degree"]
    per = d + 1 if kwargs.get("scheme") == "legendre" else d
    assert sol.grid == 1 + opts["grid"] * per


@pytest.mark.parametrize("warm_start", ["phase-plane", "convex"])
def test_warm_starts_reach_the_same_optimum(warm_start):
    """Different initial guesses, same local optimum: T agrees with the slow-profile start to
    the solver tolerance (measured identical to 1e-14; asserted 1e-8)."""
    prob = load_problem("two-link-arm")
    slow = solve(prob, method="collocation", grid=60)
    warm = solve(prob, method="collocation", grid=60, warm_start=warm_start)
    assert warm.ok and warm.stats["warm_start"].startswith(warm_start)
    assert slow.stats["warm_start"].startswith("slow")
    assert warm.T == pytest.approx(slow.T, rel=1e-8)


def test_allocation_two_tensions_are_eta_two_star(reference_T, check_decision_tensions):
    prob = load_problem("tensegrity-link-vertical").with_limits(allocation="2")
    sol = solve(prob, method="collocation", grid=100)
    assert sol.ok
    # measured 1.3e-9 against the phase-plane time with η₂* (exact switch at T/2, N even)
    assert sol.T == pytest.approx(reference_T("tensegrity-link-vertical", "2"), rel=1e-8)
    check_collocation_tensions(check_decision_tensions, prob, sol)


def test_profile_is_consistent():
    """Nodes in time order from 0 to T, boundary speeds, s from 0 to 1, Radau end points are
    the next interval's start (so s is monotone here), the collocation equations hold for s."""
    prob = load_problem("two-link-pulley-arm")
    N, d = 30, 3
    sol = solve(prob, method="collocation", grid=N, degree=d)
    assert sol.t[0] == 0.0 and sol.t[-1] == sol.T and np.all(np.diff(sol.t) > 0)
    assert sol.s[0] == 0.0 and sol.s[-1] == pytest.approx(1.0, abs=1e-12)
    assert sol.sd[0] == 0.0 and sol.sd[-1] == pytest.approx(0.0, abs=1e-9)
    assert np.all(np.diff(sol.s) >= -1e-12)
    co = lagrange_coefficients(d, "radau")
    h = sol.T / N
    s_int = np.concatenate([sol.s[:1], sol.s[d::d][:-1]])  # interval starts
    S = np.column_stack([s_int, sol.s[1:].reshape(N, d)])  # (N, d + 1)
    SD = sol.sd[1:].reshape(N, d)
    # C x = h ṡ at the collocation points, to the constraint tolerance (scaled rows: 1e-9)
    np.testing.assert_allclose(S @ co.C.T, h * SD, rtol=0, atol=1e-8)
    assert np.all(np.isnan(sol.mvc))


def test_spline_path_model_gives_the_exact_functions_time(check_decision_tensions):
    """The spline path model on a small model (forced; "auto" keeps it exact): same T as
    the exact Function. The spline's block error is ≤ SPLINE_RTOL = 1e-10 and T depends
    on the coefficients to first order, so the two optima differ by ≲ 1e-10 relative
    (measured 4e-16 at N = 100); asserted 1e-8, the solver tolerance used elsewhere. The
    NLP's tensions are checked with the exact path dynamics."""
    prob = load_problem("two-link-arm")
    exact = solve(prob, method="collocation", grid=60)
    spline = solve(prob, method="collocation", grid=60, path_model="spline")
    assert exact.stats["path_model"] == "exact"
    assert spline.stats["path_model"].startswith("spline (degree 5")
    assert spline.ok and spline.T == pytest.approx(exact.T, rel=1e-8)
    check_collocation_tensions(check_decision_tensions, prob, spline)


@pytest.mark.skipif(HELIX not in list_problems(), reason="helix-mcmp problem not available")
def test_helix_spline_is_accurate_between_knots_and_at_the_relaxed_bounds():
    """Independent of the fit's own probe points: at 400 random s in [0, 1] and at
    s = −1e-8, 1 + 1e-8 (Ipopt relaxes bounds by ~1e-8; a B-spline is undefined beyond its
    knots, hence the knot margin) every block agrees with the exact Function to
    SPLINE_RTOL of its scale (measured 3.3e-13 at the probe points)."""
    from tens_ocp.gridmap import map_eval
    from tens_ocp.mintime import collocation as col
    from tens_ocp.mintime.common import path_dynamics

    prob = load_problem(HELIX)
    dyn = path_dynamics(prob)
    model = col._path_model(dyn, "auto")
    assert model.kind == "spline" and model.error <= col.SPLINE_RTOL
    s = np.concatenate([np.random.default_rng(5).uniform(0.0, 1.0, 400), [-1e-8, 0.0, 1.0, 1.0 + 1e-8]])
    exact = map_eval(col._path_function(dyn), s)[0][:, :, 0]
    approx = np.array(model.function.map(s.size)(s[None, :])).T
    scales = col._block_scales(map_eval(col._path_function(dyn), np.linspace(0, 1, 101))[0][:, :, 0], prob.model.n)
    assert np.max(np.abs(approx - exact) / scales) <= col.SPLINE_RTOL


def test_spline_path_model_falls_back_on_a_kinked_path(tmp_path, caplog):
    """A joint spline through three waypoints has a jump in q‴ at its middle knot, so v₂ has
    a kink that no smooth spline fits to 1e-10 (measured 1.7e-4 with 1024 intervals): the
    solve uses the exact Function, says so in the stats and logs a warning."""
    src = open(load_problem("two-link-arm").source).read()
    line = 'kind = "joint-line"\nstart_deg = [20.0, 40.0]\nend_deg = [70.0, 120.0]'
    assert line in src
    f = tmp_path / "kinked.toml"
    f.write_text(src.replace(line, 'kind = "joint-spline"\nwaypoints_deg = [[20.0, 40.0], [45.0, 90.0], [70.0, 120.0]]'))
    prob = load_problem(str(f))
    with caplog.at_level("WARNING", logger="tens_ocp.mintime.collocation"):
        sol = solve(prob, method="collocation", grid=30, path_model="spline")
    assert sol.ok, sol.message
    assert sol.stats["path_model"].startswith("exact (no spline within 1e-10")
    assert "no path-dynamics spline" in caplog.text


def test_lagrange_coefficients_differentiate_polynomials_exactly():
    for scheme in ("radau", "legendre"):
        co = lagrange_coefficients(4, scheme)
        p = np.polynomial.Polynomial([0.3, -1.0, 2.0, 0.5, -0.7])  # degree 4
        x = p(co.tau)
        np.testing.assert_allclose(co.C @ x, p.deriv()(co.tau[1:]), atol=1e-12)
        assert co.D @ x == pytest.approx(p(1.0), abs=1e-12)
        assert co.dstart @ x == pytest.approx(p.deriv()(0.0), abs=1e-12)


def test_gravity_that_cannot_be_held_is_the_phase_planes_verdict(tmp_path):
    """Tendons of 10 N cannot hold the vertical pulley link: no slow profile is admissible,
    and the phase plane, asked for a start instead, locates why (the link cannot start
    from rest against gravity, at s = 0). The module reports that verdict without solving
    the NLP (from an inadmissible profile Ipopt could only end at a point of local
    infeasibility, no proof: it ground 27 s on a hanging link) and says so. The module is
    called directly: :func:`tens_ocp.solve` decides this case before any method runs (the
    end-state check, asserted last)."""
    from tens_ocp.mintime import collocation

    src = open(load_problem("pulley-link-vertical").source).read()
    f = tmp_path / "weak.toml"
    f.write_text(src.replace("yield_force_n = 100.0", "yield_force_n = 10.0"))
    sol = collocation.solve(load_problem(str(f)), CollocationOptions(grid=30))
    assert sol.status is Status.INFEASIBLE and sol.infeasible_at == 0.0
    assert math.isnan(sol.T)
    assert "phase-plane check" in sol.message and "the NLP was not solved" in sol.message
    assert "iterations" not in sol.stats  # Ipopt did not run
    shared = solve(load_problem(str(f)), method="collocation", grid=30)
    assert shared.status is Status.INFEASIBLE and shared.infeasible_at == 0.0
    assert "cannot start from rest" in shared.message


def test_a_refused_solve_reports_the_requested_grid(problem_file):
    """tensegrity-link 30° → 230°: G ∝ sin θ vanishes at θ = 180°, s = 0.75, a point of
    the module's own check grid (so its pre-check, not the shared one, refuses it when the
    module is called directly). The Solution without a time reports the grid that was
    asked for, N intervals, checked against the option given (before: 0 from the module,
    and the problem's 1000 path points from tens_ocp.solve without a grid, where the
    method runs on its own default of DEFAULT_INTERVALS intervals)."""
    from tens_ocp.mintime import collocation
    from tens_ocp.mintime.collocation import DEFAULT_INTERVALS

    prob = load_problem(problem_file("tensegrity-link", ("end_deg = [150.0]", "end_deg = [230.0]")))
    direct = collocation.solve(prob, CollocationOptions(grid=30))
    assert direct.status is Status.INFEASIBLE and direct.infeasible_at == pytest.approx(0.75)
    assert direct.grid == 30 and direct.summary()["grid"] == 30
    assert solve(prob, method="collocation", grid=40).grid == 40
    assert solve(prob, method="collocation").grid == DEFAULT_INTERVALS
    assert solve(prob, method="convex").grid == prob.solver.grid + 1  # its check points on the path grid


def test_ipopt_failure_is_a_failed_solution():
    sol = solve(load_problem("two-link-arm"), method="collocation", grid=30, max_iter=2)
    assert sol.status is Status.FAILED and math.isnan(sol.T)
    assert "Maximum_Iterations_Exceeded" in sol.message


@pytest.mark.parametrize("kwargs,error,match", [
    ({"grid": 1}, ValueError, "grid .* must be an integer >= 2"),
    ({"degree": 0}, ValueError, "degree must be an integer in 1..9"),
    ({"degree": 2.5}, ValueError, "degree must be an integer"),
    ({"scheme": "chebyshev"}, ValueError, r"scheme must be one of \('radau', 'legendre'\)"),
    ({"warm_start": "toppra"}, ValueError, "warm_start must be one of"),
    ({"path_model": "linear"}, ValueError, r"path_model must be one of \('auto', 'exact', 'spline'\)"),
    ({"tol": 1.0}, ValueError, "tol must lie in"),
    ({"max_iter": 0}, ValueError, "max_iter must be >= 1"),
    ({"intervals": 10}, TypeError, "intervals"),
])
def test_bad_options(kwargs, error, match):
    with pytest.raises(error, match=match):
        CollocationOptions(**kwargs)


def test_cli(capsys):
    assert main(["solve", "two-link-arm", "--method", "collocation", "--grid", "20", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["method"] == "collocation" and data["status"] == "ok"
    assert data["grid"] == 1 + 20 * 3  # the start node and 3 Radau points per interval
    assert data["stats"]["intervals"] == 20 and data["stats"]["return_status"] == "Solve_Succeeded"


DATA = Path(__file__).parent / "data"


def test_lagrange_basis_between_the_nodes_reproduces_polynomials():
    """The basis that evaluates the polynomials between the nodes (_lagrange, which also
    gives the scheme's coefficients) against a cubic and its derivative in closed form:
    on d + 1 = 4 nodes it must reproduce them exactly, between the nodes too."""
    from tens_ocp.mintime.collocation import _lagrange

    co = lagrange_coefficients(3, "radau")
    x = np.linspace(0, 1, 7)
    L, dL = _lagrange(co.tau, x)
    p = lambda t: 2 * t**3 - t + 0.5  # noqa: E731
    np.testing.assert_allclose(L @ p(co.tau), p(x), atol=1e-12)
    np.testing.assert_allclose(dL @ p(co.tau), 6 * x**2 - 1, atol=1e-12)


def test_a_solution_that_jumps_over_a_stretch_without_tensions_is_refused():
    """A free bar carried under gravity whose cables cannot hold it for s in (0.25824,
    0.74176) (a static closed form): Ipopt 'converged' to a solution whose first interval
    covers nearly the whole path (T = 134 s at N = 100, 'ok' before), or whose s runs
    backwards between the points (N = 20). Both are refused: the module says failed and
    why. (Started from the convex solution, which does not exist, so that Ipopt runs
    from the inadmissible slow profile: by default the module now takes the phase
    plane's verdict when no admissible profile exists to start from.) tens_ocp.solve
    reports that verdict, infeasible where the tensions give out, 0.25824 to the
    bisection's 1e-12."""
    from tens_ocp.mintime.collocation import solve as collocation

    prob = load_problem(str(DATA / "free-bar-sag.toml"))
    raw = collocation(prob, CollocationOptions(grid=20, warm_start="convex"))
    assert raw.status is Status.FAILED
    assert "between its collocation points" in raw.message
    sol = solve(prob, method="collocation", grid=20)
    assert sol.status is Status.INFEASIBLE
    assert sol.infeasible_at == pytest.approx(0.25824, abs=1e-5)  # the static closed form, to its digits
    assert "phase-plane check" in sol.message


def test_a_solution_far_beyond_the_limits_between_its_points_is_refused():
    """A pulley link swung through 255° with a minimum tension (a stress case,
    ``data/pulley-spline-unresolved-swing.toml``). At 100 intervals Ipopt converged to
    T 10.4 % below the phase plane's minimum time (the reference, exact to ~1e-11, and
    the convex method agrees to 1.5e-5 at N = 1000), reported ok: between the collocation
    points its tensions left the limits by up to 1590 N, 110 tension ranges, where one
    interval covers 14 % of the path. More than BETWEEN_MAX_RANGES (5) ranges is refused
    now (the accurate stress solutions stay below 2.9): failed, with the interval named,
    and tens_ocp.solve adds that a maneuver exists."""
    from tens_ocp.mintime.collocation import BETWEEN_MAX_RANGES
    from tens_ocp.mintime.collocation import solve as collocation

    prob = load_problem(str(DATA / "pulley-spline-unresolved-swing.toml"))
    lo, hi = prob.tension_bounds()
    raw = collocation(prob, CollocationOptions(grid=100))
    assert raw.status is Status.FAILED and math.isnan(raw.T)
    assert raw.stats["between_violation"] > BETWEEN_MAX_RANGES * float(np.max(hi - lo))
    assert "between its collocation points the tensions leave their limits" in raw.message
    ref = solve(prob, method="phase-plane")
    sol = solve(prob, method="collocation", grid=100)
    assert ref.ok and sol.status is Status.FAILED
    assert f"the phase-plane method finds T = {ref.T:.6g} s" in sol.message


def test_a_local_optimum_without_a_saturated_tendon_is_refused():
    """A two-link pulley arm swung through 416° along a spline (a stress case,
    ``data/arm-spline-local-optimum.toml``). From the slow start Ipopt converged at 100
    intervals to T 36 % above the phase plane's minimum time (the reference; convex agrees
    to 1e-4), reported ok: a local optimum with no tendon at a limit over 85 % of the
    time, which a minimum-time profile cannot have (seed Theorem 2: a tendon is at a limit
    at every instant but the switches). Refused now, with the stretch named; the accurate
    solutions of the named problems have no such stretch longer than one collocation point
    at a switch (checked here on the same module at the same grid). From the phase-plane
    profile collocation finds the minimum (-1.7e-4)."""
    from tens_ocp.mintime.collocation import UNSATURATED_MAX_SPAN, _unsaturated_stretch
    from tens_ocp.mintime.collocation import solve as collocation

    prob = load_problem(str(DATA / "arm-spline-local-optimum.toml"))
    raw = collocation(prob, CollocationOptions(grid=100))
    assert raw.status is Status.FAILED and math.isnan(raw.T)
    assert "no tendon is at a limit between t = " in raw.message and "local optimum" in raw.message
    ref = solve(prob, method="phase-plane")
    sol = solve(prob, method="collocation", grid=100)
    assert ref.ok and sol.status is Status.FAILED
    assert f"the phase-plane method finds T = {ref.T:.6g} s" in sol.message
    warm = collocation(prob, CollocationOptions(grid=100, warm_start="phase-plane"))
    assert warm.ok and warm.T == pytest.approx(ref.T, rel=5e-3)
    for name in ("tensegrity-link", "two-link-arm", "two-link-pulley-arm"):
        good = collocation(load_problem(name), CollocationOptions(grid=100))
        assert good.ok
        lo, hi = good.tension_lower, good.tension_upper
        idx = good.stats["decision_index"]
        tens, t = good.stats["decision_tensions"], good.t[idx]
        assert _unsaturated_stretch(tens, t, lo, hi, good.T, 100) is None
        # with margin: no stretch even over 2 % of T (N = 400 allows max(5 %, 8/400) = 5 %
        # of T; T scaled down by 2.5 scales that to 2 %); measured at most 1 % (a switch)
        assert _unsaturated_stretch(tens, t, lo, hi, good.T * 0.02 / UNSATURATED_MAX_SPAN, 400) is None


def test_no_admissible_slow_profile_starts_from_the_phase_plane():
    """A bar whose raised lower tension limit (min_tension_n = 25, δ = 0.6) no slow motion
    meets: collocation started from the phase-plane solution and finds its time within
    the module's 0.5 % (it returned 'ok' with T = 65 s, 355 times the minimum, from the
    inadmissible slow profile); the phase plane's T is the reference."""
    prob = load_problem(str(DATA / "bar-min-tension.toml"))
    sol = solve(prob, method="collocation", grid=50)
    ref = solve(prob, method="phase-plane")
    assert sol.ok and ref.ok, (sol.message, ref.message)
    assert sol.stats["warm_start"].startswith("phase-plane")
    assert sol.T == pytest.approx(ref.T, rel=5e-3)


def test_start_node_tensions_are_within_the_limits():
    """A two-link arm with joint pulleys and a cable that starts and ends moving (ṡ = 2
    and 1): the start node is no Radau collocation point, and its tensions (from the
    first ṡ polynomial's derivative) were 1.1e-4 N beyond a limit while max_violation
    said 5e-8. The NLP now imposes the tendon equation and box there too. Checked
    against the limits read from the file by hand (δ = 1: [0, f_y], f_y 100 N and 60 N
    for the elbow's ccw tendon): within Ipopt's tolerance (1e-6 N, measured 5e-8), and
    the start is counted in max_violation; T stays within the module's 0.5 % of the
    phase plane (measured 2.7e-7)."""
    prob = load_problem(str(DATA / "arm-pulleys-start-speed.toml"))
    sol = solve(prob, method="collocation", grid=100)
    assert sol.ok, sol.message
    f_y = np.array([100.0, 100.0, 60.0, 100.0, 100.0])  # s-ccw, s-cw, e-ccw, e-cw, mid
    t0 = sol.tensions[0]
    assert np.all(t0 >= -1e-6) and np.all(t0 <= f_y + 1e-6), t0
    assert sol.max_violation >= max(float(np.max(-t0)), float(np.max(t0 - f_y)), 0.0)
    assert sol.T == pytest.approx(solve(prob, grid=200).T, rel=5e-3)
