"""``[path]`` kinds joint-spline and helix-tube in problem files.

Good files build the same path as the library functions called directly; each bad file
differs from a good one by a few edits and must give one line naming the file, the
table and key, and what is allowed (and exit status 2 from the CLI, no traceback).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tens_ocp.cli import main
from tens_ocp.errors import ProblemFileError
from tens_ocp.path import helix_tube_path, joint_spline
from tens_ocp.problem import load_problem, problem_from_dict

REPO = Path(__file__).resolve().parents[2]
HELIX = (REPO / "problems" / "helix-mcmp.toml").read_text()
ARM = (REPO / "problems" / "two-link-arm.toml").read_text()
ARM_LINE = 'kind = "joint-line"\nstart_deg = [20.0, 40.0]\nend_deg = [70.0, 120.0]'
assert ARM_LINE in ARM, "two-link-arm.toml changed: update ARM_LINE"
SPLINE = ARM.replace(
    ARM_LINE,
    'kind = "joint-spline"\nwaypoints_deg = [[20.0, 40.0], [45.0, 90.0], [70.0, 120.0]]\n'
    'knots = "chord-length"\nend_condition = "natural"',
)

FREE_BAR = """
[model]
dimension = 2
[[model.anchors]]
name = "left"
position_m = [-1.0, 0.0]
[[model.anchors]]
name = "right"
position_m = [1.0, 0.0]
[[model.anchors]]
name = "top"
position_m = [0.0, 1.0]
[[model.bars]]
name = "rod"
kind = "free"
length_m = 0.5
mass_kg = 1.0
[[model.tendons]]
name = "t1"
from = "rod.base"
to = "left"
[[model.tendons]]
name = "t2"
from = "rod.tip"
to = "right"
[[model.tendons]]
name = "t3"
from = "rod.tip"
to = "top"
[limits]
yield_force_n = 10.0
[path]
kind = "joint-spline"
waypoints_deg = [[0.0], [30.0], [10.0]]
waypoints_m = [[0.0, 0.0], [0.1, 0.2], [0.3, 0.1]]
waypoint_s = [0.0, 0.4, 1.0]
"""


def write(tmp_path: Path, name: str, text: str) -> Path:
    f = tmp_path / f"{name}.toml"
    f.write_text(text)
    return f


def test_joint_spline_file_builds_the_spline(tmp_path):
    prob = load_problem(str(write(tmp_path, "spline", SPLINE)))
    want = joint_spline(np.radians([[20.0, 40.0], [45.0, 90.0], [70.0, 120.0]]), "chord-length", "natural")
    s = np.linspace(0.0, 1.0, 21)
    for a, b in zip(prob.path.evaluate(s), want.evaluate(s)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-15)  # the same numbers, converted once


def test_joint_spline_with_positions_and_explicit_knots(tmp_path):
    prob = load_problem(str(write(tmp_path, "free", FREE_BAR)))
    # coordinate order of a free bar: centre x, y, then θ
    Q = np.array([[0.0, 0.0, 0.0], [0.1, 0.2, math.radians(30.0)], [0.3, 0.1, math.radians(10.0)]])
    np.testing.assert_allclose(prob.path.evaluate([0.0, 0.4, 1.0])[0], Q, atol=1e-15)


def test_helix_mcmp_file_builds_the_helix_tube_path():
    prob = load_problem("helix-mcmp")
    p = dict(prob.path_spec.params)
    want = helix_tube_path(**p)
    s = np.linspace(0.0, 1.0, 11)
    for a, b in zip(prob.path.evaluate(s), want.evaluate(s)):
        np.testing.assert_allclose(a, b, rtol=0, atol=0)  # the same construction
    assert p["bar_order"] == tuple((i, j) for i in (1, 2, 3) for j in (1, 2))


def test_problem_dict_gives_the_same_path():
    import tomllib

    prob = problem_from_dict(tomllib.loads(HELIX), name="helix")
    np.testing.assert_allclose(prob.path(0.5), load_problem("helix-mcmp").path(0.5), atol=0)


BAD = [
    # (id, base, [(old, new), ...], regex the message must match)
    ("spline-missing-waypoints", SPLINE, [("waypoints_deg = [[20.0, 40.0], [45.0, 90.0], [70.0, 120.0]]\n", "")],
     r"\[path\] key 'waypoints_deg': missing required key .*2 numbers in degrees: upper.theta, fore.theta"),
    ("spline-flat-list", SPLINE, [("[[20.0, 40.0], [45.0, 90.0], [70.0, 120.0]]", "[20.0, 40.0]")],
     r"\[path\] key 'waypoints_deg': expected a list of waypoints, each a list of 2 numbers"),
    ("spline-row-length", SPLINE, [("[45.0, 90.0]", "[45.0, 90.0, 3.0]")],
     r"'waypoints_deg': waypoint #2 has 3 values, expected 2 in degrees, one per coordinate "
     r"\(upper.theta, fore.theta\)"),
    ("spline-row-type", SPLINE, [("[45.0, 90.0]", '[45.0, "ninety"]')],
     r"'waypoints_deg': waypoint #2: expected a list of numbers"),
    ("spline-one-waypoint", SPLINE, [("[[20.0, 40.0], [45.0, 90.0], [70.0, 120.0]]", "[[20.0, 40.0]]")],
     r"'waypoints_deg': a spline needs at least 2 waypoints, got 1"),
    ("spline-repeated", SPLINE, [("[45.0, 90.0], [70.0", "[45.0, 90.0], [45.0, 90.0], [70.0")],
     r"'waypoints_deg': waypoints #2 and #3 are the same configuration \(zero-length segment\)"),
    ("spline-positions-without-free-bars", SPLINE, [('knots = "chord-length"', 'knots = "chord-length"\n'
                                                     'waypoints_m = [[0.0], [0.0], [0.0]]')],
     r"'waypoints_m': this model has no position coordinates"),
    ("spline-bad-rule", SPLINE, [('knots = "chord-length"', 'knots = "centripetal"')],
     r"'knots': must be one of 'uniform', 'chord-length'; got 'centripetal'"),
    ("spline-knots-and-s", SPLINE, [('knots = "chord-length"', 'knots = "uniform"\nwaypoint_s = [0.0, 0.5, 1.0]')],
     r"'knots': give either 'knots' \(a rule\) or 'waypoint_s' \(explicit knots\), not both"),
    ("spline-s-length", SPLINE, [('knots = "chord-length"', "waypoint_s = [0.0, 1.0]")],
     r"'waypoint_s': must list 3 knots, one per waypoint; got 2"),
    ("spline-s-ends", SPLINE, [('knots = "chord-length"', "waypoint_s = [0.0, 0.5, 0.9]")],
     r"'waypoint_s': must start at 0 and end at 1"),
    ("spline-s-order", SPLINE, [('knots = "chord-length"', "waypoint_s = [0.0, 0.0, 1.0]")],
     r"'waypoint_s': must be strictly increasing"),
    ("spline-end-condition", SPLINE, [('end_condition = "natural"', 'end_condition = "periodic"')],
     r"'end_condition': must be one of 'natural', 'clamped'"),
    ("spline-unknown-key", SPLINE, [('end_condition = "natural"', 'end_condition = "natural"\nstart_deg = [1.0, 2.0]')],
     r"\[path\] key 'start_deg': unknown key; allowed keys here: .*waypoints_deg"),
    ("spline-positions-count", FREE_BAR, [("[[0.0, 0.0], [0.1, 0.2], [0.3, 0.1]]", "[[0.0, 0.0], [0.1, 0.2]]")],
     r"'waypoints_m': must list as many waypoints as 'waypoints_deg' \(3\), got 2"),
    ("spline-positions-missing", FREE_BAR, [("waypoints_m = [[0.0, 0.0], [0.1, 0.2], [0.3, 0.1]]\n", "")],
     r"'waypoints_m': missing required key .*2 numbers in metres: rod.x, rod.y"),
    # helix-tube
    ("tube-start-zero", HELIX, [("start_arclength_m = 0.1 ", "start_arclength_m = 0.0 ")],
     r"\[path\] key 'start_arclength_m': must be > 0 \(at arclength 0 every chord has zero length\)"),
    ("tube-zero-length", HELIX, [("end_arclength_m = 0.8", "end_arclength_m = 0.1")],
     r"\[path\] key 'end_arclength_m': equals 'start_arclength_m' \(0.1\): zero-length path"),
    ("tube-missing-cells", HELIX, [("kind = \"helix-tube\"\ncells = 3\n", "kind = \"helix-tube\"\n")],
     r"\[path\] key 'cells': missing required key \(expected an integer\)"),
    ("tube-cells-zero", HELIX, [("kind = \"helix-tube\"\ncells = 3", "kind = \"helix-tube\"\ncells = 0")],
     r"\[path\] key 'cells': must be >= 1"),
    ("tube-more-cells-than-bars", HELIX, [("kind = \"helix-tube\"\ncells = 3", "kind = \"helix-tube\"\ncells = 4")],
     r"\[path\]: cells = 4, stages = 2 need bars c\{cell\}s\{stage\}; the model has no bar 'c4s1', 'c4s2'"),
    ("tube-dof-mismatch", HELIX, [("stages = 2\nhelix_radius_m = 0.5\n", "stages = 1\nhelix_radius_m = 0.5\n")],
     r"\[path\]: the path gives 6 coordinates \(cells x stages x 2\), the model has 12: bar\(s\) "
     r"'c1s2', 'c2s2', 'c3s2' are not on the tube"),
    ("tube-pitch-type", HELIX, [("helix_pitch_m = 1.5\n", 'helix_pitch_m = "steep"\n')],
     r"\[path\] key 'helix_pitch_m': expected a number, got a string"),
    ("tube-too-wide", HELIX, [("tube_radius_m = 0.1\nstart", "tube_radius_m = 0.7\nstart")],
     r"\[path\] key 'tube_radius_m': must be smaller than the helix's radius of curvature "
     r"\(a\^2 \+ b\^2\)/a = 0.61398\d* m, .*\(got 0.7\)"),
    ("tube-other-helix", HELIX, [("helix_radius_m = 0.5\nhelix_pitch_m", "helix_radius_m = 0.6\nhelix_pitch_m")],
     r"\[path\]: bar 'c1s1' is based at anchor 'a1' \(.*\) but the tube starts at \(.*\) for cell 1; "
     r"give the same helix and tube radius and pitch as the model"),
    ("tube-unknown-key", HELIX, [("end_arclength_m = 0.8", "end_arclength_m = 0.8\ntwist_deg = 3.0")],
     r"\[path\] key 'twist_deg': unknown key; allowed keys here: .*start_arclength_m"),
    # a vertical chord is found by the numerical check of the built path (model and
    # path both describe a helix of radius 0.1 mm and rise 1 m per radian)
    ("tube-vertical-chord", HELIX, [("helix_radius_m = 0.5          #", "helix_radius_m = 0.0001       #"),
                                    ("helix_pitch_m = 1.5           #", "helix_pitch_m = 6.283185307179586 #"),
                                    ("tube_radius_m = 0.1           #", "tube_radius_m = 0.00001       #"),
                                    ("anchor_radius_m = 1.0 ", "anchor_radius_m = 0.001 "),
                                    ("helix_radius_m = 0.5\n", "helix_radius_m = 0.0001\n"),
                                    ("helix_pitch_m = 1.5\n", "helix_pitch_m = 6.283185307179586\n"),
                                    ("tube_radius_m = 0.1\nstart", "tube_radius_m = 0.00001\nstart")],
     r"\[path\]: helix-tube: chord of cell 1 stage 1 is vertical at s = 0"),
    # the family's own checks
    ("family-two-cells", HELIX, [("cells = 3\nstages = 2\nhelix_radius_m = 0.5 ",
                                  "cells = 2\nstages = 2\nhelix_radius_m = 0.5 ")],
     r"\[model.parameters\]: tube-mcmp: 'cells' must be an integer >= 3, got 2"),
    ("family-anchors-inside", HELIX, [("anchor_radius_m = 1.0 ", "anchor_radius_m = 0.05 ")],
     r"\[model.parameters\]: tube-mcmp: 'anchor_radius_m' \(0.05\) must exceed 'tube_radius_m' \(0.1\)"),
    ("family-bool-type", HELIX, [("verticals = true ", "verticals = 1 ")],
     r"\[model.parameters\] key 'verticals': expected true or false, got an integer 1"),
]


@pytest.mark.parametrize("case", BAD, ids=[c[0] for c in BAD])
def test_bad_path_tables_give_clear_messages(tmp_path, capsys, case):
    _id, base, edits, pattern = case
    text = base
    for old, new in edits:
        assert old in text, f"test table out of date: {old!r} not in the base file"
        text = text.replace(old, new, 1)
    path = write(tmp_path, _id, text)
    with pytest.raises(ProblemFileError, match=pattern) as info:
        load_problem(str(path))
    msg = str(info.value)
    assert msg.startswith(str(path)) and "\n" not in msg
    assert main(["show", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and str(path) in err
