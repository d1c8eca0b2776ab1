"""Statuses of infeasible requests, argument checking, and batch == loop of single calls."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

from tens_ocp.allocation import (
    ALLOCATION_METHODS,
    AllocationResult,
    AllocationStatus,
    RealTimeAllocator,
    allocate,
    allocate_batch,
)

FY = 10.0
G1 = np.array([[0.1, -0.1]])  # seed system 1 (r = 1/10)


# --------------------------------------------------------------------------------------
# statuses: never an exception, never NaN
# --------------------------------------------------------------------------------------
def assert_finite(res):
    for name in ("tensions", "eta", "G_pinv", "G_perp"):
        assert np.all(np.isfinite(getattr(res, name))), name
    assert np.isfinite(res.saturation) and np.isfinite(res.margin)


def test_saturated_returns_the_best_achievable_saturation():
    # τ = 2 N·m on system 1: t = 5 ± 10 ⇒ S = |τ|/(r f_y) = 2 is the best any η achieves
    res = allocate(G1, [2.0], FY)
    assert res.status is AllocationStatus.SATURATED and not res.feasible
    assert res.saturation == pytest.approx(2.0, abs=1e-13)  # closed form, round-off
    assert res.margin == pytest.approx(-5.0, abs=1e-12)  # min(t₂, f_y − t₁) = −5 N
    assert_finite(res)


def test_out_of_range_allocates_the_projection():
    G = np.array([[1.0, -1.0, 0.0], [2.0, -2.0, 0.0]])  # rank 1, range spanned by (1, 2)
    tau = np.array([1.0, 0.0])  # not in the range
    res = allocate(G, tau, FY)
    assert res.status is AllocationStatus.OUT_OF_RANGE
    proj = G @ res.tensions  # = G G⁺ τ, the projection onto span{(1, 2)}
    np.testing.assert_allclose(proj, np.array([1.0, 2.0]) / 5.0, atol=1e-13)
    assert res.range_residual == pytest.approx(np.linalg.norm(tau - proj), rel=1e-12)
    assert_finite(res)


def test_zero_coupling_with_nonzero_torque_is_out_of_range():
    res = allocate(np.zeros((1, 2)), [1.0], FY)
    assert res.status == "out_of_range"
    np.testing.assert_allclose(res.tensions, [5.0, 5.0])  # t_d: G = 0 leaves t free
    assert_finite(res)


@pytest.mark.parametrize("method", ["inf-min-force", "2-min-force"])
def test_min_force_infeasible_falls_back_to_minmax(method):
    # both tendons pull the same way: t₁ + t₂ = −1 has no solution with t ≥ t_min
    G = np.array([[1.0, 1.0]])
    res = allocate(G, [-1.0], FY, method, min_tension=0.5)
    ref = allocate(G, [-1.0], FY, "inf")
    assert res.status is AllocationStatus.INFEASIBLE and not res.feasible
    np.testing.assert_allclose(res.tensions, ref.tensions, atol=1e-13)  # the η∞* allocation
    assert res.saturation == pytest.approx(ref.saturation, abs=1e-13)
    assert_finite(res)


@pytest.mark.parametrize("method", ["inf-min-force", "2-min-force"])
def test_min_force_status(method):
    # t₁ − t₂ = τ/r with t ≥ t_min: minimal forces t = (t_min + τ/r, t_min) for τ ≥ 0
    ok = allocate(G1, [0.5], FY, method, min_tension=1.0)
    assert ok.status is AllocationStatus.OK
    np.testing.assert_allclose(ok.tensions, [6.0, 1.0], atol=1e-12)  # round-off
    sat = allocate(G1, [1.5], FY, method, min_tension=1.0)  # t₁ = 16 N > f_y
    assert sat.status is AllocationStatus.SATURATED
    np.testing.assert_allclose(sat.tensions, [16.0, 1.0], atol=1e-12)


@pytest.mark.parametrize("method", ["inf-min-force", "2-min-force"])
def test_square_G_min_force_checks_tautness(method):
    """ρ = 0: t = G⁻¹τ is the only allocation; below t_min it is infeasible, not "ok"."""
    G = np.array([[1.0, 0.0], [0.0, 2.0]])
    slack = allocate(G, [0.2, 4.0], FY, method, min_tension=0.5)  # t = (0.2, 2.0) N
    taut = allocate(G, [0.6, 4.0], FY, method, min_tension=0.5)  # t = (0.6, 2.0) N
    assert slack.status is AllocationStatus.INFEASIBLE and not slack.feasible
    np.testing.assert_allclose(slack.tensions, [0.2, 2.0], atol=1e-14)  # still the unique t
    assert taut.status is AllocationStatus.OK
    batch = allocate_batch(np.stack([G, G]), np.array([[0.2, 4.0], [0.6, 4.0]]), FY, method, min_tension=0.5)
    assert list(batch.status) == ["infeasible", "ok"]
    rt = RealTimeAllocator(FY, method, min_tension=0.5)
    assert [rt.step(G, np.array(tau)).status for tau in ([0.6, 4.0], [0.2, 4.0])] == [
        AllocationStatus.OK, AllocationStatus.INFEASIBLE]


def test_status_enum_is_str_valued():
    assert AllocationStatus.OK == "ok" and str(AllocationStatus.OUT_OF_RANGE) == "out_of_range"
    assert {s.value for s in AllocationStatus} == {"ok", "saturated", "out_of_range", "infeasible"}


# --------------------------------------------------------------------------------------
# bad arguments
# --------------------------------------------------------------------------------------
BAD_ALLOCATE = [
    (dict(G=np.ones(3), tau=[1.0]), ValueError, r"G must be a 2-D array of shape \(n, m\)"),
    (dict(G=np.ones((3, 2)), tau=[1.0, 1.0, 1.0]), ValueError, r"1 ≤ n ≤ m"),
    (dict(G=[[1.0, np.nan]], tau=[1.0]), ValueError, r"G must be finite"),
    (dict(tau=[1.0, 2.0]), ValueError, r"tau must have shape \(1,\)"),
    (dict(tau=[np.inf]), ValueError, r"tau must be finite"),
    (dict(tau="abc"), ValueError, r"tau must be a numeric array"),
    (dict(yield_force=0.0), ValueError, r"yield_force must be > 0"),
    (dict(yield_force=[10.0, -1.0]), ValueError, r"yield_force must be > 0"),
    (dict(yield_force=[10.0, 10.0, 10.0]), ValueError, r"yield_force must be a scalar or have shape \(2,\)"),
    (dict(method="linf"), ValueError, r"unknown method 'linf'; valid methods: 'inf', '2', 'inf-min-force', '2-min-force'"),
    (dict(method="inf", min_tension=1.0), ValueError, r"min_tension is only used by the min-force methods"),
    (dict(method="2", min_tension=1.0), ValueError, r"method '2' takes min_tension=None"),
    (dict(method="inf-min-force"), ValueError, r"method 'inf-min-force' needs min_tension"),
    (dict(method="2-min-force"), ValueError, r"method '2-min-force' needs min_tension"),
    (dict(method="2-min-force", min_tension=-1.0), ValueError, r"min_tension must be ≥ 0"),
    (dict(method="2-min-force", min_tension=10.0), ValueError, r"min_tension must be below yield_force"),
    (dict(method="2-min-force", min_tension=[1.0, 1.0, 1.0]), ValueError, r"min_tension must be a scalar or have shape \(2,\)"),
    (dict(range_rtol=0.0), ValueError, r"range_rtol must be a positive number"),
    (dict(warm_start="basis"), ValueError, r"warm_start must be an AllocationResult or None"),
]


@pytest.mark.parametrize("kwargs,exc,match", BAD_ALLOCATE)
def test_allocate_rejects_bad_arguments(kwargs, exc, match):
    args = dict(G=G1, tau=[0.3], yield_force=FY) | kwargs
    with pytest.raises(exc, match=match):
        allocate(**args)


BAD_BATCH = [
    (dict(G_stack=np.ones((2, 1, 2, 1))), r"G_stack must have shape \(N, n, m\) or \(n, m\)"),
    (dict(tau_stack=np.ones(4)), r"tau_stack must have shape \(N, 1\)"),
    (dict(tau_stack=np.ones((3, 1))), r"G_stack has 4 matrices but tau_stack has 3 rows"),
    (dict(G_index=np.array([0, 1, 2, 4])), r"G_index must hold one index into the 4 matrices"),
    (dict(G_index=np.array([0, 1, 2])), r"G_index must hold one index into the 4 matrices"),
    (dict(G_index=np.zeros(4)), r"G_index must hold one index"),
    (dict(warm_basis=np.zeros((3, 2), dtype=int)), r"warm_basis must be an integer array with one row per problem \(4\)"),
    (dict(warm_basis=np.zeros((4, 2))), r"warm_basis must be an integer array"),
    (dict(method="max"), r"unknown method 'max'; valid methods"),
    (dict(yield_force=-10.0), r"yield_force must be > 0"),
]


@pytest.mark.parametrize("kwargs,match", BAD_BATCH)
def test_allocate_batch_rejects_bad_arguments(kwargs, match):
    args = dict(G_stack=np.tile(G1, (4, 1, 1)), tau_stack=np.zeros((4, 1)), yield_force=FY) | kwargs
    with pytest.raises(ValueError, match=match):
        allocate_batch(**args)


@pytest.mark.parametrize("func", [allocate, allocate_batch])
def test_unknown_keyword_is_a_type_error(func):
    with pytest.raises(TypeError, match="unexpected keyword argument 'tolerance'"):
        func(G1 if func is allocate else G1[None], [0.3] if func is allocate else [[0.3]], FY, tolerance=1e-3)


def test_results_are_frozen():
    res = allocate(G1, [0.3], FY)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.saturation = 0.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        res.tensions[0] = 0.0
    assert isinstance(res, AllocationResult)


def test_method_table_lists_the_four_methods_of_seed_section_4():
    assert list(ALLOCATION_METHODS) == ["inf", "2", "inf-min-force", "2-min-force"]
    assert inspect.signature(allocate).parameters["method"].default == "inf"


# --------------------------------------------------------------------------------------
# batch == loop of single calls
# --------------------------------------------------------------------------------------
def mixed_stack(rng, N=60, n=3, m=6):
    """Full-rank, rank-deficient, zero and out-of-range problems, feasible and saturated."""
    G = rng.standard_normal((N, n, m))
    G[::7, 2] = G[::7, 0] - G[::7, 1]  # rank 2
    G[5] = 0.0  # rank 0
    tau = np.einsum("nij,nj->ni", G, rng.uniform(0, 1.5 * FY, (N, m)))
    tau[::9] += rng.standard_normal((len(tau[::9]), n))  # out of range where rank < n
    return G, tau


@pytest.mark.parametrize("method,t_min", [("inf", None), ("2", None), ("inf-min-force", 0.2), ("2-min-force", 0.2)])
def test_batch_equals_loop_of_single_calls(method, t_min):
    rng = np.random.default_rng(42)
    G, tau = mixed_stack(rng)
    fy = rng.uniform(8.0, 12.0, 6)
    batch = allocate_batch(G, tau, fy, method, t_min)
    assert len(batch) == len(G)
    assert batch.tensions.shape == (60, 6) and batch.G_perp.shape == (60, 6, batch.eta.shape[1])
    assert set(batch.status) > {"ok"}  # the stack mixes statuses
    for k in range(len(G)):
        one = allocate(G[k], tau[k], fy, method, t_min)
        item = batch[k]
        assert item.status == one.status, k
        assert item.rank == one.rank
        # the same SVD and solver on the same data: round-off (tensions of order 10 N)
        np.testing.assert_allclose(item.tensions, one.tensions, rtol=0, atol=1e-9)
        assert item.saturation == pytest.approx(one.saturation, abs=1e-10)
        assert item.margin == pytest.approx(one.margin, abs=1e-9)
        np.testing.assert_allclose(item.G_perp @ item.eta, one.G_perp @ one.eta, atol=1e-9)


def test_batch_with_a_shared_G_equals_the_stacked_form():
    rng = np.random.default_rng(1)
    G = rng.standard_normal((2, 5))
    tau = rng.standard_normal((40, 2)) * 5
    shared = allocate_batch(G, tau, FY)
    stacked = allocate_batch(np.repeat(G[None], 40, axis=0), tau, FY)
    np.testing.assert_allclose(shared.tensions, stacked.tensions, atol=1e-10)  # round-off
    assert list(shared.status) == list(stacked.status)


def test_batch_status_counts_and_indexing():
    tau = np.array([[0.5], [2.0], [-0.2]])
    res = allocate_batch(G1, tau, FY)
    assert res.status_counts() == {"ok": 2, "saturated": 1}
    assert res[-1].saturation == pytest.approx(0.2, abs=1e-13)
    with pytest.raises(IndexError, match="out of range for 3 problems"):
        res[3]


def test_docstring_examples_run():
    import doctest
    import importlib

    core = importlib.import_module("tens_ocp.allocation.core")
    result = doctest.testmod(core)
    assert result.attempted > 0 and result.failed == 0


def test_bad_inputs_of_the_public_helpers_are_refused():
    """Found by a black-box test: these used to return numbers (2.0, −15 N), drop an
    imaginary part with a warning, or fail inside scipy."""
    from tens_ocp.allocation import RealTimeAllocator, allocate
    from tens_ocp.allocation.saturation import percent_saturation, saturation_margin

    with pytest.raises(ValueError, match="yield_force must be finite and > 0"):
        percent_saturation([5.0, 5.0], -10.0)
    with pytest.raises(ValueError, match="yield_force must be finite and > 0"):
        saturation_margin([5.0, 5.0], 0.0)
    with pytest.raises(ValueError, match="at least one tendon"):
        percent_saturation([], 10.0)
    with pytest.raises(ValueError, match="G must be real"):
        allocate(np.array([[1j, 1.0]]), [0.5], 10.0)
    rt = RealTimeAllocator(10.0)
    r = rt.step(np.array([[0.1, -0.1]]), [0.5])
    # seed system 1 (G = r[1, −1], r = 0.1 m, f_y = 10 N, τ = 0.5 N·m) by hand:
    # t = t_c + G⁺(τ − G t_c) = 5 + [2.5, −2.5], S = max |2t/f_y − 1| = 0.5
    np.testing.assert_allclose(r.tensions, [7.5, 2.5], atol=1e-14)
    assert r.saturation == pytest.approx(0.5, abs=1e-14) and r.feasible
    with pytest.raises(ValueError, match="tau must be finite"):
        rt.step(np.array([[0.1, -0.1]]), [np.nan])


@pytest.mark.parametrize("method", ["inf", "2"])
def test_shared_matrices_by_index_equal_the_expanded_stack(method):
    """``G_index`` (one null space per distinct matrix) against the same problems with the
    matrices repeated: the same allocation (the same SVD of the same matrix, bit for bit)."""
    rng = np.random.default_rng(3)
    Gs = rng.normal(size=(3, 2, 5))
    index = np.array([2, 0, 0, 1, 2, 2])
    taus = rng.normal(size=(6, 2))
    shared = allocate_batch(Gs, taus, 4.0, method, G_index=index)
    expanded = allocate_batch(Gs[index], taus, 4.0, method)
    np.testing.assert_array_equal(shared.tensions, expanded.tensions)
    np.testing.assert_array_equal(shared.saturation, expanded.saturation)
    np.testing.assert_array_equal(shared.status, expanded.status)


def test_warm_bases_change_the_pivots_not_the_allocation():
    """``warm_basis`` per problem: the optimal bases of a cold run, a wrong (but in-range)
    basis and one of the wrong size all give the cold run's min-max allocation (the
    optimum of the LP is unique in value; a basis that is not dual feasible is replaced by
    a cold start), and the optimal bases start at the optimum (no pivot)."""
    rng = np.random.default_rng(5)
    G = rng.normal(size=(40, 3, 7))
    taus = rng.normal(size=(40, 3))
    cold = allocate_batch(G, taus, 8.0, "inf")
    rho = 7 - 3
    for warm in (np.asarray(cold.active_set), np.tile(np.arange(rho + 1), (40, 1)),
                 np.zeros((40, rho), dtype=int)):
        res = allocate_batch(G, taus, 8.0, "inf", warm_basis=warm)
        np.testing.assert_allclose(res.saturation, cold.saturation, rtol=1e-12, atol=1e-12)
    from tens_ocp.allocation.minmax import chebyshev_batch
    D = 2.0 / 8.0
    A = D * cold.G_perp
    b = D * np.einsum("kmn,kn->km", cold.G_pinv, taus) - 1.0
    again = chebyshev_batch(A, b, warm_basis=np.asarray(cold.active_set))
    assert np.all(again.iterations == 0)
    np.testing.assert_allclose(again.value, cold.saturation, rtol=1e-12)
