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
