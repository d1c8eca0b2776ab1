"""Tube paths (seed §5): Frenet frame, tube surface, chord inverse kinematics.

References: the ERRATA's corrected closed-form helix frame, the definitions of the tube
and of the bar direction β (seed §8), central finite differences of q(s), and the
nodes of the symbolic model (tip − base of every bar).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tens_ocp.errors import PathError
from tens_ocp.gridmap import map_eval
from tens_ocp.model import TendonModel
from tens_ocp.model.mcmp import tube_mcmp
from tens_ocp.path import SpaceCurve, Tube, cell_angle, helix_curve, helix_tube_path, tube_path

HELICES = [(0.5, 1.5), (0.3, 2.0), (1.0, 0.4), (0.5, -1.5)]  # (a, pitch); the last left-handed
SIGMA = np.linspace(-1.0, 4.0, 37)


def closed_form_frame(a: float, pitch: float, sigma: np.ndarray) -> tuple[np.ndarray, ...]:
    """ERRATA §5: T = α′, N = −[cos, sin, 0], B = [(b/c) sin, −(b/c) cos, a/c] (args σ/c)."""
    b = pitch / (2 * math.pi)
    c = math.hypot(a, b)
    u = sigma / c
    alpha = np.stack([a * np.cos(u) - a, a * np.sin(u), b * sigma / c], axis=1)
    T = np.stack([-(a / c) * np.sin(u), (a / c) * np.cos(u), np.full_like(u, b / c)], axis=1)
    N = -np.stack([np.cos(u), np.sin(u), np.zeros_like(u)], axis=1)
    B = np.stack([(b / c) * np.sin(u), -(b / c) * np.cos(u), np.full_like(u, a / c)], axis=1)
    return alpha, T, N, B


def frame_of(curve: SpaceCurve, sigma: np.ndarray) -> list[np.ndarray]:
    return [o[:, :, 0] for o in map_eval(curve.frame, sigma)]


@pytest.mark.parametrize("a,pitch", HELICES)
def test_helix_frame_from_ad_matches_the_corrected_closed_form(a, pitch):
    got = frame_of(helix_curve(a, pitch), SIGMA)
    want = closed_form_frame(a, pitch, SIGMA)
    for name, g, w in zip("αTNB", got, want):
        # unit vectors and O(1) points from cos/sin and one normalization: round-off
        np.testing.assert_allclose(g, w, atol=1e-13, rtol=0, err_msg=name)


@pytest.mark.parametrize("a,pitch", HELICES)
def test_frame_is_right_handed_orthonormal(a, pitch):
    _alpha, T, N, B = frame_of(helix_curve(a, pitch), SIGMA)
    F = np.stack([T, N, B], axis=2)  # columns T, N, B
    np.testing.assert_allclose(np.einsum("kji,kjl->kil", F, F), np.broadcast_to(np.eye(3), F.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(F), 1.0, atol=1e-14)
    np.testing.assert_allclose(np.cross(T, N), B, atol=1e-14)


def test_seed_printed_binormal_is_not_the_binormal():
    """The seed prints b = [(b/c) sin, +(b/c) cos, a/c]: not T × N (ERRATA §5)."""
    a, pitch = 0.5, 1.5
    b = pitch / (2 * math.pi)
    c = math.hypot(a, b)
    _alpha, T, N, B = frame_of(helix_curve(a, pitch), SIGMA)
    printed = np.stack([(b / c) * np.sin(SIGMA / c), (b / c) * np.cos(SIGMA / c), np.full_like(SIGMA, a / c)], 1)
    # the printed vector is not even orthogonal to T wherever cos(σ/c) ≠ 0
    off = np.abs(np.einsum("ki,ki->k", printed, T))
    assert np.max(off) > 0.1
    np.testing.assert_allclose(np.cross(T, N), B, atol=1e-14)


def test_helix_is_parametrized_by_arclength():
    curve = helix_curve(0.5, 1.5)
    h = 1e-6
    a1 = frame_of(curve, SIGMA + h)[0]
    a0 = frame_of(curve, SIGMA - h)[0]
    speed = np.linalg.norm((a1 - a0) / (2 * h), axis=1)
    # central difference: truncation h²|α‴|/6 ~ 1e-12, round-off eps/h ~ 2e-10
    np.testing.assert_allclose(speed, 1.0, atol=1e-8)


def test_frame_does_not_assume_arclength():
    """The same helix parametrized by its angle t = σ/c has the same frame at σ = c t."""
    import casadi as ca

    a, pitch = 0.5, 1.5
    b = pitch / (2 * math.pi)
    c = math.hypot(a, b)
    t = ca.SX.sym("t")
    by_angle = SpaceCurve(t, ca.vertcat(a * ca.cos(t) - a, a * ca.sin(t), b * t), "helix-by-angle")
    got = frame_of(by_angle, SIGMA / c)
    want = closed_form_frame(a, pitch, SIGMA)
    for g, w in zip(got, want):
        np.testing.assert_allclose(g, w, atol=1e-13)


@pytest.mark.parametrize("a,pitch", HELICES)
def test_tube_points_are_at_the_tube_radius_in_the_normal_plane(a, pitch):
    gamma = 0.1
    tube = Tube(helix_curve(a, pitch), gamma)
    alpha, T, _N, _B = frame_of(tube.curve, SIGMA)
    for v in np.linspace(0.0, 2 * math.pi, 7):
        x = map_eval(tube.function, SIGMA, np.full_like(SIGMA, v))[0][:, :, 0]
        d = x - alpha
        np.testing.assert_allclose(np.linalg.norm(d, axis=1), gamma, rtol=1e-13)
        np.testing.assert_allclose(np.einsum("ki,ki->k", d, T), 0.0, atol=1e-14)


# ---------------------------------------------------------------------------------------
# the helix-tube path
# ---------------------------------------------------------------------------------------
GEOM = dict(helix_radius_m=0.5, helix_pitch_m=1.5, tube_radius_m=0.1)


def path_of(cells=3, stages=2, s0=0.1, s1=0.8, **kw):
    return helix_tube_path(**{**GEOM, **kw}, cells=cells, stages=stages, arclength_start_m=s0, arclength_end_m=s1)


@pytest.mark.parametrize("cells,stages,s0,s1", [(3, 2, 0.1, 0.8), (4, 3, 0.05, 1.2), (3, 2, 0.8, 0.2),
                                                (3, 1, 0.2, 2.5)])
def test_tube_path_derivatives_match_central_differences(cells, stages, s0, s1):
    path = path_of(cells, stages, s0, s1)
    s = np.linspace(0.02, 0.98, 25)
    q, dq, ddq = path.evaluate(s)
    h1, h2 = 1e-5, 1e-3
    fd1 = (path.evaluate(s + h1)[0] - path.evaluate(s - h1)[0]) / (2 * h1)
    fd2 = (path.evaluate(s + h2)[0] - 2 * q + path.evaluate(s - h2)[0]) / h2**2
    # q is analytic with |q‴| ≲ 4 and |q⁗| ≲ 50 on these paths (largest on the long
    # single-stage one): truncation ≤ h1²·4/6 ≈ 7e-11 and h2²·50/12 ≈ 4e-6; round-off
    # ~eps·|q|/h1 ≈ 1e-10 and 4 eps·|q|/h2² ≈ 3e-9
    np.testing.assert_allclose(dq, fd1, atol=1e-7, rtol=0)
    np.testing.assert_allclose(ddq, fd2, atol=1e-5, rtol=0)


def test_theta_is_continuous_through_the_atan2_branch_cut():
    """Over 2.3 m of arclength the single-stage chords turn past θ = ±π (about the axis)."""
    path = path_of(3, 1, 0.2, 2.5)
    s = np.linspace(0.0, 1.0, 4001)
    q, dq, _ = path.evaluate(s)
    raw = np.arctan2(np.sin(q), np.cos(q))
    assert np.max(np.abs(np.diff(raw[:, 0::2], axis=0))) > math.pi  # the wrapped angle jumps
    # ... but q(s) itself moves by |q′| Δs per step (Δs = 2.5e-4): no 2π jump
    steps = np.abs(np.diff(q, axis=0))
    assert np.all(steps <= 1.01 * np.max(np.abs(dq)) * (s[1] - s[0]) + 1e-12)


def bar_directions(model: TendonModel, q: np.ndarray) -> np.ndarray:
    """Unit bar directions (tip − base)/|tip − base| from the model's nodes, (N, bars, 3)."""
    P = map_eval(model.nodes, q)[0]
    names = model.node_names
    out = []
    for b in model.bar_names:
        d = P[:, :, names.index(f"{b}.tip")] - P[:, :, names.index(f"{b}.base")]
        out.append(d / np.linalg.norm(d, axis=1, keepdims=True))
    return np.stack(out, axis=1)


@pytest.mark.parametrize("cells,stages", [(3, 2), (4, 3)])
def test_bar_directions_follow_the_chords(cells, stages):
    model = TendonModel(tube_mcmp(cells=cells, stages=stages, deployed_arclength_m=0.8, **GEOM))
    path = path_of(cells, stages, 0.1, 0.8)
    s = np.linspace(0.0, 1.0, 41)
    q = path.evaluate(s)[0]
    chords = map_eval(path.chords, s)[0]  # (N, 3, bars) in the path's bar order
    assert [f"c{i}s{j}" for i, j in path.bar_order] == list(model.bar_names)
    want = np.transpose(chords / np.linalg.norm(chords, axis=1, keepdims=True), (0, 2, 1))
    # β from cos/sin of θ, φ and the node arithmetic: round-off on unit vectors
    np.testing.assert_allclose(bar_directions(model, q), want, atol=1e-13)


def test_tips_lie_on_the_tube_where_chord_and_bar_lengths_agree():
    """The family sizes the bars to their chords at σ_d: the tips are on the tube there only."""
    sd = 0.8
    model = TendonModel(tube_mcmp(cells=3, stages=2, deployed_arclength_m=sd, **GEOM))
    tube = Tube(helix_curve(GEOM["helix_radius_m"], GEOM["helix_pitch_m"]), GEOM["tube_radius_m"])
    path = path_of(3, 2, 0.1, sd)
    names = model.node_names

    def tip_errors(s: float) -> float:
        P = np.array(model.nodes(path(s)))
        errs = []
        for i, j in path.bar_order:
            on_tube = tube.point(j / 2 * path.arclength_m[0] + s * j / 2 * (sd - path.arclength_m[0]),
                                 cell_angle(i, 3))
            errs.append(np.linalg.norm(P[:, names.index(f"c{i}s{j}.tip")] - on_tube))
        return max(errs)

    # positions are sums of two bar vectors of O(1) size: round-off only
    assert tip_errors(1.0) < 1e-13
    # elsewhere the chords are shorter than the bars, so the tips are off the tube
    assert tip_errors(0.0) > 1e-2


BAD = [
    (dict(s0=0.0), r"start arclength must be > 0"),
    (dict(s1=-0.3), r"end arclength must be > 0"),
    (dict(s0=0.5, s1=0.5), r"zero-length path"),
    (dict(cells=0), r"cells must be an integer >= 1"),
    (dict(tube_radius_m=0.7), r"must be smaller than the curve's radius of curvature 0.6"),
    (dict(helix_radius_m=1e-4, helix_pitch_m=2 * math.pi, tube_radius_m=1e-5), r"is vertical at s ="),
    (dict(helix_radius_m=-1.0), r"helix: radius must be > 0 m"),
]


@pytest.mark.parametrize("kw,pattern", BAD)
def test_bad_tube_paths_raise_path_error(kw, pattern):
    with pytest.raises(PathError, match=pattern):
        path_of(**kw)


def test_bar_order_must_cover_every_bar():
    tube = Tube(helix_curve(0.5, 1.5), 0.1)
    with pytest.raises(PathError, match=r"bar_order must list every \(cell, stage\)"):
        tube_path(tube, 2, 2, 0.1, 0.8, bar_order=[(1, 1), (1, 2), (2, 1), (2, 1)])


def test_a_chord_turning_far_from_uniformly_is_refused():
    """θ(s) = 6π s² strays up to 3π/2 from the uniform turn 6π s: no smooth reference."""
    import casadi as ca

    from tens_ocp.path.tube import TubePath

    s = ca.SX.sym("s")
    ang = 6 * math.pi * s**2
    chords = ca.Function("chords", [s], [ca.vertcat(ca.cos(ang), ca.sin(ang), -0.3)])
    with pytest.raises(PathError, match=r"turns by more than π about the vertical"):
        TubePath._check_and_reference(chords, "test", ((1, 1),))
    # a uniform turn by the same total angle is accepted, with ψ(0), ψ(1) its end angles
    uniform = ca.Function("chords", [s], [ca.vertcat(ca.cos(6 * math.pi * s), ca.sin(6 * math.pi * s), -0.3)])
    psi0, psi1 = TubePath._check_and_reference(uniform, "test", ((1, 1),))
    np.testing.assert_allclose([psi0[0], psi1[0]], [0.0, 6 * math.pi], atol=1e-12)
