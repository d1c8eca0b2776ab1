"""The helix-mcmp problem and the tube-mcmp family (seed §5; ERRATA §5 design notes).

Checked along the whole path (101 samples): the numerical rank of G, a strictly
positive self-stress (an LP, verified by its residual), static equilibrium under gravity
with every tension inside the problem's limits (an LP), and member clearance (exact
segment distances, themselves checked against brute-force sampling).
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from scipy.optimize import linprog

from tens_ocp.gridmap import map_eval
from tens_ocp.model import FAMILIES, ModelSpec, TendonModel
from tens_ocp.model.analysis import network_report, self_stress
from tens_ocp.model.mcmp import TUBE_MCMP_PARAMETERS, _segment_distance, member_clearance, tube_mcmp
from tens_ocp.errors import ModelError
from tens_ocp.path import helix_tube_path
from tens_ocp.problem import load_problem

SAMPLES = 101


@pytest.fixture(scope="module")
def problem():
    return load_problem("helix-mcmp")


@pytest.fixture(scope="module")
def along(problem):
    """q, G, g at 101 samples of the path."""
    s = np.linspace(0.0, 1.0, SAMPLES)
    q = problem.path.evaluate(s)[0]
    G = map_eval(problem.model.G, q)[0]
    g = map_eval(problem.model.g, q)[0][:, :, 0]
    return s, q, G, g


def test_size_and_structure(problem):
    model = problem.model
    params = problem.path_spec.params
    assert problem.family == "tube-mcmp" and problem.path_spec.kind == "helix-tube"
    assert params["cells"] >= 3 and params["stages"] >= 2
    assert model.n >= 12 and model.n == 2 * params["cells"] * params["stages"] == problem.path.dof
    assert model.m > model.n  # redundant actuation: a null space for the prestress


def test_full_row_rank_and_positive_self_stress_along_the_whole_path(problem, along):
    rep = network_report(problem.model, problem.path, SAMPLES)
    assert rep.full_row_rank, f"rank of G along the path: {rep.rank.min()}..{rep.rank.max()}"
    s, _q, G, _g = along
    margins = []
    for Gk in G:
        ss = self_stress(Gk)
        assert ss.exists
        # the LP's answer is a self-stress: G t = 0 (to the LP's 1e-9 feasibility tolerance
        # times |G| ~ 1 and m ~ 20 unit tensions) with every tension ≥ the margin
        assert np.max(np.abs(Gk @ ss.tensions)) < 1e-7
        assert np.min(ss.tensions) >= ss.margin - 1e-9
        margins.append(ss.margin)
    margins = np.array(margins)
    # design requirement (not a measured value): the weakest tendon of the most uniform
    # self-stress carries at least 5 % of the mean, so no tendon is nearly slack
    # (ERRATA: minimal networks are badly conditioned). Measured: see the report.
    assert margins.min() >= 0.05, f"self-stress margin {margins.min():.3g} at s = {s[np.argmin(margins)]:.2f}"
    print(f"\nhelix-mcmp self-stress margin: min {margins.min():.3f} at s = {s[np.argmin(margins)]:.2f}, "
          f"max {margins.max():.3f}")


def gravity_margin(G: np.ndarray, g: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """Largest μ with lo + μ ≤ t ≤ hi − μ and G t = g (static equilibrium at ṡ = 0); −inf if none."""
    n, m = G.shape
    c = np.zeros(m + 1)
    c[-1] = -1.0
    A_ub = np.block([[-np.eye(m), np.ones((m, 1))], [np.eye(m), np.ones((m, 1))]])
    b_ub = np.concatenate([-lo, hi])
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=np.hstack([G, np.zeros((n, 1))]), b_eq=g,
                  bounds=[(None, None)] * (m + 1), method="highs")
    return float(res.x[-1]) if res.status == 0 else -np.inf


def test_gravity_is_held_statically_with_margin(problem, along):
    assert np.linalg.norm(problem.model_spec.gravity_m_per_s2) > 0  # gravity is on
    s, _q, G, g = along
    lo, hi = problem.tension_bounds()
    fy = problem.model.yield_forces
    mus = np.array([gravity_margin(Gk, gk, lo, hi) for Gk, gk in zip(G, g)])
    # design requirement: every tension can stay 5 % of f_y inside its limits at rest
    assert mus.min() >= 0.05 * fy.min(), f"gravity margin {mus.min():.3g} N at s = {s[np.argmin(mus)]:.2f}"
    print(f"\nhelix-mcmp gravity margin: min {mus.min():.2f} N = {mus.min() / fy.min():.3f} f_y "
          f"at s = {s[np.argmin(mus)]:.2f}")


def test_members_keep_clear_along_the_path(problem, along):
    _s, q, _G, _g = along
    cl = member_clearance(problem.model, q)
    # bars and tendons are modelled as lines; a positive distance is required, and a
    # design margin of 2 cm between bars (1 cm bar radius each) and 1 cm tendon–bar
    assert cl.bar_bar_m > 0.02, cl
    assert cl.tendon_bar_m > 0.01, cl
    print(f"\nhelix-mcmp clearance: bars {cl.bar_bar_m:.3f} m {cl.bar_bar_pair}, "
          f"tendon-bar {cl.tendon_bar_m:.3f} m {cl.tendon_bar_pair}")


def test_mass_matrix_is_well_conditioned_along_the_path(problem, along):
    _s, q, _G, _g = along
    M = map_eval(problem.model.M, q)[0]
    eig = np.linalg.eigvalsh(M)
    assert eig.min() > 0
    # no chord is near vertical (the θ inertia ∝ cos²φ would vanish, seed §8): a bound
    # of 1e3 leaves the path-following dynamics well scaled
    assert np.max(eig[:, -1] / eig[:, 0]) < 1e3


# ---------------------------------------------------------------------------------------
# the family
# ---------------------------------------------------------------------------------------
def test_family_registry_matches_the_builder():
    fam = FAMILIES["tube-mcmp"]
    sig = inspect.signature(fam.build)
    assert fam.parameters is TUBE_MCMP_PARAMETERS
    for name, (default, _doc) in fam.parameters.items():
        assert sig.parameters[name].default == default, name
    assert set(sig.parameters) - set(fam.parameters) == {"yield_force_n"}


def test_bar_names_bases_and_anchor_radius():
    spec = tube_mcmp(cells=4, stages=3)
    bars = {b.name: b for b in spec.bars}
    assert list(bars) == [f"c{i}s{j}" for i in range(1, 5) for j in range(1, 4)]
    assert bars["c2s1"].base == "a2" and bars["c2s3"].base == "c2s2.tip"
    assert len(spec.tendons) == 4 * 3 * 3 + 4 * 2  # ring, diag, guy per tip + verticals


def internal_only(spec: ModelSpec) -> ModelSpec:
    keep = tuple(t for t in spec.tendons if not t.name.startswith("guy"))
    return ModelSpec(spec.dimension, spec.gravity_m_per_s2, spec.anchors, spec.bars, keep)


def test_erratas_eighteen_tendon_network_and_the_need_for_guys(problem):
    """ERRATA §5: internal tendons only never self-stress; 18 with guys do (3 × 2)."""
    p = problem.path_spec.params
    geom = {k: p[k] for k in ("helix_radius_m", "helix_pitch_m", "tube_radius_m")}
    path = helix_tube_path(**geom, cells=3, stages=2, arclength_start_m=p["arclength_start_m"],
                           arclength_end_m=p["arclength_end_m"])
    spec = tube_mcmp(cells=3, stages=2, verticals=False, deployed_arclength_m=p["arclength_end_m"], **geom)
    assert len(spec.tendons) == 18
    q = path.evaluate(np.linspace(0.0, 1.0, 11))[0]
    for label, sp, positive in (("18 with guys", spec, True), ("internal only", internal_only(spec), False)):
        G = map_eval(TendonModel(sp).G, q)[0]
        exists = [self_stress(Gk).exists for Gk in G]
        assert all(exists) if positive else not any(exists), label


BAD_PARAMS = [
    (dict(cells=2), r"'cells' must be an integer >= 3"),
    (dict(stages=0), r"'stages' must be an integer >= 1"),
    (dict(anchor_radius_m=0.05), r"'anchor_radius_m' \(0.05\) must exceed 'tube_radius_m'"),
    (dict(bar_mass_kg=-1.0), r"'bar_mass_kg' must be > 0"),
    (dict(tube_radius_m=0.9), r"radius of curvature"),
]


@pytest.mark.parametrize("kw,pattern", BAD_PARAMS)
def test_bad_family_parameters(kw, pattern):
    with pytest.raises(ModelError, match=pattern):
        tube_mcmp(**kw)


# ---------------------------------------------------------------------------------------
# the clearance helper
# ---------------------------------------------------------------------------------------
SEGMENTS = [
    ("random", None),
    ("parallel", (np.array([0.0, 0, 0]), np.array([1.0, 0, 0]), np.array([0.3, 0.2, 0]), np.array([1.7, 0.2, 0]))),
    ("crossing", (np.array([0.0, 0, 0]), np.array([1.0, 1, 0]), np.array([1.0, 0, 0]), np.array([0.0, 1, 0]))),
    ("collinear-apart", (np.array([0.0, 0, 0]), np.array([1.0, 0, 0]), np.array([1.5, 0, 0]), np.array([2.0, 0, 0]))),
    ("point", (np.array([0.2, 0.3, 0.1]), np.array([0.2, 0.3, 0.1]), np.array([0.0, 0, 0]), np.array([1.0, 0, 0]))),
]


@pytest.mark.parametrize("label,seg", SEGMENTS, ids=[c[0] for c in SEGMENTS])
def test_segment_distance_against_brute_force(label, seg):
    rng = np.random.default_rng(7)
    cases = [tuple(rng.normal(size=(4, 3))) for _ in range(12)] if seg is None else [seg]
    u = np.linspace(0.0, 1.0, 1001)
    for p0, p1, q0, q1 in cases:
        exact = float(_segment_distance(p0[None], p1[None], q0[None], q1[None])[0])
        P = p0 + u[:, None] * (p1 - p0)
        Q = q0 + u[:, None] * (q1 - q0)
        brute = float(np.min(np.linalg.norm(P[:, None] - Q[None], axis=2)))
        # sampling only overestimates, by at most half a grid step on each segment
        step = (np.linalg.norm(p1 - p0) + np.linalg.norm(q1 - q0)) / (2 * (u.size - 1))
        assert exact <= brute + 1e-12
        assert brute - exact <= step + 1e-12
