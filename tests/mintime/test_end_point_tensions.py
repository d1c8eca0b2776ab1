"""The tensions the grid methods report at the last grid point satisfy the limits.

A grid method's s̈ is piecewise constant; the last point has no interval of its own and
used to report the last interval's value, which the transcription does not constrain
there. On a vertical tensegrity link (gravity changes along the last interval) the
reported end tensions were -0.12 N (a slack cable) with ``max_violation`` 0.

Independent check: the tensegrity link's dynamics in closed form (a pinned uniform rod,
I = m a²/3, gravity torque m g (a/2) cos θ, tendon moment arms b sin θ / ℓᵢ from the
anchor geometry), not the project's model.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tens_ocp.mintime import solve
from tens_ocp.problem import load_problem

DATA = Path(__file__).parent / "data"

A = math.sqrt(3) / 2  # family default bar length (m)
B = 0.5               # family default anchor offset (m)
MASS, FY, G0 = 2.0, 100.0, 9.80665


def _closed_form_G(theta: float) -> np.ndarray:
    """Generalized force per unit tension: −dℓᵢ/dθ for the tip-to-(∓b, 0) tendons."""
    tip = A * np.array([math.cos(theta), math.sin(theta)])
    out = []
    for anchor in (np.array([-B, 0.0]), np.array([B, 0.0])):
        d = tip - anchor
        dtip = A * np.array([-math.sin(theta), math.cos(theta)])
        out.append(-(d @ dtip) / np.linalg.norm(d))
    return np.array(out)


@pytest.mark.parametrize("method", ["convex", "toppra"])
def test_end_point_tensions_within_limits_and_balanced(method):
    prob = load_problem(DATA / "tensegrity-vertical-alloc2-heavy.toml")
    sol = solve(prob, method=method, grid=1000)
    assert sol.ok, sol.message
    t = sol.tensions
    # 1e-6 N: the acceptance bound for reported tensions (f_y = 100 N, so 1e-8 relative,
    # well above the round-off of the allocation, ~1e-13 N here)
    assert t.min() >= -1e-6 and t.max() <= FY + 1e-6, (t.min(), t.max())
    # max_violation must account for every reported point, the last one included
    excess = float(np.max(np.maximum(-t, t - FY)))
    assert sol.max_violation >= excess - 1e-12
    # the last point: the reported (s̈, ṡ² = 0) and tensions satisfy the closed-form
    # dynamics I θ̈ + m g (a/2) cos θ = G t, θ̈ = Δθ s̈ (straight joint line, q″ = 0)
    theta, dtheta = math.radians(150.0), math.radians(120.0)
    I = MASS * A ** 2 / 3
    lhs = I * dtheta * sol.sdd[-1] + MASS * G0 * (A / 2) * math.cos(theta)
    rhs = float(_closed_form_G(theta) @ t[-1])
    # relative 1e-9: the torque is a few N·m; the tensions come from a pseudo-inverse
    # (round-off ~1e-14) and the closed form is exact
    assert abs(lhs - rhs) <= 1e-9 * max(1.0, abs(lhs)), (lhs, rhs)
