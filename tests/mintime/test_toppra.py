"""toppra as the external reference: it must converge to the phase-plane time.

toppra discretizes the path (piecewise-constant s̈ on N intervals), so its T differs
from the continuous phase-plane optimum by a discretization error that must shrink as
N grows; at N = 1000 it is below 0.1 % on every named problem (measured: ≤ 1.3e-4 with
collocation, ≤ 1e-3 with interpolation).
"""

from __future__ import annotations

import pytest

from tens_ocp.mintime import solve
from tens_ocp.problem import load_problem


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
