"""Admissible (s̈, ṡ²) polygons: every representation against an independent LP.

The reference decides membership of a point (a, b) directly: is there t in the box
with G t = u a + v2 b + v0 (allocation "inf"), or is the fixed η₂* allocation inside the
box (allocation "2")? It is checked at random points near the polygon boundary.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from tens_ocp.linalg import range_and_null_space
from tens_ocp.mintime.common import make_region, region_of
from tens_ocp.problem import load_problem
from tens_ocp.region import HalfPlanes, top_of

RNG = np.random.default_rng(11)


def lp_member(u, v2, v0, G, lo, hi, a, b) -> bool:
    res = linprog(np.zeros(G.shape[1]), A_eq=G, b_eq=u * a + v2 * b + v0, bounds=list(zip(lo, hi)),
                  method="highs")
    return res.status == 0


def hp_member(hp: HalfPlanes, a, b, tol=1e-9) -> bool:
    return bool(np.all(hp.alpha * a + hp.beta * b <= hp.gamma + tol * (1 + abs(a) + abs(b))))


def sample_points(hp: HalfPlanes, k: int) -> np.ndarray:
    """Points near the boundary: vertices pushed in and out by ±2 %."""
    V = hp.vertices()
    c = V.mean(axis=0)
    idx = RNG.integers(0, V.shape[0], k)
    w = RNG.uniform(0, 1, k)
    edge = V[idx] * w[:, None] + V[(idx + 1) % V.shape[0]] * (1 - w[:, None])
    scale = RNG.choice([0.98, 1.02], k)
    return c + (edge - c) * scale[:, None]


@pytest.mark.parametrize("name,allocation", [("two-link-arm", "inf"), ("two-link-arm", "2"),
                                             ("helix-mcmp", "inf"), ("helix-mcmp", "2")])
def test_polygon_membership_matches_direct_check(name, allocation):
    prob = load_problem(name).with_limits(allocation=allocation)
    grid = np.linspace(0, 1, 7)
    region, g, polys = make_region(prob, grid)
    lo, hi = region.lower, region.upper
    for k in (1, 3, 5):
        hp = polys[k]
        assert hp.feasible
        pts = sample_points(hp, 12)
        pts = pts[pts[:, 1] >= 0]
        for a, b in pts:
            if allocation == "inf":
                ref = lp_member(g.u[k], g.v2[k], g.v0[k], g.G[k], lo, hi, a, b)
            else:
                _, Gp, Gperp = range_and_null_space(g.G[k])
                t = Gp @ (g.u[k] * a + g.v2[k] * b + g.v0[k]) + Gperp @ (Gperp.T @ ((lo + hi) / 2))
                ref = bool(np.all(t >= lo - 1e-9) and np.all(t <= hi + 1e-9))
            assert hp_member(hp, a, b) == ref, (k, a, b)


def test_closed_form_zonotope_equals_lp_projection_for_two_dof():
    """n = 2: facets normal to the generators (closed form) vs support-function LPs."""
    prob = load_problem("two-link-arm")
    region, g, polys = make_region(prob, np.linspace(0, 1, 5))
    for k in range(5):
        ref = region._halfplanes_lp(g.u[k], g.v2[k], g.v0[k], g.G[k], 1.0)
        t1, t2 = top_of(polys[k]), top_of(ref)
        # HiGHS optimality tolerance ~1e-9 relative on the LP vertices
        assert t1.b_max == pytest.approx(t2.b_max, rel=1e-7)
        for b in np.linspace(0, 0.9 * t1.b_max, 5):
            np.testing.assert_allclose(polys[k].accel_bounds(b), ref.accel_bounds(b), rtol=1e-7, atol=1e-7)


def test_facet_certified_polygon_equals_lp_polygon_along_helix():
    """n ≥ 3: polygons from learnt zonotope facets (certified by the allocation) vs LPs."""
    prob = load_problem("helix-mcmp")
    region, g, polys = make_region(prob, np.linspace(0, 1, 40))
    assert region.facet_polygons > 30  # the certified path did the work
    for k in (5, 20, 39):
        ref = region._halfplanes_lp(g.u[k], g.v2[k], g.v0[k], g.G[k], 1.0)
        assert top_of(polys[k]).b_max == pytest.approx(top_of(ref).b_max, rel=1e-7)
        for b in (0.0, 0.5 * top_of(ref).b_max):
            np.testing.assert_allclose(polys[k].accel_bounds(b), ref.accel_bounds(b), rtol=1e-7, atol=1e-6)


def test_zero_inertia_row_bounds_speed_not_acceleration():
    """A row with α = 0 (c_i = 0, ERRATA §5) is a velocity limit: b ≤ γ/β."""
    hp = HalfPlanes(np.array([1.0, -1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0, -1.0]),
                    np.array([2.0, 3.0, 4.0, 0.0]))
    assert hp.accel_bounds(1.0) == (-3.0, 2.0)
    lo, hi = hp.accel_bounds(5.0)
    assert lo > hi  # above the velocity limit nothing is admissible
    top = top_of(hp)
    assert top.b_max == pytest.approx(4.0) and (top.a_lo, top.a_hi) == (-3.0, 2.0)  # a singular top edge


@pytest.mark.parametrize("name,allocation", [("two-link-pulley-arm", "inf"), ("two-link-pulley-arm", "2"),
                                             ("tensegrity-link", "inf"), ("tensegrity-link-vertical", "2"),
                                             ("helix-mcmp", "2")])
def test_stacked_polygons_equal_point_by_point_polygons(name, allocation):
    """polygons_from (numpy over the grid) against halfplanes_from (one point at a time)."""
    from tens_ocp.mintime.common import path_dynamics
    from tens_ocp.region import AdmissibleRegion

    prob = load_problem(name).with_limits(allocation=allocation)
    dyn = path_dynamics(prob)
    lo, hi = prob.tension_bounds()
    region = AdmissibleRegion(dyn, lo, hi, allocation, center=(lo + hi) / 2.0)
    g = dyn.evaluate(np.linspace(0, 1, 41))
    stacked = region.polygons_from(g.u, g.v2, g.v0, g.G).halfplanes()
    for k, hp in enumerate(stacked):
        ref = region.halfplanes_from(g.u[k], g.v2[k], g.v0[k], g.G[k])
        assert hp.feasible == ref.feasible and hp.reason == ref.reason
        # the same rows up to the summation order of the matrix products
        np.testing.assert_allclose(np.column_stack([hp.alpha, hp.beta, hp.gamma]),
                                   np.column_stack([ref.alpha, ref.beta, ref.gamma]), rtol=1e-12, atol=1e-12)
        t, t_ref = hp.top, top_of(ref)
        assert t.b_max == pytest.approx(t_ref.b_max, rel=1e-12)
        # a at the top vertex: the intersection of two rows, ~1e-11 relative sensitivity
        assert (t.a_lo, t.a_hi) == pytest.approx((t_ref.a_lo, t_ref.a_hi), rel=1e-9, abs=1e-9, nan_ok=True)
        for b in (0.0, 0.5 * t_ref.b_max if np.isfinite(t_ref.b_max) else 1.0):
            assert hp.accel_bounds(b) == pytest.approx(ref.accel_bounds(b), rel=1e-12, abs=1e-12)


def test_facet_normals_are_orthogonal_unit_vectors_and_fall_back_to_qr():
    """facet_normals against the definition (gensᵀy = 0, |y| = 1) and the last column of a
    complete QR (the same line up to sign), including a facet whose generators span the
    solver's fixed auxiliary vector (singular LU system: the QR fallback must answer)."""
    from tens_ocp.region import _generic_unit, facet_normals

    rng = np.random.default_rng(3)
    n = 12
    gens = rng.normal(size=(5, 7, n, n - 1))
    gens[2, 3, :, 0] = _generic_unit(n) * 2.0  # x in the span: the LU system is singular
    y = facet_normals(gens)
    assert np.all(np.isfinite(y))
    np.testing.assert_allclose(np.linalg.norm(y, axis=-1), 1.0, atol=1e-14)
    assert np.abs(np.einsum("...nj,...n->...j", gens, y)).max() < 1e-12 * np.abs(gens).max()
    Q = np.linalg.qr(gens, mode="complete")[0][..., -1]
    np.testing.assert_allclose(np.abs(np.einsum("...n,...n->...", Q, y)), 1.0, atol=1e-12)


def test_candidate_polygons_reusing_earlier_normals_equal_fresh_ones():
    """A candidate polygon built after more facets were learnt, reusing the normals of an
    earlier one at the same point, equals one computed from scratch (same rows, bit for
    bit: the reused normals are the ones a fresh solve gives), batched and single."""
    prob = load_problem("helix-mcmp")
    region, g, _ = make_region(prob, np.linspace(0, 1, 12))
    ks = np.array([2, 7, 11])
    data = [(g.u[k], g.v2[k], g.v0[k], g.G[k]) for k in ks]
    first = region.candidate_halfplanes_many(g.u[ks], g.v2[ks], g.v0[ks], g.G[ks])
    single = region.candidate_halfplanes(*data[0])
    known = set(region._facets)
    m, n = region.m, region.n
    extra = [f for f in (tuple(range(j, j + n - 1)) for j in range(m - n + 2)) if f not in known][:3]
    assert extra, "no unknown facet to add"
    for f in extra:
        region._facets[f] = None
    reused = region.candidate_halfplanes_many(g.u[ks], g.v2[ks], g.v0[ks], g.G[ks], previous=first)
    fresh = region.candidate_halfplanes_many(g.u[ks], g.v2[ks], g.v0[ks], g.G[ks])
    for a, b in zip(reused, fresh):
        assert len(a.alpha) == len(b.alpha) > len(first[0].alpha)
        for x, y in ((a.alpha, b.alpha), (a.beta, b.beta), (a.gamma, b.gamma)):
            np.testing.assert_array_equal(x, y)
    one = region.candidate_halfplanes(*data[0], previous=single)
    np.testing.assert_array_equal(one.gamma, region.candidate_halfplanes(*data[0]).gamma)


def test_region_refuses_inverted_tension_limits():
    """lower > upper used to give a region whose accel_bounds were (inf, -inf) silently."""
    from tens_ocp.mintime.common import path_dynamics
    from tens_ocp.region import AdmissibleRegion

    prob = load_problem("pulley-link")
    with pytest.raises(ValueError, match="lower < upper"):
        AdmissibleRegion(path_dynamics(prob), np.array([5.0, 5.0]), np.array([1.0, 1.0]))


def test_facet_bases_are_the_saturated_tendons_of_an_independent_lp():
    """The LP bases that certification starts from, for points on the candidate polygon's
    boundary (the bounds at half the top's speed²), against scipy's HiGHS on the epigraph LP
    min θ s.t. |D t − 1| ≤ θ, G t = τ − G lo, 0 ≤ t ≤ f: where the optimum is unique its
    saturated tendons (|D t − 1| = θ = 1 on the boundary) and their sides are the basis.
    Then certify_each with the bases gives the same verdicts as without."""
    prob = load_problem("helix-mcmp")
    region, g, _ = make_region(prob, np.linspace(0, 1, 9))
    lo, hi = region.lower, region.upper
    checked = 0
    for k in (1, 4, 7):
        data = (g.u[k], g.v2[k], g.v0[k], g.G[k])
        region.halfplanes_from(*data)  # the exact polygon: its facets are learnt
        hp = region.candidate_halfplanes(*data)  # from them: its boundary is the true one
        t = top_of(hp)
        pts = np.array([[hp.accel_bounds(0.5 * t.b_max)[0], 0.5 * t.b_max],
                        [hp.accel_bounds(0.5 * t.b_max)[1], 0.5 * t.b_max]])
        G = g.G[k]
        tau = pts[:, :1] * g.u[k] + pts[:, 1:] * g.v2[k] + g.v0[k]
        bases = region._facet_bases(G[None], [tau - G @ region.centre_tension], [hp._normals])[0]
        m = region.m
        for p_tau, basis in zip(tau, bases):
            # HiGHS: variables (t, θ); |2 (t − lo)/(hi − lo) − 1| ≤ θ
            D = 2.0 / (hi - lo)
            c = np.r_[np.zeros(m), 1.0]
            A_ub = np.block([[np.diag(D), -np.ones((m, 1))], [-np.diag(D), -np.ones((m, 1))]])
            b_ub = np.r_[1.0 + D * lo, -1.0 - D * lo]
            res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=np.c_[G, np.zeros(G.shape[0])], b_eq=p_tau,
                          bounds=[(None, None)] * m + [(0, None)], method="highs")
            assert res.status == 0
            dev = D * (res.x[:m] - lo) - 1.0
            assert res.x[m] == pytest.approx(1.0, abs=1e-8)  # on the boundary of the zonotope
            sat = np.nonzero(np.abs(dev) > 1.0 - 1e-7)[0]
            if sat.size != m - region.n + 1:
                continue  # a vertex of the polygon (more tendons saturated): no unique basis
            expect = sorted(int(i) if dev[i] > 0 else int(i) + m for i in sat)
            assert sorted(basis.tolist()) == expect
            checked += 1
        ok_warm = region.certify_each([(data, pts)], [hp._normals])
        ok_cold = region.certify_each([(data, pts)])
        assert ok_warm.tolist() == ok_cold.tolist()
    assert checked >= 3


def test_facet_normals_isolate_an_exactly_singular_system():
    """A facet with a zero generator (its LU system exactly singular, as where a tendon's
    column of G vanishes) is answered by the QR without moving the others off the LU:
    each other normal equals the one computed alone, bit for bit; the degenerate one is a
    unit vector orthogonal to its generators (checked against the definition)."""
    from tens_ocp.region import facet_normals

    rng = np.random.default_rng(5)
    n = 10
    gens = rng.normal(size=(4, 6, n, n - 1))
    gens[1, 2, :, 3] = 0.0
    y = facet_normals(gens)
    assert np.all(np.isfinite(y))
    np.testing.assert_allclose(np.linalg.norm(y, axis=-1), 1.0, atol=1e-14)
    assert np.abs(np.einsum("...nj,...n->...j", gens, y)).max() < 1e-12 * np.abs(gens).max()
    for i, j in ((0, 0), (1, 1), (3, 5)):
        np.testing.assert_array_equal(y[i, j], facet_normals(gens[i, j][None])[0])


def test_may_bind_keeps_binding_and_approaching_facets_only():
    """Facet screening over a step (region._may_bind) on hand-made rows, one facet per
    column, at the step's two ends (b = 0): facet 0 bounds s̈ ≤ 1 at both ends (binding),
    facet 1 is 5 above it at both (kept out), facet 2 comes from 1.0 to 0.2 above it
    (approaching: kept), facet 3 bounds s̈ from below (binding: kept); the mirrored
    rows (−y) bound nothing that binds. With no lower bound at all: no screening (None)."""
    from tens_ocp.region import _may_bind

    def rows(slack2):
        # rows: alpha a + beta b <= gamma; + rows then the − rows (normal −y)
        al = np.array([1.0, 1.0, 1.0, -1.0])
        ga = np.array([1.0, 6.0, 1.0 + slack2, 2.0])
        return np.concatenate([al, -al]), np.zeros(8), np.concatenate([ga, 100.0 + ga])

    r0, r1 = rows(1.0), rows(0.2)
    keep = _may_bind(tuple(np.stack([a, b]) for a, b in zip(r0, r1)), np.array([0.0]))
    assert keep.tolist() == [True, False, True, True]
    al, be, ga = (np.stack([a, b]) for a, b in zip(r0, r1))
    al[:] = 1.0  # every row bounds from above: the lower bound is −inf
    assert _may_bind((al, be, ga), np.array([0.0])) is None


def test_screened_candidates_between_step_ends_give_the_full_candidates_bounds():
    """The candidate polygons of one Runge–Kutta step's points with facet screening
    (only the facets that may bind between the two ends) give the same acceleration bounds
    at the step's speeds² as the polygons of every remembered facet, which in turn equal
    the exact LP polygon's (the reference: region.halfplanes_from); the inner points carry
    fewer facets."""
    from scipy.integrate._ivp.dop853_coefficients import C

    prob = load_problem("helix-mcmp")
    region, g, _ = make_region(prob, np.linspace(0, 1, 21))
    for k in range(0, 21, 2):
        region.halfplanes_from(g.u[k], g.v2[k], g.v0[k], g.G[k])  # learn the facets
    s = np.sort(np.unique(0.41 + 4e-3 * np.append(C[1:12], 1.0)))
    d = region.dynamics.evaluate(s)
    exact = region.halfplanes_from(d.u[0], d.v2[0], d.v0[0], d.G[0])
    b = 0.5 * top_of(exact).b_max * np.array([0.98, 1.0, 1.02])
    full = region.candidate_halfplanes_many(d.u, d.v2, d.v0, d.G)
    scr = region.candidate_halfplanes_many(d.u, d.v2, d.v0, d.G, screen=b)
    inner = [hp for hp in scr if hp.__dict__.get("_partial")]
    assert len(inner) == len(s) - 2 and not scr[0].__dict__.get("_partial")
    assert all(len(hp._subs) < len(full[0]._subs) for hp in inner)
    # with the polygon of every facet at the step's start 0.41 as the near end: only the
    # farthest point gets them all
    d0 = region.dynamics.evaluate(np.array([0.41]))
    start = region.candidate_halfplanes_many(d0.u, d0.v2, d0.v0, d0.G)[0]
    from_start = region.candidate_halfplanes_many(d.u, d.v2, d.v0, d.G, screen=b, start=start)
    assert [hp.__dict__.get("_partial", False) for hp in from_start] == [True] * (len(s) - 1) + [False]
    for k in range(len(s)):
        ref = region.halfplanes_from(d.u[k], d.v2[k], d.v0[k], d.G[k]) if k in (0, 5, len(s) - 1) else None
        for bb in b:
            got = scr[k].accel_bounds(bb)
            assert got == pytest.approx(full[k].accel_bounds(bb), rel=1e-12, abs=1e-12)
            assert from_start[k].accel_bounds(bb) == pytest.approx(full[k].accel_bounds(bb), rel=1e-12, abs=1e-12)
            if ref is not None:  # the candidate's bounds are the exact ones (to certification's 1e-9)
                assert got == pytest.approx(ref.accel_bounds(bb), rel=1e-9, abs=1e-9)


def test_strip_polygons_from_certified_facets_equal_the_lp_ones():
    """A free bar on a joint line (v₂ = 0: every polygon a strip in s̈): the polygons the
    grid methods get come from the known facets, certified at the two ends of the b = 0
    section, after the first point's LPs; their bounds equal the LP polygons' (the
    reference, region._halfplanes_lp) at every point and speed²."""
    from pathlib import Path

    prob = load_problem(str(Path(__file__).parent / "mintime" / "data" / "free-bar-line.toml"))
    region, g, polys = make_region(prob, np.linspace(0.0, 1.0, 25))
    assert region.lp_polygons <= 2 and region.facet_polygons >= 23
    for k, hp in enumerate(polys):
        ref = region._halfplanes_lp(g.u[k], g.v2[k], g.v0[k], g.G[k], 1.0)
        for b in (0.0, 1.0, 100.0):
            assert hp.accel_bounds(b) == pytest.approx(ref.accel_bounds(b), rel=1e-9, abs=1e-9)


def test_tied_support_lps_still_give_the_polygon():
    """A three-link arm at rest (``mintime/data/arm3-pulleys-tied-supports.toml``, s = 0):
    the LPs along ±a and ±b return only two points, the edge b = 0's right end and the top
    vertex, left of the edge's left end. The polygon had been taken for a degenerate one
    (a strip: b unbounded, s̈ ≤ 0.4884) and the profile started 1.6 % faster than
    admissible. Checked against LPs solved here with scipy (independent of the module): the
    largest b, and the s̈ range at b = 0, of {(a, b): u a + v₂ b + v₀ = G t, t in the box};
    then the phase-plane T against the convex method at N = 4000 (measured 8e-7 apart,
    convex's own error there; 1e-5)."""
    from tens_ocp.mintime import solve
    from tens_ocp.mintime.common import region_of

    prob = load_problem(str(Path(__file__).parent / "mintime" / "data" / "arm3-pulleys-tied-supports.toml"))
    region = region_of(prob)
    u, v2, v0, G = region.dynamics.at(0.0)
    hp = region.halfplanes_from(u, v2, v0, G)  # the first polygon of a fresh region: by LPs
    lo_t, hi_t = prob.tension_bounds()
    m = G.shape[1]
    A_eq = np.hstack([-u[:, None], -v2[:, None], G])  # G t − u a − v₂ b = v₀

    def lp(c, b_fixed=None):
        bounds = [(None, None), (0.0, None) if b_fixed is None else (b_fixed, b_fixed)] + list(zip(lo_t, hi_t))
        res = linprog(c, A_eq=A_eq, b_eq=v0, bounds=bounds, method="highs")
        assert res.status == 0
        return res.x

    b_top = lp(np.r_[0.0, -1.0, np.zeros(m)])[1]
    a_hi = lp(np.r_[-1.0, 0.0, np.zeros(m)], 0.0)[0]
    a_lo = lp(np.r_[1.0, 0.0, np.zeros(m)], 0.0)[0]
    assert top_of(hp).b_max == pytest.approx(b_top, rel=1e-9)
    np.testing.assert_allclose(hp.accel_bounds(0.0), (a_lo, a_hi), rtol=1e-9)
    sol = solve(prob, grid=1000)
    assert sol.ok, sol.message
    assert sol.T == pytest.approx(solve(prob, method="convex", grid=4000).T, rel=1e-5)


@pytest.mark.parametrize("kappa", [-3.0, -1.0, -0.4, 0.0, 0.5, 2.0, "level"])
def test_polygon_where_the_plane_only_touches_the_zonotope_is_bounded(kappa):
    """Three coordinates, u ∦ v₂, and the plane ``τ = u a + v₂ b + v₀`` a supporting plane of
    the zonotope ``G·box`` (normal w ⊥ one generator g_j, so the plane meets it along that
    generator's edge only). Built so that the polygon is known in closed form: with
    v₀ the edge's end (t_j at its lower limit, every other tendon at the limit w favours)
    and v₂ = g_j − κ u (u ⊥ w), ``u a + v₂ b = u (a − κ b) + g_j b`` lies on the edge iff
    a = κ b and 0 ≤ b ≤ L = hi_j − lo_j: the segment from (0, 0) to (κ L, L), MVC = L.
    With v₂ + w instead, no b > 0 is admissible: the point (0, 0), MVC = 0. "level": u = g_j,
    v₂ = x ⊥ w and v₀ moved by −2x, the segment b = 2, 0 ≤ a ≤ L (its top an edge). All are
    also checked against scipy LPs (max b; a's range at the top). The support LPs span only
    a segment or a point there (or a sliver triangle, a corner returned twice ~1e-13
    apart: κ < 0), and the polygon had been taken for a strip (b unbounded: a three-link
    arm on a clamped straight spline had an infinite MVC where an LP finds zero).
    Tolerance 1e-7 relative: the LPs' feasibility tolerance (HiGHS, 1e-7)."""
    from tens_ocp.mintime.common import region_of

    prob = load_problem(str(Path(__file__).parent / "mintime" / "data" / "arm3-cables-mvc-sliver.toml"))
    rng = np.random.default_rng(5)
    _, _, _, G = region_of(prob).dynamics.at(0.3)
    lo, hi = prob.tension_bounds()
    j = 0
    g = G[:, j]
    r = rng.normal(size=3)
    w = r - (r @ g) / (g @ g) * g
    gw = G.T @ w
    assert np.all(np.abs(np.delete(gw, j)) > 1e-3 * np.linalg.norm(w) * np.linalg.norm(np.delete(G, j, 1), axis=0))
    t0 = np.where(gw > 0, hi, lo)
    t0[j] = lo[j]
    x = rng.normal(size=3)
    x = x - (x @ w) / (w @ w) * w  # in the supporting plane, not along g_j
    L = hi[j] - lo[j]
    scale = float(np.abs(G).max() * (np.abs(hi).max() + 1.0))
    if kappa == "level":
        u, v0 = g, G @ t0 - 2.0 * x
        cases = [(x, 2.0, (0.0, L))]
    else:
        u, v0 = x, G @ t0
        cases = [(g - kappa * u, L, (kappa * L,) * 2), (g - kappa * u + w, 0.0, (0.0, 0.0))]

    def lp(v2, c, b_fixed=None):
        A_eq = np.hstack([-u[:, None], -v2[:, None], G])
        bounds = [(None, None), (0.0, None) if b_fixed is None else (b_fixed, b_fixed)] + list(zip(lo, hi))
        res = linprog(np.r_[c, np.zeros(G.shape[1])], A_eq=A_eq, b_eq=v0, bounds=bounds, method="highs")
        assert res.status == 0
        return res.x[:2]

    for v2, b_top, a_top in cases:
        region = region_of(prob)  # a fresh region: no facets yet, the polygon by LPs
        hp = region.halfplanes_from(u, v2, v0, G)
        top = top_of(hp)
        assert hp.feasible
        assert top.b_max == pytest.approx(b_top, rel=1e-7, abs=1e-7 * scale)
        assert top.b_max == pytest.approx(lp(v2, (0.0, -1.0))[1], rel=1e-7, abs=1e-7 * scale)
        assert (top.a_lo, top.a_hi) == pytest.approx(a_top, rel=1e-7, abs=1e-7 * scale)
        lp_range = (lp(v2, (1.0, 0.0), b_top)[0], lp(v2, (-1.0, 0.0), b_top)[0])
        assert hp.accel_bounds(b_top) == pytest.approx(lp_range, rel=1e-7, abs=1e-7 * scale)
        if b_top > 0 and kappa != "level":  # half-way up the segment: a single acceleration
            lo_a, hi_a = hp.accel_bounds(0.5 * b_top)
            assert (lo_a, hi_a) == pytest.approx((0.5 * kappa * b_top,) * 2, rel=1e-7, abs=1e-7 * scale)


def test_polygon_shrunk_to_a_point_is_not_taken_for_empty():
    """A three-link arm on six cables where its polygon shrinks to the point (0, 0)
    (``tests/mintime/data/arm3-clamped-held-at-rest.toml``, no gravity, s = 0.96211432).
    The tensions t = 0 are in the box [0, f_y] and give G t = 0 = u·0 + v₂·0 + v₀ (v₀ = 0
    without gravity), so the polygon holds (0, 0) by construction (the independent
    check). HiGHS's presolve had called two of the support LPs infeasible there (status
    2; optimal at (0, 0) without presolve), and the region reported "no admissible
    tensions at any speed". Its top is at ṡ² ≈ 0 (to 1e-9: the LPs' round-off)."""
    prob = load_problem(str(Path(__file__).parent / "mintime" / "data" / "arm3-clamped-held-at-rest.toml"))
    region = region_of(prob)
    s = 0.96211432
    u, v2, v0, G = region.dynamics.at(s)
    lo, hi = prob.tension_bounds()
    assert np.all(v0 == 0.0) and np.all(lo <= 0.0) and np.all(hi >= 0.0)  # t = 0 is admissible at rest
    hp = region.halfplanes(s)
    assert hp.feasible, hp.reason
    assert top_of(hp).b_max == pytest.approx(0.0, abs=1e-9)
    assert hp_member(hp, 0.0, 0.0)
