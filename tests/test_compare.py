"""compare, resimulate and the CLI main job.

Re-simulation is checked against the path's own end state (the 1-DOF acceptance level
1e-3 rad, rad/s at the default grid) and against an independent expectation: a profile
perturbed on purpose must show a large end error.
"""

from __future__ import annotations

import json
import math

import numpy as np

import pytest

from tens_ocp.cli import main
from tens_ocp.compare import compare
from tens_ocp.mintime import solve
from tens_ocp.problem import load_problem
from tens_ocp.resimulate import resimulate


@pytest.mark.parametrize("name", ["pulley-link", "tensegrity-link", "pulley-link-vertical", "tensegrity-link-vertical"])
def test_one_dof_resimulation_ends_at_the_path_end(name):
    sol = solve(load_problem(name), grid=1000)
    r = resimulate(sol)
    assert r.success
    assert r.end_position_error < 1e-3 and r.end_velocity_error < 1e-3
    assert r.max_path_distance < 1e-9  # one coordinate: the path is the whole line


def test_resimulation_detects_wrong_tensions():
    sol = solve(load_problem("tensegrity-link"), grid=400)
    sol.tensions = sol.tensions * 1.05  # 5 % too strong: must miss the end state
    r = resimulate(sol)
    assert r.end_position_error > 1e-2


def test_resimulation_error_shrinks_with_the_grid():
    prob = load_problem("two-link-arm")
    errs = [resimulate(solve(prob, grid=N)).end_position_error for N in (250, 1000)]
    assert errs[1] < errs[0] / 3  # measured ~7x per 4x grid (tension history interpolation)


def test_compare_json_has_results_for_every_method(capsys, tmp_path):
    assert main(["compare", "tensegrity-link", "--grid", "200", "--methods", "phase-plane", "toppra",
                 "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["method"] for r in data["results"]] == ["phase-plane", "toppra"]
    assert data["problem"] == "tensegrity-link" and data["grid_option"] == 200
    for r in data["results"]:
        for key in ("problem", "method", "status", "T", "grid", "wall_s", "max_violation", "message", "diff_pct"):
            assert key in r
    assert data["results"][0]["diff_pct"] == 0.0
    assert abs(data["results"][1]["diff_pct"]) < 1.0  # toppra at N = 200: ~0.4 %
    assert (tmp_path / "tensegrity-link" / "compare.json").is_file()
    assert (tmp_path / "tensegrity-link" / "compare.png").is_file()


def test_compare_rejects_unknown_method():
    with pytest.raises(ValueError, match="unknown method"):
        compare(load_problem("pulley-link"), ["nope"])


def test_compare_needs_a_problem_or_all(capsys):
    assert main(["compare"]) == 2
    assert "compare needs one problem" in capsys.readouterr().err


def test_an_unstable_open_loop_is_also_resimulated_in_re_anchored_stretches():
    """A six-link arm (``mintime/data/arm6-unstable-open-loop.toml``, stress round 13)
    whose open loop is unstable: driven by the convex solution's tensions it ends 127 rad
    off at N = 200 (every method alike, 92 rad with the phase plane's at N = 1000).
    Re-anchored at the plan's state every 1/20 of the grid the deviation stays small, and
    it shrinks with shorter stretches (10, 20, 40 of them: measured 4.3e-3, 5.5e-4,
    4.0e-4 rad), as an amplified local error must; on the stable tensegrity link the
    re-anchored check is not needed and not made."""
    import importlib
    from pathlib import Path

    rs = importlib.import_module("tens_ocp.resimulate")
    prob = load_problem(str(Path(__file__).parent / "mintime" / "data" / "arm6-unstable-open-loop.toml"))
    sol = solve(prob, method="convex", grid=200)
    assert sol.ok
    r = resimulate(sol)
    assert r.success and r.max_trajectory_deviation > 1.0  # rad: diverged
    assert 0.0 < r.segment_deviation < 1e-2
    path, n = prob.path, prob.model.n

    def planned(k):
        return np.concatenate([path(float(sol.s[k])), path(float(sol.s[k]), 1) * sol.sd[k]])

    devs = []
    for segments in (10, 40):
        old, rs.SEGMENTS = rs.SEGMENTS, segments
        try:
            devs.append(rs._segment_deviation(prob.model.dynamics_parts, sol.t, sol.tensions, planned, n, 1e-10, 1e-12))
        finally:
            rs.SEGMENTS = old
    assert devs[0] > r.segment_deviation > devs[1]
    assert math.isnan(resimulate(solve(load_problem("tensegrity-link"), grid=200)).segment_deviation)


@pytest.mark.parametrize("grid", [99, 100])
def test_resimulation_follows_the_tensions_through_the_switch(grid):
    """pulley-link in the horizontal plane: bang-bang with one switch at T/2 (closed
    form: the symmetric rest-to-rest maneuver), the tensions constant on each side. At
    grid 100 the switch falls between two samples, at grid 99 on one (s = 49/98 = 0.5);
    the samples' linear interpolation across it had missed the end by 1.8e-5 and 2.1e-2
    rad. Through the jump of s̈ the phase plane reports (``accel_jumps``) the tensions are
    exact, so the end state is reached to the integrator's tolerance (rtol 1e-10 on
    θ ~ 2 rad, 1e-12 atol: 1e-9 leaves a margin)."""
    sol = solve(load_problem("pulley-link"), grid=grid)
    jumps = sol.accel_jumps
    assert jumps.t.size == 1 and jumps.t[0] == pytest.approx(sol.T / 2, rel=1e-12)
    assert jumps.s[0] == pytest.approx(0.5, abs=1e-12) and jumps.before[0] > 0.0 > jumps.after[0]
    r = resimulate(sol)
    assert r.end_position_error < 1e-9 and r.end_velocity_error < 1e-9
