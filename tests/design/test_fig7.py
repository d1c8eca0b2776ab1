"""Figure commands of seed Fig. 7 (data and files; the full sweep is the figure command)."""

from __future__ import annotations

import json
from pathlib import Path

from tens_ocp.design.energy import EnergyStudy
from tens_ocp.figures import FigureOutput
from tens_ocp.figures.fig7 import make_fig7a, make_fig7b


def test_fig7a(tmp_path: Path) -> None:
    out = make_fig7a(tmp_path, progress=False)
    assert isinstance(out, FigureOutput) and out.name == "fig7a"
    assert (tmp_path / "fig7a.png").stat().st_size > 0
    data = json.loads((tmp_path / "fig7a.json").read_text())
    assert data["n_opt"] == 8 and data["n"] == list(range(1, 21))
    # ERRATA §9: 0.51 % at n = 20 for β = 0.8 (given to two decimals)
    assert abs(100 * data["tendon_share_at_max_stages"] - 0.51) < 0.005
    assert out.summary and out.files[0].suffix == ".png"


def test_fig7b_small_sweep(tmp_path: Path, capsys) -> None:
    study = EnergyStudy(stages=(1, 2), actuator_noise_m2=(2e-7, 2e-6), sdp_max_stages=1)
    out = make_fig7b(tmp_path, progress=True, study=study)
    assert (tmp_path / "fig7b.png").stat().st_size > 0
    data = json.loads((tmp_path / "fig7b.json").read_text())
    assert set(data["curves"]) == {"2e-07", "2e-06"}
    assert data["curves"]["2e-07"]["n"] == [1, 2]
    assert data["curves"]["2e-07"]["sdp_energy_m2"][1] is None  # n = 2 > sdp_max_stages
    assert set(data["n_opt"]) == {"2e-07", "2e-06"}
    assert data["sdp_statuses"] == ["optimal"]
    assert len(data["points"]) == 4 and any("remark (ii)" in line for line in out.summary)
    assert "fig7b" in capsys.readouterr().err  # progress shown (tqdm or plain lines)


def test_fig7b_max_stages_is_a_short_sweep(tmp_path: Path) -> None:
    """`tens-ocp figure fig7b --max-stages N`: the same study on n = 1..N only (the full
    sweep takes ~30 min); refused for the other figures."""
    import pytest

    from tens_ocp.figures import make_figure

    out = make_figure("fig7b", tmp_path, progress=False, max_stages=2)
    data = json.loads((tmp_path / "fig7b.json").read_text())
    assert all(c["n"] == [1, 2] for c in data["curves"].values()) and out.files
    with pytest.raises(ValueError, match="fig7b only"):
        make_figure("fig7a", tmp_path, max_stages=2)


def _remark_ii_line(stages, minima):
    """The remark (ii) line of fig7b's summary for curves with their minimum at ``minima``
    (noise level -> n), built from synthetic points (energy (n − n_min)² + 1)."""
    from types import SimpleNamespace

    from tens_ocp.figures.fig7 import _curve_remarks

    study = EnergyStudy(stages=tuple(stages), actuator_noise_m2=tuple(minima), sdp_max_stages=0)
    curves = {v: [SimpleNamespace(n=n, energy_m2=float((n - k) ** 2 + 1)) for n in stages]
              for v, k in minima.items()}
    (line,) = [x for x in _curve_remarks(study, curves)[1] if "remark (ii)" in x]
    return line.split("more stages': ", 1)[1]


def test_fig7b_remark_ii_is_not_judged_where_the_sweep_cannot_order_the_optima() -> None:
    """Seed remark (ii): the optimal n does not increase with the actuator noise. A minimum
    at the end of the sweep only says n ≥ n_max, so two such levels cannot be ordered.
    Before, `figure fig7b --max-stages 2` (every minimum at n = 2) printed 'holds'.
    Checked against the orders the minima allow: judged where they are decided."""
    assert _remark_ii_line([1, 2], {2e-7: 2, 2e-6: 2}).startswith(
        "not judged (the sweep n ≤ 2 cannot order σa² = 2e-07 (n ≥ 2) vs 2e-06 m² (n ≥ 2)")
    five = [1, 2, 3, 4, 5]
    assert _remark_ii_line(five, {2e-7: 4, 2e-6: 2}).startswith("holds")
    assert _remark_ii_line(five, {2e-7: 5, 2e-6: 2}).startswith("holds")  # ≥ 5 against 2: decided
    assert _remark_ii_line(five, {2e-7: 2, 2e-6: 4}).startswith(
        "does not hold (σa² = 2e-07 (n = 2) vs 2e-06 m² (n = 4))")
    # the shipped sweep's minima (results/fig7b.json): 2e-8 and 2e-7 both at n = 20
    assert _remark_ii_line(list(range(1, 21)), {2e-8: 20, 2e-7: 20, 2e-6: 3}).startswith("not judged")
