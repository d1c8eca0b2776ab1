"""Convex path-domain transcription (Verscheure et al. 2009) solved by Ipopt and by Clarabel.

References: the phase-plane solver (T exact to ~1e-11, seed §5 Theorem 2), the closed-form
bang-bang time of the pulley link with a moving start, the SOCP of the same grid solved by
an independent interior-point solver (Clarabel), and the tendon limits themselves checked
on the NLP's own tension variables.

Measured grid convergence ((T_N − T_pp)/T_pp, phase-plane reference; N grid points):

=========================  ========  ========  ========  ========  =====
problem                    N = 100   N = 200   N = 400   N = 1000  order
=========================  ========  ========  ========  ========  =====
pulley-link                +1.3e-5   +3.2e-6   +7.9e-7   +1.3e-7   2.0
pulley-link-vertical       −2.0e-4   −7.2e-5   −2.6e-5   −6.6e-6   1.5
tensegrity-link            −1.2e-3   −4.3e-4   −1.6e-4   −4.0e-5   1.5
tensegrity-link-vertical   −1.7e-3   −6.2e-4   −2.2e-4   −5.7e-5   1.5
two-link-arm               −1.5e-3   −5.5e-4   −2.0e-4   −5.1e-5   1.5
two-link-pulley-arm        +6.4e-5   +2.0e-5   +3.3e-6   +3.7e-8   2.1
helix-mcmp                 +9.7e-5   +3.2e-5   +1.1e-5   +2.9e-6   1.5
=========================  ========  ========  ========  ========  =====

(order: fitted over N = 100…400.) The tendon rows sit at the interval midpoints, where
the piecewise-constant-acceleration profile's state is exact (b the mean of the ends): a
midpoint rule, second order where the profile is smooth. Next to a rest end b ~ Δs on
the last intervals, so an O(Δs²) error of b there is relative O(Δs) over a time ~ √Δs:
order 1.5 on the problems that start or stop at rest at an acceleration limit that
varies along the path. The rows at the grid points (forward differences, the scheme
before) were first order: 5.7e-4 on two-link-arm at N = 1000, and 6.6 % on a stress
path (test below).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tens_ocp.cli import main
from tens_ocp.mintime import METHODS, solve
from tens_ocp.mintime.convex import ConvexOptions
from tens_ocp.problem import list_problems, load_problem
from tens_ocp.solution import Status

PROBLEMS = ["pulley-link", "pulley-link-vertical", "tensegrity-link", "tensegrity-link-vertical",
            "two-link-arm", "two-link-pulley-arm"]
HELIX = "helix-mcmp"
# a few seconds (phase-plane reference, convex N = 1000 ~1 s): fast enough to run by default
helix_case = pytest.param(HELIX, marks=[
    pytest.mark.skipif(HELIX not in list_problems(), reason="helix-mcmp problem not available"),
])


def rel_err(T: float, ref: float) -> float:
    return (T - ref) / ref


# ---------------------------------------------------------------------------------------
def test_registered_method():
    assert METHODS["convex"] == ("tens_ocp.mintime.convex", "ConvexOptions")


@pytest.mark.parametrize("name", PROBLEMS + [helix_case])
def test_time_matches_phase_plane_at_N_1000(name, reference_T, check_decision_tensions):
    """Acceptance: within 0.1 % at N = 1000. The measured errors (module table) follow
    C N^-p with p ≥ 1.5 and are at most 5.7e-5 (tensegrity-link-vertical), so 1e-3 holds
    with margin 17 on the worst problem."""
    prob = load_problem(name)
    sol = solve(prob, method="convex", grid=1000)
    assert sol.status is Status.OK, sol.message
    assert abs(rel_err(sol.T, reference_T(name))) < 1e-3
    # samples at the N + 1 check points (the ends and the interval midpoints), where the
    # tendon rows live; the profile at the N grid points is in the stats
    assert sol.grid == 1001 and sol.stats["node_s"].size == 1000
    assert sol.stats["return_status"] == "Solve_Succeeded"
    check_decision_tensions(prob, sol)
    # the allocation along the profile (finish_solution) also finds admissible tensions
    assert sol.max_violation <= 1e-6


@pytest.mark.parametrize("name", ["tensegrity-link", "two-link-arm", "two-link-pulley-arm", "pulley-link-vertical"])
def test_observed_order_of_grid_convergence(name, record_property, reference_T):
    """Fit log|T_N − T_pp| against log N over N = 100, 200, 400 (see the module table).

    The midpoint rows are second order on a smooth profile and 1.5 next to a rest end at a
    varying limit (module docstring): measured 1.48 to 2.13, so the fitted order must be
    at least 1.3 (the forward-difference rows measured 0.88 to 2.2 and fail this on
    two-link-arm), and the error must shrink at every refinement."""
    prob = load_problem(name)
    Ns = np.array([100, 200, 400])
    errs = np.array([abs(rel_err(solve(prob, method="convex", grid=int(N)).T, reference_T(name))) for N in Ns])
    order = -np.polyfit(np.log(Ns), np.log(errs), 1)[0]
    record_property("observed_order", float(order))
    print(f"{name}: |T_N - T_ref|/T_ref = {errs} for N = {Ns}; observed order {order:.2f}")
    assert np.all(np.diff(errs) < 0)
    assert order > 1.3


def test_fast_swing_matches_phase_plane():
    """A vertical pulley link swung through 457° along a spline with a minimum tension
    (``data/pulley-vertical-spline-swing.toml``): ṡ² spans five orders of magnitude and
    b″/b′ is large. Checked against the phase plane, itself confirmed there by an
    independent LSODA integration of b′ = 2 a_lo(s, b) with a_lo from an LP (to 1e-5).

    With the tendon rows at the grid points convex was 6.6 % fast at N = 1000 (3.3 % at
    2000: first order with a large constant). The midpoint rows measured +3.8e-5 at
    N = 1000 and +1.2e-5 at N = 2000, so 1e-3 (the issue's bound) holds with margin 26 and
    fails the old rows by a factor 66; the error must also shrink by at least 2 from
    N = 500 to 1000 (measured 1.2e-4 → 3.8e-5, order 1.7)."""
    prob = load_problem(str(Path(__file__).parent / "data" / "pulley-vertical-spline-swing.toml"))
    ref = solve(prob, method="phase-plane")
    assert ref.ok, ref.message
    coarse, fine = (solve(prob, method="convex", grid=N) for N in (500, 1000))
    assert coarse.ok and fine.ok, (coarse.message, fine.message)
    assert abs(rel_err(fine.T, ref.T)) < 1e-3
    assert abs(rel_err(fine.T, ref.T)) < 0.5 * abs(rel_err(coarse.T, ref.T))
    assert fine.max_violation <= 1e-6


def test_moving_start_matches_closed_form(tmp_path):
    """Pulley link from ṡ₀ = 0.8: b = b₀ + 2A s meets b = 2A(1 − s); T = (2√b* − √b₀)/A.

    Constant dynamics: the only discretization error is the switch inside an interval
    (measured 7.8e-8 at N = 1000, second order); 1e-6 leaves 10x margin."""
    src = open(load_problem("pulley-link").source).read().replace("start_speed_per_s = 0.0", "start_speed_per_s = 0.8")
    f = tmp_path / "moving.toml"
    f.write_text(src)
    prob = load_problem(str(f))
    I = float(prob.model.M(0.0))
    r = prob.model_spec.tendons[0].radius_m
    fy = prob.model.yield_forces[0]
    A = r * fy / (I * float(prob.path(1.0)[0] - prob.path(0.0)[0]))
    b0 = 0.8**2
    b_star = 2 * A * (1 - (2 * A - b0) / (4 * A))
    T = (2 * math.sqrt(b_star) - math.sqrt(b0)) / A
    sol = solve(prob, method="convex", grid=1000)
    assert sol.T == pytest.approx(T, rel=1e-6)
    assert sol.sd[0] == pytest.approx(0.8, rel=1e-12) and sol.sd[-1] == 0.0


@pytest.mark.parametrize("name,allocation", [("tensegrity-link", "inf"), ("tensegrity-link", "2"),
                                             ("two-link-arm", "inf"), ("two-link-pulley-arm", "2"),
                                             ("tensegrity-link-vertical", "inf")])
def test_clarabel_socp_agrees_with_ipopt(name, allocation, check_decision_tensions):
    """Same grid, same linear constraints: the SOCP's optimum is the NLP's (module docstring).

    Ipopt is run at tol 1e-9 with the objective scaled against the barrier's duality gap
    (its T agrees with tol 1e-12 runs to 3e-11); Clarabel stops at relative gap and
    feasibility 1e-8 and its T(b) exceeds Ipopt's by at most 1e-7 (measured over every
    problem and allocation, worst the helix with 21 000 tension bounds). 1e-6 is that
    solver tolerance with 10x margin."""
    prob = load_problem(name).with_limits(allocation=allocation)
    a = solve(prob, method="convex", grid=400)
    b = solve(prob, method="convex", grid=400, solver="clarabel")
    assert a.ok and b.ok, (a.message, b.message)
    assert b.stats["solver"] == "clarabel" and b.stats["return_status"] == "optimal"
    assert b.T == pytest.approx(a.T, rel=1e-6)
    # the profiles agree too, to the same tolerance relative to the peak speed
    np.testing.assert_allclose(b.sd, a.sd, rtol=0, atol=1e-5 * a.sd.max())
    check_decision_tensions(prob, a)
    check_decision_tensions(prob, b)


def test_free_eta_is_never_slower():
    """η₂* fixes the tensions inside the η-free box (Corollary 2 vs Theorem 2): on the same
    grid the η-free optimum can only be faster (up to the solver tolerance)."""
    prob = load_problem("tensegrity-link")
    t_inf = solve(prob, method="convex", grid=300).T
    t_2 = solve(prob.with_limits(allocation="2"), method="convex", grid=300).T
    assert t_inf <= t_2 * (1 + 1e-9)
    assert t_2 / t_inf > 1.1  # measured 1.172: the free null space matters here


def test_profile_is_the_transcription():
    """Checked against the kinematics of a piecewise-constant acceleration: at the grid
    points b_{k+1} − b_k = 2 a_k Δs with t from the exact interval times; the samples are
    the interval midpoints (b the mean of the interval's ends, t reached at constant a_k)
    and the ends, at the boundary speeds; t increases."""
    prob = load_problem("two-link-arm")
    N = 301
    sol = solve(prob, method="convex", grid=N)
    st = sol.stats
    s, b, ds = st["node_s"], st["node_sd"] ** 2, np.diff(st["node_s"])
    a = sol.stats["decision_sdd"][1:-1]  # the interval accelerations, at the midpoints
    np.testing.assert_allclose(np.diff(b), 2 * a * ds, rtol=0, atol=1e-9 * b.max())
    np.testing.assert_allclose(sol.sdd[1:-1], a, rtol=1e-12)
    dt = 2 * ds / (st["node_sd"][:-1] + st["node_sd"][1:])
    np.testing.assert_allclose(st["node_t"], np.concatenate([[0.0], np.cumsum(dt)]), rtol=1e-12)
    np.testing.assert_allclose(sol.s, np.concatenate([[0.0], s[:-1] + ds / 2, [1.0]]), rtol=0, atol=1e-15)
    np.testing.assert_allclose(sol.sd[1:-1] ** 2, 0.5 * (b[:-1] + b[1:]), rtol=1e-12)
    # from s_k to the midpoint at constant a_k: the root of v t + a t²/2 = Δs/2 (solved
    # here as the quadratic, not as the module's mean-speed form; its cancellation in
    # √(v² + aΔs) − v costs up to v²/|aΔs| ≤ 500 times the round-off here: measured
    # 1.5e-13, so 1e-10)
    v = st["node_sd"][:-1]
    with np.errstate(invalid="ignore", divide="ignore"):
        t_quad = np.where(np.abs(a) > 1e-9, (np.sqrt(v**2 + a * ds) - v) / a, 0.5 * ds / v)
    np.testing.assert_allclose(sol.t[1:-1] - st["node_t"][:-1], t_quad, rtol=1e-10)
    assert sol.t[-1] == sol.T == st["node_t"][-1] and sol.sd[0] == 0.0 and sol.sd[-1] == 0.0
    assert np.all(np.diff(sol.t) > 0)
    assert np.all(np.isnan(sol.mvc)) and sol.mvc.shape == sol.s.shape


MOVING_ENDS = ("[solver]", "[boundary]\nstart_speed_per_s = 0.3\nend_speed_per_s = 0.2\n\n[solver]")


@pytest.mark.parametrize("name,allocation,edit", [
    ("pulley-link", "inf", None), ("tensegrity-link-vertical", "2", None),
    # moving ends where v2 ≠ 0 next to them: the fixed end speeds enter the midpoint rows
    # of the first and last interval (once counted twice in the start: residual 1.3e-3)
    ("two-link-pulley-arm", "inf", MOVING_ENDS), ("two-link-pulley-arm", "2", MOVING_ENDS),
    pytest.param(HELIX, "2", None, marks=helix_case.marks)])
def test_feasible_start_is_strictly_feasible(name, allocation, edit, problem_file):
    """The start Ipopt gets: every equality row met (to round-off of the scaled rows),
    tensions strictly inside the box (|w| ≤ θ < 1), b > 0 inside the path."""
    from tens_ocp.mintime.convex import build_data, check_points
    from tens_ocp.mintime.common import path_dynamics
    from tens_ocp.mintime.ocp_common import tension_box

    prob = load_problem(str(problem_file(name, edit)) if edit else name).with_limits(allocation=allocation)
    N = 300
    s = np.linspace(0.0, 1.0, N)
    data = build_data(prob, s, path_dynamics(prob).evaluate(check_points(s)), tension_box(prob))
    x = data.start
    assert x is not None and x.shape == (data.nx,) and data.nb == N - 2 and data.K == N + 1
    np.testing.assert_allclose(data.A @ x, data.rhs, rtol=0, atol=1e-10)
    t = data.unpack(x)[2]
    w = (t - data.box.centre) / data.box.radius
    assert w.shape == (data.K, prob.model.m)
    assert np.max(np.abs(w)) < 1.0 - 1e-3
    assert np.all(x[: N - 2] > 0)


def test_no_feasible_start_when_rest_is_near_a_limit():
    """two-link-arm at rest: the minimum-norm tensions leave the box (max |w| = 1.31 > 0.99): no start
    is built and Ipopt begins from the generic guess (the solve is checked elsewhere)."""
    from tens_ocp.mintime.convex import build_data, check_points
    from tens_ocp.mintime.common import path_dynamics
    from tens_ocp.mintime.ocp_common import tension_box

    prob = load_problem("two-link-arm")
    s = np.linspace(0.0, 1.0, 100)
    data = build_data(prob, s, path_dynamics(prob).evaluate(check_points(s)), tension_box(prob))
    assert data.start is None


def test_deterministic():
    prob = load_problem("two-link-pulley-arm")
    a = solve(prob, method="convex", grid=200)
    b = solve(prob, method="convex", grid=200)
    assert a.T == b.T and np.array_equal(a.sd, b.sd)


@pytest.mark.parametrize("solver,grid,named", [("ipopt", 1000, "HiGHS"), ("ipopt", 100, "Ipopt"),
                                               ("clarabel", 100, "Clarabel")])
def test_gravity_that_cannot_be_held_is_infeasible(tmp_path, solver, grid, named):
    """Tendons of 10 N cannot hold the vertical pulley link (r f_y < m g a/2): no profile.

    All constraints are linear, so an infeasibility verdict is a certificate; three
    solvers give it independently: Ipopt's restoration phase on a single grid; at N = 1000
    the coarse grid's Ipopt run, then the N-point grid's LP (HiGHS, asked before Ipopt
    there); Clarabel on the SOCP. The module is called directly (its own verdict):
    :func:`tens_ocp.solve` and the CLI decide this case before any method runs, from the
    end state."""
    from tens_ocp.mintime import convex

    src = open(load_problem("pulley-link-vertical").source).read()
    f = tmp_path / "weak.toml"
    f.write_text(src.replace("yield_force_n = 100.0", "yield_force_n = 10.0"))
    sol = convex.solve(load_problem(str(f)), ConvexOptions(grid=grid, solver=solver))
    assert sol.status is Status.INFEASIBLE
    assert math.isnan(sol.T)
    assert "no admissible profile" in sol.message and named in sol.message
    assert (sol.stats.get("lp_status") == 2) == (named == "HiGHS")  # scipy's linprog: 2 = infeasible
    if named == "HiGHS":  # the coarse grid's Ipopt verdict came first, and no N-point Ipopt run
        assert [(lv["grid"], lv["return_status"]) for lv in sol.stats["levels"]] == [
            (251, "Infeasible_Problem_Detected")]
    assert main(["solve", str(f), "--method", "convex", "--grid", "50"]) == 1


def test_ipopt_failure_is_a_failed_solution():
    sol = solve(load_problem("tensegrity-link"), method="convex", grid=200, max_iter=3)
    assert sol.status is Status.FAILED and math.isnan(sol.T)
    assert "Maximum_Iterations_Exceeded" in sol.message
    assert sol.stats["iterations"] == 3


def test_coarse_grids():
    """Each grid has ~4 times fewer intervals than the next, the coarsest >= 200 points."""
    from tens_ocp.mintime.convex import COARSE_MIN_POINTS, coarse_grids

    assert coarse_grids(100) == [100] and coarse_grids(796) == [796]
    assert coarse_grids(1000) == [251, 1000]
    assert coarse_grids(4000) == [251, 1001, 4000]
    for N in (797, 1000, 3001, 12345):
        grids = coarse_grids(N)
        assert grids[-1] == N and min(grids) >= COARSE_MIN_POINTS
        assert all(abs((b - 1) / (a - 1) - 4) < 0.02 for a, b in zip(grids, grids[1:]))


def _kkt_data(name: str, N: int):
    from tens_ocp.mintime import convex
    from tens_ocp.mintime.common import path_dynamics
    from tens_ocp.mintime.ocp_common import tension_box

    prob = load_problem(name)
    grid = np.linspace(0.0, 1.0, N)
    return convex.build_data(prob, grid, path_dynamics(prob).evaluate(convex.check_points(grid)), tension_box(prob))


@pytest.mark.parametrize("name", ["tensegrity-link", "two-link-arm"])
def test_coarse_transfer_predicts_the_fine_solution(name):
    """The warm start of a 1000-point grid from a 251-point solution, against the 1000-point
    NLP's own optimum and KKT multipliers (an independent Ipopt solve from the slow profile).

    Away from the switches (where the bang-bang tensions jump and an interpolation cannot
    follow) the transferred point is the fine one to O(Δs²) (median 5e-13) and the
    multipliers are close, once rescaled by Δs_fine/Δs_coarse and the rows' scales: the
    median error of the row multipliers, relative to their median size, was measured at
    1.1e-4 (tensegrity-link) and 3.6e-3 (two-link-arm, more switches), and that of the
    tension bounds' at 9.1e-5 and 2.5e-3; carried over without the Δs factor (1/4 here)
    the row multipliers are 0.75 off. Transferred onto its own grid, a solution is returned
    unchanged (the rescalings cancel: to round-off)."""
    from tens_ocp.mintime import convex

    coarse, fine = _kkt_data(name, 251), _kkt_data(name, 1000)
    opts = ConvexOptions()
    rc, rf = convex._solve_ipopt(coarse, opts), convex._solve_ipopt(fine, opts)
    assert rc.bad is None and rf.bad is None
    x0, lam_x0, lam_g0 = convex._transfer(coarse, rc, fine)
    scale = np.median(np.abs(rf.lam_g))

    def median_err(lam_g):
        return float(np.median(np.abs(lam_g - rf.lam_g))) / scale

    assert median_err(lam_g0) < 1e-2
    assert median_err(lam_g0 / 4) > 0.1  # the check would see a missing Δs factor
    w = slice(fine.nb + 2, None)
    assert np.median(np.abs(lam_x0[w] - rf.lam_x[w])) < 1e-2 * np.median(np.abs(rf.lam_x[w]))
    assert np.median(np.abs(x0 - rf.x)) < 1e-6  # b̂ ~ 1 and |w| <= 1
    same = convex._transfer(coarse, rc, coarse)
    for got, want in zip(same, (rc.x, rc.lam_x, rc.lam_g)):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14 * np.abs(want).max())


@pytest.mark.parametrize("name", ["tensegrity-link", "two-link-pulley-arm"])
def test_coarse_start_gives_the_cold_optimum(name):
    """The coarse start (default) and the slow-profile start solve the same convex NLP: T
    agrees to the solver tolerance (Ipopt tol 1e-9 with the objective scaling puts T within
    ~1e-10 of the optimum: measured 7e-11 apart on the named problems at N = 1000), and
    the samples alike; the record lists the grids solved."""
    prob = load_problem(name)
    warm = solve(prob, method="convex", grid=1000)
    cold = solve(prob, method="convex", grid=1000, coarse_start=False)
    assert warm.ok and cold.ok
    assert warm.T == pytest.approx(cold.T, rel=5e-10)
    np.testing.assert_allclose(warm.sd, cold.sd, rtol=1e-6, atol=1e-9 * cold.sd.max())
    levels = warm.stats["levels"]
    assert [lv["grid"] for lv in levels] == [251, 1000]
    assert [lv["start"] for lv in levels] == ["slow profile", "coarser grid"]
    assert all(lv["return_status"] == "Solve_Succeeded" for lv in levels)
    assert warm.stats["iterations"] == levels[-1]["iterations"]
    assert warm.stats["iterations_total"] == sum(lv["iterations"] for lv in levels)
    assert warm.stats["ipopt_wall_s"] == levels[-1]["ipopt_wall_s"]
    assert warm.stats["ipopt_wall_total_s"] == pytest.approx(sum(lv["ipopt_wall_s"] for lv in levels))
    assert "levels" not in cold.stats


def test_coarse_start_falls_back_to_the_cold_solve(tmp_path):
    """A coarse grid that does not succeed leaves the verdict to the N-point grid solved from
    the slow profile: the iteration limit hit on the 251-point grid, and an infeasible
    maneuver (10 N tendons cannot hold the vertical pulley link)."""
    sol = solve(load_problem("tensegrity-link"), method="convex", grid=1000, max_iter=3)
    assert sol.status is Status.FAILED and "Maximum_Iterations_Exceeded" in sol.message
    assert [(lv["grid"], lv["start"]) for lv in sol.stats["levels"]] == [(251, "slow profile"), (1000, "slow profile")]
    assert sol.stats["iterations"] == 3
    from tens_ocp.mintime import convex

    src = open(load_problem("pulley-link-vertical").source).read()
    f = tmp_path / "weak.toml"
    f.write_text(src.replace("yield_force_n = 100.0", "yield_force_n = 10.0"))
    sol = convex.solve(load_problem(str(f)), ConvexOptions(grid=1000, lp_first=False))  # Ipopt's verdict
    assert sol.status is Status.INFEASIBLE and "no admissible profile" in sol.message
    assert [lv["start"] for lv in sol.stats["levels"]] == ["slow profile", "slow profile"]


def test_rank_loss_is_infeasible_at_its_path_point(tmp_path):
    """tensegrity-link through θ = 0: G = 0 there (both tendons along the bar)."""
    src = open(load_problem("tensegrity-link").source).read().replace("start_deg = [30.0]", "start_deg = [-30.0]")
    f = tmp_path / "through-zero.toml"
    f.write_text(src)
    sol = solve(load_problem(str(f)), method="convex", grid=181)  # θ = 0 at s = 1/6, on the grid
    assert sol.status is Status.INFEASIBLE
    assert sol.infeasible_at == pytest.approx(1 / 6, abs=1e-9)
    assert "G loses rank" in sol.message


@pytest.mark.parametrize("kwargs,error,match", [
    ({"grid": 2}, ValueError, "grid must be an integer >= 3"),
    ({"grid": 10.5}, ValueError, "grid must be an integer"),
    ({"solver": "scs"}, ValueError, r"solver must be one of \('ipopt', 'clarabel'\)"),
    ({"tol": 0.0}, ValueError, "tol must lie in"),
    ({"max_iter": 0}, ValueError, "max_iter must be >= 1"),
    ({"gird": 10}, TypeError, "gird"),
])
def test_bad_options(kwargs, error, match):
    with pytest.raises(error, match=match):
        ConvexOptions(**kwargs)


def test_solver_default_tolerances():
    assert ConvexOptions().tol == 1e-9
    assert ConvexOptions(solver="clarabel").tol == 1e-8
    assert ConvexOptions(solver="clarabel", tol=1e-7).tol == 1e-7


def test_cli_solver_flag(capsys):
    assert main(["solve", "tensegrity-link", "--method", "convex", "--solver", "clarabel", "--grid", "200",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["method"] == "convex" and data["status"] == "ok" and data["grid"] == 201  # N + 1 check points
    assert data["stats"]["solver"] == "clarabel"
    assert data["T"] == pytest.approx(solve(load_problem("tensegrity-link"), method="convex", grid=200).T, rel=1e-6)
    assert main(["solve", "tensegrity-link", "--solver", "clarabel"]) == 1
    assert "--solver applies to --method convex only" in capsys.readouterr().err
