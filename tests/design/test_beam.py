"""The self-similar beam as a tendon model: its equilibrium reproduces eq. (10)'s forces."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tens_ocp.design.beam import bar_compressions, build_beam, pretension
from tens_ocp.design.mass import SEED_BEAM, SelfSimilarBeam, mass_breakdown, member_forces

# Forces come from an SVD null-space basis and a least-squares solve on a well-conditioned
# system: agreement with the closed forms to ~1e3 ulps of the largest force.
FORCE_RTOL = 1e-10


@pytest.mark.parametrize("n", [1, 2, 3, 6])
def test_equilibrium_reproduces_eq10_member_forces(n: int) -> None:
    bm = build_beam(n)
    m, q, t = bm.model, bm.q_bar, bm.tensions_n
    f = member_forces(SEED_BEAM, n)
    # a pure self-stress: G(q̄) t = g(q̄) = 0 (no gravity)
    G = np.array(m.G(q))
    assert np.abs(np.array(m.g(q))).max() == 0.0
    assert np.linalg.norm(G @ t) <= FORCE_RTOL * np.linalg.norm(G) * np.linalg.norm(t)
    # the null space has one self-stress per stage
    assert G.shape == (2 * n, 3 * n) and np.linalg.matrix_rank(G) == 2 * n
    ten = dict(zip(m.tendon_names, t))
    scale = max(abs(v) for v in ten.values())
    for j in range(1, n + 1):
        assert ten[f"top{j}"] == pytest.approx(f.horizontal_tension_n, abs=FORCE_RTOL * scale)
        assert ten[f"bot{j}"] == pytest.approx(f.horizontal_tension_n, abs=FORCE_RTOL * scale)
        assert ten[f"ver{j}"] == pytest.approx(f.vertical_tensions_n[j - 1], abs=FORCE_RTOL * scale)
    comp = bar_compressions(m, q, t)
    assert set(comp) == {f"{c}{j}" for c in "ab" for j in range(1, n + 1)}
    for name, c in comp.items():
        assert c == pytest.approx(f.bar_compression_n, abs=FORCE_RTOL * scale), name


def test_geometry_and_sizing() -> None:
    n = 4
    bm = build_beam(n)
    m = bm.model
    P = np.array(m.nodes(bm.q_bar))
    idx = {nm: k for k, nm in enumerate(m.node_names)}
    a = SEED_BEAM.length_m / n
    for j in range(1, n + 1):
        np.testing.assert_allclose(P[:, idx[("a" if j % 2 else "b") + f"{j}.tip"]], [j * a, 1.0], atol=1e-14)
        np.testing.assert_allclose(P[:, idx[("b" if j % 2 else "a") + f"{j}.tip"]], [j * a, 0.0], atol=1e-14)
    assert bm.tip_node == "b4.tip"
    sizing = mass_breakdown(SEED_BEAM, n)
    assert sum(b.mass_kg for b in bm.spec.bars) == pytest.approx(sizing.mass_bars_kg, rel=1e-14)
    tendons = {t.name: t for t in bm.spec.tendons}
    E, s_h = SEED_BEAM.tendon.youngs_modulus_pa, sizing.horizontal_area_m2
    assert tendons["top1"].stiffness_n_per_m == pytest.approx(E * s_h / a, rel=1e-14)
    assert tendons["ver1"].stiffness_n_per_m == pytest.approx(E * sizing.vertical_areas_m2[0] / 1.0, rel=1e-14)
    # rest lengths give the pretension back through Hooke's law
    lengths = np.array(m.lengths(bm.q_bar)).ravel()
    np.testing.assert_allclose(m.stiffness * (lengths - bm.rest_lengths_m), bm.tensions_n, rtol=1e-9)


def test_pretension_scales_with_F() -> None:
    beam = SelfSimilarBeam(pretension_n=80.0)
    bm = build_beam(3, beam)
    t2 = pretension(bm.model, bm.q_bar, 40.0)
    np.testing.assert_allclose(t2, 0.5 * bm.tensions_n, rtol=1e-10)


def test_linearized_beam_is_stiff_and_symmetric() -> None:
    bm = build_beam(3)
    lin = bm.model.linearize(bm.q_bar, bm.rest_lengths_m)
    assert np.abs(lin.equilibrium_residual).max() <= 1e-10 * np.abs(bm.tensions_n).max()
    # at an equilibrium K is the Hessian of the potential: symmetric; the prestressed beam
    # is stable, so K ≻ 0
    np.testing.assert_allclose(lin.K, lin.K.T, atol=1e-9 * np.abs(lin.K).max())
    assert np.linalg.eigvalsh(0.5 * (lin.K + lin.K.T)).min() > 0
    assert math.isfinite(float(np.linalg.cond(lin.M)))
