"""Ipopt transcriptions (convex path-domain NLP, direct collocation) against toppra.

For each problem and size N this prints the wall time of the whole solve (path dynamics on
the grid, NLP build, solver, allocation check), the solver's own wall time, Ipopt's
iteration count, T relative to the phase-plane reference, and toppra's time on the same
problem and N in the same run (``solve(prob, method="toppra", grid=N)``). The convex
method runs with its default coarse start (``iter`` then lists each grid's iterations,
coarsest first, e.g. ``18+18+14``) and, as the baseline of the same run, from the slow
profile alone (``convex/cold``, ``coarse_start=False``); each is the best of two solves,
the two interleaved. For the convex
method N is the number of grid points; for collocation it is the number of intervals
(degree 3, Radau: 3N + 1 points). The model and its path-dynamics Function are built once
per problem before timing (every method shares them). ``cpu s`` is this process's CPU
time (the machine may be shared); ``µs/pt`` is the convex CPU time per grid point,
constant when the cost grows linearly in N.

Collocation uses the default path model (``path_model="auto"``: a verified B-spline of the
path dynamics for the 12-coordinate helix, the exact Function for the small models); the
``colloc/exact`` rows solve the same N with the exact path-dynamics Function (and, for the
helix, L-BFGS), the previous default, as the baseline of the same run.

Goals (issue 5): convex at N = 1000 under 1 s, growing no faster than linearly in N;
collocation at N = 100 under 2 s. No assertion: the numbers are printed, with a summary per
problem (the goal rows, the ratio to the exact-path baseline, the log-log slope of the
convex wall time against N for N ≥ 500, 1 for linear growth, the same for the cold
baseline and its wall time per Ipopt iteration, which separates the cost of one KKT
factorization from the slow growth of the iteration count, and the ratio of the two
starts' wall times; wall rather than CPU time because MUMPS's BLAS may run a second
thread on the larger KKT fronts, which adds CPU time without shortening the run).

Run:  python benchmarks/bench_ocp.py [--quick] [--problems NAME ...]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from tens_ocp.mintime import solve
from tens_ocp.mintime.common import path_dynamics
from tens_ocp.problem import list_problems, load_problem


def timed(prob, method: str, repeat: int = 1, **opts):
    """Solution, wall time and CPU time of this process (less sensitive to a busy machine);
    the best of ``repeat`` solves."""
    best = None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        sol = solve(prob, method=method, **opts)
        run = (sol, time.perf_counter() - t0, time.process_time() - c0)
        best = run if best is None or run[1] < best[1] else best
    return best


def iterations(sol) -> str:
    """Ipopt's iterations: per grid of a coarse-start sequence (``a+b+c``), or the one run's."""
    levels = sol.stats.get("levels")
    if levels:
        return "+".join(str(lv["iterations"]) for lv in levels)
    return str(sol.stats.get("iterations", -1))


def row(name: str, method: str, N: int, run, ref: float, toppra_run) -> str:
    sol, wall, cpu = run
    tp, t_tp, _ = toppra_run
    it = iterations(sol)
    solver_s = sol.stats.get("ipopt_wall_total_s",  # the coarse start's grids together
                             sol.stats.get("ipopt_wall_s", sol.stats.get("clarabel_wall_s", float("nan"))))
    err = f"{(sol.T - ref) / ref:+.2e}" if sol.ok else sol.status.value
    tp_err = f"{(tp.T - ref) / ref:+.2e}" if tp.ok else tp.status.value
    per_point = f"{1e6 * cpu / N:.0f}" if method.startswith("convex") else ""
    return (f"{name:<17}{method:<13}{N:>6}{wall:>9.3f}{cpu:>8.3f}{solver_s:>9.3f}{it:>10}{err:>11}{per_point:>8}"
            f"{t_tp:>10.3f}{tp_err:>11}")


def summary(name: str, convex_runs: dict[int, tuple], cold_runs: dict[int, tuple], colloc: tuple | None,
            exact: tuple | None) -> str:
    """Goal rows, baseline ratios and growth slopes of one problem."""
    lines = [f"{name}:"]
    if 1000 in convex_runs:
        _, wall, cpu = convex_runs[1000]
        lines.append(f"  convex N = 1000: wall {wall:.3f} s, cpu {cpu:.3f} s (goal < 1 s)")
    big = sorted(N for N in convex_runs if N >= 500)
    if len(big) >= 2:
        wall = np.array([convex_runs[N][1] for N in big])
        slope = np.polyfit(np.log(big), np.log(wall), 1)[0]
        lines.append(f"  convex wall ~ N^{slope:.2f} over N = {big[0]}..{big[-1]} (goal <= 1); Ipopt iterations "
                     + ", ".join(f"{iterations(convex_runs[N][0])} at {N}" for N in big))
        cold = np.array([cold_runs[N][1] for N in big])
        cold_slope = np.polyfit(np.log(big), np.log(cold), 1)[0]
        line = f"  convex/cold (slow-profile start only) wall ~ N^{cold_slope:.2f}"
        counts = [cold_runs[N][0].stats.get("iterations") for N in big]
        if all(c is not None and c > 0 for c in counts):  # else no per-iteration figure
            iters = np.array(counts, float)
            per_it = np.polyfit(np.log(big), np.log(cold / iters), 1)[0]
            line += f"; per Ipopt iteration ~ N^{per_it:.2f}, iterations {int(iters[0])}..{int(iters[-1])}"
        lines.append(line)
        lines.append("  convex / convex-cold wall: " + ", ".join(
            f"{convex_runs[N][1] / cold_runs[N][1]:.2f} at {N}" for N in big))
    if colloc is not None:
        _, wall, cpu = colloc
        lines.append(f"  collocation N = 100: wall {wall:.3f} s, cpu {cpu:.3f} s (goal < 2 s)"
                     f" [{colloc[0].stats.get('path_model', '?')}]")
        if exact is not None:
            lines.append(f"  exact-path baseline: cpu {exact[2]:.3f} s, ratio {exact[2] / cpu:.1f}x; "
                         f"T(default)/T(exact) - 1 = {colloc[0].T / exact[0].T - 1:+.1e}")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer sizes (convex 100, 1000; collocation 50, 100)")
    ap.add_argument("--problems", nargs="*", default=["tensegrity-link", "helix-mcmp"])
    args = ap.parse_args()
    convex_N = [100, 1000] if args.quick else [100, 250, 500, 1000, 2000, 4000]
    colloc_N = [50, 100] if args.quick else [25, 50, 100, 200]
    available = list_problems()
    print(f"{'problem':<17}{'method':<13}{'N':>6}{'wall s':>9}{'cpu s':>8}{'solver s':>9}{'iter':>10}{'rel err':>11}"
          f"{'µs/pt':>8}{'toppra s':>10}{'toppra err':>11}")
    summaries = []
    for name in args.problems:
        if name not in available:
            print(f"{name:<17}(skipped: no problem named {name!r} yet)")
            continue
        prob = load_problem(name)
        path_dynamics(prob)  # build the model's Functions once, outside the timings
        for method, opts in (("convex", {"grid": 20}), ("convex", {"grid": 20, "solver": "clarabel"}),
                             ("toppra", {"grid": 20}), ("collocation", {"grid": 4}),
                             ("collocation", {"grid": 4, "path_model": "exact"})):
            solve(prob, method=method, **opts)  # warm-up: imports and first-call costs
        ref = solve(prob, method="phase-plane").T
        convex_runs: dict[int, tuple] = {}
        cold_runs: dict[int, tuple] = {}
        for N in convex_N:
            tp = timed(prob, "toppra", grid=N)
            # best of 2, interleaved: the two starts in the same minute of a shared machine
            convex_runs[N] = timed(prob, "convex", repeat=2, grid=N)
            cold_runs[N] = timed(prob, "convex", repeat=2, grid=N, coarse_start=False)
            print(row(name, "convex", N, convex_runs[N], ref, tp), flush=True)
            print(row(name, "convex/cold", N, cold_runs[N], ref, tp), flush=True)
        for N in (100, 1000):
            print(row(name, "convex/clar.", N, timed(prob, "convex", grid=N, solver="clarabel"), ref,
                      timed(prob, "toppra", grid=N)), flush=True)
        colloc = exact = None
        for N in colloc_N:
            run = timed(prob, "collocation", grid=N)
            colloc = run if N == 100 else colloc
            print(row(name, "collocation", N, run, ref, timed(prob, "toppra", grid=N)), flush=True)
        if 100 in colloc_N:
            exact = timed(prob, "collocation", grid=100, path_model="exact")
            print(row(name, "colloc/exact", 100, exact, ref, timed(prob, "toppra", grid=100)), flush=True)
        summaries.append(summary(name, convex_runs, cold_runs, colloc, exact))
    print()
    print("\n".join(summaries))


if __name__ == "__main__":
    main()
