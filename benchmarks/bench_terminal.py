"""Benchmark: terminal-controller SDP (seed §7) solve time vs the number of beam stages.

Run ``python benchmarks/bench_terminal.py [--quick]``. For each number of stages ``n`` of
the self-similar beam (seed §9; state dimension ``4n``, ``n`` actuators, ``4n`` sensors)
it solves the minimum-energy problem at σa² = 2e-7 m² with

* ``lmi``: the seed's LMI in (U, K, X, Y),
* ``separated``: the same LMI with Y at its Kalman supremum (half the size),
* ``lqg``: the LQG dual (Riccati equations and bisection; no SDP),

and prints one table: wall time, solver time, iterations, status, and the relative
difference of the SDP optimum from the LQG dual. The OpenBLAS thread count is left as the
environment sets it; on a loaded machine ``OPENBLAS_NUM_THREADS=1`` makes the dense
linear algebra of the LQG column markedly faster.
"""

from __future__ import annotations

import argparse
import time

from tens_ocp.control.terminal import design, lqg_design
from tens_ocp.design.energy import EnergyStudy, beam_plant


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="n ≤ 3 only (about half a minute)")
    ap.add_argument("--max-lmi", type=int, default=6, help="largest n for the full LMI (default 6)")
    ap.add_argument("--max-separated", type=int, default=12, help="largest n for the separated SDP (default 12)")
    ap.add_argument("--max-lqg", type=int, default=20, help="largest n for the LQG dual (default 20)")
    ap.add_argument("--noise", type=float, default=2e-7, help="actuator noise intensity, m² (default 2e-7)")
    args = ap.parse_args(argv)
    if args.quick:
        args.max_lmi, args.max_separated, args.max_lqg = 3, 3, 3
    study = EnergyStudy()
    n_max = max(args.max_lmi, args.max_separated, args.max_lqg)
    header = (f"{'n':>3} {'nx':>4} | {'method':>9} {'wall s':>8} {'solver s':>9} {'iter':>5} "
              f"{'status':>20} {'energy m²':>12} {'rel. diff':>10}")
    print(f"terminal controller, self-similar beam, σa² = {args.noise:g} m², Ω = {study.omega_m2:g} m²")
    print(header)
    print("-" * len(header))
    for n in range(1, n_max + 1):
        _, mp, T, _ = beam_plant(n, args.noise, study)
        t0 = time.perf_counter()
        ref = lqg_design(mp.plant, study.omega_m2, state_transform=T)
        t_lqg = time.perf_counter() - t0
        rows = []
        if n <= args.max_lqg:
            rows.append(("lqg", t_lqg, ref))
        for method, n_lim in (("separated", args.max_separated), ("lmi", args.max_lmi)):
            if n <= n_lim:
                t0 = time.perf_counter()
                d = design(mp.plant, study.omega_m2, method=method, state_transform=T, energy_scale=ref.energy)
                rows.append((method, time.perf_counter() - t0, d))
        for method, wall, d in rows:
            rel = (d.energy - ref.energy) / ref.energy if method != "lqg" else 0.0
            print(f"{n:>3} {mp.plant.nx:>4} | {method:>9} {wall:>8.2f} {d.solver.solve_time_s:>9.2f} "
                  f"{d.solver.iterations or 0:>5} {str(d.status):>20} {d.energy:>12.6g} {rel:>10.1e}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
