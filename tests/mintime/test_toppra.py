"""toppra as the external reference: it must converge to the phase-plane time.

toppra discretizes the path (piecewise-constant s̈ on N intervals), so its T differs
from the continuous phase-plane optimum by a discretization error that must shrink as
N grows; at N = 1000 it is below 0.1 % on every named problem (measured: ≤ 1.3e-4 with
collocation, ≤ 1e-3 with interpolation).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tens_ocp.mintime import solve
from tens_ocp.problem import load_problem
from tens_ocp.region import HalfPlanes


@pytest.mark.parametrize("name,allocation", [("tensegrity-link", "inf"), ("tensegrity-link-vertical", "2"),
                                             ("two-link-pulley-arm", "inf"), ("two-link-arm", "inf")])
@pytest.mark.parametrize("discretization", ["collocation", "interpolation"])
def test_toppra_converges_to_phase_plane(name, allocation, discretization):
    prob = load_problem(name).with_limits(allocation=allocation)
    ref = solve(prob, grid=200).T
    errs = [abs(solve(prob, method="toppra", grid=N, discretization=discretization).T - ref) / ref
            for N in (100, 400, 1600)]
    assert errs[2] < errs[1] < errs[0]
    # at N = 1600 the interpolation error (~0.7/N) is 4e-4; collocation is smaller still
    assert errs[2] < 1e-3


def test_toppra_reports_infeasible_problem(tmp_path):
    src = open(load_problem("pulley-link-vertical").source).read().replace("yield_force_n = 100.0", "yield_force_n = 20.0")
    f = tmp_path / "weak.toml"
    f.write_text(src)
    sol = solve(load_problem(str(f)), method="toppra", grid=100)
    assert sol.status.value == "infeasible" and "s =" in sol.message


def test_toppra_rejects_bad_discretization():
    with pytest.raises(ValueError, match="discretization must be one of"):
        solve(load_problem("pulley-link"), method="toppra", discretization="spline")


@pytest.mark.parametrize("mass", [1e-2, 1e4, 1e6])
def test_toppra_time_scales_as_the_square_root_of_the_mass(problem_file, mass):
    """Dimensional analysis: the same geometry and tendon forces with every mass scaled by
    m move as t ∝ √m (τ = M q̈ with M ∝ m), so T/√m is the same number. toppra works with
    absolute tolerances; handed the problem in units where a typical ṡ² is ~10³ it gives
    that number to round-off (measured ≤ 1.1e-15; in SI units it was 0.12–0.18 % off at
    1e4–1e6 kg). 1e-12 leaves room for the order of operations on other machines."""
    ref = solve(load_problem("tensegrity-link"), method="toppra", grid=1000)
    prob = load_problem(problem_file("tensegrity-link", ("mass_kg = 1.0", f"mass_kg = {mass!r}")))
    sol = solve(prob, method="toppra", grid=1000)
    assert sol.ok and sol.T / np.sqrt(mass) == pytest.approx(ref.T, rel=1e-12)


@pytest.mark.parametrize("edit, at", [
    (("start_speed_per_s = 0.0", "start_speed_per_s = 50.0"), 0.0),  # too fast to stop by the end
    (("end_speed_per_s = 0.0", "end_speed_per_s = 50.0"), 1.0),      # the end speed is out of reach
])
def test_toppra_places_an_unreachable_boundary_speed_where_the_phase_plane_does(problem_file, edit, at):
    """Against the phase plane's verdict: a start speed above the controllable set is an
    obstruction at s = 0, a start below it (the end speed cannot be reached) one at s = 1.
    toppra's own point (its controllable sets, a discretization, so its verdict is a
    failure that tens_ocp.solve hands to the phase plane) is in its stats."""
    from tens_ocp.mintime import toppra_method

    prob = load_problem(problem_file("tensegrity-link", edit))
    tp, pp = solve(prob, method="toppra", grid=200), solve(prob, method="phase-plane", grid=200)
    assert tp.status.value == pp.status.value == "infeasible"
    assert tp.infeasible_at == pp.infeasible_at == at
    own = toppra_method.solve(prob, toppra_method.ToppraOptions(grid=200))
    assert own.status.value == "failed" and own.stats["toppra_infeasible_at"] == at




def test_toppra_places_a_stall_where_the_phase_plane_does():
    """A start too slow to get over the gravity hump stalls on the way: toppra (its forward
    reachable sets) names the last point it reaches, within one grid spacing of the phase
    plane's stall point (an adaptive integration, to ~1e-10); it named s = 1."""
    prob = load_problem(str(Path(__file__).parent / "data" / "bar-stall.toml"))
    from tens_ocp.mintime import toppra_method

    N = 400
    tp, pp = solve(prob, method="toppra", grid=N), solve(prob, method="phase-plane", grid=N)
    assert tp.status.value == pp.status.value == "infeasible"
    assert 0.1 < pp.infeasible_at < 0.2
    own = toppra_method.solve(prob, toppra_method.ToppraOptions(grid=N))
    assert own.status.value == "failed" and "it cannot keep moving there" in own.message
    assert abs(own.stats["toppra_infeasible_at"] - pp.infeasible_at) <= 1.0 / (N - 1)


def test_an_empty_controllable_set_is_no_proof_of_infeasibility():
    """``pulley-spline-toppra-false-obstruction.toml`` (a stress case): toppra's
    controllable sets are empty from s = 0.5866 at N = 1000, where the phase plane (exact
    to ~1e-10) and the convex method (an independent NLP, 1.3e-5 from it at N = 1000)
    find a maneuver. toppra had reported the problem infeasible there; its discretization
    is no proof, so it is a failure, with toppra's point, and tens_ocp.solve adds that a
    maneuver exists."""
    from tens_ocp.mintime import toppra_method

    prob = load_problem(str(Path(__file__).parent / "data" / "pulley-spline-toppra-false-obstruction.toml"))
    pp = solve(prob, method="phase-plane")
    cv = solve(prob, method="convex", grid=1000)
    assert pp.ok and cv.ok
    assert cv.T == pytest.approx(pp.T, rel=1e-4)  # measured 1.3e-5
    own = toppra_method.solve(prob, toppra_method.ToppraOptions(grid=1000))
    assert own.status.value == "failed" and own.infeasible_at is None
    assert own.stats["toppra_infeasible_at"] == pytest.approx(0.5866, abs=1e-3)
    tp = solve(prob, method="toppra", grid=1000)
    assert tp.status.value == "failed" and f"the phase-plane method finds T = {pp.T:.6g} s" in tp.message


def test_redundant_rows_are_left_out_exactly_and_toppra_then_solves():
    """``arm5-redundant-rows-toppra.toml`` (stress round 13): five coordinates, polygons of
    37–229 rows, most of them redundant. toppra's seidel LPs had found its controllable
    set empty at s ≈ 0.2525 (N = 500, 999, 1000, 2000) where the phase plane, convex,
    collocation and an independent TOPP find a maneuver. The rows handed over are now the
    essential ones: checked to be the same polygon (the same top and a-range at five
    speeds², against the region's own exact polygon), and toppra then solves it; its T
    against the convex method's on the same grid (both first order: toppra measured
    2.0e-3 below the phase plane at N = 500, convex 3e-5 above; 5e-3)."""
    from tens_ocp.mintime import toppra_method
    from tens_ocp.mintime.common import make_region
    from tens_ocp.region import top_of

    prob = load_problem(str(Path(__file__).parent / "data" / "arm5-redundant-rows-toppra.toml"))
    _, _, polys = make_region(prob, np.linspace(0.0, 1.0, 500))  # as toppra's grid builds them
    many = [hp for hp in polys if len(hp.alpha) > toppra_method.PRUNE_ROWS]
    assert len(many) > 100
    for hp in many[::10]:
        al, be, ga = toppra_method._essential_rows(hp)
        assert len(al) < len(hp.alpha)
        top = top_of(hp)
        kept = HalfPlanes(al, be, ga)
        assert top_of(kept).b_max == pytest.approx(top.b_max, rel=1e-12)
        for b in np.linspace(0.0, top.b_max, 5):
            assert kept.accel_bounds(b) == pytest.approx(hp.accel_bounds(b), rel=1e-12, abs=1e-12)
    tp = solve(prob, method="toppra", grid=500)
    assert tp.ok, tp.message
    cv = solve(prob, method="convex", grid=500)
    assert tp.T == pytest.approx(cv.T, rel=5e-3)


def test_redundant_rows_are_left_out_above_a_least_speed():
    """A triangle, (0, 8), (±2, 10) in (s̈, ṡ²), whose least speed² (8, from two tilted
    rows) lies above half its top (10): a point inside is found further up, and the rows
    |a| ≤ 5, a ≤ 100, a ≤ 200, b ≤ 50 and b ≥ 0, which touch it nowhere, are left out;
    the rest is the same polygon (its a-range at the speeds² 8 … 10 and its top computed
    from all the rows, exactly)."""
    from tens_ocp.mintime import toppra_method
    from tens_ocp.region import top_of

    r = 1.0 / np.sqrt(2.0)
    rows = [(0.0, 1.0, 10.0), (-r, -r, -8.0 * r), (r, -r, -8.0 * r), (1.0, 0.0, 5.0), (-1.0, 0.0, 5.0),
            (1.0, 0.0, 100.0), (1.0, 0.0, 200.0), (0.0, 1.0, 50.0), (0.0, -1.0, 0.0)]
    hp = HalfPlanes(*(np.array(c) for c in zip(*rows)))
    al, be, ga = toppra_method._essential_rows(hp)
    assert sorted(zip(al, be, ga)) == sorted(rows[:3])
    kept = HalfPlanes(al, be, ga)
    assert top_of(kept).b_max == top_of(hp).b_max == 10.0
    for b in np.linspace(8.0, 10.0, 9):
        assert kept.accel_bounds(b) == hp.accel_bounds(b)
