"""Benchmark of the min-max allocation η∞* (seed §4) against a general-purpose LP.

Run ``python benchmarks/bench_allocation.py`` (10⁴ problems per size, about a minute, most
of it in HiGHS) or ``python benchmarks/bench_allocation.py --quick`` (500 problems).

For each size (n, m) it draws random coupling matrices G (standard normal entries, full
row rank) and generalized forces τ = G t₀ with t₀ uniform in [−0.25, 1.25] f_y, then

* allocates the whole batch with ``tens_ocp.allocation.allocate_batch(..., method="inf")``
  (batched SVD, closed form for ρ = 1, batched exact simplex for ρ ≥ 2), timed end to end;
* solves the same LP one problem at a time with ``scipy.optimize.linprog(method="highs")``
  in the η-form of the seed, ``min θ s.t. −θ e ≤ D(G⊥η + G⁺τ) − e ≤ θ e``, timing only the
  ``linprog`` calls (G⁺ and G⊥ are computed beforehand and not charged to HiGHS);

and prints the time ratio and the largest relative difference of the optimal values
``S = min_η ‖D t(η) − e‖∞``. Then it measures the single-call rate of
``allocate(..., method="inf")`` at a tracking-control size (n = 18, m = 30, ρ = 12), cold
and warm-started from the previous step along a smooth trajectory.

The numbers printed are measurements on the machine at hand, not assertions.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from tens_ocp.allocation import allocate, allocate_batch
from tens_ocp.allocation.minmax import chebyshev_batch
from tens_ocp.linalg import range_and_null_space

YIELD_FORCE = 10.0  # N, the seed's value
SIZES = [(1, 2), (2, 4), (6, 9), (12, 18)]


def random_problems(rng: np.random.Generator, N: int, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """N random (G, τ) with τ = G t₀ in the range of G, t₀ uniform in [−0.25, 1.25] f_y
    (so that some problems cannot be allocated without saturation)."""
    G = rng.standard_normal((N, n, m))
    t0 = rng.uniform(-0.25 * YIELD_FORCE, 1.25 * YIELD_FORCE, (N, m))
    tau = np.einsum("nij,nj->ni", G, t0)
    return G, tau


def highs_values(G: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, float]:
    """Optimal S of every problem by linprog/HiGHS, one by one; returns (values, seconds)."""
    from scipy.optimize import linprog

    N, n, m = G.shape
    D = 2.0 / YIELD_FORCE
    forms = []
    for i in range(N):
        rank, G_pinv, G_perp = range_and_null_space(G[i])
        rho = m - rank
        A = D * G_perp
        b = D * (G_pinv @ tau[i]) - 1.0
        # variables (η, θ): A η − θ ≤ −b and −A η − θ ≤ b
        A_ub = np.block([[A, -np.ones((m, 1))], [-A, -np.ones((m, 1))]])
        forms.append((np.r_[np.zeros(rho), 1.0], A_ub, np.r_[-b, b], [(None, None)] * (rho + 1)))
    values = np.empty(N)
    t0 = time.perf_counter()
    for i, (c, A_ub, b_ub, bounds) in enumerate(forms):
        res = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
        values[i] = res.fun if res.status == 0 else np.nan
    return values, time.perf_counter() - t0


def bench_batch(N: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    rows = []
    for n, m in SIZES:
        G, tau = random_problems(rng, N, n, m)
        allocate_batch(G[:10], tau[:10], YIELD_FORCE, "inf")  # warm up imports/caches
        t0 = time.perf_counter()
        res = allocate_batch(G, tau, YIELD_FORCE, "inf")
        t_ours = time.perf_counter() - t0
        ref, t_highs = highs_values(G, tau)
        rel = np.abs(res.saturation - ref) / np.maximum(np.abs(ref), 1e-300)
        rows.append(dict(n=n, m=m, rho=m - n, N=N, ours=t_ours, highs=t_highs, ratio=t_highs / t_ours,
                         rel=float(np.nanmax(rel)), gap=float(res.optimality_gap.max()),
                         failed=int(np.isnan(ref).sum()), saturated=int((res.saturation > 1).sum())))
    return rows


def smooth_trajectory(rng: np.random.Generator, steps: int, n: int, m: int, dt: float):
    """G(q(t)) and τ(t) varying smoothly (a stand-in for a control loop at 1/dt Hz)."""
    G0 = rng.standard_normal((n, m))
    G1 = rng.standard_normal((n, m)) * 0.2
    t_a = rng.uniform(3.0, 7.0, m)
    t_b = rng.uniform(-1.0, 1.0, m)
    for k in range(steps):
        s = k * dt
        G = G0 + np.sin(2 * np.pi * 0.5 * s) * G1
        yield G, G @ (t_a + np.sin(2 * np.pi * 1.0 * s) * t_b)


def bench_latency(calls: int, seed: int, n: int = 18, m: int = 30) -> dict:
    rng = np.random.default_rng(seed)
    G, tau = random_problems(rng, 200, n, m)
    for i in range(20):
        allocate(G[i], tau[i], YIELD_FORCE, "inf")
    # cold: independent problems, no warm start
    t0 = time.perf_counter()
    for i in range(calls):
        allocate(G[i % 200], tau[i % 200], YIELD_FORCE, "inf")
    cold = calls / (time.perf_counter() - t0)
    # the pieces: the SVD helper alone, and the pivots of a cold start
    t0 = time.perf_counter()
    for i in range(calls):
        range_and_null_space(G[i % 200])
    svd = calls / (time.perf_counter() - t0)
    pivots = []
    for i in range(200):
        r, Gp, Gq = range_and_null_space(G[i])
        sol = chebyshev_batch((0.2 * Gq)[None], (0.2 * (Gp @ tau[i]) - 1.0)[None])
        pivots.append(int(sol.iterations[0]))
    # warm: a smooth trajectory at 1 kHz, each step warm-started from the previous one
    traj = list(smooth_trajectory(rng, calls, n, m, 1e-3))
    prev = None
    warm_pivots = []
    t0 = time.perf_counter()
    for Gk, tk in traj:
        prev = allocate(Gk, tk, YIELD_FORCE, "inf", warm_start=prev)
    warm = calls / (time.perf_counter() - t0)
    prev = None
    for Gk, tk in traj[:200]:
        r, Gp, Gq = range_and_null_space(Gk)
        w = None if prev is None else np.array(prev.active_set)[None]
        sol = chebyshev_batch((0.2 * Gq)[None], (0.2 * (Gp @ tk) - 1.0)[None], warm_basis=w)
        warm_pivots.append(int(sol.iterations[0]))
        prev = allocate(Gk, tk, YIELD_FORCE, "inf", warm_start=prev)
    return dict(n=n, m=m, rho=m - n, cold=cold, warm=warm, svd=svd,
                pivots=float(np.mean(pivots)), warm_pivots=float(np.mean(warm_pivots[1:])))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="500 problems per size instead of 10⁴")
    parser.add_argument("--n", type=int, default=None, help="problems per size (overrides --quick)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    N = args.n or (500 if args.quick else 10_000)
    calls = 500 if args.quick else 3000

    print(f"min-max allocation η∞*: {N} random (G, τ) per size, f_y = {YIELD_FORCE} N")
    print(f"{'n':>3} {'m':>3} {'ρ':>3} | {'ours [s]':>9} {'linprog [s]':>11} {'ratio':>8} | "
          f"{'max rel diff S':>14} {'max gap':>9} | {'S>1':>5}")
    for r in bench_batch(N, args.seed):
        print(f"{r['n']:>3} {r['m']:>3} {r['rho']:>3} | {r['ours']:>9.3f} {r['highs']:>11.3f} "
              f"{r['ratio']:>7.0f}x | {r['rel']:>14.2e} {r['gap']:>9.1e} | {r['saturated']:>5}"
              + (f"  ({r['failed']} linprog failures)" if r["failed"] else ""))
    lat = bench_latency(calls, args.seed)
    print()
    print(f"single call allocate(method='inf') at n = {lat['n']}, m = {lat['m']}, ρ = {lat['rho']}:")
    print(f"  cold start : {lat['cold']:8.0f} calls/s  ({lat['pivots']:.1f} simplex pivots on average)")
    print(f"  warm start : {lat['warm']:8.0f} calls/s  ({lat['warm_pivots']:.2f} pivots, smooth trajectory at 1 kHz)")
    print(f"  SVD only   : {lat['svd']:8.0f} calls/s  (tens_ocp.linalg.range_and_null_space, the floor)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
