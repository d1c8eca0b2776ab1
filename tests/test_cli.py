"""The ``list`` and ``show`` commands, in-process (the entry point is tested in test_problem)."""

from __future__ import annotations

import json

import pytest

from tens_ocp.cli import main


def test_list_json(capsys):
    assert main(["list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    names = {p["name"] for p in data["problems"]}
    assert {"pulley-link", "tensegrity-link", "two-link-arm"} <= names


@pytest.mark.parametrize("name,dof,m", [("tensegrity-link", 1, 2), ("pulley-link", 1, 2), ("two-link-arm", 2, 5)])
def test_show_json_reports_rank_and_self_stress(capsys, name, dof, m):
    assert main(["show", name, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["dof"] == dof and len(data["tendons"]) == m
    # these networks are full row rank along their paths with ρ = m − n
    assert data["full_row_rank_along_path"] is True
    assert data["nullity_G"] == {"min": m - dof, "max": m - dof}
    assert all(v["exists"] for v in data["positive_self_stress"].values())


def test_show_detects_rank_loss(tmp_path, capsys):
    """tensegrity-link through θ = 0: both tendons align with the bar, so G = 0 there."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "problems" / "tensegrity-link.toml").read_text()
    f = tmp_path / "through-zero.toml"
    f.write_text(text.replace("start_deg = [30.0]", "start_deg = [-150.0]"))  # s = 0.5 is θ = 0
    assert main(["show", str(f), "--json", "--samples", "3"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["full_row_rank_along_path"] is False
    assert data["rank_G"] == {"min": 0, "max": 1}


def test_show_detects_missing_self_stress(tmp_path, capsys):
    """Two pulley tendons pulling the same way: G = r[1, 1] has no positive null vector."""
    f = tmp_path / "same-way.toml"
    f.write_text("""
[model]
dimension = 2
[[model.anchors]]
name = "pin"
position_m = [0.0, 0.0]
[[model.bars]]
name = "bar"
base = "pin"
length_m = 1.0
mass_kg = 1.0
[[model.tendons]]
name = "t1"
kind = "joint"
bar = "bar"
radius_m = 0.1
[[model.tendons]]
name = "t2"
kind = "joint"
bar = "bar"
radius_m = 0.1
[limits]
yield_force_n = 10.0
[path]
kind = "joint-line"
start_deg = [0.0]
end_deg = [90.0]
""")
    assert main(["show", str(f), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["full_row_rank_along_path"] is True
    assert not any(v["exists"] for v in data["positive_self_stress"].values())
