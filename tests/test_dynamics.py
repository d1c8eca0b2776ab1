"""Path-following dynamics against direct substitution of q(s(t)) into M q̈ + h (seed §5).

The reference uses finite differences of q(s) (not the AD derivatives) and the model's
own M and h, so it checks u, v₂, v₀ and the AD chain independently.
"""

from __future__ import annotations

import numpy as np
import pytest

from tens_ocp.dynamics import PathDynamics
from tens_ocp.path import joint_line
from tens_ocp.problem import load_problem

RNG = np.random.default_rng(7)


@pytest.mark.parametrize("name", ["two-link-arm", "two-link-pulley-arm", "tensegrity-link-vertical"])
def test_u_v_match_direct_substitution(name):
    prob = load_problem(name)
    dyn = PathDynamics(prob.model, prob.path)
    s = RNG.uniform(0.05, 0.95, 6)
    grid = dyn.evaluate(s)
    h = 1e-5
    for k, sk in enumerate(s):
        sd, sdd = RNG.normal(), RNG.normal()
        q = prob.path(sk)
        dq = (prob.path(sk + h) - prob.path(sk - h)) / (2 * h)
        ddq = (prob.path(sk + h) - 2 * q + prob.path(sk - h)) / h**2
        qd = dq * sd
        qdd = dq * sdd + ddq * sd**2
        direct = np.array(prob.model.M(q)) @ qdd + np.array(prob.model.h(q, qd)).ravel()
        via_path = grid.u[k] * sdd + grid.v2[k] * sd**2 + grid.v0[k]
        # second differences with h = 1e-5: error ~1e-6 relative on q″ (round-off / h²)
        np.testing.assert_allclose(via_path, direct, rtol=1e-5, atol=1e-5 * (1 + np.abs(direct).max()))


def test_curved_path_has_velocity_terms():
    """On a two-link joint line V(q, q′)q′ ≠ 0, so the check above is not vacuous for v₂."""
    prob = load_problem("two-link-pulley-arm")
    grid = PathDynamics(prob.model, prob.path).evaluate(np.array([0.3]))
    assert np.abs(grid.v2).max() > 1e-2


def test_dof_mismatch_is_a_clear_error():
    prob = load_problem("two-link-arm")
    with pytest.raises(ValueError, match="the path has 1 coordinates but the model has 2"):
        PathDynamics(prob.model, joint_line([0.0], [1.0]))
