"""The ``list`` and ``show`` commands, in-process (the entry point is tested in test_problem)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tens_ocp.cli import main


def test_list_json(capsys):
    assert main(["list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    names = {p["name"] for p in data["problems"]}
    assert {"pulley-link", "tensegrity-link", "two-link-arm"} <= names


@pytest.mark.parametrize("name,dof,m", [("tensegrity-link", 1, 2), ("pulley-link", 1, 2), ("two-link-arm", 2, 5)])
def test_show_json_reports_rank_and_self_stress(capsys, name, dof, m):
    assert main(["show", name, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["dof"] == dof and len(data["tendons"]) == m
    # these networks are full row rank along their paths with ρ = m − n
    assert data["full_row_rank_along_path"] is True
    assert data["nullity_G"] == {"min": m - dof, "max": m - dof}
    assert all(v["exists"] for v in data["positive_self_stress"].values())


def test_show_names_the_angles_a_joint_tendon_turns(capsys):
    """two-link-pulley-arm's elbow tendons act on fore.theta - upper.theta, but show said
    'pulley on fore.theta' (and gave neither radius nor sign). Reference: the coordinates
    named must be exactly those the tendon's length depends on (central differences of the
    model's lengths, here), with the radius and sign of that dependence."""
    import re

    from tens_ocp.problem import load_problem

    assert main(["show", "two-link-pulley-arm", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    model = load_problem("two-link-pulley-arm").model
    q, h = np.array([0.3, 1.1]), 1e-6
    dl = np.array([(np.array(model.lengths(q + h * e)) - np.array(model.lengths(q - h * e))).ravel() / (2 * h)
                   for e in np.eye(model.n)])  # (n, m): dℓ/dq
    for j, t in enumerate(data["tendons"]):
        named = re.findall(r"([\w-]+\.(?:theta|phi))", t["between"])
        # ℓ = ℓ0 − sign r (angle): the lengths' slopes are ±r (round-off of the differences ~1e-10)
        moved = [model.coordinate_names[i] for i in range(model.n) if abs(dl[i, j]) > 1e-8]
        assert sorted(named) == sorted(moved), (t, moved)
        own = model.coordinate_names.index(named[0])
        assert t["radius_m"] == pytest.approx(abs(dl[own, j]), rel=1e-8)
        assert t["sign"] == -np.sign(dl[own, j])
    assert main(["show", "two-link-pulley-arm"]) == 0
    assert "pulley on fore.theta - upper.theta" in capsys.readouterr().out


def test_show_detects_rank_loss(problem_file, capsys):
    """tensegrity-link through θ = 0: both tendons align with the bar, so G = 0 there."""
    f = problem_file("tensegrity-link", ("start_deg = [30.0]", "start_deg = [-150.0]"))  # s = 0.5 is θ = 0
    assert main(["show", str(f), "--json", "--samples", "3"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["full_row_rank_along_path"] is False
    assert data["rank_G"] == {"min": 0, "max": 1}
    assert data["rank_loss"]["s"] == pytest.approx(0.5, abs=1e-9)


def test_show_reports_the_rank_loss_the_solvers_use(problem_file, capsys):
    """30° → 187°: θ = 180° (G = 0) at s = 150/157 falls between show's 101 samples, whose
    per-sample ranks all look full; the continuous-path verdict of the solvers is shown."""
    f = problem_file("tensegrity-link", ("end_deg = [150.0]", "end_deg = [187.0]"))
    assert main(["show", str(f), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["rank_G"] == {"min": 1, "max": 1}  # the samples miss it
    assert data["full_row_rank_along_path"] is False
    assert data["rank_loss"]["s"] == pytest.approx(150 / 157, abs=1e-8)
    assert main(["show", str(f)]) == 0  # the text says where the samples' full rank comes from
    assert "NOT full row rank everywhere (it drops between the samples, below)" in capsys.readouterr().out


def test_show_counts_rank_with_the_solvers_tolerance(problem_file, capsys):
    """30° → 180° − 1e-9°: at the last sample, s = 1, σ_min(G) = 2.1e-11, above the
    per-sample LAPACK threshold (~1e-15) but below the solvers' 1e-9 × the largest σ
    along the path. Before, show printed 'rank G 1 along the path' next to 'NOT full row
    rank everywhere' at s = 1. One rule now, shown: checked against σ computed here on the
    401 samples of the rank check and RANK_RTOL."""
    import numpy as np

    from tens_ocp.mintime.common import RANK_RTOL
    from tens_ocp.problem import load_problem

    f = problem_file("tensegrity-link", ("end_deg = [150.0]", "end_deg = [179.999999999]"))
    assert main(["show", str(f), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    prob = load_problem(str(f))
    G = np.array([np.array(prob.model.G(prob.path(s))) for s in np.linspace(0.0, 1.0, 401)])
    scale = float(np.linalg.svd(G, compute_uv=False).max())
    assert data["rank_tolerance"] == {"tolerance": pytest.approx(RANK_RTOL * scale, rel=1e-12),
                                      "rtol": RANK_RTOL, "scale": pytest.approx(scale, rel=1e-12)}
    assert data["rank_G"] == {"min": 0, "max": 1}  # the sample at s = 1 has lost rank
    assert data["full_row_rank_along_path"] is False and data["rank_loss"]["s"] == 1.0
    assert main(["show", str(f)]) == 0
    out = capsys.readouterr().out
    assert "rank G       0..1 at the 101 path samples" in out
    assert f"singular values <= {RANK_RTOL * scale:.3g} count as zero (1e-09 x {scale:.3g}" in out


def test_show_detects_missing_self_stress(tmp_path, capsys):
    """Two pulley tendons pulling the same way: G = r[1, 1] has no positive null vector."""
    f = tmp_path / "same-way.toml"
    f.write_text("""
[model]
dimension = 2
[[model.anchors]]
name = "pin"
position_m = [0.0, 0.0]
[[model.bars]]
name = "bar"
base = "pin"
length_m = 1.0
mass_kg = 1.0
[[model.tendons]]
name = "t1"
kind = "joint"
bar = "bar"
radius_m = 0.1
[[model.tendons]]
name = "t2"
kind = "joint"
bar = "bar"
radius_m = 0.1
[limits]
yield_force_n = 10.0
[path]
kind = "joint-line"
start_deg = [0.0]
end_deg = [90.0]
""")
    assert main(["show", str(f), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["full_row_rank_along_path"] is True
    assert not any(v["exists"] for v in data["positive_self_stress"].values())


@pytest.mark.parametrize("argv", [
    ["solve", "pulley-link", "--grid", "2"],
    ["compare", "pulley-link", "--grid", "2"],
    ["track", "pulley-link", "--grid", "2"],
    ["solve", "pulley-link", "--grid", "many"],
])
def test_grid_option_below_three_is_a_usage_error(capsys, argv):
    """Every --grid has the problem file's minimum of 3 points (2 made toppra and convex fail
    with unrelated messages): argparse rejects it with exit status 2 before anything runs."""
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "argument --grid:" in err and ">= 3" in err


def test_grid_of_three_runs_toppra_and_convex(tmp_path, capsys):
    """The smallest accepted grid is usable by the two methods that failed on 2 points. The
    pulley link's bang-bang switch is at s = 1/2, the middle node, so on 3 points both are
    exact: T is the closed form 2√(Δθ I / (r f_y)) (seed §5) to their solver tolerances
    (measured 2.6e-9 for toppra, 1e-15 for convex)."""
    import numpy as np

    from tens_ocp.problem import load_problem

    assert main(["compare", "pulley-link", "--grid", "3", "--methods", "toppra", "convex",
                 "--no-resim", "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    # convex samples its N + 1 check points (the ends and the interval midpoints)
    assert [(e["method"], e["status"], e["grid"]) for e in data["results"]] == [("toppra", "ok", 3), ("convex", "ok", 4)]
    prob = load_problem("pulley-link")
    I, r, fy = float(prob.model.M(0.0)), prob.model_spec.tendons[0].radius_m, float(prob.model.yield_forces[0])
    closed = 2.0 * np.sqrt(float(prob.path(1.0)[0] - prob.path(0.0)[0]) * I / (r * fy))
    for e in data["results"]:
        assert e["T"] == pytest.approx(closed, rel=1e-8), e["method"]


@pytest.mark.parametrize("argv,where", [
    (["show", "pulley-link"], "pulley-link"),
    (["compare", "--all", "--no-resim", "--methods", "phase-plane"], "tensegrity-link"),
])
def test_numpy_linalg_failure_is_reported_with_the_problem(monkeypatch, tmp_path, capsys, argv, where):
    """numpy's LinAlgError is a ValueError; the generic fallback must not print its bare text
    ("SVD did not converge") but name the problem (with --all: the one being solved, here
    the second of two, so not merely the first name) and say it is a numerical failure,
    exit status 1."""
    import importlib

    import numpy as np

    import tens_ocp.cli as cli

    compare_module = importlib.import_module("tens_ocp.compare")  # the package attribute is the function
    real_compare = compare_module.compare

    def fail(*_args, **_kwargs):
        raise np.linalg.LinAlgError("SVD did not converge")

    def fail_second(prob, *args, **kwargs):
        return fail() if prob.name == "tensegrity-link" else real_compare(prob, *args, **kwargs)

    monkeypatch.setattr(cli, "show_data", fail)
    monkeypatch.setattr(compare_module, "compare", fail_second)
    from tens_ocp.problem import list_problems

    two = {k: list_problems()[k] for k in ("pulley-link", "tensegrity-link")}  # --all over these two
    monkeypatch.setattr("tens_ocp.problem.list_problems", lambda: two)
    argv = argv + ["--out", str(tmp_path)] if argv[0] == "compare" else argv
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err == (f"tens-ocp: error: {where}: numerical failure (numpy.linalg.LinAlgError): "
                   "SVD did not converge\n")


@pytest.mark.parametrize("argv, option", [(["--delta", "1.5"], "--delta"), (["--rate-hz", "0"], "--rate-hz"),
                                          (["--bandwidth", "-1"], "--bandwidth"), (["--delta-sweep", "0"], "--delta-sweep")])
def test_track_options_out_of_range_name_the_option(argv, option, capsys):
    """Bad option values are the option's fault (exit 2, named), not the problem file's."""
    with pytest.raises(SystemExit) as exc:
        main(["track", "pulley-link", *argv])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {option}:" in err and "[limits]" not in err


@pytest.mark.parametrize("argv, says", [
    (["track", "tensegrity-link", "--uncertainty", "nan"], "argument --uncertainty"),
    (["track", "tensegrity-link", "--anchor-error", "-0.1"], "uncertainty 'anchor' must be >= 0"),
    (["track", "tensegrity-link", "--disturbance", "0.1@-3"], "--disturbance '0.1@-3'"),
    # an '@' without a frequency ran silently with the default 4/T
    (["track", "tensegrity-link", "--disturbance", "0.1@"], "--disturbance '0.1@'"),
    (["track", "tensegrity-link", "--controller", "robust", "--anti-windup"], "--anti-windup applies to"),
    (["track", "tensegrity-link", "--controller", "robust", "--robust-input", "sign"], "give --rate-hz"),
    (["track", "tensegrity-link", "--allocation", "inf-min-force"], "needs [limits] min_tension_n"),
    # --delta was ignored by the sweep, which plans with its own deltas (exit 0 before)
    (["track", "tensegrity-link", "--delta", "0.5", "--delta-sweep", "0.9"], "--delta and --delta-sweep exclude"),
    (["track", "tensegrity-link", "--delta", "0.5", "--delta-sweep"], "--delta and --delta-sweep exclude"),
    (["show", "tensegrity-link", "--samples", "0"], "argument --samples: must be >= 2"),
    (["figure", "fig7b", "--max-stages", "0"], "--max-stages must be >= 1"),
])
def test_bad_option_values_are_usage_errors(capsys, argv, says):
    """A value the command cannot use exits 2 with one line naming the option, like the
    values argparse checks itself (they exited 1, some with scipy's or numpy's words)."""
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's own: exit 2
        rc = exc.code
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert says in err[-1] and "Traceback" not in "\n".join(err)


def test_an_output_path_that_cannot_be_written_is_a_usage_error(tmp_path, capsys):
    """``--out`` naming an existing file: one line naming the path, exit 2, no traceback."""
    f = tmp_path / "taken"
    f.write_text("")
    assert main(["figure", "fig7a", "--out", str(f)]) == 2
    assert f"cannot write {f}" in capsys.readouterr().err


def test_output_piped_into_a_reader_that_stops_is_not_an_error():
    """``tens-ocp show NAME --json | head -c 10``: exit 0 and nothing on stderr.

    The reader's end of the pipe is closed before the command writes, so its first write
    fails with EPIPE whatever the timing (independent of the CLI: the operating system's
    pipe semantics). BrokenPipeError is an OSError, and the handler for unwritable output
    paths used to catch it first: exit 2 with "cannot write ?: Broken pipe".
    """
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "tens_ocp", "show", "tensegrity-link", "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0, err
    assert err == ""


@pytest.mark.parametrize("argv, says", [
    (["--initial-error", "1e160"], "initial_error (--initial-error)"),  # a scipy IndexError traceback
    (["--initial-error", "1e308"], "initial_error (--initial-error)"),  # exit 1, "tau must be finite"
    (["--length-error", "1e308"], "uncertainty (--uncertainty, --length-error"),  # OverflowError traceback
    (["--uncertainty", "1e308"], "uncertainty (--uncertainty, --length-error"),  # exit 1, "mass must be > 0"
    (["--anchor-error", "1e308"], "uncertainty (--uncertainty, --length-error"),  # exit 1, "G must be finite"
    (["--disturbance", "1e308"], "disturbance (--disturbance)"),  # exit 1, "G must be finite", warnings
    (["--bandwidth", "1e200"], "bandwidth (--bandwidth)"),  # OverflowError traceback
])
def test_track_option_values_that_overflow_the_law_are_usage_errors(capsys, argv, says):
    """Finite option values so large that the controller's arithmetic overflows: exit 2 with
    one line naming the problem and the option (the README's contract for bad input, checked
    on the captured stderr; no numbers are compared, so there is no tolerance)."""
    try:
        rc = main(["track", "tensegrity-link", *argv])
    except SystemExit as exc:
        rc = exc.code
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("tens-ocp: error: tensegrity-link: ") and says in err[0]
