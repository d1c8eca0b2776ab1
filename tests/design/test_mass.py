"""Minimal mass of the self-similar beam (seed §9, eqs. 8–10, Fig. 7a)."""

from __future__ import annotations

import math

import pytest
from scipy.optimize import minimize_scalar

from tens_ocp.design.mass import (
    CARBON,
    SEED_BEAM,
    STEEL,
    Material,
    SelfSimilarBeam,
    analytic_optimum,
    eq10_masses,
    integer_optimum,
    mass_breakdown,
    member_forces,
)


def test_seed_example_has_eight_stages() -> None:
    # seed §9: L = 10 m, H = 1 m gives n* = (L/H)√(2/3) = 8.165, and "the 8-stage
    # configuration leads to the minimum mass"
    assert analytic_optimum(SEED_BEAM) == pytest.approx(10 * math.sqrt(2 / 3), rel=1e-15)
    assert integer_optimum(SEED_BEAM) == 8
    assert round(analytic_optimum(SEED_BEAM)) == 8


@pytest.mark.parametrize("beta,share_percent", [(0.8, 0.51), (0.0, 0.24)])
def test_tendon_share_at_twenty_stages(beta: float, share_percent: float) -> None:
    # ERRATA §9: β = 0.8 reproduces the seed's "0.5 %" (0.51 %), β = 0 gives 0.24 %;
    # the reference values are given to two decimals, hence the 0.005 % tolerance
    beam = SelfSimilarBeam(beta=beta)
    assert 100 * mass_breakdown(beam, 20).tendon_share == pytest.approx(share_percent, abs=0.005)


@pytest.mark.parametrize("beta", [0.0, 0.5, 0.8])
@pytest.mark.parametrize("n", [1, 2, 7, 8, 20, 50])
def test_member_sizing_reproduces_printed_eq10(n: int, beta: float) -> None:
    beam = SelfSimilarBeam(beta=beta)
    mb = mass_breakdown(beam, n)
    m_bars, m_tendons = eq10_masses(beam, n)
    # same quantity by two routes (member sums vs closed form): rounding only
    assert mb.mass_bars_kg == pytest.approx(m_bars, rel=1e-12)
    assert mb.mass_tendons_kg == pytest.approx(m_tendons, rel=1e-12)


def test_bars_buckle_and_tendons_yield_at_their_load() -> None:
    beam = SEED_BEAM
    mb = mass_breakdown(beam, 5)
    r, Lb = mb.bar_outer_radius_m, mb.bar_length_m
    # eq. (8) at the sizing radius equals the compression
    f_buckle = math.pi**3 * STEEL.youngs_modulus_pa * r**4 * (1 - beam.beta**4) / (4 * Lb**2)
    assert f_buckle == pytest.approx(mb.forces.bar_compression_n, rel=1e-12)
    # eq. (9): every tendon at its yield force
    assert CARBON.yield_stress_pa * mb.horizontal_area_m2 == pytest.approx(beam.pretension_n, rel=1e-12)
    for s, v in zip(mb.vertical_areas_m2, mb.forces.vertical_tensions_n):
        assert CARBON.yield_stress_pa * s == pytest.approx(v, rel=1e-12)


def test_member_forces() -> None:
    f = member_forces(SEED_BEAM, 4)
    # C = F n L_b / L; V_j = 2 F n H / L inside, F n H / L at the free end
    assert f.bar_compression_n == pytest.approx(50 * 4 * math.hypot(2.5, 1.0) / 10, rel=1e-15)
    assert f.vertical_tensions_n == pytest.approx((40.0, 40.0, 40.0, 20.0), rel=1e-15)


def test_analytic_optimum_minimizes_bar_mass() -> None:
    # first/second derivative test of M_bars(n) done numerically over real n
    res = minimize_scalar(_bars_real, bounds=(1, 30),
                          method="bounded", options={"xatol": 1e-10})
    assert res.x == pytest.approx(analytic_optimum(SEED_BEAM), rel=1e-6)  # bounded Brent, xatol 1e-10
    assert _bars_real(8.0) == pytest.approx(eq10_masses(SEED_BEAM, 8)[0], rel=1e-14)  # same formula


def _bars_real(n: float) -> float:
    """M_bars of eq. (10) for real n (the closed form does not need an integer)."""
    F, L, H, b = 50.0, 10.0, 1.0, SEED_BEAM.beta
    return 4 * 7850 / n * math.sqrt(F * (1 - b * b) / (math.pi * 2.1e11 * L * (1 + b * b))) * (n * n * H * H + L * L) ** 1.25


def test_integer_optimum_scales_with_aspect_ratio() -> None:
    beam = SelfSimilarBeam(length_m=20.0)
    assert integer_optimum(beam) in (math.floor(analytic_optimum(beam)), math.ceil(analytic_optimum(beam)))


@pytest.mark.parametrize(
    "factory,match",
    [
        (lambda: SelfSimilarBeam(beta=1.0), r"beta must lie in \[0, 1\)"),
        (lambda: SelfSimilarBeam(length_m=-1.0), "length_m must be a finite number > 0"),
        (lambda: SelfSimilarBeam(tendon=STEEL), "tendon needs a yield_stress_pa"),
        (lambda: Material(0.0, 1.0), "youngs_modulus_pa must be a finite number > 0"),
        (lambda: Material(1.0, 1.0, yield_stress_pa=-2.0), "yield_stress_pa must be > 0"),
        (lambda: mass_breakdown(SEED_BEAM, 0), "number of stages must be an integer >= 1"),
        (lambda: member_forces(SEED_BEAM, 2.5), "number of stages must be an integer >= 1"),
    ],
)
def test_bad_input(factory, match) -> None:
    with pytest.raises(ValueError, match=match):
        factory()
