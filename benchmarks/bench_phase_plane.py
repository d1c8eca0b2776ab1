"""Phase-plane solver against toppra: wall time and accuracy on the same problem and grid.

Both timings include building the admissible region (path dynamics and polygons) from
scratch. The phase-plane solver's compiled stage recursion (allocation "inf" with n ≤ 2,
or "2" with n ≤ 6) depends only on the number of polygon rows and is built once per
process (~5 ms, in the first of the repeated timings, which the best-of timing drops);
its per-problem part is in every timing. Accuracy is measured against the phase-plane
solution at tight tolerance (rtol 1e-12, exact-polygon steps), which the pulley link's
closed form confirms to 1e-15.

Run:  python benchmarks/bench_phase_plane.py [--quick] [--problems NAME|FILE ...] [--cells 3 4 5]
                                             [--repeat 3]
(``--problems`` takes named problems or problem files, e.g. the three-coordinate ones in
``tests/mintime/data/``, reported in results/README.md.) Prints one table per sweep;
ratios > 1 mean the phase-plane solver is slower. Each solve is timed ``--repeat`` times
(fresh problem each time) and the best wall and CPU times are kept, which filters out the
load of a shared machine. ``--cells`` adds a sweep over the number of cells of the
helix-mcmp structure (2 stages) at N = 200 (timed once).
"""

from __future__ import annotations

import argparse
import copy
import time
import tomllib
from pathlib import Path

from tens_ocp.mintime import solve
from tens_ocp.problem import load_problem, problem_from_dict

HELIX = Path(__file__).resolve().parents[1] / "problems" / "helix-mcmp.toml"


def timed(make_problem, method: str, repeat: int, **opts):
    """Best wall and CPU times of ``repeat`` solves, each on a fresh problem (nothing
    cached between solves or methods: the region is built from scratch every time)."""
    walls, cpus = [], []
    for _ in range(repeat):
        prob = make_problem()
        t0, c0 = time.perf_counter(), time.process_time()
        sol = solve(prob, method=method, **opts)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return sol, min(walls), min(cpus)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N = 100, 1000 only")
    ap.add_argument("--problems", nargs="*", default=["tensegrity-link", "two-link-arm", "two-link-pulley-arm"])
    ap.add_argument("--cells", nargs="*", type=int, default=[], help="helix-mcmp cell counts to sweep")
    ap.add_argument("--repeat", type=int, default=3, help="timings per solve (best kept)")
    args = ap.parse_args()
    grids = [100, 1000] if args.quick else [100, 1000, 10000]
    import toppra  # noqa: F401  (its import is not part of any solve)

    print(f"{'problem':<22}{'N':>7}{'pp wall s':>11}{'toppra s':>10}{'ratio':>8}{'cpu ratio':>11}"
          f"{'pp rel err':>12}{'toppra rel err':>16}")
    for name in args.problems:
        # the exact-polygon steps: at rtol 1e-12 DOP853's error estimate is at round-off, where
        # the compiled and numpy formula paths steer different steps (measured 4.5e-9 apart)
        ref = solve(load_problem(name), grid=200, rtol=1e-12, atol=1e-14, compiled=False).T
        for N in grids:
            pp, t_pp, c_pp = timed(lambda: load_problem(name), "phase-plane", args.repeat, grid=N)
            tp, t_tp, c_tp = timed(lambda: load_problem(name), "toppra", args.repeat, grid=N,
                                   discretization="interpolation")
            print(f"{name:<22}{N:>7}{t_pp:>11.3f}{t_tp:>10.3f}{t_pp / t_tp:>8.2f}{c_pp / c_tp:>11.2f}"
                  f"{abs(pp.T - ref) / ref:>12.1e}{abs(tp.T - ref) / ref:>16.1e}", flush=True)

    if args.cells:
        print(f"\n{'cells':>5}{'n':>5}{'m':>5}{'pp wall s':>11}{'toppra s':>10}{'ratio':>8}{'cpu ratio':>11}"
              f"{'T pp (s)':>12}{'T toppra (s)':>14}")
        base = tomllib.loads(HELIX.read_text())
        for cells in args.cells:
            d = copy.deepcopy(base)
            d["model"]["parameters"]["cells"] = cells
            d["path"]["cells"] = cells

            def make(d=d, cells=cells):
                return problem_from_dict(d, name=f"helix-{cells}-cells")

            pp, t_pp, c_pp = timed(make, "phase-plane", 1, grid=200)
            tp, t_tp, c_tp = timed(make, "toppra", 1, grid=200)
            probe = make()
            n, m = probe.model.n, probe.model.m
            print(f"{cells:>5}{n:>5}{m:>5}{t_pp:>11.2f}{t_tp:>10.2f}{t_pp / t_tp:>8.2f}{c_pp / c_tp:>11.2f}"
                  f"{pp.T:>12.6g}{tp.T:>14.6g}", flush=True)


if __name__ == "__main__":
    main()
