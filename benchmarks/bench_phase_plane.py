"""Phase-plane solver against toppra: wall time and accuracy on the same problem and grid.

Both timings include building the admissible region (path dynamics and polygons) from
scratch. Accuracy is measured against the phase-plane solution at tight tolerance
(rtol 1e-12), which the pulley link's closed form confirms to 1e-15.

Run:  python benchmarks/bench_phase_plane.py [--quick] [--problems NAME ...] [--cells 3 4 5]
Prints one table per sweep; ratios > 1 mean the phase-plane solver is slower. ``--cells``
adds a sweep over the number of cells of the helix-mcmp structure (2 stages) at N = 200.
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


def timed(problem_name: str, method: str, **opts):
    prob = load_problem(problem_name)  # fresh: nothing cached between methods
    t0 = time.perf_counter()
    sol = solve(prob, method=method, **opts)
    return sol, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N = 100, 1000 only")
    ap.add_argument("--problems", nargs="*", default=["tensegrity-link", "two-link-arm", "two-link-pulley-arm"])
    ap.add_argument("--cells", nargs="*", type=int, default=[], help="helix-mcmp cell counts to sweep")
    args = ap.parse_args()
    grids = [100, 1000] if args.quick else [100, 1000, 10000]
    print(f"{'problem':<22}{'N':>7}{'pp wall s':>11}{'toppra s':>10}{'ratio':>8}"
          f"{'pp rel err':>12}{'toppra rel err':>16}")
    for name in args.problems:
        ref = solve(load_problem(name), grid=200, rtol=1e-12, atol=1e-14).T
        for N in grids:
            pp, t_pp = timed(name, "phase-plane", grid=N)
            tp, t_tp = timed(name, "toppra", grid=N, discretization="interpolation")
            print(f"{name:<22}{N:>7}{t_pp:>11.3f}{t_tp:>10.3f}{t_pp / t_tp:>8.2f}"
                  f"{abs(pp.T - ref) / ref:>12.1e}{abs(tp.T - ref) / ref:>16.1e}")


    if args.cells:
        print(f"\n{'cells':>5}{'n':>5}{'m':>5}{'pp wall s':>11}{'toppra s':>10}{'ratio':>8}{'T pp (s)':>12}{'T toppra (s)':>14}")
        base = tomllib.loads(HELIX.read_text())
        for cells in args.cells:
            d = copy.deepcopy(base)
            d["model"]["parameters"]["cells"] = cells
            d["path"]["cells"] = cells
            res = []
            for method in ("phase-plane", "toppra"):
                prob = problem_from_dict(d, name=f"helix-{cells}-cells")
                t0 = time.perf_counter()
                sol = solve(prob, method=method, grid=200)
                res.append((sol, time.perf_counter() - t0))
            (pp, t_pp), (tp, t_tp) = res
            print(f"{cells:>5}{prob.model.n:>5}{prob.model.m:>5}{t_pp:>11.2f}{t_tp:>10.2f}{t_pp / t_tp:>8.2f}"
                  f"{pp.T:>12.6g}{tp.T:>14.6g}")


if __name__ == "__main__":
    main()
