"""Phase-plane minimum-time solver (seed §5, Theorem 2, Corollary 2).

References: closed-form bang-bang times of the pulley link (constant G, no gravity),
time-reversal symmetry of a reversible maneuver, the second allocation as a bound
(η free can never be slower than η = η₂*), and the tendon limits themselves.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tens_ocp.cli import main
from tens_ocp.mintime import solve
from tens_ocp.problem import load_problem
from tens_ocp.solution import Status


def pulley_constants(prob):
    I = float(prob.model.M(0.0))
    r = prob.model_spec.tendons[0].radius_m
    fy = prob.model.yield_forces[0]
    dtheta = float(prob.path(1.0)[0] - prob.path(0.0)[0])
    return I, r, fy, dtheta


@pytest.mark.parametrize("allocation", ["inf", "2"])
def test_pulley_link_matches_closed_form(allocation):
    """T = 2 √(Δθ I / (r f_y)) for a bang-bang rest-to-rest turn with torque ±r f_y."""
    prob = load_problem("pulley-link").with_limits(allocation=allocation)
    sol = solve(prob, grid=200)
    I, r, fy, dth = pulley_constants(prob)
    assert sol.status is Status.OK
    assert sol.T == pytest.approx(2 * math.sqrt(dth * I / (r * fy)), rel=1e-6)
    assert [p.kind for p in sol.switching_points] == ["accel-to-decel"]
    assert sol.switching_points[0].s == pytest.approx(0.5, abs=1e-9)


def test_pulley_link_with_start_speed_matches_closed_form(problem_file):
    """From ṡ₀ > 0: b = b₀ + 2A s meets b = 2A (1 − s); T = (2√b* − √b₀)/A."""
    prob = load_problem(problem_file("pulley-link", ("start_speed_per_s = 0.0", "start_speed_per_s = 0.8")))
    I, r, fy, dth = pulley_constants(prob)
    A = r * fy / (I * dth)  # largest |s̈|
    b0 = 0.8**2
    s_star = (2 * A - b0) / (4 * A)
    b_star = 2 * A * (1 - s_star)
    T = (2 * math.sqrt(b_star) - math.sqrt(b0)) / A
    sol = solve(prob, grid=100)
    assert sol.T == pytest.approx(T, rel=1e-6)
    assert sol.sd[0] == pytest.approx(0.8, rel=1e-9)



def test_spline_knots_end_the_integration_steps():
    """A pulley link along a monotone natural spline (-59° → 76.6° → 334.8°): rest to rest
    with a constant torque limit ±δ r f_y the time does not depend on the path's shape,
    T = 2 √(Δθ I / (δ r f_y)) (closed form). At the knot s = 0.5 q‴ jumps, so the path
    dynamics' slope does; a compiled step across it was accepted with its error estimate
    below the tolerance and T came out 1.1e-6 off (found by a stress round). Steps now
    end at the path's breakpoints: within 1e-10 at the default rtol 1e-10 (measured
    2.5e-12)."""
    from pathlib import Path

    prob = load_problem(str(Path(__file__).parent / "data" / "pulley-spline-knot.toml"))
    assert prob.path.breakpoints.tolist() == [0.5]
    I, r, fy, dth = pulley_constants(prob)
    delta = prob.limits.delta
    sol = solve(prob, grid=200)
    assert sol.status is Status.OK
    assert sol.T == pytest.approx(2 * math.sqrt(dth * I / (delta * r * fy)), rel=1e-10)

def test_delta_scales_pulley_time_as_one_over_sqrt_delta():
    """Torque limit δ r f_y: T(δ) = T(1)/√δ (closed form)."""
    prob = load_problem("pulley-link")
    T1 = solve(prob, grid=50).T
    Th = solve(prob.with_limits(delta=0.25), grid=50).T
    assert Th == pytest.approx(2.0 * T1, rel=1e-7)


def test_tensegrity_link_is_faster_than_pulley_link():
    """The seed's leverage claim (§4): system 2 sustains more torque, so it moves faster."""
    Tp = solve(load_problem("pulley-link"), grid=100).T
    Tt = solve(load_problem("tensegrity-link"), grid=100).T
    assert Tt < Tp
    assert Tt / Tp < 0.9  # measured 0.694; a clear advantage, not round-off


@pytest.mark.parametrize("name", ["tensegrity-link", "two-link-arm", "two-link-pulley-arm", "tensegrity-link-vertical"])
def test_free_eta_is_never_slower_and_limits_hold(name):
    prob = load_problem(name)
    s_inf = solve(prob.with_limits(allocation="inf"), grid=200)
    s_2 = solve(prob.with_limits(allocation="2"), grid=200)
    assert s_inf.ok, s_inf.message
    if s_2.ok:
        # the η₂* region is a subset of the η-free region (Corollary 2 vs Theorem 2)
        assert s_inf.T <= s_2.T * (1 + 1e-9)
    for sol in (s_inf, s_2):
        if not sol.ok:
            continue
        lo, hi = sol.tension_lower, sol.tension_upper
        assert np.all(sol.tensions >= lo - 1e-6) and np.all(sol.tensions <= hi + 1e-6)
        # G t = τ along the profile (allocation exactness)
        from tens_ocp.mintime.common import path_dynamics

        g = path_dynamics(prob).evaluate(sol.s)
        tau = g.tau(sol.sdd, sol.sd)
        Gt = np.einsum("knm,km->kn", g.G, sol.tensions)
        np.testing.assert_allclose(Gt, tau, atol=1e-8 * (1 + np.abs(tau).max()))
        assert sol.t[0] == 0 and sol.t[-1] == pytest.approx(sol.T) and np.all(np.diff(sol.t) > 0)


def test_reversible_maneuver_has_symmetric_profile():
    """No gravity, constant G, straight joint line: reversing time maps the optimum to itself."""
    sol = solve(load_problem("two-link-pulley-arm"), grid=401)
    assert sol.ok
    np.testing.assert_allclose(sol.sd, sol.sd[::-1], rtol=1e-6, atol=1e-8)
    kinds = [p.kind for p in sol.switching_points]
    assert kinds.count("tangent") == 2  # the profile touches the MVC on both lobes
    assert np.all(sol.sd**2 <= sol.mvc * (1 + 1e-8))


def test_time_is_grid_independent_and_converges_in_integrator_tolerance():
    """The curves are integrated on the continuous path, so the grid (output and MVC scan)
    does not change T; refining the DOP853 tolerance converges T (observed order ≈ 1 in rtol)."""
    prob = load_problem("two-link-pulley-arm")
    Ts = {N: solve(prob, grid=N).T for N in (25, 100, 400, 1000)}
    # the grid enters T only through the time quadrature's subdivisions (and the searches'
    # brackets, to 1e-13 in s): measured 2.4e-13 apart, the round-off of b next to the rest
    # ends; 2e-12 fails the quadrature across the curves' kinks, which the step ends as
    # nodes avoid (2.4e-11 apart)
    assert max(Ts.values()) - min(Ts.values()) < 2e-12 * Ts[400]
    ref = solve(prob, grid=100, rtol=1e-12, atol=1e-14).T
    errs = [abs(solve(prob, grid=100, rtol=r, atol=r * 1e-2).T - ref) for r in (1e-5, 1e-7)]
    assert errs[1] < errs[0]
    order = math.log10(errs[0] / max(errs[1], 1e-16)) / 2.0
    print(f"observed order of T in rtol: {order:.2f} (errors {errs})")
    assert order > 0.5


def test_gravity_that_cannot_be_held_is_infeasible(problem_file):
    f = problem_file("pulley-link-vertical", ("yield_force_n = 100.0", "yield_force_n = 20.0"))
    sol = solve(load_problem(str(f)), grid=100)
    assert sol.status is Status.INFEASIBLE
    assert sol.infeasible_at is not None and 0.0 <= sol.infeasible_at <= 1.0
    assert "s =" in sol.message
    assert main(["solve", str(f), "--grid", "50"]) == 1


def test_rank_loss_is_reported_with_its_path_point(problem_file):
    """tensegrity-link through θ = 0: G = 0 there (both tendons along the bar)."""
    f = problem_file("tensegrity-link", ("start_deg = [30.0]", "start_deg = [-30.0]"))
    sol = solve(load_problem(str(f)), grid=181)  # θ = -30 + 180 s: θ = 0 at s = 1/6, on the grid
    assert sol.status is Status.INFEASIBLE
    assert sol.infeasible_at == pytest.approx(1 / 6, abs=1e-9)
    assert "G loses rank" in sol.message


def test_solve_rejects_unknown_method_and_option():
    prob = load_problem("pulley-link")
    with pytest.raises(ValueError, match="unknown method 'bogus'; methods: phase-plane"):
        solve(prob, method="bogus")
    with pytest.raises(TypeError, match=r"unknown option\(s\) \['gird'\] for method 'phase-plane'; its options: grid"):
        solve(prob, gird=10)
    with pytest.raises(TypeError, match=r"with_limits"):  # the allocation belongs to the problem
        solve(prob, allocation="2")
    for bad in (1, 2, 1000.0, "x", True):  # the CLI's and the problem file's minimum, 3
        with pytest.raises(ValueError, match="grid must be an integer >= 3"):
            solve(prob, grid=bad)
    assert solve("pulley-link", grid=50).ok  # a name works wherever a problem does


def test_cli_solve_json(capsys):
    import json

    assert main(["solve", "tensegrity-link", "--grid", "50", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("problem", "method", "status", "T", "grid", "wall_s", "max_violation", "message"):
        assert key in data
    assert data["status"] == "ok" and data["grid"] == 50 and data["max_violation"] <= 1e-6


def test_certified_grid_mvc_equals_exact_polygon_tops():
    """n ≥ 3, allocation "inf": the solver certifies only the polygon tops on its grid (no
    whole polygons); they must equal the tops of the exact polygons of make_region."""
    from tens_ocp.mintime.common import make_region
    from tens_ocp.region import top_of

    prob = load_problem("helix-mcmp")
    grid = np.linspace(0, 1, 25)
    sol = solve(prob, grid=25)
    assert sol.ok, sol.message
    _, _, polys = make_region(prob, grid)
    # both certified by the min-max allocation to S ≤ 1 + 1e-9 (and LPs to HiGHS' 1e-9)
    np.testing.assert_allclose(sol.mvc, [top_of(hp).b_max for hp in polys], rtol=1e-7)


ARM_LINE = 'kind = "joint-line"\nstart_deg = [0.0, 0.0]\nend_deg = [90.0, 450.0]'


@pytest.mark.parametrize("waypoints, end", [
    # s ≈ 0.681: a V-shaped MVC minimum, then an MVC stretch that bounds the controllable
    # states (2 a_lo < MVC′) but is no trajectory (MVC′/2 ≈ 3.4 > a_hi ≈ −9); riding it
    # violated the tendon limits by 142 N
    ("[[0, 0], [60, 100], [30, 250], [90, 450]]", "natural"),
    # a kink of the MVC where its top changes vertex (s ≈ 0.1974): the switching point,
    # located by 1e-7 finite-difference slopes, fell 4.7e-9 right of it, where the
    # deceleration curve met the MVC again at once (200 switching curves, then a failure)
    ("[[0.0, 0.0], [-0.2, 51.7], [-9.7, 79.0], [106.8, 192.1], [177.2, 229.5]]", "natural"),
])
def test_splines_with_a_kinked_mvc_match_the_convex_time(problem_file, waypoints, end):
    """The pulley arm along splines whose MVC has kinks and stretches that are no trajectory.

    Checked against the convex transcription (an independent method: an NLP on the grid).
    Its relative errors against the phase plane at N = 500, 1000, 2000, 4000: +6.0e-6,
    +9.5e-7, +4.4e-7, +2.6e-8 (first case) and −3.9e-7, −1.7e-6, −1.3e-6, −4.2e-7
    (second): below 2e-6 from N = 1000 on, so 5e-6 at N = 2000. (Its rows at the grid
    points, before the midpoint rows, were 1.2e-4 and 5.9e-4 off at N = 1000.)
    """
    prob = load_problem(problem_file("two-link-pulley-arm", (ARM_LINE, f'kind = "joint-spline"\nwaypoints_deg = '
                                                                      f'{waypoints}\nend_condition = "{end}"')))
    sol = solve(prob, method="phase-plane", grid=1000)
    assert sol.status is Status.OK, sol.message
    assert sol.max_violation <= 1e-9  # round-off of the allocation at 100 N (measured 5.7e-14)
    T1, T2 = (solve(prob, method="convex", grid=N).T for N in (1000, 2000))
    assert sol.T == pytest.approx(T2, rel=5e-6)
    assert abs(sol.T - T2) < abs(sol.T - T1)  # and the convex times approach it


def test_curves_that_meet_the_mvc_at_once_do_not_creep():
    """A two-link arm along a spline whose MVC has a sharp corner (slope −37 → +1098, the
    top's vertex and a_lo jumping 8.9 → −1114 at s = 0.388076): the deceleration curve
    started at the switching point there met the MVC again within 1e-12, and the next
    search returned the same point; the curves crept left by ~1e-13 each until 'more
    than 200 switching curves' at grid 200 (found by a stress round). Now ok, with the T
    of grid 100, which never crept: within 1e-9 (measured 1.9e-11). Checked against the
    convex method too, which converges at order 1.5 here: −1.5e-3, −5.7e-4, −2.0e-4,
    −7.5e-5 at N = 500 … 4000 (ratios 2.6, 2.8, 2.7 per doubling). Its Richardson
    extrapolation for that order from N = 1000 and 2000, T₂ + (T₂ − T₁)/(2^1.5 − 1), is
    +2e-6 from the phase plane; 2e-5 leaves a factor 10 for the next-order terms, and the
    N = 2000 time alone is 100 times farther."""
    from pathlib import Path

    prob = load_problem(str(Path(__file__).parent / "data" / "arm-spline-mvc-corner.toml"))
    at_200, at_100 = solve(prob, grid=200), solve(prob, grid=100)
    assert at_200.ok and at_100.ok, (at_200.message, at_100.message)
    assert at_200.T == pytest.approx(at_100.T, rel=1e-9)
    T1, T2 = (solve(prob, method="convex", grid=N).T for N in (1000, 2000))
    assert at_200.T == pytest.approx(T2 + (T2 - T1) / (2**1.5 - 1), rel=2e-5)
    # at grid 2000 the corner's switching point was moved 3.2e-7 left of it, onto a
    # "kink" that a smooth a_lo had faked (the three-sample jump test), and the forward
    # curves crept there instead; same tolerance as above (measured 6.7e-11)
    at_2000 = solve(prob, grid=2000)
    assert at_2000.ok, at_2000.message
    assert at_2000.T == pytest.approx(at_100.T, rel=1e-9)


def test_a_step_across_a_row_that_changes_side_is_retried_short():
    """A two-link pulley arm along a clamped spline (found by a stress round): an
    accelerating curve leaves the MVC at s = 0.2930348 where a polygon row's α changes sign
    (a nearly flat row, a velocity limit there) between the first two points of the first
    try. The kink hints could not tell a row that was not on the followed side at the point
    before, and DOP853 accepted one step of 0.0023 with error norm 0.4: the curve came out
    1.2e-3 off and T 1.4e-6 below T at rtol 1e-12, which takes 59 steps there. Such a
    change is now a kink to step up to. Checked against the solve at rtol 1e-12 (atol
    1e-14): within 1e-9, the default tolerance 1e-10 over the profile's 42 arcs
    (measured 3.4e-12)."""
    from pathlib import Path

    prob = load_problem(str(Path(__file__).parent / "data" / "pulley-arm-spline-flat-row.toml"))
    default, tight = solve(prob, grid=200), solve(prob, grid=200, rtol=1e-12, atol=1e-14)
    assert default.ok and tight.ok, (default.message, tight.message)
    assert default.T == pytest.approx(tight.T, rel=1e-9)


def test_a_stretch_of_mvc_shorter_than_the_grid_spacing_is_not_ridden():
    """A two-link arm along a spline whose MVC cannot be followed leftwards over
    [0.1115, 0.1213], a stretch that begins at a corner of the MVC and lies between the
    grid-50 points 0.102 and 0.122 (found by a stress round). The backward pass scanned
    only the grid's points, missed it and rode the MVC over it: B was the MVC there, and
    T came out 2.4e-4 below the other grids', with no violation at any grid point. The
    searches now scan at least SEARCH_MIN_POINTS points whatever the grid. Checked on the
    upper boundary B of the backward pass against grid 1000's: the same switching points
    to the searches' 1e-9 (their Brent tolerance is 1e-13), the stretch's ends among them.
    (The full solve of this file fails, loudly: see the next test.)"""
    from pathlib import Path

    from tens_ocp.mintime import phase_plane as pp

    prob = load_problem(str(Path(__file__).parent / "data" / "arm-spline-short-uncontrollable.toml"))
    assert 1.0 / pp.SEARCH_MIN_POINTS < 0.1213 - 0.1115 < 1.0 / 49  # the stretch between grid-50 points

    def upper_boundary(N: int) -> np.ndarray:
        grid = np.linspace(0.0, 1.0, N)
        oracle = pp._grid_region(prob, grid)[0]
        B = pp._backward(oracle, 0.0, pp._search_points(grid), pp.PhasePlaneOptions(grid=N))
        return np.unique(np.round([p.s0 for p in B], 9))

    coarse, fine = upper_boundary(50), upper_boundary(1000)
    assert np.array_equal(coarse, fine), (coarse, fine)
    for end in (0.1115265, 0.1213460):
        assert np.any(np.abs(coarse - end) < 1e-6), coarse


def test_mvc_minima_at_a_strips_round_off_are_not_refined():
    """The MVC-minimum guard skips grid values above 1e10 times the profile's speed² (a
    strip's MVC, u ∥ v₂ to round-off: a free bar along a clamped spline had 24 minima at
    ~1e15–1e17 refined for 3.3 s, each refined value still ~1e14 times the profile's) and
    still refines, and reports, a dip among moderate values. Checked with a stub oracle
    that counts the MVC evaluations and answers a dip below the profile."""
    from tens_ocp.mintime.phase_plane import PhasePlaneOptions, _check_mvc_minima, _Crossed, _Piece

    class DipOracle:
        calls = 0

        def mvc(self, s):
            self.calls += 1
            return 10.0  # below the profile's 25: a crossing wherever it is asked

    grid = np.linspace(0.0, 1.0, 101)
    wiggles = 1.0 + 0.5 * np.random.default_rng(0).random(grid.size)  # ~50 local minima
    pieces = [_Piece(0.0, 1.0, "accel", lambda s: np.full(np.shape(s), 25.0))]
    oracle = DipOracle()
    _check_mvc_minima(oracle, pieces, grid, 1e16 * wiggles, PhasePlaneOptions())
    assert oracle.calls == 0
    # 4e7 times the profile (below the 1e10): refined, and the stub's dip is reported
    with pytest.raises(_Crossed, match="passes above the MVC"):
        _check_mvc_minima(oracle, pieces, grid, 1e9 * wiggles, PhasePlaneOptions())
    assert oracle.calls > 0


def test_a_dip_of_the_mvc_narrower_than_the_steps_fails_loudly():
    """The same arm: its MVC falls to ṡ² ~ 1e-9 at s = 0.1045871 (a tendon's tension at
    rest reaches its limit there) from ~1e-7 within 3e-8, and the deceleration curves
    stepped over the dip at ṡ² ≈ 1e-7: T = 2.9202 s at every grid, no violation at any
    grid point, while the convex method gave 2.2–2.4 s. The solver now refines the MVC's
    minima on the grid and reports the crossing instead (status failed, with the point).
    The dip is checked against an independent LP (scipy's HiGHS): the largest ṡ² with
    admissible tensions there, max b over (s̈, b, t) with G t = u s̈ + v₂ b + v₀ and t in
    the box, is below a tenth of the profile's 9.6e-8 at the point, and above 1e-6 at
    1e-6 on either side."""
    from pathlib import Path

    from scipy.optimize import linprog

    from tens_ocp.mintime.common import path_dynamics

    prob = load_problem(str(Path(__file__).parent / "data" / "arm-spline-short-uncontrollable.toml"))
    sols = [solve(prob, grid=N) for N in (50, 1000)]
    for sol in sols:
        assert sol.status is Status.FAILED, (sol.status, sol.message)
        assert "passes above the MVC" in sol.message
        assert "all but touches zero" in sol.message  # the hint: ~1e-9 against an MVC up to 354
    # the same dip at both grids, to the minimization's 1e-10 and the dip's width (3e-8);
    # that it is a dip of the MVC is checked by the LP below
    assert abs(sols[0].infeasible_at - sols[1].infeasible_at) < 1e-7
    sol = sols[1]
    lo, hi = prob.tension_bounds()
    dyn = path_dynamics(prob)

    def lp_mvc(s: float) -> float:
        u, v2, v0, G = dyn.at(s)
        n, m = G.shape
        A_eq = np.hstack([-u[:, None], -v2[:, None], G])  # G t − u a − v₂ b = v₀
        res = linprog(np.r_[0.0, -1.0, np.zeros(m)], A_eq=A_eq, b_eq=v0,
                      bounds=[(None, None), (0.0, None)] + list(zip(lo, hi)), method="highs")
        assert res.status == 0, res.message
        return float(res.x[1])

    at = float(sol.infeasible_at)
    # HiGHS's feasibility tolerance (1e-7 on rows of ~10 N) leaves ṡ² accurate to ~1e-9
    assert lp_mvc(at) < 9.6e-9  # measured 0.0: ten times below the profile at least
    assert min(lp_mvc(at - 1e-6), lp_mvc(at + 1e-6)) > 1e-6  # measured 1.4e-6, 3.3e-6: narrow


@pytest.mark.parametrize("name, toppra_grid", [("arm-no-tensions-stretch", 200),
                                               ("arm-no-tensions-between-grid-points", 200),
                                               ("arm-no-tensions-before-the-end", 1000),
                                               ("tube-no-tensions-before-the-end", 200)])
def test_the_first_point_without_admissible_tensions_is_refined_between_grid_points(name, toppra_grid):
    """Two-link arms along splines that no tensions hold, at any speed, from s ≈ 0.440989
    on (the first file), over a stretch from s ≈ 0.425868 that no grid-50 point falls in
    (the second) and over [0.909845, 0.914277], right of which the end lies (the third;
    all found by stress rounds). The reported point was the first grid point past it
    (0.44898, 0.44221, 0.44144 at grids 50, 200, 1000); it is now bisected on the exact
    polygons, the same at every grid to 1e-10, and toppra's too on a grid with a point in
    the stretch (toppra sees only its grid). On the second file at grid 50 the curves had
    run into the stretch and ground for 146 s until DOP853's step fell below the spacing of
    floats, reporting 0.428028; an empty polygon met anywhere now ends the solve with the
    stretch's start. On the third, at grids 50 and 200, the backward pass from the end
    met the stretch and reported its end, 0.914277. The fourth, a tube-mcmp structure
    (stress round 14), has no tensions from s ≈ 0.019539 and none at its end either: the
    end check, which runs before every method, had reported s = 1; it now reports the
    first stretch's start, found on the rank check's samples. Checked against an independent LP
    (scipy's HiGHS): some (s̈, ṡ² ≥ 0) and tensions in the box with
    G t = u s̈ + v₂ ṡ² + v₀ exist 1e-8 before the point and none 1e-8 after it."""
    from pathlib import Path

    from scipy.optimize import linprog

    prob = load_problem(str(Path(__file__).parent / "data" / f"{name}.toml"))
    sols = [solve(prob, grid=N) for N in (50, 200, 1000)] + [solve(prob, method="toppra", grid=toppra_grid)]
    assert all(s.status is Status.INFEASIBLE for s in sols)
    at = [s.infeasible_at for s in sols]
    assert max(at) - min(at) < 1e-10, at
    from tens_ocp.mintime.common import path_dynamics

    lo, hi = prob.tension_bounds()
    dyn = path_dynamics(prob)

    def admissible(s: float) -> bool:
        u, v2, v0, G = dyn.at(s)
        n, m = G.shape
        # variables (a, b, t): G t − u a − v₂ b = v₀, b ≥ 0, lo ≤ t ≤ hi
        A_eq = np.hstack([-u[:, None], -v2[:, None], G])
        bounds = [(None, None), (0.0, None)] + list(zip(lo, hi))
        res = linprog(np.zeros(m + 2), A_eq=A_eq, b_eq=v0, bounds=bounds, method="highs")
        return res.status == 0

    assert admissible(at[1] - 1e-8) and not admissible(at[1] + 1e-8)


@pytest.mark.parametrize("grid", [5, 50, 1000])
def test_a_structure_that_cannot_leave_rest_is_infeasible(grid):
    """A two-link arm without gravity on a clamped spline (``arm-clamped-cannot-start.toml``,
    a stress case): from rest its tendons admit no positive path acceleration on
    (0, 0.18), checked here on the exact polygons (the region's own LP bounds), so the
    structure cannot start. The acceleration curve stayed at ṡ² = 0 and the solve
    reported T = 1.8e149 s, ok; now no maneuver of finite time, infeasible at the start,
    and tens_ocp.solve gives every method that verdict. Grid 5 too: the profile itself is
    sampled, not the output grid (at grids 3 to 6 a check of the grid points missed it)."""
    from tens_ocp.mintime.ocp_common import bare_region, tension_box

    prob = load_problem(str(Path(__file__).parent / "data" / "arm-clamped-cannot-start.toml"))
    region = bare_region(prob, tension_box(prob))
    for s in (1e-3, 0.05, 0.1, 0.17):
        assert region.accel_bounds(s, 0.0)[1] <= 1e-9  # no forward acceleration from rest
    sol = solve(prob, method="phase-plane", grid=grid)
    assert sol.status is Status.INFEASIBLE and math.isnan(sol.T)
    assert sol.infeasible_at == 0.0
    assert "stays at rest from s = 0" in sol.message
    conv = solve(prob, method="convex", grid=200)
    assert conv.status is Status.INFEASIBLE and conv.infeasible_at == 0.0


def test_forward_curves_do_not_creep_over_a_sliver_of_mvc():
    """A three-link arm on six cables (``data/arm3-cables-mvc-sliver.toml``, a stress case,
    certified queries: n = 3). The backward pass's switching point lies a few 1e-9 left of
    a corner of the MVC, where the certified tops differ by ~1e-8 relative, so B rides the
    MVC over a sliver where it is no trajectory; each acceleration curve from it met B
    again within 1e-12, and the solve ended "more than 200 switching curves" (as
    infeasible) after 136 s at grid 1000. Now B is followed over the sliver after two
    such curves. Checked against the convex method at N = 4000 (independent; its own
    error there measured 2.9e-6, order ~1.4 from N = 1000's 2.0e-5): 1e-5. ``max_arcs =
    30`` keeps the failing case quick (the solve needs 9 curves; without the fix it ends
    failed, as "more than 30 switching curves")."""
    prob = load_problem(str(Path(__file__).parent / "data" / "arm3-cables-mvc-sliver.toml"))
    sol = solve(prob, grid=500, max_arcs=30)
    assert sol.ok, sol.message
    assert sol.T == pytest.approx(solve(prob, method="convex", grid=4000).T, rel=1e-5)


def test_switching_points_at_a_spline_knot_where_the_mvc_kinks():
    """A three-link arm on a cubic spline (``data/arm3-spline-knot-kink.toml``, a stress
    case, allocation "2"): the MVC's slope jumps at the interior knots (at 0.8 from −73
    to +45), and the switching points ~4e-8 right of the knot (the finite-difference
    slope straddling it) had made the deceleration curves creep towards it until "more
    than 200 switching curves". The switching points are now on the knots, the same T at
    grids 50 and 1000 (to 1e-12: measured 1.5e-13), and T against the convex method's
    Richardson extrapolation from N = 2000 and 4000 (independent; measured 1.6e-6 apart,
    the extrapolations from 1000/2000 and 2000/4000 differing by 1.3e-6): 5e-6.
    ``max_arcs = 30`` keeps the failing case quick (the solve needs 8 curves)."""
    prob = load_problem(str(Path(__file__).parent / "data" / "arm3-spline-knot-kink.toml"))
    coarse, fine = (solve(prob, grid=N, max_arcs=30) for N in (50, 1000))
    assert coarse.ok and fine.ok, (coarse.message, fine.message)
    assert coarse.T == pytest.approx(fine.T, rel=1e-12)
    at = {w.s for w in fine.switching_points if w.kind == "discontinuity"}
    assert set(prob.path.breakpoints[2:].tolist()) <= at, fine.switching_points  # 0.6 and 0.8 exactly
    t2, t4 = (solve(prob, method="convex", grid=N).T for N in (2000, 4000))
    assert fine.T == pytest.approx(2 * t4 - t2, rel=5e-6)


def test_too_many_switching_curves_is_a_failure_not_infeasible():
    """The cap on switching curves is a limit of the search, no proof: failed, with the
    point where it stopped (the pulley arm's backward pass needs 3 curves, with 2 it stops
    at the second switching point)."""
    sol = solve(load_problem("two-link-pulley-arm"), grid=100, max_arcs=2)
    assert sol.status is Status.FAILED
    assert "more than 2 switching curves" in sol.message and "no proof of infeasibility" in sol.message
    assert 0.0 <= sol.infeasible_at <= 1.0


def test_a_curve_leaving_through_a_least_speed_is_infeasible():
    """A free bar with a minimum tension in gravity (``data/free-bar-least-speed.toml``).
    The maximum-deceleration curve from the end leaves the admissible region at s = 0.5258
    through its least admissible speed, not the MVC; taken for an MVC meeting, the solve
    had reported T = 0.6037 s "ok" with ṡ² jumping from 31.7 to 0.06 there. Checked against
    LPs solved here with scipy (the least ṡ² with tensions in the box at that s, and the
    least just left of it, which the curve falls below) and against the convex method, which
    proves infeasibility on its grid (its constraints are linear)."""
    from scipy.optimize import linprog

    from tens_ocp.mintime.common import region_of

    prob = load_problem(str(Path(__file__).parent / "data" / "free-bar-least-speed.toml"))
    sol = solve(prob, grid=200)
    assert sol.status is Status.INFEASIBLE
    assert "least admissible speed" in sol.message
    s_stop = sol.infeasible_at
    assert s_stop == pytest.approx(0.525793, abs=1e-5)
    region = region_of(prob)
    lo_t, hi_t = prob.tension_bounds()

    def least_speed2(s):
        u, v2, v0, G = region.dynamics.at(s)
        bounds = [(None, None), (0.0, None)] + list(zip(lo_t, hi_t))
        res = linprog(np.r_[0.0, 1.0, np.zeros(G.shape[1])], A_eq=np.hstack([-u[:, None], -v2[:, None], G]),
                      b_eq=v0, bounds=bounds, method="highs")
        assert res.status == 0
        return res.x[1]

    b_msg = float(sol.message.split("at ṡ² = ")[1].split(",")[0])
    assert b_msg == pytest.approx(least_speed2(s_stop), rel=1e-4)  # the message's 6 digits
    assert least_speed2(s_stop - 0.005) > b_msg  # the least speed rises leftwards, the curve falls
    assert solve(prob, method="convex", grid=1000).status is Status.INFEASIBLE


def test_a_discontinuous_profile_is_a_failure():
    """The safety net: pieces that do not meet are no motion (failed, at the jump)."""
    from tens_ocp.mintime.phase_plane import _check_continuous, _Failed, _Piece

    a = _Piece(0.0, 0.5, "accel", lambda s: np.asarray(s) * 2.0)
    b = _Piece(0.5, 1.0, "decel", lambda s: 1.0 - np.asarray(s))  # 0.5 at s = 0.5, where a ends at 1
    with pytest.raises(_Failed, match="jumps from ṡ² = 1 to 0.5 at s = 0.5"):
        _check_continuous([a, b])
    _check_continuous([a, _Piece(0.5, 1.0, "decel", lambda s: 1.0 - 2.0 * (np.asarray(s) - 0.5))])


def test_kink_retries_are_capped_per_curve():
    """A three-link arm on pulleys and cables (``data/arm3-mixed-kink-chatter.toml``): a
    deceleration curve found a kink ~1e-11 ahead at every step and crept for hours. After
    _KINK_ARC_RETRIES kink retries in one curve the error estimate alone steers it: the
    solve takes ~9 s. T against the convex method at N = 4000 (independent; its T rises
    4.7e-5 then 2.0e-5 relative over N = 1000, 2000, 4000, so it is ~2e-5 low there: measured
    3.1e-5 apart) to 1e-4; grids 200 and 1000 agree to 1.8e-10."""
    from tens_ocp.mintime.phase_plane import _KINK_ARC_RETRIES

    prob = load_problem(str(Path(__file__).parent / "data" / "arm3-mixed-kink-chatter.toml"))
    sol = solve(prob, grid=200)
    assert sol.ok, sol.message
    assert sol.stats["kink_retries"] < 10 * _KINK_ARC_RETRIES
    assert sol.T == pytest.approx(solve(prob, method="convex", grid=4000).T, rel=1e-4)


def test_a_stretch_where_the_tendons_hold_the_arm_only_at_rest_is_the_verdict():
    """A three-link arm on six cables along a clamped straight spline, no gravity
    (``data/arm3-clamped-held-at-rest.toml``, stress case y016): the MVC falls to zero at
    s ≈ 0.962114 and stays zero to the end, so the arm can be held there but not moved.
    The backward curve stalled at 0.999998, next to the zero-inertia end, and that point
    was the verdict ("even maximum deceleration brings the speed to zero"); the verdict
    is now the stretch's start, judged on the uniform search points, so the same at every
    grid (bit for bit at 100 and 10001; on the grid's own points it had gone back to the
    stall at 10001, where points next to the end have an unbounded MVC). Checked against
    HiGHS LPs of the polygon's top,
    max ṡ² over {G t = u s̈ + v₂ ṡ², 0 ≤ t ≤ f_y} with presolve off (independent of the
    region code): positive 1e-6 left of the point, zero (to 1e-12, LP round-off) 1e-6
    right of it."""
    from scipy.optimize import linprog

    from tens_ocp.mintime.common import path_dynamics

    prob = load_problem(str(Path(__file__).parent / "data" / "arm3-clamped-held-at-rest.toml"))
    points = []
    for grid in (100, 10001):
        sol = solve(prob, grid=grid)
        assert sol.status is Status.INFEASIBLE
        assert sol.message.startswith(f"the structure cannot move along the path from s = {sol.infeasible_at:.6g} on")
        points.append(sol.infeasible_at)
    assert points[0] == points[1]
    dyn = path_dynamics(prob)
    lo, hi = prob.tension_bounds()

    def top(s: float) -> float:
        u, v2, v0, G = dyn.at(s)
        m = G.shape[1]
        res = linprog(np.r_[0.0, -1.0, np.zeros(m)], A_eq=np.hstack([-u[:, None], -v2[:, None], G]), b_eq=v0,
                      bounds=[(None, None), (0.0, None), *zip(lo, hi)], method="highs", options={"presolve": False})
        assert res.status == 0
        return -res.fun

    assert top(points[1] - 1e-6) > 1e-6
    assert top(points[1] + 1e-6) == pytest.approx(0.0, abs=1e-12)
