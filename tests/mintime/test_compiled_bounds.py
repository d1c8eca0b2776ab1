"""Compiled acceleration bounds and DOP853 tries of the phase-plane solver
(:mod:`tens_ocp.mintime.compiled_bounds`).

Independent references: the exact polygons of the region module (numpy, a different
formula path: normalized rows, per-sign splits), scipy's own DOP853 step on a right-hand
side built from them, and whole solves with the compiled steps switched off.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import DOP853, solve_ivp
from scipy.integrate._ivp.rk import Dop853DenseOutput, rk_step  # one step's stages, its interpolant

from tens_ocp.mintime import solve
from tens_ocp.mintime.common import region_of
from tens_ocp.mintime.compiled_bounds import ROW_C, CompiledBounds
from tens_ocp.problem import load_problem
from tens_ocp.region import top_of

SMALL = ["pulley-link", "tensegrity-link", "two-link-arm", "two-link-pulley-arm"]
DATA = Path(__file__).parent / "data"


def _problems():
    """The named n ≤ 2 problems and variants with other limits and allocation centre."""
    out = [(name, load_problem(name)) for name in SMALL]
    out.append(("two-link-arm delta 0.6", load_problem("two-link-arm").with_limits(delta=0.6)))
    out.append(("tensegrity-link delta 0.3", load_problem("tensegrity-link").with_limits(delta=0.3)))
    out.append(("two-link-pulley-arm allocation 2", load_problem("two-link-pulley-arm").with_limits(allocation="2")))
    return out


def _allocation_2():
    """Allocation "2" (rows from G⁺, :func:`_rows_allocation_2`) on one, two and three
    coordinates: the 1-DOF link (v₂ = 0 there: every top is infinite), the pulley arm, and
    a three-link arm on a spline (``data/arm3-spline-knot-kink.toml``, whose tops are mostly
    flagged: two tendons' rows are parallel to round-off, the tops' unsure case)."""
    return [("tensegrity-link", load_problem("tensegrity-link").with_limits(allocation="2")),
            ("two-link-pulley-arm", load_problem("two-link-pulley-arm").with_limits(allocation="2")),
            ("arm3-spline-knot-kink", load_problem(str(DATA / "arm3-spline-knot-kink.toml")))]


_POINT_CASES = _problems() + [(f"{label} allocation 2", prob) for label, prob in _allocation_2()]


@pytest.mark.parametrize("label, prob", _POINT_CASES, ids=[p[0] for p in _POINT_CASES])
def test_point_bounds_equal_the_exact_polygon(label, prob):
    """At random (s, b) with b up to 1.5× the MVC (above it the bounds cross, lo > hi, and
    are still compared), the compiled bounds equal the exact polygon's to round-off
    (measured ≤ 2e-14 relative, ≤ 4.3e-14 with allocation "2", whose G⁺ comes from the
    normal equations here and from an SVD there; 1e-12 allows for the normalization of
    the exact rows). At least 95 % of the points are answered (measured: all), so the
    check is not vacuous."""
    region = region_of(prob)
    fast = CompiledBounds.for_region(region)
    assert fast is not None
    rng = np.random.default_rng(7)
    answered = 0
    for _ in range(300):
        s = float(rng.uniform())
        hp = region.halfplanes(s)
        b_max = top_of(hp).b_max
        b = float(rng.uniform(0.0, 1.5 * b_max if np.isfinite(b_max) else 10.0))
        got = fast.point(s, b)
        if got is None:
            continue
        answered += 1
        lo, hi = hp.accel_bounds(b)
        scale = 1.0 + abs(lo) + abs(hi)
        assert abs(got[0] - lo) <= 1e-12 * scale and abs(got[1] - hi) <= 1e-12 * scale, (s, b, got, (lo, hi))
    assert answered >= 285


@pytest.mark.parametrize("label, prob", _problems(), ids=[p[0] for p in _problems()])
def test_tops_equal_the_exact_polygon(label, prob):
    """The compiled MVC and a-range at the top against :func:`top_of` on the exact polygon
    at 400 random points: measured ≤ 1.5e-13 relative for b_max and ≤ 3.3e-12 for the
    a-range (the two-link arm: the top's a moves with b by β/α, which amplifies b_max's
    round-off); 1e-11 allows for that. An infinite MVC (no pair bounds b: the 1-DOF links
    with v₂ = 0) must be infinite in both, with NaN a-ranges. At least 95 % answered."""
    fast = CompiledBounds.for_region(region_of(prob))
    s = np.random.default_rng(11).uniform(0.0, 1.0, 400)
    b, lo, hi, flagged = fast.tops(s)
    assert (~flagged).sum() >= 380
    region = region_of(prob)
    for k in np.nonzero(~flagged)[0]:
        top = top_of(region.halfplanes(float(s[k])))
        if not np.isfinite(top.b_max):
            assert b[k] == top.b_max and np.isnan(lo[k]) and np.isnan(hi[k])
            continue
        assert b[k] == pytest.approx(top.b_max, rel=1e-11)
        scale = 1.0 + abs(top.a_lo) + abs(top.a_hi)
        assert abs(lo[k] - top.a_lo) <= 1e-11 * scale and abs(hi[k] - top.a_hi) <= 1e-11 * scale


def test_special_cases_are_flagged_to_the_exact_polygon(arm_clamped):
    """u = 0 at a zero-inertia end (every row a velocity limit), and speed² below zero:
    the compiled bounds decline, the exact polygon answers (compared in the solve below)."""
    fast = CompiledBounds.for_region(region_of(arm_clamped))
    assert fast.point(0.0, 0.1) is None and fast.point(1.0, 0.1) is None
    assert fast.point(0.5, -1e-3) is None
    assert fast.point(0.5, 0.1) is not None
    assert fast.tops(np.array([0.0, 1.0]))[3].all() and not fast.tops(np.array([0.5]))[3].any()
    helix = load_problem("helix-mcmp")
    assert CompiledBounds.for_region(region_of(helix)) is None  # allocation "inf", n ≥ 3
    assert CompiledBounds.for_region(region_of(helix.with_limits(allocation="2"))) is None  # n = 12 > 6


@pytest.mark.parametrize("name, which", [("two-link-arm", "max"), ("two-link-pulley-arm", "min"),
                                         ("tensegrity-link", "max")])
def test_one_try_equals_scipys_dop853_step_on_the_exact_polygons(name, which):
    """One compiled try against scipy's DOP853 taking the same step (first_step = max_step
    = h, tolerances loose enough to accept it) on a right-hand side from the exact
    polygons: the same step end to round-off (measured ≤ 6e-15 relative), and the margin
    min(a_hi − a_lo, b) there as the exact polygon's (round-off). The error norm,
    which steers every step, against scipy's estimate from its own stages (``rk_step``
    and ``_estimate_error_norm``) on a 10× longer step, where it is 1.8, 1.2e8 and 4.3
    (on the short one, 1e-7, it is round-off: the two differ by ~1e-9 absolutely):
    measured ≤ 5e-8 relative."""
    region = region_of(load_problem(name))
    fast = CompiledBounds.for_region(region)
    pick = 1 if which == "max" else 0

    def rhs(s, y):
        return [2.0 * region.halfplanes(s).accel_bounds(y[0])[pick]]

    s0, b0, h = 0.3, min(0.2 * top_of(region.halfplanes(0.3)).b_max, 1.0), 0.02  # the MVC may be inf
    h = h if which == "max" else -h
    f0 = rhs(s0, [b0])[0]
    K, y_new, err, margin, width, used, F = fast.step(s0, b0, f0, h, which, 1e-10, 1e-12)
    ref = solve_ivp(rhs, (s0, s0 + h), [b0], method="DOP853", first_step=abs(h), max_step=abs(h),
                    rtol=1e-2, atol=1e-2, dense_output=True)
    assert ref.t[1] == pytest.approx(s0 + h, abs=1e-15)
    assert y_new == pytest.approx(ref.y[0, 1], rel=1e-13)
    # the dense output from the compiled coefficients, inside the step, as scipy's own
    inside = s0 + h * np.array([0.1, 0.5, 0.9])
    dense = Dop853DenseOutput(s0, s0 + h, np.array([b0]), F)
    assert dense(inside)[0] == pytest.approx(ref.sol(inside)[0], rel=1e-13)
    assert K[0, 0] == f0
    lo, hi = region.halfplanes(s0 + h).accel_bounds(y_new)  # the margin at the step end, exactly
    assert margin == pytest.approx(min(hi - lo, y_new), rel=1e-12, abs=1e-12 * (1 + abs(hi)))
    # the rows' bounds on the followed side (the kink hints): their extreme at the start
    # (s0, b0) and at the end (s0 + h, y_new) is the exact polygon's bound there, and the
    # width its a-range (round-off, as the bounds above)
    for col, (s_at, b_at) in ((0, (s0, b0)), (int(np.argmax(ROW_C)), (s0 + h, y_new))):
        lo, hi = region.halfplanes(s_at).accel_bounds(b_at)
        extreme = used[:, col].min() if which == "max" else used[:, col].max()
        assert extreme == pytest.approx(hi if which == "max" else lo, rel=1e-12, abs=1e-12)
        assert width[col] == pytest.approx(hi - lo, rel=1e-12, abs=1e-12 * (1 + abs(hi)))
    h = 10 * h
    err = fast.step(s0, b0, f0, h, which, 1e-10, 1e-12)[2]
    stepper = DOP853(rhs, s0, [b0], s0 + h, first_step=abs(h), rtol=1e-10, atol=1e-12)
    K_ref = np.zeros((stepper.n_stages + 1, 1))
    y_ref, _ = rk_step(stepper.fun, s0, np.array([b0]), np.array([f0]), h, stepper.A, stepper.B, stepper.C, K_ref)
    scale = 1e-12 + np.maximum(abs(b0), np.abs(y_ref)) * 1e-10
    assert err > 1.0 and err == pytest.approx(stepper._estimate_error_norm(K_ref, h, scale), rel=1e-6)


@pytest.mark.parametrize("name", SMALL + ["arm-clamped"] + [f"{label} allocation 2" for label, _ in _allocation_2()])
def test_compiled_and_exact_steps_give_the_same_solution(name, arm_clamped):
    """The whole solve with and without compiled steps: the same switching structure and
    T to 1e-9 relative (both integrate at rtol 1e-10; the step sizes differ by round-off
    only; measured ≤ 1e-12 on the named problems, ≤ 1.4e-11 with allocation "2", the
    three-link arm's 461 flagged tops on the exact polygons). The clamped arm's end stages
    take the exact path (flagged)."""
    if name == "arm-clamped":
        prob = arm_clamped
    elif name.endswith(" allocation 2"):
        prob = dict(_allocation_2())[name.removesuffix(" allocation 2")]
    else:
        prob = load_problem(name)
    fast = solve(prob, method="phase-plane", grid=200)
    exact = solve(prob, method="phase-plane", grid=200, compiled=False)
    assert fast.ok and exact.ok, (fast.message, exact.message)
    assert fast.T == pytest.approx(exact.T, rel=1e-9)
    assert [p.kind for p in fast.switching_points] == [p.kind for p in exact.switching_points]
    assert fast.stats["compiled_steps"] > 0 and exact.stats["compiled_steps"] == 0
    if name == "arm-clamped":
        assert fast.stats["flagged_queries"] > 0


def test_row_switches_of_a_compiled_try():
    """Kinks of a compiled try from its rows' bounds (:func:`_row_switches`), against closed
    forms: from above the bounds 1 + s and 3 − s cross at s = 1 (their difference is linear
    in s, so the interpolated switch is exact) with the bound's slope jumping by 2; the
    a-range 1.2 − s closes at the MVC, s = 1.2, where the right-hand side turns to the
    midpoint (slope jump half the width's, 0.5) and the walk ends. From below (the bounds
    negated) the same. One row throughout and inside: nothing."""
    from tens_ocp.mintime.phase_plane import _row_switches

    s = 0.5 + ROW_C * 1.0  # a try of h = 1 from s = 0.5
    used = np.vstack([1.0 + s, 3.0 - s])
    width = 1.2 - s
    def switches(*args):
        return np.array(_row_switches(*args)).ravel()

    assert switches(s, width, used, "max") == pytest.approx([1.0, 2.0, 1.2, 0.5], rel=1e-14)
    assert switches(s, width, -used, "min") == pytest.approx([1.0, 2.0, 1.2, 0.5], rel=1e-14)
    assert _row_switches(s, np.ones_like(s), np.vstack([1.0 + s, 9.0 - s]), "max") == []
    back = 1.5 - ROW_C * 1.0  # a backward try over the same stretch: the switch from its start
    assert switches(back, np.ones_like(back), np.vstack([1.0 + back, 3.0 - back]), "max") == \
        pytest.approx([1.0, 2.0], rel=1e-14)


def test_compiled_kink_retries_converge_to_plain_step_control(monkeypatch):
    """The pulley arm's curves cross kinks of s̈'s bound (the bounding tendon changes) and
    the MVC: the compiled tries are retried up to them, and T converges with the
    tolerance to plain error-estimate step control on the exact polygons at rtol 1e-13
    (``compiled=False``: no kink handling), the independent reference: within a few rtol
    at the default 1e-10 (DOP853's global error; measured 1.2e-12) and to 1e-12 at rtol
    1e-12 (measured 1e-14). The retries save tries: fewer than plain step control's at
    the same tolerance (measured 101 against 152)."""
    prob = load_problem("two-link-pulley-arm")
    default = solve(prob, method="phase-plane", grid=200)
    tight = solve(prob, method="phase-plane", grid=200, rtol=1e-12, atol=1e-14)
    ref = solve(prob, method="phase-plane", grid=200, rtol=1e-13, atol=1e-15, compiled=False)
    assert default.ok and tight.ok and ref.ok
    assert default.stats["kink_retries"] > 0
    assert default.T == pytest.approx(ref.T, rel=5e-10)
    assert tight.T == pytest.approx(ref.T, rel=1e-12)
    from tens_ocp.mintime.phase_plane import _PredictingDOP853

    with monkeypatch.context() as m:  # no kink retries: the error estimate's step control alone
        m.setattr(_PredictingDOP853, "_to_kink", staticmethod(lambda *a: None))
        without = solve(prob, method="phase-plane", grid=200)
    assert default.stats["compiled_steps"] < without.stats["compiled_steps"]


def test_allocation_2_rows_against_an_svd_and_the_conditioning_flag():
    """The allocation-"2" rows (:func:`_rows_allocation_2`) at random data with G of set
    condition numbers, against the region module's formula computed with numpy's SVD
    pseudo-inverse (``t = G⁺τ + (I − G⁺G) t_d`` within ``t_mid ± r``): equal to 1e-12 of
    the rows' size at cond(G) = 10 (the normal equations' round-off ~ε cond²: measured
    ~1e-15), and the flag raised at cond(G) = 1e3 and 1e6 (≥ 316, where that round-off
    would pass 2e-11), and at rank loss; not at cond(G) = 10."""
    from tens_ocp.mintime.compiled_bounds import _rows_allocation_2

    rng = np.random.default_rng(5)
    for n, m in ((2, 4), (3, 6)):
        fn = _rows_allocation_2(n, m)
        for cond, flagged in ((10.0, False), (1e3, True), (1e6, True), (np.inf, True)):
            U, _ = np.linalg.qr(rng.normal(size=(n, n)))
            V, _ = np.linalg.qr(rng.normal(size=(m, n)))
            sv = np.geomspace(1.0, 1.0 / cond, n) if np.isfinite(cond) else np.r_[np.ones(n - 1), 0.0]
            G = U @ np.diag(sv) @ V.T
            u, v2, v0 = (rng.normal(size=n) for _ in range(3))
            t_mid, r, t_d = rng.uniform(2, 4, m), rng.uniform(0.5, 1, m), rng.uniform(2, 4, m)
            al, be, ga, fl = (np.asarray(x).ravel() for x in fn(u, v2, v0, G, t_mid, r, t_d))
            assert bool(fl[0]) is flagged, (n, cond)
            if flagged:
                continue
            Gp = np.linalg.pinv(G)
            c, d = Gp @ u, Gp @ v2
            e = Gp @ v0 + (np.eye(m) - Gp @ G) @ t_d
            ref = (np.r_[c, -c], np.r_[d, -d], np.r_[t_mid + r - e, e - t_mid + r])
            for got, want in zip((al, be, ga), ref):
                np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())
