"""Allocations that must not depend on the units of the forces or on round-off in G G⁺τ.

Every expected value here comes from outside the allocation code: a tension vector solved by
hand, or a tension vector ``t₀`` inside the box from which τ = G t₀ was built.
"""

from __future__ import annotations

import numpy as np
import pytest

from tens_ocp.allocation import AllocationStatus, allocate, allocate_batch

# Two coordinates, three tendons: null(G) is spanned by v = (0.5, 1, 1).
G3 = np.array([[0.1, -0.1, 0.05], [0.0, 0.08, -0.08]])
TAU3 = np.array([0.3, 0.2])


@pytest.mark.parametrize("unit", [1.0, 1e6, 1e9, 1e12])
@pytest.mark.parametrize("method", ["2-min-force", "inf-min-force"])
def test_min_force_is_homogeneous_in_the_force_unit(method, unit):
    """η₂† and η∞† of (k τ, k f_y, k t_min) are k times those of (τ, f_y, t_min).

    Independent solution, by hand: with t₃ at its bound t_min = 1 N, G t = τ gives
    t₂ = 0.2/0.08 + 1 = 3.5 and t₁ = (0.3 − 0.05 + 0.35)/0.1 = 6. Along the only free
    direction v = (0.5, 1, 1) every tension falls together, and t₃ stops the descent, so
    t = (6, 3.5, 1) minimizes both ‖t‖₂ and ‖t‖∞. In newtons of f_y = 1e7 N and more the
    least-distance solver of η₂† had raised SolverError (its residual test was absolute).
    The tolerance 1e-9 relative is the allocation's KKT acceptance (KKT_RTOL).
    """
    res = allocate(G3, unit * TAU3, unit * 10.0, method, unit * 1.0)
    assert res.status is AllocationStatus.OK
    np.testing.assert_allclose(res.tensions / unit, [6.0, 3.5, 1.0], rtol=1e-9)


def test_min_norm_needing_tensions_far_beyond_the_deficit_is_solved():
    """A feasible η₂† whose tensions are ~1e8 times the tautness deficit: solved, not raised.

    G = ε [1, −1] with ε = 1e-8 and τ = 1: every allocation is t = (t₂ + 1/ε, t₂), so the
    minimum norm with t ≥ t_min = 1 N is t = (1 + 1e8, 1) (hand solution; saturated,
    since f_y = 10 N). Tolerance 1e-9 of ‖t‖∞ = 1e8 N: the KKT acceptance is relative to
    the size of the terms of G⊥η − h, so the small tension is exact to ~1e-8 N only.
    """
    res = allocate(np.array([[1e-8, -1e-8]]), np.array([1.0]), 10.0, "2-min-force", 1.0)
    assert res.status is AllocationStatus.SATURATED
    np.testing.assert_allclose(res.tensions, [1.0 + 1e8, 1.0], rtol=0.0, atol=1e-9 * 1e8)


def _near_rank_loss(rng, small):
    """A 3 × 6 G with singular values (3, 1.5, 3 small) and a τ = G t₀, t₀ ∈ [2, 8]⁶ N."""
    U, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    G = U @ np.diag([3.0, 1.5, 3.0 * small]) @ V[:3]
    t0 = rng.uniform(2.0, 8.0, 6)
    return G, G @ t0, t0


@pytest.mark.parametrize("small", [2e-9, 1e-10])
def test_full_row_rank_G_is_never_out_of_range(small):
    """cond(G) = 5e8 (accepted by the path's rank check, σ_min > 1e-9 σ_max) and 1e10.

    τ = G t₀ with t₀ inside [0, f_y] (f_y = 10 N) is produced by t₀ itself, so the status
    must be ok with S ≤ S(t₀) = max |2 t₀/f_y − 1| (independent of the allocator). Before,
    the round-off of G G⁺τ through the explicit pseudo-inverse (~1e-16 · cond · ‖τ‖) broke
    the range test's 1e-9 and 69 % of such τ were reported "not in the range of G" at
    cond 1e9. The 1e-6 slack on S covers that round-off in the tensions (≲ 1e-6 N).
    """
    rng = np.random.default_rng(11)
    cases = [_near_rank_loss(rng, small) for _ in range(20)]
    for G, tau, t0 in cases:
        res = allocate(G, tau, 10.0, "inf")
        assert res.rank == 3
        assert res.status is AllocationStatus.OK, res.message
        assert res.saturation <= np.abs(2.0 * t0 / 10.0 - 1.0).max() + 1e-6
    batch = allocate_batch(np.array([c[0] for c in cases]), np.array([c[1] for c in cases]), 10.0, "inf")
    assert batch.status_counts() == {"ok": 20}


def test_rank_deficient_G_is_still_out_of_range():
    """The range test still applies where it means something: rank 1 < n = 2.

    G's rows are proportional, so τ = (1, 0) has a component (2, −1)/√5 outside the range
    (independent: the left null vector of G by hand).
    """
    G = np.array([[1.0, -1.0, 0.0], [2.0, -2.0, 0.0]])
    assert allocate(G, [1.0, 0.0], 10.0).status is AllocationStatus.OUT_OF_RANGE
    assert list(allocate_batch(G, np.array([[1.0, 0.0]]), 10.0).status) == ["out_of_range"]


@pytest.mark.parametrize("small", [2e-9, 1e-10])
def test_produced_tau_of_an_ill_conditioned_rank_deficient_G_is_in_range(small):
    """Rank 2 of 3 rows with singular values (3, 3 small, 0): τ = G t₀ with t₀ in the box
    is produced by t₀, so it is not out of range; τ plus 1e-6 ‖τ‖ along the left null
    vector (the third left singular vector, from numpy's SVD here) is. Before, the range
    residual τ − G G⁺τ carried the pseudo-inverse's round-off (~ε cond ‖τ‖) and 15 of 50
    produced τ were called out of range at σ₂/σ₁ = 2e-9."""
    rng = np.random.default_rng(12)
    for _ in range(20):
        U, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        G = U @ np.diag([3.0, 3.0 * small, 0.0]) @ V[:3]
        t0 = rng.uniform(2.0, 8.0, 6)
        tau = G @ t0
        res = allocate(G, tau, 10.0, "inf")
        assert res.rank == 2 and res.status is not AllocationStatus.OUT_OF_RANGE, res.message
        off = tau + 1e-6 * np.linalg.norm(tau) * np.linalg.svd(G)[0][:, 2]
        assert allocate(G, off, 10.0, "inf").status is AllocationStatus.OUT_OF_RANGE
        batch = allocate_batch(np.array([G, G]), np.array([tau, off]), 10.0, "inf")
        assert list(batch.status)[1] == "out_of_range" and list(batch.status)[0] != "out_of_range"
