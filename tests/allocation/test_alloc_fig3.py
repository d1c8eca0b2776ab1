"""Seed Fig. 3: ``make(tmp_path)`` writes the PNG and the JSON, and the data are sane
(checked against the closed forms of systems 1 and 2)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tens_ocp.figures import FigureOutput
from tens_ocp.figures.fig3 import make

A, B, R, FY = math.sqrt(3) / 2, 0.5, 0.1, 10.0


def g12(theta):
    e = B / A
    c1 = 1 + e**2 + 2 * e * np.cos(theta)
    c2 = 1 + e**2 - 2 * e * np.cos(theta)
    return A * e * np.sin(theta) / np.sqrt(c1), A * e * np.sin(theta) / np.sqrt(c2)


@pytest.fixture(scope="module")
def fig3(tmp_path_factory):
    out_dir = tmp_path_factory.mktemp("fig3")
    return out_dir, make(out_dir, progress=False)


def test_writes_png_and_json(fig3):
    out_dir, out = fig3
    assert isinstance(out, FigureOutput) and out.name == "fig3"
    png, js = out_dir / "fig3.png", out_dir / "fig3.json"
    assert out.files == [png, js]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    data = json.loads(js.read_text())
    assert data["checks"] == out.data["checks"]


def test_grid_and_maps_are_sane(fig3):
    _, out = fig3
    d = out.data
    theta, tau = np.array(d["theta_deg"]), np.array(d["tau_Nm"])
    assert theta.min() > 0 and theta.max() < 180 and np.all(np.diff(theta) > 0)
    assert tau.min() < -5 and tau.max() > 5  # covers system 2's largest torque b f_y = 5 N·m
    for key in ("system1_inf", "system2_inf", "system2_2"):
        S = np.array(d["S"][key])
        assert S.shape == (theta.size, tau.size)
        assert np.all(np.isfinite(S)) and S.min() >= 0
        assert d["status_counts"][key].get("out_of_range", 0) == 0
    # system 1: S = |τ|/(r f_y) for every θ (closed form, round-off)
    np.testing.assert_allclose(np.array(d["S"]["system1_inf"]), np.tile(np.abs(tau) / (R * FY), (theta.size, 1)),
                               atol=1e-12)
    # S₂ ≥ S∞ everywhere (seed: the least-squares minimizer is slightly inferior)
    assert d["checks"]["max_S_inf_minus_S_2"] <= 1e-12  # float round-off
    assert d["checks"]["mean_S_2_minus_S_inf_admissible"] > 0


def test_sustainable_torque_matches_closed_form(fig3):
    """t ∈ [0, f_y]² and τ = g₁t₁ − g₂t₂ ⇒ τ ∈ [−f_y g₂, f_y g₁]; system 1: ±r f_y."""
    _, out = fig3
    d = out.data
    theta = np.deg2rad(np.array(d["theta_deg"]))
    g1, g2 = g12(theta)
    tq = {k: np.array(v) for k, v in d["sustainable_torque_Nm"].items()}
    # bisection to 2⁻⁶⁰ of the bracket: the error is float round-off of S near 1
    np.testing.assert_allclose(tq["system2_positive"], FY * g1, atol=1e-9)
    np.testing.assert_allclose(tq["system2_negative"], FY * g2, atol=1e-9)
    np.testing.assert_allclose(tq["system1_both"], R * FY, atol=1e-9)
    assert np.all(tq["system2_ls_positive"] <= tq["system2_positive"] + 1e-9)  # η₂* sustains less
    # the θ interval where system 2 beats system 1 for both signs: f_y min(g₁, g₂) = r f_y
    (lo, hi), = d["checks"]["system2_exceeds_system1_theta_deg"]["both"]
    from scipy.optimize import brentq

    lo_ref = math.degrees(brentq(lambda th: FY * g12(th)[0] - R * FY, 1e-3, math.pi / 2))
    # linear interpolation between 1° grid points of a smooth curve: well below 0.1°
    assert lo == pytest.approx(lo_ref, abs=0.05)
    assert hi == pytest.approx(180 - lo_ref, abs=0.05)


def test_summary_states_the_seed_claims(fig3):
    _, out = fig3
    text = "\n".join(out.summary)
    assert "max(S∞ − S₂)" in text and "S₂ ≥ S∞ everywhere" in text
    assert "system 2 sustains more torque than system 1" in text
    assert "r f_y for every θ" in text
