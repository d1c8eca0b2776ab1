"""Problem files: the named problems load, and bad files give one clear line.

Each bad file differs from a valid one by one edit; the message must name the file,
the table/key and what is allowed, and the CLI must exit with status 2 without a
traceback.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tens_ocp.cli import main
from tens_ocp.errors import ProblemFileError
from tens_ocp.problem import list_problems, load_problem

REPO = Path(__file__).resolve().parents[1]
GOOD_FAMILY = (REPO / "problems" / "tensegrity-link.toml").read_text()
GOOD_GENERIC = (REPO / "problems" / "two-link-arm.toml").read_text()


def test_named_problems_exist_and_load():
    names = set(list_problems())
    required = {"pulley-link", "pulley-link-vertical", "tensegrity-link", "tensegrity-link-vertical",
                "two-link-arm"}
    assert required <= names
    for name in names:
        prob = load_problem(name)
        assert prob.model.n == prob.path.dof
        lo, hi = prob.tension_bounds()
        assert np.all(lo < hi)


def test_generic_arm_has_at_least_three_tendons_and_two_links():
    prob = load_problem("two-link-arm")
    assert prob.model.m >= 3 and len(prob.model_spec.bars) == 2 and prob.family is None


def test_degree_keys_are_converted_to_radians():
    prob = load_problem("tensegrity-link")
    np.testing.assert_allclose(prob.path(0.0), [np.radians(30.0)], rtol=1e-15)
    np.testing.assert_allclose(prob.path(1.0), [np.radians(150.0)], rtol=1e-15)
    np.testing.assert_allclose(prob.path(0.5, 1), [np.radians(120.0)], rtol=1e-14)


BAD_EDITS = [
    # (id, base text, old, new, regex the message must match)
    ("unknown-top-key", GOOD_FAMILY, 'description =', 'colour = "red"\ndescription =',
     r"top level key 'colour': unknown key"),
    ("unknown-limits-key", GOOD_FAMILY, "delta = 1.0", "delta = 1.0\nyield = 3",
     r"\[limits\] key 'yield': unknown key; allowed keys here: .*yield_force_n"),
    ("wrong-type", GOOD_FAMILY, "yield_force_n = 10.0", 'yield_force_n = "ten"',
     r"\[limits\] key 'yield_force_n': expected a number, got a string"),
    ("negative-mass", GOOD_FAMILY, "mass_kg = 1.0", "mass_kg = -1.0",
     r"\[model.parameters\] key 'mass_kg': must be > 0 \(got -1.0\)"),
    ("missing-yield", GOOD_FAMILY, "yield_force_n = 10.0", "",
     r"\[limits\] key 'yield_force_n': missing required key"),
    ("bad-delta", GOOD_FAMILY, "delta = 1.0", "delta = 1.5", r"'delta': must lie in \(0, 1\]"),
    ("bad-allocation", GOOD_FAMILY, 'allocation = "inf"', 'allocation = "3"',
     r"'allocation': must be one of 'inf', '2'"),
    ("unknown-family", GOOD_FAMILY, 'family = "tensegrity-link"', 'family = "tensegrity-lnk"',
     r"unknown family 'tensegrity-lnk'; families: pulley-link, tensegrity-link"),
    ("start-length", GOOD_FAMILY, "start_deg = [30.0]", "start_deg = [30.0, 40.0]",
     r"\[path\] key 'start_deg': must list 1 angles in degrees.*bar.theta"),
    ("missing-path", GOOD_FAMILY, '[path]\nkind = "joint-line"\nstart_deg = [30.0]\nend_deg = [150.0]', "",
     r"top level key 'path': missing required table \[path\]"),
    ("unknown-path-kind", GOOD_FAMILY, 'kind = "joint-line"', 'kind = "spiral"',
     r"\[path\] key 'kind': must be one of"),
    ("path-kind-choices", GOOD_FAMILY, 'kind = "joint-line"', 'kind = "helix"',
     r"\[path\] key 'kind': must be one of 'joint-line', 'joint-spline', 'helix-tube'; got 'helix'"),
    ("spline-needs-waypoints", GOOD_FAMILY, 'kind = "joint-line"\nstart_deg = [30.0]\nend_deg = [150.0]',
     'kind = "joint-spline"', r"\[path\] key 'waypoints_deg': missing required key"),
    ("tube-needs-3d-bars", GOOD_FAMILY, 'kind = "joint-line"\nstart_deg = [30.0]\nend_deg = [150.0]',
     'kind = "helix-tube"\ncells = 1\nstages = 1\nhelix_radius_m = 0.5\nhelix_pitch_m = 1.5\n'
     'tube_radius_m = 0.1\nstart_arclength_m = 0.1\nend_arclength_m = 0.8',
     r"\[path\] key 'kind': 'helix-tube' drives 3-D serial bars; the model is 2-D"),
    ("zero-length-path", GOOD_FAMILY, "end_deg = [150.0]", "end_deg = [30.0]", r"zero-length path"),
    ("start-not-a-list", GOOD_FAMILY, "start_deg = [30.0]", "start_deg = 30.0",
     r"'start_deg': expected a list of numbers"),
    ("negative-speed", GOOD_FAMILY, "start_speed_per_s = 0.0", "start_speed_per_s = -1.0",
     r"\[boundary\] key 'start_speed_per_s': must be >= 0"),
    ("grid-too-small", GOOD_FAMILY, "grid = 1000", "grid = 1", r"\[solver\] key 'grid': must be >= 2"),
    ("toml-syntax", GOOD_FAMILY, "delta = 1.0", "delta = = 1.0", r"not valid TOML"),
    ("unknown-node", GOOD_GENERIC, 'to = "far-left"', 'to = "n9"',
     r"tendon 'fore-left' 'from'|tendon 'fore-left' 'to' names unknown node 'n9'; anchors: "),
    ("unknown-bar-in-node", GOOD_GENERIC, 'from = "fore.tip"\nto = "far-left"', 'from = "forearm.tip"\nto = "far-left"',
     r"tendon 'fore-left' 'from' names unknown bar 'forearm'"),
    ("negative-bar-mass", GOOD_GENERIC, "mass_kg = 0.6", "mass_kg = -0.6",
     r"\[\[model.bars\]\] #2 'fore' key 'mass_kg': must be > 0"),
    ("bar-missing-length", GOOD_GENERIC, "length_m = 0.4\n", "",
     r"\[\[model.bars\]\] #2 'fore' key 'length_m': missing required key"),
    ("unknown-tendon-key", GOOD_GENERIC, 'name = "elbow"', 'name = "elbow"\ncolor = 3',
     r"\[\[model.tendons\]\] #5 'elbow' key 'color': unknown key"),
    ("bad-fraction", GOOD_GENERIC, 'from = "fore@0.5"', 'from = "fore@1.5"', r"fraction must lie in \[0, 1\]"),
    ("gravity-length", GOOD_GENERIC, "gravity_m_per_s2 = [0.0, -9.80665]", "gravity_m_per_s2 = [0.0, 0.0, -9.8]",
     r"'gravity_m_per_s2': must have 2 entries"),
    ("duplicate-name", GOOD_GENERIC, 'name = "elbow"', 'name = "upper"', r"name 'upper' is already used"),
    ("serial-without-base", GOOD_GENERIC, 'base = "upper.tip"\n', "",
     r"#2 'fore' key 'base': missing required key"),
    ("cycle", GOOD_GENERIC, 'base = "shoulder"', 'base = "fore.tip"', r"serial bars form a cycle"),
]


@pytest.mark.parametrize("case", BAD_EDITS, ids=[c[0] for c in BAD_EDITS])
def test_bad_problem_files_give_clear_messages(tmp_path, capsys, case):
    _id, base, old, new, pattern = case
    assert old in base, f"test table out of date: {old!r} not in the base file"
    path = tmp_path / f"{_id}.toml"
    path.write_text(base.replace(old, new, 1))
    with pytest.raises(ProblemFileError, match=pattern) as info:
        load_problem(str(path))
    msg = str(info.value)
    assert msg.startswith(str(path)) and "\n" not in msg
    # the CLI: exit status 2, one line on stderr, no traceback
    assert main(["show", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and str(path) in err


def test_unknown_problem_name_lists_the_named_ones(capsys):
    with pytest.raises(ProblemFileError, match=r"unknown problem 'nope'; named problems: .*tensegrity-link"):
        load_problem("nope")
    assert main(["show", "nope"]) == 2


def test_missing_file_is_a_clear_error():
    with pytest.raises(ProblemFileError, match=r"cannot read problem file"):
        load_problem("/nonexistent/dir/x.toml")


def test_python_dash_m_entry_point_runs():
    out = subprocess.run([sys.executable, "-m", "tens_ocp", "list"], capture_output=True, text=True,
                         cwd=REPO, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "tensegrity-link" in out.stdout
