"""The phase-plane solver's region oracle (allocation "inf", n ≥ 3): which answers it
certifies, and which deferred certifications it drops.

Checked against the exact polygons (region.halfplanes_from, built by LPs) and against the
definition of the queries' certification points.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tens_ocp.mintime.common import make_region
from tens_ocp.mintime.phase_plane import _bounds_query, _Oracle
from tens_ocp.problem import load_problem
from tens_ocp.region import HalfPlanes, top_of


def _square() -> HalfPlanes:
    """−1 ≤ a ≤ 2, 0 ≤ b ≤ 3 (rows normalized)."""
    return HalfPlanes(np.array([1.0, -1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0, -1.0]),
                      np.array([2.0, 1.0, 3.0, 0.0]))


def test_bounds_query_certifies_only_the_bound_a_curve_uses():
    """A maximum-acceleration curve uses hi only: its query certifies the one point
    (hi, b); a minimum one (lo, b); the events' query both; above the polygon nothing."""
    hp = _square()
    for which, points in ((None, [[-1.0, 1.0], [2.0, 1.0]]), ("max", [[2.0, 1.0]]), ("min", [[-1.0, 1.0]])):
        (lo, hi), pts = _bounds_query(1.0, which)(hp)
        assert (lo, hi) == (-1.0, 2.0)
        np.testing.assert_array_equal(pts, points)
    assert _bounds_query(4.0, "max")(hp)[1] is None  # b above 3: outside, nothing to certify


def test_bounds_query_with_one_side_unbounded():
    """No lower bound (a ≤ 2 only): "max" still certifies (2, b); "min" and both sides
    ask the exact polygon (an empty point set)."""
    hp = HalfPlanes(np.array([1.0, 0.0]), np.array([0.0, -1.0]), np.array([2.0, 0.0]))
    np.testing.assert_array_equal(_bounds_query(1.0, "max")(hp)[1], [[2.0, 1.0]])
    assert _bounds_query(1.0, "min")(hp)[1].shape == (0, 2)
    assert _bounds_query(1.0)(hp)[1].shape == (0, 2)


def test_rejected_try_queries_are_dropped_and_accepted_ones_certified():
    """Deferred queries of a rejected Runge–Kutta try are dropped (begin_try(retry=True));
    those of the first try and of the accepted retry stay pending, and checking them
    certifies answers that equal the exact polygon's bounds."""
    prob = load_problem("helix-mcmp")
    region, g, _ = make_region(prob, np.linspace(0, 1, 11))
    exact = {k: region.halfplanes_from(g.u[k], g.v2[k], g.v0[k], g.G[k]) for k in (3, 4, 5, 6)}
    oracle = _Oracle(region)
    oracle.defer(True)
    s = np.linspace(0, 1, 11)
    b = {k: 0.5 * top_of(hp).b_max for k, hp in exact.items()}
    oracle.begin_try(retry=False)
    first = oracle.accel(s[3], b[3], "max")
    oracle.begin_try(retry=True)  # the first try was rejected: its query is dropped
    assert len(oracle._pending) == 0
    answers = {k: oracle.accel(s[k], b[k], "max") for k in (4, 5)}
    oracle.begin_try(retry=True)  # rejected again
    for _round in range(6):  # the accepted try, asked again after each failed check (a rewind)
        oracle.begin_try(retry=False)
        answers = {k: oracle.accel(s[k], b[k], "max") for k in (5, 6)}
        assert len(oracle._pending) == 2
        if oracle.check(final=True) is None:
            break
    else:
        raise AssertionError("the answers were never certified")
    assert oracle.certified_queries == 2
    for k, a in answers.items():
        assert abs(a - exact[k].accel_bounds(b[k])[1]) <= 1e-9 * max(1.0, abs(a))
    # the dropped answer was never certified (with the facets known then it is an outer,
    # too-large bound here): it only chose a step size in the solver
    assert first >= exact[3].accel_bounds(b[3])[1] - 1e-9 * max(1.0, abs(first))


def _two_rows(s: float) -> HalfPlanes:
    """A candidate polygon of two facets: s̈ ≤ 1 + s (facet 0) and s̈ ≤ 3 − s (facet 1)
    from above, s̈ ≥ −10 and s̈ ≥ −4 − s from below, and b ≥ 0 (rows normalized, laid out
    as the region's: the facets' +y rows, their −y rows, then b ≥ 0)."""
    hp = HalfPlanes(np.array([1.0, 1.0, -1.0, -1.0, 0.0]), np.array([0.0, 0.0, 0.0, 0.0, -1.0]),
                    np.array([1.0 + s, 3.0 - s, 10.0, 4.0 + s, 0.0]))
    object.__setattr__(hp, "_subs", np.array([[0, 1], [2, 3]]))
    return hp


def test_kink_is_where_the_bounding_row_changes():
    """_Oracle.kinks on a try whose stage points cross the switch of the bounding row:
    from above the bounds 1 + s and 3 − s cross at s = 1 (their difference is linear, so the
    interpolated switch is exact), forward and backward; from below, −10 and −4 − s at
    s = 6; with the jumps of the bound's slope there, 2 and 1. No change within the try:
    None. Checked against these closed forms."""
    prob = load_problem("helix-mcmp")
    region, _, _ = make_region(prob, np.linspace(0, 1, 3))
    oracle = _Oracle(region)

    def ask(start, stages, which):
        oracle._cand[start] = (region.facet_version, _two_rows(start), None)
        oracle._log = [(x, 0.5, _two_rows(x)) for x in stages]
        found = oracle.kinks(start, 0.5, which)
        assert len(found) <= 1  # one switch in these rows
        return found[0] if found else None

    # (switch, jump of the bound's slope): 1 + s against 3 − s jump by 2, −10 against −4 − s by 1
    assert ask(0.5, [0.8, 0.6, 1.5, 1.2], "max") == pytest.approx((1.0, 2.0), rel=1e-15)
    assert ask(2.0, [4.0, 5.0, 7.0], "min") == pytest.approx((6.0, 1.0), rel=1e-15)
    assert ask(0.5, [0.6, 0.7, 0.9], "max") is None  # facet 0 bounds the whole try
    assert ask(3.0, [2.5, 2.0, 0.5], "max") == pytest.approx((1.0, 2.0), rel=1e-15)  # a backward try


def test_kink_retries_on_a_helix_converge_to_plain_step_control(monkeypatch):
    """A 4-cell helix (16 coordinates, 28 tendons), whose certified curves cross many
    kinks of s̈'s bound: some tries are retried up to a kink, and T converges with the
    tolerance to the solution of plain error-estimate step control (no kink handling) at
    rtol 1e-12, the independent reference: within a few rtol at the default 1e-10 (the
    global error of DOP853; measured 1.3e-10) and to 3e-11 at rtol 1e-12 (measured 6e-12;
    accepting steps over weak kinks had left it 5.9e-11 off, no better than at 1e-10)."""
    import copy
    import tomllib

    from tens_ocp.mintime import solve
    from tens_ocp.mintime.phase_plane import _Oracle
    from tens_ocp.problem import problem_from_dict

    base = tomllib.loads((Path(__file__).resolve().parents[2] / "problems" / "helix-mcmp.toml").read_text())
    d = copy.deepcopy(base)
    d["model"]["parameters"]["cells"] = d["path"]["cells"] = 4

    def T(**kw):
        sol = solve(problem_from_dict(d, name="helix-4"), grid=200, **kw)
        assert sol.ok, sol.message
        return sol

    default, tight = T(), T(rtol=1e-12, atol=1e-14)
    assert 0 < default.stats["kink_retries"] < default.stats["certified_tries"]
    with monkeypatch.context() as m:
        m.setattr(_Oracle, "kinks", lambda self, *a: (self._log.clear(), [])[1])
        ref = T(rtol=1e-12, atol=1e-14).T
    assert default.T == pytest.approx(ref, rel=5e-10)
    assert tight.T == pytest.approx(ref, rel=3e-11)


def test_strip_polygons_are_certified_not_rebuilt_by_lps():
    """A free bar on a joint line: M is constant and q″ = 0, so v₂ = 0 and every polygon
    is a strip (s̈ bounded, ṡ² free). The grid's tops (b_max = inf) are certified from
    the strip's section at b = 0 instead of two LPs per point, and equal the exact
    polygons' (region.halfplanes_from, the reference); T agrees with the convex method at
    N = 2000 (measured +9.6e-7, +3.3e-7, +1.1e-7 at N = 1000, 2000, 4000: 3e-6 is a
    factor 9 over N = 2000's)."""
    from tens_ocp.mintime import solve
    from tens_ocp.region import top_of

    prob = load_problem(str(Path(__file__).parent / "data" / "free-bar-line.toml"))
    grid = np.linspace(0.0, 1.0, 41)
    sol = solve(prob, grid=41)
    assert sol.ok, sol.message
    _, _, polys = make_region(prob, grid)
    assert all(top_of(hp).b_max == np.inf for hp in polys)
    np.testing.assert_array_equal(sol.mvc, np.full(41, np.inf))
    assert sol.stats["lp_count"] <= 10  # the first polygons' LPs only (it was 2 per grid point)
    assert sol.T == pytest.approx(solve(prob, method="convex", grid=2000).T, rel=3e-6)


def test_zero_inertia_ends_of_a_three_coordinate_model():
    """The free bar on a clamped spline (``data/free-bar-clamped.toml``): q′ = 0 at both
    ends, where every row of the polygon bounds ṡ² alone and its top has no bound on s̈.
    The certified tops there had been certified at s̈ = ±inf (τ = NaN: a ValueError from
    the allocation); such a point is now left to the exact polygon. T against the convex
    method (independent, Ipopt on the path-domain NLP) at N = 1000 and 4000: measured
    1.8e-7 and 1.6e-8 apart (order 1.7), so 2e-6 at N = 1000 is a factor 10 over it. No
    warning either (the MVC is unbounded next to an interior minimum there, which the
    minima check's Brent search had met as inf)."""
    import warnings

    from tens_ocp.mintime import solve

    prob = load_problem(str(Path(__file__).parent / "data" / "free-bar-clamped.toml"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sol = solve(prob, grid=200)
    assert sol.ok, sol.message
    assert sol.T == pytest.approx(solve(prob, method="convex", grid=1000).T, rel=2e-6)
    # at rtol 1e-12 the backward curve stops at s = 1.04e-6, 4.3e-6 below the MVC of
    # 4.7e12 there (the polygons' round-off next to the end), which a least-speed test with
    # a 1e-6 gap had called infeasible; the same T as at the default tolerance (measured
    # 2.5e-11 apart, 1e-9 being the default rtol 1e-10 with a margin)
    tight = solve(prob, grid=200, rtol=1e-12, atol=1e-14)
    assert tight.ok, tight.message
    assert tight.T == pytest.approx(sol.T, rel=1e-9)


def test_many_certified_tops_equal_the_exact_polygons_tops():
    """``_Oracle.tops_many`` at many points of a three-coordinate model certifies them
    together (one batched allocation a round): the MVC and the a-range at its top equal
    the exact polygons' (``region.halfplanes_from``, support-function LPs) to 1e-8
    relative, the certification's allowance (tensions within 1e-9 of their range beyond
    a limit) with a margin; and where some polygons are empty (a free bar that gravity
    pulls beyond its cables' capacity for s in ~[0.26, 0.72]) it raises _NoTensions at the
    first such point in the order asked, as a point-by-point loop would."""
    from tens_ocp.mintime.phase_plane import _NoTensions

    prob = load_problem(str(Path(__file__).parent / "data" / "arm3-cables-mvc-sliver.toml"))
    region, _, _ = make_region(prob, np.linspace(0, 1, 11))
    s = np.linspace(0.05, 0.95, 13)
    oracle = _Oracle(region)
    b, lo, hi = oracle.tops_many(s)
    assert oracle.certified_queries > 0  # the batch certified (measured: all 13), not only exact polygons
    for k, x in enumerate(s):
        top = top_of(region.halfplanes_from(*region.dynamics.at(float(x))))
        scale = max(abs(top.a_lo), abs(top.a_hi))
        assert b[k] == pytest.approx(top.b_max, rel=1e-8)
        assert abs(lo[k] - top.a_lo) <= 1e-8 * scale and abs(hi[k] - top.a_hi) <= 1e-8 * scale

    prob = load_problem(str(Path(__file__).parent / "data" / "free-bar-sag.toml"))
    region, _, _ = make_region(prob, np.linspace(0, 1, 11))
    with pytest.raises(_NoTensions) as err:
        _Oracle(region).tops_many(np.array([0.1, 0.2, 0.5, 0.4, 0.9]))
    assert err.value.s == 0.5
