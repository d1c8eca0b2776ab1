"""Shared references and checks of the Ipopt transcriptions' tests (convex, collocation).

Fixtures rather than importable helpers (the suite runs with ``--import-mode=importlib``):

- ``reference_T(name, allocation=None)``: the phase-plane minimum time of a named problem
  (T exact to ~1e-11, seed §5 Theorem 2), solved once per test session;
- ``check_decision_tensions(prob, sol, atol_n=1e-6)``: the NLP's own tension variables
  checked against the exact path dynamics at the points where they live.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Callable

import numpy as np
import pytest

from tens_ocp.linalg import range_and_null_space
from tens_ocp.mintime import solve
from tens_ocp.mintime.common import path_dynamics
from tens_ocp.problem import load_problem


@lru_cache(maxsize=None)
def _phase_plane_T(name: str, allocation: str | None = None) -> float:
    prob = load_problem(name)
    if allocation is not None:
        prob = prob.with_limits(allocation=allocation)
    sol = solve(prob, method="phase-plane")
    assert sol.ok, sol.message
    return sol.T


def _check_decision_tensions(prob, sol, atol_n: float = 1e-6) -> None:
    """The NLP's tensions: inside the box and ``G t = τ`` at every point they live on.

    ``atol_n`` = 1e-6 N (the issue's acceptance criterion). The box is imposed as variable
    bounds (Ipopt returns them exactly, honor_original_bounds; Clarabel to 1e-8 of the
    half-range). The tendon equations are evaluated here with the exact path dynamics at
    the solved s: in the convex NLP they are linear in the variables and met to ~1e-13
    N·m; in the collocation NLP they are met to Ipopt's constr_viol_tol 1e-9 on rows
    divided by each coordinate's torque range (≤ 100 N·m here), i.e. to ~1e-7 N·m
    (measured ≤ 8.4e-8, also with the spline path model, whose own error adds ≤ 5e-9).
    For allocation "2" the tensions must be η₂*: ``t = G⁺τ + (I − G⁺G) t_c``
    (Corollary 2), checked on 50 points.
    """
    idx = sol.stats["decision_index"]
    t = sol.stats["decision_tensions"]
    lo, hi = prob.tension_bounds()
    assert t.shape == (idx.size, prob.model.m)
    assert np.all(t >= lo - atol_n) and np.all(t <= hi + atol_n)
    g = path_dynamics(prob).evaluate(sol.s[idx])
    # the NLP's own accelerations (at its end points the convex profile reports the
    # admissible s̈ nearest to the adjacent interval's, not the NLP's free end variables)
    tau = g.tau(sol.stats.get("decision_sdd", sol.sdd)[idx], sol.sd[idx])
    np.testing.assert_allclose(np.einsum("knm,km->kn", g.G, t), tau, rtol=0, atol=atol_n)
    if prob.limits.allocation == "2":
        tc = 0.5 * (lo + hi)
        for k in range(0, idx.size, max(1, idx.size // 50)):
            _, Gp, _ = range_and_null_space(g.G[k])
            np.testing.assert_allclose(t[k], Gp @ tau[k] + tc - Gp @ (g.G[k] @ tc), rtol=0, atol=atol_n)


@pytest.fixture(scope="session")
def reference_T() -> Callable[..., float]:
    """``reference_T(name, allocation=None)``: phase-plane T of a named problem (cached)."""
    return _phase_plane_T


@pytest.fixture(scope="session")
def check_decision_tensions() -> Callable[..., None]:
    """``check_decision_tensions(prob, sol, atol_n=1e-6)`` (see :func:`_check_decision_tensions`)."""
    return _check_decision_tensions
