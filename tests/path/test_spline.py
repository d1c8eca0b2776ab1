"""joint-spline paths: checked against finite differences, scipy's CubicSpline and the
defining properties of a C² interpolating cubic spline."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from tens_ocp.errors import PathError
from tens_ocp.gridmap import map_eval
from tens_ocp.path import joint_line, joint_spline

RNG = np.random.default_rng(4)
WAYPOINTS = RNG.uniform(-2.0, 2.0, size=(5, 3))  # 5 waypoints of a 3-coordinate model
CASES = [
    ("uniform", "natural"),
    ("chord-length", "natural"),
    ("uniform", "clamped"),
    ((0.0, 0.1, 0.45, 0.7, 1.0), "clamped"),
]


def interior_points(knots: np.ndarray, margin: float, count: int = 41) -> np.ndarray:
    """Points of (0, 1) at least ``margin`` away from every knot (FD stencils stay in one piece)."""
    s = np.linspace(0.0, 1.0, count * 4)
    keep = np.min(np.abs(s[:, None] - knots[None, :]), axis=1) > margin
    return s[keep][::4]


@pytest.mark.parametrize("knots,end", CASES)
def test_derivatives_match_central_differences(knots, end):
    path = joint_spline(WAYPOINTS, knots, end)
    # Within one piece q is a cubic, so the central difference errors are exact:
    # (q(s+h) − q(s−h))/2h − q′ = h² q‴/6 and the second difference has no truncation
    # error at all (q⁗ = 0). |q‴| ≲ 2e4 for these waypoints, so with h1 = 1e-5 the
    # first is ≲ 4e-7; round-off is ~eps·|q|/h1 ≈ 1e-10 and ~4 eps·|q|/h2² ≈ 2e-9 for
    # h2 = 1e-3. Tolerances 1e-6 cover both with margin.
    h1, h2 = 1e-5, 1e-3
    s = interior_points(path.knots, margin=2 * h2)
    q, dq, ddq = path.evaluate(s)
    fd1 = (path.evaluate(s + h1)[0] - path.evaluate(s - h1)[0]) / (2 * h1)
    fd2 = (path.evaluate(s + h2)[0] - 2 * q + path.evaluate(s - h2)[0]) / h2**2
    np.testing.assert_allclose(dq, fd1, atol=1e-6, rtol=0)
    np.testing.assert_allclose(ddq, fd2, atol=1e-6, rtol=0)


@pytest.mark.parametrize("knots,end", CASES)
def test_passes_through_waypoints_and_matches_scipy(knots, end):
    path = joint_spline(WAYPOINTS, knots, end)
    # interpolation: the piece starting at s_k evaluates to q_k exactly at τ = 0; only
    # s = 1 is reached at the end of the last piece (a few ulps of |q| ≤ 2 of round-off)
    np.testing.assert_allclose(path.evaluate(path.knots)[0], WAYPOINTS, atol=1e-13, rtol=0)
    # independent reference: scipy's CubicSpline with the same knots and end condition
    ref = CubicSpline(path.knots, WAYPOINTS, bc_type=end)
    s = np.linspace(-0.05, 1.05, 113)  # also the cubic extrapolation beyond [0, 1]:
    # through the CasADi Function (evaluate() refuses s outside [0, 1], a user error)
    q, dq, ddq = (o[:, :, 0] for o in map_eval(path.function, s))
    # two round-off-level evaluations of the same cubic: |q″| ≲ 1.3e3, so ~1e-12 each
    for order, val in enumerate((q, dq, ddq)):
        np.testing.assert_allclose(val, ref(s, order), atol=1e-11, rtol=0)


@pytest.mark.parametrize("knots,end", CASES)
def test_second_derivative_is_continuous_at_the_knots(knots, end):
    path = joint_spline(WAYPOINTS, knots, end)
    d = 1e-9
    inner = path.knots[1:-1]
    left = path.evaluate(inner - d)
    right = path.evaluate(inner + d)
    # Across 2d a C² function changes q, q′, q″ by at most 2d times the largest |q′|,
    # |q″|, |q‴| (taken from scipy's spline, an independent reference), ≲ 4e-5 here;
    # twice that plus round-off bounds the difference. A spline that was only C¹ (C⁰)
    # would instead jump by O(|q″|) (O(|q′|)), i.e. 1 to 1000 for these waypoints.
    ref = CubicSpline(path.knots, WAYPOINTS, bc_type=end)
    fine = np.linspace(0.0, 1.0, 4001)
    for order in (0, 1, 2):
        bound = 2 * (2 * d) * np.max(np.abs(ref(fine, order + 1))) + 1e-12
        np.testing.assert_allclose(left[order], right[order], atol=bound, rtol=0)
    # q‴ (the slope of q″, constant on each piece) does jump: this is a genuine piecewise
    # cubic, so the continuity above is not trivially that of a single polynomial
    h = 1e-4
    slope_left = (path.evaluate(inner - h)[2] - path.evaluate(inner - 2 * h)[2]) / h
    slope_right = (path.evaluate(inner + 2 * h)[2] - path.evaluate(inner + h)[2]) / h
    assert np.max(np.abs(slope_right - slope_left)) > 1.0


def test_end_conditions():
    natural = joint_spline(WAYPOINTS, "uniform", "natural")
    clamped = joint_spline(WAYPOINTS, "uniform", "clamped")
    # evaluated exactly at the ends: the coefficients make these zero up to round-off of
    # the tridiagonal solve (|c| ~ 1e2, eps·1e2·condition ≈ 1e-13)
    np.testing.assert_allclose(natural(np.array([0.0, 1.0]), 2), 0.0, atol=1e-11)
    np.testing.assert_allclose(clamped(np.array([0.0, 1.0]), 1), 0.0, atol=1e-11)


def test_chord_length_knots_follow_the_waypoint_polygon():
    path = joint_spline(WAYPOINTS, "chord-length")
    seg = np.linalg.norm(np.diff(WAYPOINTS, axis=0), axis=1)
    np.testing.assert_allclose(np.diff(path.knots), seg / seg.sum(), rtol=1e-14)


def test_two_natural_waypoints_give_the_straight_line():
    q0, q1 = np.array([0.2, -1.0]), np.array([1.4, 0.5])
    s = np.linspace(0.0, 1.0, 11)
    spline, line = joint_spline([q0, q1]), joint_line(q0, q1)
    for a, b in zip(spline.evaluate(s), line.evaluate(s)):
        np.testing.assert_allclose(a, b, atol=1e-15)  # both are q0 + s (q1 − q0)


BAD = [
    ([[0.0, 1.0]], {}, r"at least 2 waypoints"),
    ([[0.0, 1.0], [0.0, 1.0], [1.0, 2.0]], {}, r"waypoints 0 and 1 \(0-based\) are the same configuration"),
    ([[0.0, 1.0], [1.0]], {}, r"rectangular list of numbers"),
    ([[0.0, np.nan], [1.0, 2.0]], {}, r"finite"),
    ([[0.0], [1.0]], {"knots": "centripetal"}, r"knots must be one of 'uniform', 'chord-length'"),
    ([[0.0], [1.0], [2.0]], {"knots": (0.0, 1.0)}, r"3 waypoints need 3 knots"),
    ([[0.0], [1.0], [2.0]], {"knots": (0.0, 0.7, 0.7)}, r"must start at 0 and end at 1"),
    ([[0.0], [1.0], [2.0], [3.0]], {"knots": (0.0, 0.7, 0.5, 1.0)}, r"strictly increasing"),
    ([[0.0], [1.0]], {"end_condition": "periodic"}, r"end_condition must be one of 'natural', 'clamped'"),
]


@pytest.mark.parametrize("waypoints,kw,pattern", BAD)
def test_bad_input_raises_path_error(waypoints, kw, pattern):
    with pytest.raises(PathError, match=pattern):
        joint_spline(waypoints, **kw)


@pytest.mark.parametrize("s, match", [([], "empty"), (1.5, r"lie in \[0, 1\]"), (-0.1, r"lie in \[0, 1\]"),
                                      (float("nan"), "finite")])
def test_evaluation_outside_the_path_is_refused(s, match):
    """s outside [0, 1] (beyond 1e-6 of round-off), NaN or nothing: a clear error, not a
    silent extrapolation or a CasADi 'degenerate map' message."""
    path = joint_spline(WAYPOINTS, *CASES[0])
    with pytest.raises(ValueError, match=match):
        path(s)
