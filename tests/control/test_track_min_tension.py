"""Tracking keeps [limits] min_tension_n as the plan does (allocations "inf" and "2").

The plan allocates on its tension box [max((1−δ) f_y/2, min_tension_n), (1+δ) f_y/2],
centred on the box centre; the real-time allocator used to centre on f_y/2 whatever the
box, so the same torque got other tensions: on the pulley link below (min_tension_n =
3 N) the exact-model loop commanded 1.5 N.

Independent check, in closed form: the pulley link (G = r [1, −1], I = m a²/3, no
gravity) between the limits [3, 10] N carries at most |τ| = r (10 − 3) = 0.7 N·m, the
plan's bang-bang torque; with the exact model the loop commands that torque, and the
allocation centred on the box centre 6.5 N gives t = 6.5 ± τ/(2r) ∈ [3, 10] N: the
commanded extremes are the box's ends.
"""

from __future__ import annotations

import pytest

import tens_ocp

FILE = """
description = "pulley link, min tension 3 N"
[model]
family = "pulley-link"
[limits]
yield_force_n = 10.0
min_tension_n = 3.0
allocation = "{alloc}"
[path]
kind = "joint-line"
start_deg = [30.0]
end_deg = [150.0]
[solver]
grid = 300
"""


@pytest.mark.parametrize("alloc", ["inf", "2"])
def test_exact_model_tracking_commands_the_plans_box(tmp_path, alloc):
    f = tmp_path / f"pulley-min-tension-{alloc}.toml"
    f.write_text(FILE.format(alloc=alloc))
    run = tens_ocp.track(tens_ocp.load_problem(f), "computed-torque")
    m = run.metrics
    assert run.status == "ok" and m.max_error < 1e-8
    # 1e-6 N: the acceptance bound on tensions; the exact-model feedback moved them by
    # ~3e-8 N here (before: 1.5 N, i.e. 1.5 N below the bound)
    assert m.min_tension_n == pytest.approx(3.0, abs=1e-6)
    assert m.max_tension_n == pytest.approx(10.0, abs=1e-6)
