"""``tens-ocp track``, in-process: JSON fields, plots, the δ sweep and bad input."""

from __future__ import annotations

import json

import pytest

from tens_ocp.cli import main


def test_track_json_and_plots(capsys, tmp_path):
    code = main(["track", "tensegrity-link", "--delta", "0.8", "--grid", "300", "--controller", "robust",
                 "--uncertainty", "0.1", "--disturbance", "0.05", "--json", "--plot", "--out", str(tmp_path)])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["status"] == "ok"
    assert data["controller"] == "robust" and data["delta"] == 0.8
    for key in ("rms_error", "max_error", "final_error", "saturated_s", "max_tension_n", "min_tension_n",
                "effort_n2_s", "chattering_n_per_s"):
        assert key in data["metrics"]
    assert data["gain_condition"]["holds"] is True
    assert sorted(p.rsplit("/", 1)[-1] for p in data["files"]) == [
        "track-robust-error.png", "track-robust-tensions.png"]
    assert all((tmp_path / "tensegrity-link" / f).stat().st_size > 0
               for f in ("track-robust-error.png", "track-robust-tensions.png"))


def test_track_delta_sweep_reports_time_and_saturation(capsys, tmp_path):
    code = main(["track", "tensegrity-link", "--grid", "300", "--delta-sweep", "0.7", "1.0", "--json",
                 "--plot", "--out", str(tmp_path)])
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    rows = {r["delta"]: r for r in data["rows"]}
    # the full-range plan is faster, and leaves no reserve: the perturbed loop saturates
    assert rows[1.0]["T_s"] < rows[0.7]["T_s"]
    assert rows[0.7]["saturated_s"] == 0.0 and rows[1.0]["saturated_s"] > 0.0
    assert data["uncertainty"].startswith("estimated model: mass +0.1")
    assert (tmp_path / "tensegrity-link" / "track-delta-sweep.png").stat().st_size > 0


@pytest.mark.parametrize("argv, message", [
    (["--controller", "robust", "--robust-input", "sign"], "sign law"),
    (["--disturbance", "abc"], "--disturbance"),
])
def test_track_bad_input_exits_nonzero(capsys, argv, message):
    code = main(["track", "tensegrity-link", "--grid", "100", *argv])
    assert code == 2  # a bad option value, as argparse's own
    assert message in capsys.readouterr().err
    # (out-of-range option values, e.g. --delta 1.5, are argparse errors: tests/test_cli.py)


def test_track_infeasible_reference_exits_nonzero(capsys):
    assert main(["track", "two-link-arm", "--delta", "0.5"]) == 1
    # the limits the plan was made with are named (a tracking round's finding: a plan
    # refused at --delta 0.8 spoke of "the limits" without saying which)
    assert "no reference to track (planned with delta = 0.5, allocation 'inf')" in capsys.readouterr().err


def test_track_rate_slower_than_the_run_is_a_bad_option(capsys):
    """--rate-hz 0.01 on tensegrity-link (T = 1.004 s, run 1.255 s with T/4 of settling):
    exit 2 (a bad option) with one line naming --rate-hz and the run; before, exit 0 after
    simulating 100 s."""
    assert main(["track", "tensegrity-link", "--grid", "100", "--rate-hz", "0.01"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--rate-hz" in err and "longer than the run it controls" in err


def test_track_allocation_applies_to_the_plan_too(capsys, problem_file):
    """--allocation 2: the reference is the phase-plane plan with allocation '2' (η = η₂*),
    checked against tens_ocp.solve of the problem with that allocation (T = 1.177 s on
    tensegrity-link, against 1.004 s with 'inf'); the exact-model loop then tracks it
    without saturation (before: the 'inf' plan, which η₂* cannot realise, saturated 99 %
    of the run with a 1.2 rad error). A min-force method has no plan counterpart: the
    plan keeps the problem's allocation."""
    import tens_ocp

    assert main(["track", "tensegrity-link", "--grid", "300", "--allocation", "2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    plan = tens_ocp.solve(tens_ocp.load_problem("tensegrity-link").with_limits(allocation="2"),
                          method="phase-plane", grid=300)
    assert data["allocation"] == data["plan_allocation"] == "2"
    assert data["T_reference_s"] == pytest.approx(plan.T, rel=1e-6)  # the reference's re-integration
    assert data["metrics"]["saturated_s"] == 0.0 and data["metrics"]["max_error"] < 1e-6
    f = problem_file("tensegrity-link", ('allocation = "inf"', 'allocation = "inf"\nmin_tension_n = 0.5'))
    assert main(["track", str(f), "--grid", "300", "--allocation", "inf-min-force", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["allocation"] == "inf-min-force" and data["plan_allocation"] == "inf"


def test_track_that_does_not_follow_the_plan_exits_1(capsys):
    """tensegrity-link planned with δ = 1 (no tension reserve) under a 10 % mass error and a
    5 % disturbance: saturated 98.5 % of the run, it ends 0.85 rad off a 2.09 rad turn,
    beyond FOLLOW_RTOL = 10 % of the motion (results/README.md: 'the clipped loop loses
    the reference'). JSON status 'failed', one line on stderr, exit 1 (before: 'ok', exit
    0). The same errors on the δ = 0.8 plan end 7.5e-4 rad off: ok, exit 0."""
    argv = ["track", "tensegrity-link", "--grid", "300", "--uncertainty", "0.1", "--disturbance", "0.05", "--json"]
    assert main(argv) == 1
    out, err = capsys.readouterr()
    data = json.loads(out)
    assert data["status"] == "failed" and "did not follow the plan" in data["message"]
    assert data["metrics"]["saturated_fraction"] > 0.9 and data["metrics"]["final_error"] > 0.1 * 2.09
    assert err.count("\n") == 1 and "did not follow the plan: its final error 0.85" in err
    assert main([*argv, "--delta", "0.8"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "ok" and data["metrics"]["final_error"] < 1e-3
