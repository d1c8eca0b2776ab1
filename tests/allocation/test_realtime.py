"""RealTimeAllocator against allocate (the independent, SVD-based path).

Along a smooth helix-mcmp trajectory, on random G, rank-deficient G, out-of-range τ, jumps
in G and infeasible tautness bounds, for all four minimizers of seed §4. What is compared:

* ``"2"`` and ``"2-min-force"``: the tensions (unique minimizers);
* ``"inf"``: the optimal value S (eq. 3) and the feasibility of t (``G t = τ``); η∞* need
  not be unique;
* ``"inf-min-force"``: the optimal value ``max t`` and ``t ≥ t_min``, ``G t = τ``;
* the status of every step.
"""

from __future__ import annotations

import numpy as np
import pytest

import tens_ocp
from tens_ocp.allocation import AllocationStatus, RealTimeAllocation, RealTimeAllocator, allocate, realtime
from tens_ocp.allocation.minmax import CERT_RTOL

METHODS = [("inf", None), ("2", None), ("inf-min-force", 2.0), ("2-min-force", 2.0)]
METHOD_IDS = [m for m, _ in METHODS]

# Both LP results carry a certificate with duality gap ≤ CERT_RTOL (1 + S) (the exact
# solver's and the warm basis's), so their optimal values differ by at most twice that.
VALUE_RTOL = 2 * CERT_RTOL
# η₂*: t = t_d + Gᵀ(GGᵀ)⁻¹(τ − G t_d) against the SVD formula; the normal equations add
# ~eps·cond(GGᵀ) ≤ 2e-10 relative for the accepted cond(GGᵀ) ≤ 1e6 (helix-mcmp: ~1e2).
CLOSED_FORM_RTOL = 1e-9
# η₂†: allocate's NNLS accepts its KKT conditions at 1e-9 relative (least_squares.KKT_RTOL,
# now polished on the active set); measured deviation from the exact active-set solution
# 2.9e-12 along the helix trajectory and 7.5e-11 on the random sequences, relative to ‖t‖∞.
MIN_NORM_RTOL = 1e-9
# G t = τ: t is formed from LU/Cholesky factors of n × n matrices; round-off relative to
# ‖G‖‖t‖ + ‖τ‖ is ~1e-14 for cond(G) ≲ 1e2; 1e-10 leaves room for cond(G) up to 1e3.
EQ_RTOL = 1e-10


def _compare(method, t_min, fy, G, tau, got: RealTimeAllocation, ref) -> None:
    """One step of the allocator against allocate for the same (G, τ, method)."""
    assert got.status == ref.status
    scale = np.abs(G).max() * np.abs(ref.tensions).max() + np.abs(tau).max()
    np.testing.assert_allclose(G @ got.tensions, G @ ref.tensions, atol=EQ_RTOL * scale)
    if method == "inf":
        assert got.saturation == pytest.approx(ref.saturation, rel=VALUE_RTOL, abs=VALUE_RTOL)
    elif method == "inf-min-force":
        assert got.tensions.max() == pytest.approx(ref.tensions.max(), rel=VALUE_RTOL, abs=VALUE_RTOL)
        # (G.shape test, not got.eta: reading η would compute the allocator's lazy basis)
        if ref.status is not AllocationStatus.INFEASIBLE and G.shape[0] < G.shape[1]:
            assert got.tensions.min() >= t_min - VALUE_RTOL * (1 + np.abs(got.tensions).max())
    elif method == "2":
        np.testing.assert_allclose(got.tensions, ref.tensions, rtol=0, atol=CLOSED_FORM_RTOL * np.abs(ref.tensions).max())
    else:
        np.testing.assert_allclose(got.tensions, ref.tensions, rtol=0, atol=MIN_NORM_RTOL * np.abs(ref.tensions).max())
    assert got.saturation == pytest.approx(float(np.abs(2 * got.tensions / fy - 1).max()), rel=1e-12)


def _run(alloc: RealTimeAllocator, method, t_min, fy, Gs, taus) -> list[RealTimeAllocation]:
    out = []
    for G, tau in zip(Gs, taus):
        got = alloc.step(G, tau)
        _compare(method, t_min, fy, G, tau, got, allocate(G, tau, fy, method, t_min))
        out.append(got)
    return out


# --------------------------------------------------------------------------------------
# a real trajectory: helix-mcmp, rest to rest in 0.1 s with a smoothstep s(t)
# --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def helix():
    prob = tens_ocp.load_problem("helix-mcmp")
    dyn = tens_ocp.PathDynamics(prob.model, prob.path)
    T, K = 0.1, 400  # 0.1 s (the min time is 0.095 s): S > 1 on about a quarter of the steps
    x = np.linspace(0.0, 1.0, K)
    s = 3 * x**2 - 2 * x**3
    grid = dyn.evaluate(s)
    tau = grid.tau((6 - 12 * x) / T**2, (6 * x - 6 * x**2) / T)
    return prob.model.yield_forces, grid.G, tau


@pytest.mark.parametrize("method,t_min", METHODS, ids=METHOD_IDS)
def test_helix_trajectory_matches_allocate(helix, method, t_min):
    fy, Gs, taus = helix
    alloc = RealTimeAllocator(fy, method, t_min)
    out = _run(alloc, method, t_min, fy, Gs, taus)
    statuses = {str(o.status) for o in out}
    assert statuses >= {"ok", "saturated"}, "the trajectory should exercise both statuses"
    counts = alloc.route_counts
    assert counts["exact"] == 0  # G(q) keeps full row rank with cond ≈ 10 along this path
    # the warm basis / active set is reused on most steps (that is the point of the class)
    assert counts["fast"] >= 0.9 * len(Gs), counts


def test_helix_null_space_basis_is_continuous(helix):
    """G⊥ is orthonormal, spans null(G), varies smoothly, and η = G⊥ᵀ t."""
    fy, Gs, taus = helix
    alloc = RealTimeAllocator(fy, "inf")
    prev = None
    for G, tau in zip(Gs, taus):
        r = alloc.step(G, tau)
        N = r.G_perp
        assert N.shape == (21, 9)
        np.testing.assert_allclose(N.T @ N, np.eye(9), atol=1e-13)  # Cholesky QR, cond(N₁) ≤ √2
        np.testing.assert_allclose(G @ N, 0.0, atol=1e-12 * np.abs(G).max())
        np.testing.assert_allclose(r.eta, N.T @ r.tensions, atol=1e-12)
        if prev is not None:
            # consecutive path points differ by Δs = 1/400: the basis moves by O(Δs)
            assert np.abs(N - prev).max() < 0.05
        prev = N
    assert not N.flags.writeable


# --------------------------------------------------------------------------------------
# the lazy null-space basis: eta and G_perp computed on first access
# --------------------------------------------------------------------------------------
# Cholesky QR of N₁ with σ_min(N₁)² ≥ 1/2 (the guard) or a Householder QR: orthonormal to
# a few ulp times √ρ; 1e-13 leaves a factor ~100.
ORTHO_ATOL = 1e-13


def _check_basis(G, tau, r: RealTimeAllocation) -> None:
    """G⊥ orthonormal, spanning null(G) (ρ = m − n columns, G G⊥ = 0), t = G⁺τ + G⊥η."""
    n, m = G.shape
    N = r.G_perp
    assert N.shape == (m, m - n) and not N.flags.writeable
    np.testing.assert_allclose(N.T @ N, np.eye(m - n), atol=ORTHO_ATOL)
    # G G⊥ = 0 to round-off of the projection, relative to ‖G‖ (cond(G) ≲ 1e2 here)
    np.testing.assert_allclose(G @ N, 0.0, atol=1e-12 * np.abs(G).max())
    # t = G⁺τ + G⊥η with G⁺ from numpy's SVD (independent of the allocator)
    t = np.linalg.pinv(G) @ tau + N @ r.eta
    np.testing.assert_allclose(t, r.tensions, atol=1e-11 * (1.0 + np.abs(r.tensions).max()))
    assert r.eta is r.eta and r.G_perp is N  # cached: the same arrays on every read


@pytest.mark.parametrize("method,t_min", METHODS, ids=METHOD_IDS)
@pytest.mark.parametrize("refresh", [1, 7, realtime.BASIS_REFRESH, 10**9])
def test_lazy_basis_read_late(helix, method, t_min, refresh):
    """Results kept and read only after the whole trajectory (newest first, then oldest),
    for anchors refreshed every step, every few steps, by default and never."""
    fy, Gs, taus = helix
    alloc = RealTimeAllocator(fy, method, t_min, basis_refresh=refresh)
    out = [alloc.step(G, tau) for G, tau in zip(Gs, taus)]
    order = list(range(len(out) - 1, len(out) // 2, -1)) + list(range(len(out) // 2 + 1))
    for k in order:
        _check_basis(Gs[k], taus[k], out[k])


@pytest.mark.parametrize("method,t_min", METHODS, ids=METHOD_IDS)
def test_reading_the_basis_does_not_change_the_allocation(helix, method, t_min):
    """Routes and optimal values do not depend on whether (or when) G_perp is read.

    The ``"solve"`` steps run the exact solver in the coordinates of the basis, which differs
    with the anchor it was projected from, so the minimizer of a non-unique LP may differ;
    the compared values are those of ``_compare``.
    """
    fy, Gs, taus = helix
    reader = RealTimeAllocator(fy, method, t_min)
    lazy = RealTimeAllocator(fy, method, t_min)
    for G, tau in zip(Gs, taus):
        r = reader.step(G, tau)
        _check_basis(G, tau, r)
        got = lazy.step(G, tau)
        assert got.route == r.route and got.status == r.status
        _compare(method, t_min, fy, G, tau, got, allocate(G, tau, fy, method, t_min))


def test_lazy_basis_across_jumps_rank_loss_and_reset(helix):
    """Guard failures (jumps in G), "exact" steps (rank loss) and reset, read afterwards."""
    fy, Gs, taus = helix
    rng = np.random.default_rng(21)
    alloc = RealTimeAllocator(fy, "inf")
    seq, out = [], []
    for k in range(0, 120, 3):
        G, tau = Gs[(k * 37) % len(Gs)], taus[(k * 37) % len(Gs)]  # far-apart points: jumps
        if k % 30 == 0:
            G = rng.standard_normal((12, 21))
            tau = G @ rng.uniform(5.0, 45.0, 21)
        if k == 60:
            Gr = G.copy()
            Gr[3] = Gr[5]  # rank loss: an "exact" step
            seq.append((Gr, Gr @ np.full(21, 20.0)))
            out.append(alloc.step(*seq[-1]))
            assert out[-1].route == "exact"
        if k == 90:
            alloc.reset()
        seq.append((G, tau))
        out.append(alloc.step(G, tau))
    for (G, tau), r in zip(seq, out):
        if r.route != "exact":
            _check_basis(G, tau, r)


def test_lazy_basis_uses_the_G_of_its_step(helix):
    """The result keeps its own copy of G: changing the caller's array afterwards does not
    change the basis read later."""
    fy, Gs, taus = helix
    alloc = RealTimeAllocator(fy, "inf")
    for G, tau in zip(Gs[:10], taus[:10]):
        alloc.step(G, tau)
    G = Gs[10].copy()
    r = alloc.step(G, taus[10])
    assert r.route == "fast"
    G[:] = Gs[200]
    _check_basis(Gs[10], taus[10], r)


def test_result_is_read_only():
    alloc = RealTimeAllocator(10.0, "inf")
    G = np.array([[0.1, -0.1, 0.2]])
    alloc.step(G, np.array([0.5]))
    r = alloc.step(G, np.array([0.6]))
    for name in ("tensions", "eta", "G_perp", "saturation", "status", "route"):
        with pytest.raises(AttributeError):
            setattr(r, name, None)
    assert not hasattr(r, "__dict__") and not r.G_perp.flags.writeable
    assert "route='fast'" in repr(r)


# --------------------------------------------------------------------------------------
# the "pivot" route: dual simplex pivots from the previous optimal basis
# --------------------------------------------------------------------------------------
def _highs_value(method, t_min, fy, G, tau) -> float:
    """Optimal value of the LP by HiGHS in the tension space, independent of both solvers.

    ``"inf"``: ``min θ`` s.t. ``±(D t − 1) ≤ θ``, ``G t = τ``; ``"inf-min-force"``:
    ``min θ`` s.t. ``t ≤ θ``, ``t ≥ t_min``, ``G t = τ``.
    """
    from scipy.optimize import linprog

    n, m = G.shape
    c = np.zeros(m + 1)
    c[m] = 1.0
    one = np.ones((m, 1))
    if method == "inf":
        D = np.diag(2.0 / np.broadcast_to(fy, (m,)))
        A_ub = np.block([[D, -one], [-D, -one]])
        b_ub = np.concatenate([np.ones(m), -np.ones(m)])
        bounds = [(None, None)] * (m + 1)
    else:
        A_ub = np.block([[np.eye(m), -one]])
        b_ub = np.zeros(m)
        bounds = [(t_min, None)] * m + [(None, None)]
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=np.hstack([G, np.zeros((n, 1))]), b_eq=tau,
                  bounds=bounds, method="highs")
    assert res.status == 0, res.message
    return float(res.fun)


@pytest.mark.parametrize("method,t_min", [("inf", None), ("inf-min-force", 2.0)], ids=["inf", "inf-min-force"])
def test_helix_active_set_changes_take_the_pivot_route(helix, method, t_min):
    """Along the trajectory the optimal basis changes; the pivots find the new one.

    The steps whose warm basis fails its certificate are re-solved by a few dual simplex
    pivots (not by the exact solver), each certified, with allocate's optimal value and,
    independently, HiGHS's.
    """
    fy, Gs, taus = helix
    alloc = RealTimeAllocator(fy, method, t_min)
    out = _run(alloc, method, t_min, fy, Gs, taus)
    counts = alloc.route_counts
    assert counts["pivot"] >= 10, counts  # the basis changes ~20 times along this path
    assert counts["solve"] <= 2, counts  # the first step (no basis yet), not the changes
    pivoted = [k for k, o in enumerate(out) if o.route == "pivot"]
    for k in pivoted:
        o = out[k]
        value = o.saturation if method == "inf" else o.tensions.max()
        # the certificate of the exact solver: gap ≤ CERT_RTOL (1 + |value|)
        assert o.optimality_gap <= CERT_RTOL * (1.0 + abs(value))
        # HiGHS's own optimality tolerances (~1e-7 primal/dual feasibility by default)
        assert value == pytest.approx(_highs_value(method, t_min, fy, Gs[k], taus[k]), rel=1e-6, abs=1e-6)
    # the basis found by the pivots is kept as the warm basis of the next step
    assert all(out[k + 1].route in ("fast", "pivot") for k in pivoted if k + 1 < len(out))


@pytest.mark.parametrize("method,t_min", [("inf", None), ("inf-min-force", 2.0)], ids=["inf", "inf-min-force"])
@pytest.mark.parametrize("n,m", [(3, 7), (6, 9)])
def test_random_active_set_changes_pivot(method, t_min, n, m):
    """A drifting G with a new random τ at every step: the basis changes at almost every
    step, and most steps are solved by pivots, with allocate's results (compared in _run)."""
    rng = np.random.default_rng(100 * n + m)
    Gs, taus = _random_sequence(rng, 60, n, m, 0.002)
    alloc = RealTimeAllocator(10.0, method, t_min)
    _run(alloc, method, t_min, 10.0, Gs, taus)
    counts = alloc.route_counts
    assert counts["pivot"] >= counts["solve"], counts


@pytest.mark.parametrize("method,t_min", [("inf", None), ("inf-min-force", 2.0)], ids=["inf", "inf-min-force"])
def test_pivot_limit_falls_back_to_the_exact_solver(helix, method, t_min, monkeypatch):
    """With one pivot allowed, basis changes that need more take the exact solver; every
    step still matches allocate."""
    monkeypatch.setattr(realtime, "_MAX_PIVOTS", 1)
    fy, Gs, taus = helix
    rng = np.random.default_rng(8)
    # every 10th step a random τ in the range of G: the basis moves by several lines
    taus = [G @ rng.uniform(5.0, 45.0, 21) if k % 10 == 5 else tau for k, (G, tau) in enumerate(zip(Gs, taus))]
    alloc = RealTimeAllocator(fy, method, t_min)
    _run(alloc, method, t_min, fy, Gs[:200], taus[:200])
    counts = alloc.route_counts
    assert counts["pivot"] >= 1 and counts["solve"] >= 5, counts


# --------------------------------------------------------------------------------------
# random G: independent problems (every step is a jump), slowly varying sequences
# --------------------------------------------------------------------------------------
def _random_sequence(rng, K, n, m, drift):
    G0 = rng.standard_normal((n, m))
    Gs, taus = [], []
    for k in range(K):
        G = G0 + drift * k * rng.standard_normal((n, m)) if drift else rng.standard_normal((n, m))
        if drift:
            G0 = G
        t0 = rng.uniform(-2.0, 12.0, m)  # some steps need S > 1 (f_y = 10)
        Gs.append(G)
        taus.append(G @ t0)
    return Gs, taus


@pytest.mark.parametrize("method,t_min", METHODS, ids=METHOD_IDS)
@pytest.mark.parametrize("n,m", [(1, 2), (2, 3), (3, 7), (6, 9), (12, 21)])
@pytest.mark.parametrize("drift", [0.0, 0.002], ids=["independent", "drifting"])
def test_random_sequences_match_allocate(method, t_min, n, m, drift):
    rng = np.random.default_rng(100 * n + m)
    Gs, taus = _random_sequence(rng, 60, n, m, drift)
    alloc = RealTimeAllocator(10.0, method, t_min)
    _run(alloc, method, t_min, 10.0, Gs, taus)


def test_square_G_has_one_allocation():
    rng = np.random.default_rng(3)
    for method, t_min in METHODS:
        alloc = RealTimeAllocator(10.0, method, t_min)
        Gs, taus = _random_sequence(rng, 10, 4, 4, 0.001)
        out = _run(alloc, method, t_min, 10.0, Gs, taus)
        assert all(o.eta.shape == (0,) for o in out)


# --------------------------------------------------------------------------------------
# rank loss, out-of-range τ, jumps, infeasible tautness
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("method,t_min", METHODS, ids=METHOD_IDS)
def test_rank_loss_and_recovery(helix, method, t_min):
    """A step with a rank-deficient G takes allocate's path; the next ones are right again."""
    fy, Gs, taus = helix
    alloc = RealTimeAllocator(fy, method, t_min)
    _run(alloc, method, t_min, fy, Gs[:20], taus[:20])
    G = Gs[20].copy()
    G[3] = G[5]  # rank 11 < 12
    tau_in = G @ np.full(21, 20.0)
    tau_out = tau_in.copy()
    tau_out[3] += 1.0  # not in the range of G (rows 3 and 5 equal, τ₃ ≠ τ₅)
    r_in, r_out = _run(alloc, method, t_min, fy, [G, G], [tau_in, tau_out])
    assert r_in.route == "exact" and r_out.route == "exact"
    assert r_in.status is not AllocationStatus.OUT_OF_RANGE
    assert r_out.status is AllocationStatus.OUT_OF_RANGE
    assert r_out.range_residual > 0.1
    # nearly rank-deficient (cond(G) ~ 1e5 > 1e3): the SVD path too
    G2 = Gs[21].copy()
    G2[3] = G2[5] + 1e-5 * G2[3]
    (r_near,) = _run(alloc, method, t_min, fy, [G2], [G2 @ np.full(21, 20.0)])
    assert r_near.route == "exact"
    out = _run(alloc, method, t_min, fy, Gs[22:60], taus[22:60])
    assert out[-1].route in ("fast", "solve")


@pytest.mark.parametrize("method,t_min", METHODS, ids=METHOD_IDS)
def test_jumps_in_G(helix, method, t_min):
    """Alternating between far-apart configurations and random G of the same size."""
    fy, Gs, taus = helix
    rng = np.random.default_rng(5)
    seq_G, seq_tau = [], []
    for k in range(30):
        j = (k * 131) % len(Gs)  # far-apart path points
        seq_G.append(Gs[j])
        seq_tau.append(taus[j])
        if k % 3 == 0:
            G = rng.standard_normal((12, 21))
            seq_G.append(G)
            seq_tau.append(G @ rng.uniform(5.0, 45.0, 21))
    alloc = RealTimeAllocator(fy, method, t_min)
    _run(alloc, method, t_min, fy, seq_G, seq_tau)


@pytest.mark.parametrize("method", ["inf-min-force", "2-min-force"])
def test_infeasible_tautness(method):
    """No η gives t ≥ t_min (G has no positive self-stress): infeasible, as allocate says.

    helix-mcmp has a strictly positive self-stress, so any t_min is reachable there; random
    G with ρ = 2 often have none.
    """
    rng = np.random.default_rng(11)
    Gs, taus = _random_sequence(rng, 80, 3, 5, 0.01)
    alloc = RealTimeAllocator(10.0, method, 1.0)
    out = _run(alloc, method, 1.0, 10.0, Gs, taus)
    statuses = {str(o.status) for o in out}
    assert "infeasible" in statuses and statuses - {"infeasible"}, statuses


def test_reset_forgets_the_basis(helix):
    fy, Gs, taus = helix
    alloc = RealTimeAllocator(fy, "inf")
    for G, tau in zip(Gs[:5], taus[:5]):
        alloc.step(G, tau)
    assert alloc.step(Gs[5], taus[5]).route == "fast"
    alloc.reset()
    assert alloc.step(Gs[6], taus[6]).route == "solve"


# --------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "args,kwargs,match",
    [
        ((10.0, "linf"), {}, "unknown method"),
        ((10.0, "inf-min-force"), {}, "needs min_tension"),
        ((10.0, "inf", 1.0), {}, "only used by the min-force"),
        ((-1.0,), {}, "yield_force must be > 0"),
        (([10.0, 10.0], "2-min-force", [1.0, 1.0, 1.0]), {}, "different lengths"),
        (([10.0, 10.0], "2-min-force", [1.0, 11.0]), {}, "below yield_force"),
        ((10.0,), {"range_rtol": 0.0}, "range_rtol"),
        ((10.0,), {"cond_max": float("nan")}, "cond_max"),
        ((10.0,), {"basis_refresh": 0}, "basis_refresh"),
        ((10.0,), {"basis_refresh": 2.5}, "basis_refresh"),
    ],
)
def test_bad_arguments(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        RealTimeAllocator(*args, **kwargs)


def test_bad_steps():
    alloc = RealTimeAllocator([10.0, 10.0, 10.0])
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        alloc.step(np.ones((1, 4)), np.ones(1))  # m ≠ len(yield_force), checked by allocate
    alloc.step(np.array([[1.0, -1.0, 0.5]]), np.array([1.0]))
    with pytest.raises(ValueError, match="fixed by the first step"):
        alloc.step(np.ones((2, 3)), np.ones(2))
    with pytest.raises(ValueError, match="finite"):
        alloc.step(np.array([[1.0, np.nan, 0.5]]), np.array([1.0]))
    with pytest.raises(ValueError, match="finite"):
        alloc.step(np.array([[1.0, -1.0, 0.5]]), np.array([np.inf]))
    with pytest.raises(TypeError):
        RealTimeAllocator(10.0, "inf", None, bogus=1)  # type: ignore[call-arg]
