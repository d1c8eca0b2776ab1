"""tens_ocp.lp.linprog: HiGHS with an infeasible status confirmed without presolve.

Checked against constructions whose feasibility is known without any solver: an LP
with a feasible point written down, and one whose constraints contradict each other.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tens_ocp.lp import INFEASIBLE, linprog
from tens_ocp.mintime.common import path_dynamics
from tens_ocp.problem import load_problem


def _degenerate_support_lp():
    """max s̈ over {G t = u s̈ + v₂ ṡ², 0 ≤ t ≤ f_y, ṡ² ≥ 0} for a three-link arm at a
    point where that set is (s̈, ṡ², t) = (0, 0, 0) and hardly more (no gravity: v₀ = 0)."""
    prob = load_problem(str(Path(__file__).parent / "mintime" / "data" / "arm3-clamped-held-at-rest.toml"))
    u, v2, v0, G = path_dynamics(prob).at(0.96211432)
    lo, hi = prob.tension_bounds()
    m = G.shape[1]
    return dict(c=np.r_[-1.0, 0.0, np.zeros(m)], A_eq=np.hstack([-u[:, None], -v2[:, None], G]), b_eq=v0,
                bounds=[(None, None), (0.0, None), *zip(lo, hi)]), m


def test_a_feasible_lp_that_presolve_calls_infeasible_is_solved():
    """scipy 1.17.1's HiGHS with presolve returned status 2 here (measured; without presolve:
    optimal at 0). A later HiGHS that gets it right passes this test through the first
    solve, so the test holds either way; tests/test_region.py checks what it broke."""
    kw, m = _degenerate_support_lp()
    x0 = np.zeros(2 + m)  # feasible by construction: every bound holds and A x0 = 0 = b_eq
    assert np.all(kw["b_eq"] == 0.0) and np.allclose(kw["A_eq"] @ x0, kw["b_eq"])
    res = linprog(**kw)
    assert res.status == 0
    assert abs(res.x[0]) < 1e-9  # the set is a point up to the LP's round-off


def test_an_infeasible_lp_stays_infeasible():
    # x ≥ 1 and x ≤ 0 through an equality x + y = 0 with y ≥ 0: no solution
    res = linprog(np.zeros(2), A_eq=np.array([[1.0, 1.0]]), b_eq=np.zeros(1), bounds=[(1.0, None), (0.0, None)])
    assert res.status == INFEASIBLE


def test_a_retry_that_gives_no_answer_keeps_the_verdict():
    """The second solve (presolve off) replaces an infeasible status only with an answer:
    here it stops at its iteration limit (status 1) on an LP that is infeasible by
    construction (x₁ ≥ 1, x₂ ≥ 0 and x₁ + x₂ = 0 contradict each other); the verdict stays
    infeasible, which the region and the allocation's fallback act on (a reviewer's case:
    the retry's status 1 had been returned)."""
    kw = dict(A_eq=np.array([[1.0, 1.0], [1.0, -1.0]]), b_eq=np.array([0.0, 5.0]),
              bounds=[(1.0, None), (0.0, None)], options={"maxiter": 0})
    assert linprog(np.zeros(2), **kw).status == INFEASIBLE
