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

Finally (``--realtime`` runs only this part) it measures control steps per second of
``tens_ocp.allocation.RealTimeAllocator.step`` along the helix-mcmp minimum-time maneuver
(the toppra profile at 200 path points, sampled at 2000 uniform instants, i.e. a 21 kHz
loop over T ≈ 0.095 s; τ = u s̈ + v₂ ṡ² + v₀ from ``tens_ocp.PathDynamics``), against
``allocate`` cold and ``allocate(..., warm_start=previous)`` in the same run, for the four
minimizers (t_min = 1 N for the min-force ones). Rates are given in wall-clock time and in
process CPU time (the machine may be shared), with the routes the allocator took and its
largest deviation from ``allocate`` (optimal value S for "inf", max t for "inf-min-force",
tensions for "2" and "2-min-force").

The numbers printed are measurements on the machine at hand, not assertions.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from tens_ocp.allocation import RealTimeAllocator, allocate, allocate_batch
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


REALTIME_METHODS = [("inf", None), ("2", None), ("inf-min-force", 1.0), ("2-min-force", 1.0)]


def helix_maneuver(steps: int) -> tuple[np.ndarray, list[np.ndarray], list[np.ndarray], float]:
    """(f_y, G_k, τ_k, T) along the helix-mcmp minimum-time maneuver at ``steps`` instants.

    The toppra profile has a constant s̈ on each grid interval, so between grid times
    ``s = s_i + ṡ_i Δt + s̈_i Δt²/2`` and ``ṡ = ṡ_i + s̈_i Δt``.
    """
    import tens_ocp

    prob = tens_ocp.load_problem("helix-mcmp")
    sol = tens_ocp.solve(prob, method="toppra", grid=200)
    if not sol.ok:
        raise RuntimeError(f"toppra failed on helix-mcmp: {sol.message}")
    T = float(sol.t[-1])
    times = np.linspace(0.0, T, steps)
    i = np.clip(np.searchsorted(sol.t, times, side="right") - 1, 0, sol.t.size - 2)
    dt = times - sol.t[i]
    sdd = sol.sdd[i]
    sd = np.maximum(sol.sd[i] + sdd * dt, 0.0)
    s = np.clip(sol.s[i] + sol.sd[i] * dt + 0.5 * sdd * dt**2, sol.s[0], sol.s[-1])
    grid = tens_ocp.PathDynamics(prob.model, prob.path).evaluate(s)
    tau = grid.tau(sdd, sd)
    return prob.model.yield_forces, list(grid.G), list(tau), T


def _rates(run, steps: int, repeat: int) -> tuple[float, float]:
    """Steps per second of ``run()`` in wall-clock and process CPU time, best of ``repeat``
    runs (the machine may be shared: the fastest run is the least disturbed one)."""
    wall, cpu = np.inf, np.inf
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        run()
        wall = min(wall, time.perf_counter() - w0)
        cpu = min(cpu, time.process_time() - c0)
    return steps / wall, steps / max(cpu, 1e-9)


def _deviation(method: str, got, ref) -> float:
    """Deviation of one allocator step from allocate in the compared quantity."""
    if method == "inf":
        return abs(got.saturation - ref.saturation)
    if method == "inf-min-force":
        return abs(float(got.tensions.max()) - float(ref.tensions.max()))
    return float(np.abs(got.tensions - ref.tensions).max())


def bench_realtime(steps: int, repeat: int = 3) -> tuple[list[dict], float]:
    """Steps/s of allocate (cold, warm) and RealTimeAllocator.step along the maneuver.

    The timed loops keep only the last result, as a control loop does.
    """
    fy, Gs, taus, T = helix_maneuver(steps)
    rows = []
    for method, t_min in REALTIME_METHODS:
        for k in range(20):  # warm up imports and caches
            allocate(Gs[k], taus[k], fy, method, t_min)

        def cold_run():
            for G, tau in zip(Gs, taus):
                allocate(G, tau, fy, method, t_min)

        def warm_run():
            prev = None
            for G, tau in zip(Gs, taus):
                prev = allocate(G, tau, fy, method, t_min, warm_start=prev)

        routes = {}

        def rt_run():
            alloc = RealTimeAllocator(fy, method, t_min)  # a fresh one per run: same start
            for G, tau in zip(Gs, taus):
                alloc.step(G, tau)
            routes.update(alloc.route_counts)

        cold, warm, rt = (_rates(run, steps, repeat) for run in (cold_run, warm_run, rt_run))
        # per-step latency of a fresh allocator (its own pass: nothing else runs in between)
        alloc = RealTimeAllocator(fy, method, t_min)
        lat = np.empty(steps)
        for k, (G, tau) in enumerate(zip(Gs, taus)):
            t0 = time.perf_counter()
            alloc.step(G, tau)
            lat[k] = time.perf_counter() - t0
        # untimed pass: deviation from allocate
        alloc = RealTimeAllocator(fy, method, t_min)
        dev, not_ok = 0.0, 0
        for G, tau in zip(Gs, taus):
            ref = allocate(G, tau, fy, method, t_min)
            dev = max(dev, _deviation(method, alloc.step(G, tau), ref))
            not_ok += ref.status != "ok"
        rows.append(dict(method=method, cold=cold, warm=warm, rt=rt, routes=routes, dev=dev, not_ok=not_ok,
                         p50=float(np.median(lat)), p99=float(np.quantile(lat, 0.99)), worst=float(lat.max())))
    return rows, T


def print_realtime(rows: list[dict], steps: int, T: float) -> None:
    print(f"control steps along helix-mcmp (n = 12, m = 21, ρ = 9): {steps} steps over the "
          f"min-time maneuver T = {T:.4f} s ({steps / T / 1e3:.0f} kHz loop)")
    print("steps/s, best run, wall clock (process CPU time in parentheses); ratios of the wall-clock rates")
    print(f"{'method':>14} | {'allocate cold':>17} {'allocate warm':>17} {'RealTimeAllocator':>19} | "
          f"{'vs cold':>7} {'vs warm':>7} | {'fast/pivot/solve/exact':>22} {'max dev':>8} {'not ok':>6}")
    for r in rows:
        c, w, t = r["cold"], r["warm"], r["rt"]
        routes = "/".join(str(r["routes"][k]) for k in ("fast", "pivot", "solve", "exact"))
        print(f"{r['method']:>14} | {c[0]:7.0f} ({c[1]:7.0f}) {w[0]:7.0f} ({w[1]:7.0f}) {t[0]:8.0f} ({t[1]:8.0f}) | "
              f"{t[0] / c[0]:6.1f}x {t[0] / w[0]:6.1f}x | {routes:>22} {r['dev']:8.1e} {r['not_ok']:>6}")
    print("RealTimeAllocator.step latency, µs (median / 99th percentile / worst):")
    for r in rows:
        print(f"{r['method']:>14} : {r['p50'] * 1e6:6.0f} / {r['p99'] * 1e6:6.0f} / {r['worst'] * 1e6:6.0f}")
    print("max dev: |ΔS| (inf), |Δ max t| N (inf-min-force), max |Δt| N (2, 2-min-force) against allocate; "
          "not ok: steps allocate reports as saturated/infeasible")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="500 problems per size instead of 10⁴")
    parser.add_argument("--n", type=int, default=None, help="problems per size (overrides --quick)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--realtime", action="store_true",
                        help="only the control-loop benchmark of RealTimeAllocator along helix-mcmp")
    parser.add_argument("--steps", type=int, default=2000, help="control steps along the helix-mcmp maneuver")
    parser.add_argument("--repeat", type=int, default=3, help="runs per control-loop rate (the best is printed)")
    args = parser.parse_args(argv)
    N = args.n or (500 if args.quick else 10_000)
    calls = 500 if args.quick else 3000
    if args.realtime:
        rows, T = bench_realtime(args.steps, args.repeat)
        print_realtime(rows, args.steps, T)
        return 0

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
    print()
    rows, T = bench_realtime(args.steps, 1 if args.quick else args.repeat)
    print_realtime(rows, args.steps, T)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
