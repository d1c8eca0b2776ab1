"""Minimal control energy of the beam (seed §9, Fig. 7b): SDP vs LQG dual on small n."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tens_ocp.control.terminal import design
from tens_ocp.design.energy import EnergyStudy, beam_plant, minimal_energy, sweep

# SDP vs the LQG dual: Clarabel at 1e-8 gap/feasibility; on the beam plants the two
# were measured to agree to ≤ 3e-6 (lmi) and ≤ 4e-7 (separated) for n ≤ 8, so the
# design's own verification rtol (1e-5) is the tolerance.
ENERGY_RTOL = 1e-5
STUDY = EnergyStudy(stages=(1, 2), actuator_noise_m2=(2e-7,), sdp_max_stages=2)


@pytest.mark.parametrize("n", [1, 2])
def test_sdp_matches_lqg_dual(n: int) -> None:
    point, lq, sd = minimal_energy(n, 2e-7, STUDY)
    assert lq.ok and sd is not None and sd.ok, (lq.message, sd and sd.message)
    assert point.state_dimension == 4 * n
    assert point.sdp_energy_m2 == pytest.approx(point.energy_m2, rel=ENERGY_RTOL)
    # the dual gap certifies the LQG optimum (bisection stops at 1e-8)
    assert point.energy_m2 - point.energy_lower_bound_m2 <= 1e-8 * point.energy_m2
    # the bound holds, and is active (the undamped beam needs all the control it gets)
    assert point.tip_std_m <= STUDY.tip_std_bound_m * (1 + ENERGY_RTOL)
    assert point.tip_std_m == pytest.approx(STUDY.tip_std_bound_m, rel=ENERGY_RTOL)


def test_seed_lmi_on_the_beam() -> None:
    _, mp, T, _ = beam_plant(2, 2e-7, STUDY)
    point, _, _ = minimal_energy(2, 2e-7, STUDY, sdp=False)
    d = design(mp.plant, STUDY.omega_m2, method="lmi", state_transform=T, energy_scale=point.energy_m2)
    assert d.ok, d.message
    assert d.energy == pytest.approx(point.energy_m2, rel=ENERGY_RTOL)


def test_plant_channels() -> None:
    bm, mp, T, omega = beam_plant(3, 2e-7, STUDY)
    p = mp.plant
    assert mp.actuators == ("top1", "top2", "top3")
    assert p.nu == 3 and p.ny == 4 * 3 and p.nz == 1 and p.nw == 3 + 1
    assert mp.output_labels == (f"{bm.tip_node}.y",)
    np.testing.assert_allclose(np.diag(p.W), [2e-7] * 3 + [10.0])
    np.testing.assert_allclose(np.diag(p.V), 1e-7)
    assert np.all(np.diff(omega) >= 0) and omega[0] > 0


def test_more_noise_costs_more_energy() -> None:
    low = minimal_energy(2, 2e-8, STUDY, sdp=False)[0].energy_m2
    high = minimal_energy(2, 2e-6, STUDY, sdp=False)[0].energy_m2
    assert high > low


@pytest.mark.slow
def test_noisy_actuators_have_an_interior_optimum() -> None:
    # the finding reported for Fig. 7b: at σa² = 2e-6 m² the energy has a minimum at a
    # small number of stages, while at 2e-8 m² it still decreases there
    study = EnergyStudy(stages=(1, 2, 3, 4, 5, 6), actuator_noise_m2=(2e-8, 2e-6), sdp_max_stages=0)
    res = sweep(study)
    n_noisy = res.optimal_stages(2e-6)
    assert n_noisy is not None and 1 < n_noisy < 6
    quiet = [p.energy_m2 for p in res.curve(2e-8)]
    assert all(b < a for a, b in zip(quiet, quiet[1:]))
    assert all(math.isfinite(p.energy_m2) and p.lqg_status == "optimal" for p in res.points)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(stages=()), "stages must be integers >= 1"),
        (dict(stages=(0, 1)), "stages must be integers >= 1"),
        (dict(actuator_noise_m2=(0.0,)), "actuator_noise_m2 must be > 0"),
        (dict(tip_std_bound_m=-1.0), "tip_std_bound_m must be > 0"),
        (dict(sdp_max_stages=-1), "sdp_max_stages must be an integer >= 0"),
        (dict(sdp_method="bfgs"), "sdp_method must be 'separated' or 'lmi'"),
    ],
)
def test_bad_study(kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        EnergyStudy(**kwargs)
