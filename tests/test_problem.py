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
GOOD_PULLEYS = (REPO / "problems" / "two-link-pulley-arm.toml").read_text()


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
    ("grid-too-small", GOOD_FAMILY, "grid = 1000", "grid = 1", r"\[solver\] key 'grid': must be >= 3"),
    # 2 points used to pass and then made toppra and convex fail with unrelated messages
    ("grid-2", GOOD_FAMILY, "grid = 1000", "grid = 2", r"\[solver\] key 'grid': must be >= 3 \(got 2\)"),
    ("unknown-method", GOOD_FAMILY, "grid = 1000", 'grid = 1000\nmethods = ["convex", "bogus"]',
     r"\[solver\] key 'methods': unknown method 'bogus'; methods: phase-plane, toppra, collocation, convex$"),
    # optional keys the reader only asks about are allowed keys too (waypoint_s was left out)
    ("spline-unknown-key", GOOD_FAMILY, 'kind = "joint-line"\nstart_deg = [30.0]\nend_deg = [150.0]',
     'kind = "joint-spline"\nwaypoints_deg = [[30.0], [90.0], [150.0]]\nfoo = 1',
     r"\[path\] key 'foo': unknown key; allowed keys here: end_condition, kind, knots, waypoint_s, waypoints_deg$"),
    ("name-used-twice", GOOD_GENERIC, 'name = "shoulder"\nposition_m = [0.0, 0.0]',
     'name = "upper"\nposition_m = [0.0, 0.0]', r"bar name 'upper' is already used by an anchor"),
    ("pulley-relative-to-itself", GOOD_PULLEYS, 'name = "elbow-ccw"\nkind = "joint"\nbar = "fore"\nrelative_to = "upper"',
     'name = "elbow-ccw"\nkind = "joint"\nbar = "fore"\nrelative_to = "fore"',
     r"tendon 'elbow-ccw': 'relative_to' names its own bar 'fore'"),
    ("method-twice", GOOD_FAMILY, "grid = 1000", 'grid = 1000\nmethods = ["convex", "toppra", "convex"]',
     r"\[solver\] key 'methods': lists 'convex' more than once$"),
    ("min-tension-above-upper", GOOD_GENERIC, "delta = 1.0", "delta = 0.9\nmin_tension_n = 300.0",
     r"\[limits\] key 'min_tension_n': must be below the upper tension limit .* \(got 300.0\); .*"
     r"'upper-left', .* \(190 N\)"),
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


OVERFLOW_EDITS = [
    # (id, base text, old, new, key the message must name, derived quantity it must name)
    ("mass-1e308", GOOD_FAMILY, "mass_kg = 1.0", "mass_kg = 1e308",
     r"\[model.parameters\] key 'mass_kg': 1e\+308 is too large", "inertia terms"),
    ("bar-mass-1e308", GOOD_GENERIC, "mass_kg = 0.6", "mass_kg = 1e308",
     r"\[\[model.bars\]\] #2 'fore' key 'mass_kg': 1e\+308 is too large", "inertia terms"),
    ("length-1e200", GOOD_FAMILY, "bar_length_m = 0.8660254037844386", "bar_length_m = 1e200",
     r"\[model.parameters\] key 'bar_length_m': 1e\+200 is too large", "inertia overflow"),
    ("yield-1e308", GOOD_FAMILY, "yield_force_n = 10.0", "yield_force_n = 1e308",
     r"\[limits\] key 'yield_force_n': 1e\+308 is too large", "largest generalized force"),
    ("anchor-1e308", GOOD_GENERIC, "position_m = [-0.8, -0.2]", "position_m = [-1e308, -0.2]",
     r"\[\[model.anchors\]\] #4 'far-left' key 'position_m': -1e\+308 is too large", "tendon coupling G"),
    ("gravity-1e308", GOOD_GENERIC, "gravity_m_per_s2 = [0.0, -9.80665]", "gravity_m_per_s2 = [0.0, -1e308]",
     r"\[model\] key 'gravity_m_per_s2': -1e\+308 is too large", "gravity term"),
    ("angle-1e308", GOOD_FAMILY, "end_deg = [150.0]", "end_deg = [1e308]",
     r"\[path\] key 'end_deg': 1e\+308 is too large", "the path q(s)"),
    ("speed-1e200", GOOD_FAMILY, "start_speed_per_s = 0.0", "start_speed_per_s = 1e200",
     r"\[boundary\] key 'start_speed_per_s': 1e\+200 is too large", "start speed"),
]


@pytest.mark.parametrize("case", OVERFLOW_EDITS, ids=[c[0] for c in OVERFLOW_EDITS])
def test_values_whose_derived_quantities_overflow_are_file_errors(tmp_path, capsys, case):
    """Finite values so large that a quantity derived from them is not finite (or beyond
    REPRESENTABLE = 1e150, whose square is still a double): one line naming the file, the
    key and the derived quantity, exit status 2 for every command, as any bad key. Checked
    against the key edited. Before: mass_kg = 1e308 loaded (u = M q′ = 5.2e307 is finite,
    v₂ is not) and `solve` reported 'the path acceleration is unbounded' (exit 1), a bar
    1e200 m long and a start speed of 1e200 1/s raised a Python OverflowError traceback,
    f_y = 1e308 gave infinite tension limits and far anchors 'SVD did not converge'."""
    _id, base, old, new, key, quantity = case
    assert old in base, f"test table out of date: {old!r} not in the base file"
    path = tmp_path / f"{_id}.toml"
    path.write_text(base.replace(old, new, 1))
    with pytest.raises(ProblemFileError, match=key) as info:
        load_problem(str(path))
    msg = str(info.value)
    assert msg.startswith(str(path)) and "\n" not in msg and quantity in msg
    for command in ("show", "solve"):
        assert main([command, str(path)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "Traceback" not in err and "too large" in err


def test_large_but_representable_values_still_load(tmp_path):
    """Negative control: a 1e100 kg bar keeps every derived quantity below 1e150 (u ~ 5e99
    kg m²): accepted, and its minimum time scales as √m (T = 1.004 s × 1e50; measured
    within 8e-6 relative, the solver's absolute tolerances do not scale with the mass)."""
    path = tmp_path / "heavy.toml"
    path.write_text(GOOD_FAMILY.replace("mass_kg = 1.0", "mass_kg = 1e100"))
    from tens_ocp.mintime import solve

    sol = solve(load_problem(str(path)), method="phase-plane", grid=200)
    light = solve(load_problem("tensegrity-link"), method="phase-plane", grid=200)
    assert sol.ok and sol.T == pytest.approx(light.T * 1e50, rel=1e-4)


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


def test_python_dash_m_cli_module_runs():
    """``python -m tens_ocp.cli`` (the module that holds ``main``) ran nothing: it printed
    nothing and exited 0, so a ``solve`` that way looked like a silent success."""
    out = subprocess.run([sys.executable, "-m", "tens_ocp.cli", "list"], capture_output=True, text=True,
                         cwd=REPO, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "tensegrity-link" in out.stdout
    bad = subprocess.run([sys.executable, "-m", "tens_ocp.cli", "show", "nope"], capture_output=True,
                         text=True, cwd=REPO, timeout=120)
    assert bad.returncode == 2 and "unknown problem 'nope'" in bad.stderr


# ---------------------------------------------------------------------------------------
# min_tension_n against the upper tension limits (1 + delta) f_y/2 of the model's tendons
# ---------------------------------------------------------------------------------------
def _with_tendon_yield(text: str, tendon: str, fy: float) -> str:
    """GOOD_GENERIC with a per-tendon yield force for ``tendon``."""
    old = f'name = "{tendon}"'
    assert old in text
    return text.replace(old, f"{old}\nyield_force_n = {fy}", 1)


def test_min_tension_at_or_above_the_smallest_upper_limit_is_a_file_error(tmp_path):
    """Per-tendon yield forces differ, so only the weak tendon is named, with its own limit.

    two-link-arm has f_y = 200 N (upper limit 200 N at delta = 1); 'elbow' gets 100 N, so its
    upper limit is 100 N and min_tension_n = 100 (equal: an empty range) must be rejected
    for 'elbow' alone, while 99.5 N is allowed.
    """
    base = _with_tendon_yield(GOOD_GENERIC, "elbow", 100.0)
    for tmin in (100.0, 150.0):
        path = tmp_path / f"tmin-{tmin:g}.toml"
        path.write_text(base.replace("delta = 1.0", f"delta = 1.0\nmin_tension_n = {tmin}", 1))
        with pytest.raises(ProblemFileError) as info:
            load_problem(str(path))
        msg = str(info.value)
        assert msg.startswith(f"{path}: [limits] key 'min_tension_n': ")
        assert f"(got {tmin})" in msg and "'elbow' (100 N)" in msg and "upper-left" not in msg
    ok = tmp_path / "tmin-ok.toml"
    ok.write_text(base.replace("delta = 1.0", "delta = 1.0\nmin_tension_n = 99.5", 1))
    lo, hi = load_problem(str(ok)).tension_bounds()
    assert np.all(lo < hi)


def test_with_limits_checks_min_tension_against_the_upper_limits(tmp_path):
    """Library use: the same text as the file error, without the file, as a ValueError.

    With f_y = 100 N, min_tension_n = 60 N is below the upper limit (1 + delta) f_y/2 at
    delta = 1 (100 N) and 0.5 (75 N) but not at delta = 0.1 (55 N): lowering delta alone must
    be rejected, and so must min_tension_n = 120 N at delta = 1.
    """
    path = tmp_path / "arm.toml"
    path.write_text(GOOD_GENERIC.replace("yield_force_n = 200.0", "yield_force_n = 100.0\nmin_tension_n = 60.0"))
    prob = load_problem(str(path))
    with pytest.raises(ValueError) as info:
        prob.with_limits(delta=0.1)
    msg = str(info.value)
    assert not isinstance(info.value, ProblemFileError) and str(path) not in msg
    assert msg.startswith("[limits] key 'min_tension_n': must be below the upper tension limit")
    assert "(got 60.0)" in msg and "(55 N)" in msg
    with pytest.raises(ValueError, match=r"'min_tension_n'.*\(got 120.0\)"):
        prob.with_limits(min_tension_n=120.0)
    assert prob.with_limits(delta=0.5).tension_bounds()[0][0] == 60.0  # upper 75 N: allowed


# ---------------------------------------------------------------------------------------
# cables whose ends coincide somewhere on the path
# ---------------------------------------------------------------------------------------
ZERO_LENGTH_CABLE = """
description = "cable anchor coincides with the bar tip at the start (zero-length cable)"
[model]
dimension = 2
[[model.anchors]]
name = "pin"
position_m = [0.0, 0.0]
[[model.anchors]]
name = "A"
position_m = [A_X, A_Y]
[[model.anchors]]
name = "B"
position_m = [0.0, 0.8]
[[model.anchors]]
name = "C"
position_m = [0.0, -0.8]
[[model.bars]]
name = "bar"
base = "pin"
length_m = 0.5
mass_kg = 1.0
[[model.tendons]]
name = "tb"
from = "bar.tip"
to = "B"
[[model.tendons]]
name = "ta"
from = "bar.tip"
to = "A"
[[model.tendons]]
name = "tc"
from = "bar.tip"
to = "C"
[limits]
yield_force_n = 10.0
[path]
kind = "joint-line"
start_deg = [0.0]
end_deg = [60.0]
"""


def _anchor_file(tmp_path: Path, radius_m: float, angle_deg: float) -> Path:
    """ZERO_LENGTH_CABLE with anchor A at polar (radius_m, angle_deg); the tip circle has radius 0.5."""
    th = np.radians(angle_deg)
    path = tmp_path / f"anchor-{radius_m!r}-{angle_deg!r}.toml"
    path.write_text(ZERO_LENGTH_CABLE.replace("A_X", repr(float(radius_m * np.cos(th))))
                    .replace("A_Y", repr(float(radius_m * np.sin(th)))))
    return path


def test_cable_with_coinciding_ends_at_a_path_end_is_a_file_error(tmp_path, capsys):
    """The robustness run's e15: anchor A = bar tip at s = 0 used to end in "SVD did not converge"."""
    path = tmp_path / "e15.toml"
    path.write_text(ZERO_LENGTH_CABLE.replace("A_X", "0.5").replace("A_Y", "0.0"))
    with pytest.raises(ProblemFileError) as info:
        load_problem(str(path))
    assert str(info.value) == (
        f"{path}: [model] tendon 'ta': its ends coincide at s = 0 (length 0 m; configuration "
        "bar.theta = 0 deg): the cable direction and G are undefined there")
    for cmd in ("show", "compare"):
        assert main([cmd, str(path), "--out", str(tmp_path)] if cmd == "compare" else [cmd, str(path)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "tendon 'ta': its ends coincide" in err


def test_cable_zero_between_samples_is_found_on_the_continuous_path(tmp_path):
    """A at 30.1 deg on the tip circle: the tip passes through it at s* = 30.1/60, between the
    201 samples (spacing 0.005 in s, nearest samples 0.5 and 0.505 where the cable is ~0.9 mm
    and ~1.7 mm long), so only the refinement on the continuous path can find it. The
    message prints s to 6 significant digits, hence the 1e-6 comparison with s*."""
    with pytest.raises(ProblemFileError, match=r"tendon 'ta': its ends coincide at s = 0\.501667 ") as info:
        load_problem(str(_anchor_file(tmp_path, 0.5, 30.1)))
    s_found = float(str(info.value).split("at s = ")[1].split(" ")[0])
    assert abs(s_found - 30.1 / 60) < 1e-6  # printed to 6 significant digits
    assert "configuration bar.theta = 30.1 deg" in str(info.value)


@pytest.mark.parametrize("radius_m", [0.5 + 1e-6, 0.5 - 1e-6, 0.45])
def test_short_but_nonzero_cable_is_accepted(tmp_path, radius_m):
    """Near misses (the tip passes 1 um, and 5 cm, from A) are valid files. Checked against
    the closed form: at s* = 30.1/60 the tip and A lie on one ray from the pin, at radii
    0.5 and r, so the cable is |r − 0.5| long there, and no shorter anywhere (the distance
    of a point on the tip circle to A); 1e-6 relative is the path's round-off at 1 um."""
    from tens_ocp.gridmap import map_eval

    prob = load_problem(str(_anchor_file(tmp_path, radius_m, 30.1)))
    i = prob.model.tendon_names.index("ta")
    at_star = float(np.asarray(prob.model.lengths(prob.path(30.1 / 60)[0])).ravel()[i])
    assert at_star == pytest.approx(abs(radius_m - 0.5), rel=1e-6)
    ell = map_eval(prob.model.lengths, prob.path.evaluate(np.linspace(0.0, 1.0, 20001))[0])[0][:, i, 0]
    assert ell.min() >= abs(radius_m - 0.5) * (1 - 1e-6)


def test_helix_mcmp_has_no_zero_length_cable():
    """Negative control of the cable check on the largest shipped network (21 cables along
    the helix deployment): the check finds nothing, and independently the shortest cable on
    2001 samples is 0.1732 m (measured), far above the 1e-9 m
    threshold. Its cost (~6 ms) is not asserted: timings belong in benchmarks."""
    import tens_ocp.problem as problem_module
    from tens_ocp.gridmap import map_eval

    prob = load_problem("helix-mcmp")
    assert problem_module._shortest_cable(prob.model, prob.path) is None
    L = map_eval(prob.model.lengths, prob.path.evaluate(np.linspace(0.0, 1.0, 2001))[0])[0]
    assert L[:, prob.model.cable_indices, 0].min() > 0.1


def test_model_part_errors_name_the_file_and_entry(tmp_path):
    """A cable with both ends on one node is refused by the model part itself (ModelError);
    the problem file reader must still name the file and the [[model.tendons]] entry."""
    f = tmp_path / "same-node.toml"
    text = ZERO_LENGTH_CABLE.replace('to = "A"', 'to = "bar.tip"').replace("A_X", "1.0").replace("A_Y", "0.0")
    f.write_text(text)
    with pytest.raises(ProblemFileError, match=r"same-node\.toml: \[\[model\.tendons\]\] #2 'ta': .*same node"):
        load_problem(str(f))
