"""Control steps per second of the tracking loop (issue 8), with its allocation step.

Runs the digital computed-torque loop on a named problem (default helix-mcmp: n = 12
coordinates, m = 21 tendons), the reference being its phase-plane min-time solution, with
the exact model and a disturbance so that the feedback works. It prints, measured in this
one run:

- allocation steps/s of the real-time allocator inside the loop (goal ≥ 10 kHz);
- control-law steps/s (reference, the controller's model at q, allocation);
- whole-loop steps/s (the plant simulation included);

and, on the same sequence of (G(q_k), τ_k) the loop produced, the steps/s of
``allocate`` cold and warm-started (the baseline) and the ratios. No assertion: the numbers
are printed.

Run:  python benchmarks/bench_tracking.py [--problem NAME] [--rate-hz 10000] [--controller robust]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import tens_ocp
from tens_ocp.allocation import RealTimeAllocator, allocate
from tens_ocp.gridmap import map_eval


def replay(G_seq, tau_seq, fy, method, min_tension=None):
    """Steps/s of three allocators on one recorded sequence."""
    out = {}
    t0 = time.perf_counter()
    for G, tau in zip(G_seq, tau_seq):
        allocate(G, tau, fy, method, min_tension=min_tension)
    out["allocate cold"] = len(G_seq) / (time.perf_counter() - t0)
    prev = None
    t0 = time.perf_counter()
    for G, tau in zip(G_seq, tau_seq):
        prev = allocate(G, tau, fy, method, min_tension=min_tension, warm_start=prev)
    out["allocate warm"] = len(G_seq) / (time.perf_counter() - t0)
    rt = RealTimeAllocator(fy, method, min_tension)
    t0 = time.perf_counter()
    for G, tau in zip(G_seq, tau_seq):
        rt.step(G, tau)
    out["RealTimeAllocator"] = len(G_seq) / (time.perf_counter() - t0)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="helix-mcmp")
    ap.add_argument("--rate-hz", type=float, default=10000.0)
    ap.add_argument("--controller", default="computed-torque", choices=["computed-torque", "robust"])
    ap.add_argument("--grid", type=int, default=200, help="phase-plane grid of the reference")
    args = ap.parse_args()

    prob = tens_ocp.load_problem(args.problem)
    if prob.limits.delta == 1.0:
        prob = prob.with_limits(delta=0.8)  # leave a reserve so that the loop does not saturate
    sol = tens_ocp.solve(prob, method="phase-plane", grid=args.grid)
    print(f"{prob.name}: n = {prob.model.n}, m = {prob.model.m}, reference T = {sol.T:.4g} s "
          f"(phase plane, delta = {prob.limits.delta:g}, allocation '{prob.limits.allocation}')")
    res = tens_ocp.track(prob, args.controller, reference=sol, rate_hz=args.rate_hz, disturbance=0.02)
    st = res.stats
    steps = st["control_steps"]
    print(f"digital {args.controller} loop at {args.rate_hz:g} Hz: {res.status}, max error "
          f"{res.metrics.max_error:.3g}, saturated {res.metrics.saturated_s:.3g} s, {steps} control steps, "
          f"allocator routes {st['allocation_routes']}")
    rows = [("allocation step (real-time allocator)", steps / st["allocation_wall_s"]),
            ("control-law step (reference + model + allocation)", steps / st["control_wall_s"]),
            ("whole loop step (plant simulation included)", steps / st["wall_s"])]
    for label, rate in rows:
        print(f"  {label:<52} {rate:>9.0f} steps/s")
    # baseline on the same (G, τ) sequence: with the exact model Ĝ = G and τ = G t_cmd
    G_stack = map_eval(prob.model.G, res.q)[0]  # one mapped call for the whole run
    G_seq = list(G_stack)
    tau_seq = list(np.einsum("kij,kj->ki", G_stack, res.tensions_cmd))
    tmin = prob.limits.min_tension_n if res.allocation.endswith("min-force") else None
    rates = replay(G_seq, tau_seq, prob.model.yield_forces, res.allocation, tmin)
    base = rates["allocate warm"]
    print(f"replay of the loop's {len(G_seq)} (G, tau) pairs, allocation '{res.allocation}':")
    for k, v in rates.items():
        print(f"  {k:<20} {v:>9.0f} steps/s   ratio to allocate warm {v / base:5.2f}")
    print("goal: >= 10000 allocation steps/s (issue 8)")


if __name__ == "__main__":
    main()
