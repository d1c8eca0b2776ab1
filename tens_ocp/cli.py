"""Command line: ``tens-ocp`` (also ``python -m tens_ocp``).

The CLI only parses arguments, calls the library and prints; everything it shows is
available from Python. Exit status: 0 success, 1 an infeasible problem or a failed
solve, 2 bad input (unknown name, malformed problem file, bad option).
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import sys
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from . import __version__
from .errors import OptionError, ProblemFileError, TensOcpError
from .progress import progress

__all__ = ["main"]

EXIT_OK, EXIT_FAIL, EXIT_USAGE = 0, 1, 2


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def _print_json(obj: Any) -> None:
    print(json.dumps(_jsonable(obj), indent=2))


# ---------------------------------------------------------------------------------------
def _cmd_list(args: argparse.Namespace) -> int:
    from .problem import list_problems, load_problem

    rows = []
    for name, path in list_problems().items():
        try:
            desc = load_problem(str(path)).description
        except ProblemFileError as exc:
            desc = f"INVALID: {exc}"
        rows.append({"name": name, "file": str(path), "description": desc})
    if args.json:
        _print_json({"problems": rows})
    else:
        width = max((len(r["name"]) for r in rows), default=4)
        for r in rows:
            print(f"{r['name']:<{width}}  {r['description']}")
    return EXIT_OK


def _pulley_text(t) -> str:
    """The angle a joint tendon turns: its bar's, or its bar's relative to ``relative_to``
    (then it turns both bars, in opposite senses)."""
    angle = f"{t.bar}.{t.angle}"
    if t.relative_to is not None:
        angle = f"{angle} - {t.relative_to}.{t.angle}"
    return f"pulley on {angle}"


def show_data(name: str, samples: int = 101) -> dict[str, Any]:
    """The data ``tens-ocp show`` prints, as a dictionary."""
    from .mintime.common import RANK_RTOL, rank_loss, rank_scale
    from .model.analysis import network_report
    from .problem import load_problem

    prob = load_problem(name)
    model, path = prob.model, prob.path
    scale = rank_scale(prob)
    tol = RANK_RTOL * scale  # one rank rule: the one of the verdict below, which every method uses
    rep = network_report(model, path, samples, tol=tol)
    loss = rank_loss(prob)  # the continuous-path verdict every method uses
    lo, hi = prob.tension_bounds()
    spec = prob.model_spec
    return {
        "problem": prob.name,
        "file": prob.source,
        "description": prob.description,
        "family": prob.family,
        "dimension": model.dimension,
        "dof": model.n,
        "coordinates": [f"{n} [{u}]" for n, u in zip(model.coordinate_names, model.coordinate_units)],
        "bars": [
            {"name": b.name, "kind": b.kind, "length_m": b.length_m, "mass_kg": b.mass_kg, "base": b.base}
            for b in spec.bars
        ],
        "tendons": [
            {
                "name": t.name,
                "kind": t.kind,
                "between": [t.from_node, t.to_node] if t.kind == "cable" else _pulley_text(t),
                "yield_force_n": t.yield_force_n,
                "min_tension_n": float(lo[i]),
                "max_tension_n": float(hi[i]),
                **({} if t.kind == "cable" else {"radius_m": t.radius_m, "sign": t.sign,
                                                 "relative_to": t.relative_to}),
            }
            for i, t in enumerate(spec.tendons)
        ],
        "limits": {"delta": prob.limits.delta, "allocation": prob.limits.allocation,
                   "min_tension_n": prob.limits.min_tension_n},
        "path": {"kind": prob.path_spec.kind, "samples": samples},
        "boundary": {"start_speed_per_s": prob.boundary.start_speed_per_s,
                     "end_speed_per_s": prob.boundary.end_speed_per_s},
        "rank_G": {"min": int(rep.rank.min()), "max": int(rep.rank.max())},
        "nullity_G": {"min": int(rep.nullity.min()), "max": int(rep.nullity.max())},
        "rank_tolerance": {"tolerance": tol, "rtol": RANK_RTOL, "scale": scale},
        "full_row_rank_along_path": rep.full_row_rank and loss is None,
        "rank_loss": None if loss is None else {"s": loss.s, "sigma_min": loss.sigma_min, "scale": loss.scale,
                                                "reason": loss.reason},
        "positive_self_stress": {
            k: {"exists": v.exists, "margin": v.margin} for k, v in rep.self_stress.items()
        },
    }


def _cmd_show(args: argparse.Namespace) -> int:
    data = show_data(args.problem, args.samples)
    if args.json:
        _print_json(data)
        return EXIT_OK
    print(f"problem      {data['problem']}  ({data['file']})")
    if data["description"]:
        print(f"             {data['description']}")
    plural = "s" if data["dof"] != 1 else ""
    print(f"model        {data['dimension']}-D, {data['dof']} degree{plural} of freedom"
          + (f", family {data['family']}" if data["family"] else ""))
    print(f"coordinates  {', '.join(data['coordinates'])}")
    print(f"bars ({len(data['bars'])})")
    for b in data["bars"]:
        base = f", base {b['base']}" if b["base"] else ""
        print(f"  {b['name']:<10} {b['kind']:<6} a = {b['length_m']:.4g} m, m = {b['mass_kg']:.4g} kg{base}")
    print(f"tendons ({len(data['tendons'])})")
    for t in data["tendons"]:
        between = " - ".join(t["between"]) if isinstance(t["between"], list) else t["between"]
        print(f"  {t['name']:<10} {t['kind']:<6} {between:<28} f_y = {t['yield_force_n']:.4g} N, "
              f"t in [{t['min_tension_n']:.4g}, {t['max_tension_n']:.4g}] N")
    lim = data["limits"]
    print(f"limits       delta = {lim['delta']:g}, allocation = {lim['allocation']!r}")
    r, nu = data["rank_G"], data["nullity_G"]
    rank_txt = f"{r['min']}" if r["min"] == r["max"] else f"{r['min']}..{r['max']}"
    nul_txt = f"{nu['min']}" if nu["min"] == nu["max"] else f"{nu['min']}..{nu['max']}"
    tol = data["rank_tolerance"]
    verdict = "full row rank everywhere" if data["full_row_rank_along_path"] else "NOT full row rank everywhere"
    if not data["full_row_rank_along_path"] and r["min"] == data["dof"]:
        verdict += " (it drops between the samples, below)"
    print(f"rank G       {rank_txt} at the {data['path']['samples']} path samples; "
          f"null-space dimension rho(G) = {nul_txt}; {verdict}")
    print(f"             singular values <= {tol['tolerance']:.3g} count as zero ({tol['rtol']:g} x "
          f"{tol['scale']:.3g}, the largest along the path)")
    if data["rank_loss"] is not None:
        rl = data["rank_loss"]
        print(f"             at s = {rl['s']:.6g}: {rl['reason']}; every method reports the maneuver infeasible")
    ss = data["positive_self_stress"]
    print("self-stress  " + "; ".join(
        f"{k}: {'yes' if v['exists'] else 'no'} (margin {v['margin']:.3g})" for k, v in ss.items()))
    return EXIT_OK


def _cmd_solve(args: argparse.Namespace) -> int:
    from .mintime import solve
    from .problem import load_problem

    prob = load_problem(args.problem)
    if args.allocation:
        prob = prob.with_limits(allocation=args.allocation)
    options = {}
    if args.grid is not None:
        options["grid"] = args.grid
    if args.solver is not None:
        if args.method != "convex":
            raise ValueError(f"--solver applies to --method convex only (got --method {args.method})")
        options["solver"] = args.solver
    sol = solve(prob, method=args.method, **options)
    files = []
    if args.plot and sol.s.size and sol.sd.size:
        from .plots import plot_solution

        files = plot_solution(sol, Path(args.out) / prob.name, prob.model.tendon_names)
    if args.json:
        data = sol.summary()
        data["files"] = [str(f) for f in files]
        _print_json(data)
    else:
        print(f"{prob.name}: {sol.method}, allocation '{sol.allocation}', grid {sol.grid}: {sol.status}")
        print(f"  {sol.message}")
        if sol.ok:
            print(f"  T = {sol.T:.9g} s, largest tension-limit violation {sol.max_violation:.3g} N, "
                  f"wall {sol.stats.get('wall_s', float('nan')):.3g} s")
            for p in sol.switching_points:
                print(f"  switch at s = {p.s:.6f} (sd = {np.sqrt(max(p.b, 0)):.6g} 1/s): {p.kind}")
        for f in files:
            print(f"  wrote {f}")
    return EXIT_OK if sol.ok else EXIT_FAIL


def _cmd_compare(args: argparse.Namespace) -> int:
    from .compare import compare, write_compare
    from .golden import write_golden
    from .problem import list_problems, load_problem

    if args.all == bool(args.problem):
        raise ProblemFileError("compare needs one problem NAME|FILE or --all (not both)")
    names = list(list_problems()) if args.all else [args.problem]
    allocations = ["inf", "2"] if args.update_golden else [None]
    results, golden, status = [], [], EXIT_OK
    work = [(n, a) for n in names for a in allocations]
    for name, alloc in progress(work, "compare", not args.json and len(work) > 1):
        args.current_problem = name  # named in main()'s message for a numerical failure
        prob = load_problem(name)
        primary = alloc is None or alloc == prob.limits.allocation
        if alloc is not None:
            prob = prob.with_limits(allocation=alloc)
        res = compare(prob, args.methods, args.grid, resimulate_solutions=not args.no_resim)
        if primary:
            files = write_compare(res, Path(args.out) / prob.name)
            results.append((res, files))
        for e in res.entries:
            s = e.solution
            if not s.ok and primary:  # the other allocation's outcome is recorded, not an error
                status = EXIT_FAIL
            golden.append({"problem": prob.name, "method": s.method, "allocation": s.allocation,
                           "grid": s.grid, "grid_option": args.grid,
                           "status": s.status.value, "T": s.T if s.ok else None})
    if args.update_golden:
        path = write_golden(golden, Path(args.out) / "mintimes.json")
        if not args.json:
            print(f"wrote {path} ({len(golden)} entries)")
    if args.json:
        if len(results) == 1:
            _print_json(results[0][0].to_dict())
        else:
            _print_json({"problems": [r.to_dict() for r, _ in results]})
    else:
        for res, files in results:
            print(f"\n{res.problem}")
            print(res.table())
            for f in files:
                print(f"wrote {f}")
    return status


def _cmd_figure(args: argparse.Namespace) -> int:
    from .figures import make_figure

    if args.max_stages is not None and args.max_stages < 1:
        raise OptionError(f"--max-stages must be >= 1 (got {args.max_stages})")
    try:
        out = make_figure(args.name, args.out, progress=not args.json and not args.no_progress,
                          max_stages=args.max_stages)
    except ValueError as exc:
        if args.max_stages is None:
            raise
        raise OptionError(f"{args.name} --max-stages {args.max_stages}: {exc}") from None
    if args.json:
        _print_json(out.data)
    else:
        for line in out.summary:
            print(line)
        for f in out.files:
            print(f"wrote {f}")
    return EXIT_OK


def _parse_disturbance(text: str | None):
    """``FRACTION`` or ``FRACTION@HZ`` (``@0``: a constant bias) → Disturbance or None."""
    from .control.uncertainty import Disturbance

    if text is None:
        return None
    frac, at, freq = text.partition("@")
    try:
        if at and not freq.strip():  # "0.1@": a frequency was announced but not given
            raise ValueError("no frequency after '@'")
        return Disturbance(fraction=float(frac), frequency_hz=float(freq) if at else None)
    except ValueError as exc:
        raise ValueError(f"--disturbance {text!r}: expected FRACTION or FRACTION@HZ ({exc})") from None


def _track_setup(args: argparse.Namespace):
    from .problem import load_problem

    prob = load_problem(args.problem)
    try:
        return _track_options(args, prob)
    except ValueError as exc:  # the options' own checks: a bad value, or one the problem cannot take
        raise OptionError(f"{args.problem}: {exc}") from None


def _track_options(args: argparse.Namespace, prob):
    from .control.laws import ComputedTorque, RobustLyapunov
    from .control.uncertainty import Uncertainty
    from .problem import ALLOCATIONS

    if args.delta is not None and args.delta_sweep is not None:
        raise ValueError("--delta and --delta-sweep exclude each other: the sweep plans with each of its "
                         "deltas (give the values to --delta-sweep)")
    if args.delta is not None:
        prob = prob.with_limits(delta=args.delta)
    if args.allocation in ALLOCATIONS:  # the plan and the real-time allocator alike
        prob = prob.with_limits(allocation=args.allocation)
    if args.controller == "robust":
        if args.anti_windup:
            raise ValueError("--anti-windup applies to --controller computed-torque only (the robust law has no integral)")
        law = RobustLyapunov(bandwidth_rad_s=args.bandwidth, robust_input=args.robust_input)
    else:
        if args.robust_input != "saturation":
            raise ValueError("--robust-input applies to --controller robust only")
        law = ComputedTorque(bandwidth_rad_s=args.bandwidth, anti_windup=args.anti_windup)
    if args.controller == "robust" and args.robust_input == "sign" and args.rate_hz is None:
        raise ValueError("--robust-input sign: the sign law k_d sgn(r) is discontinuous: give --rate-hz "
                         "(a digital loop) or keep --robust-input saturation")
    method = args.allocation or prob.limits.allocation
    if method.endswith("min-force") and prob.limits.min_tension_n is None:
        raise ValueError(f"--allocation {method} needs [limits] min_tension_n in the problem file")
    sweep = args.delta_sweep is not None
    mass = args.uncertainty if args.uncertainty is not None else (0.1 if sweep else 0.0)
    unc = Uncertainty(mass=mass, length=args.length_error, anchor=args.anchor_error)
    dist = _parse_disturbance(args.disturbance if args.disturbance is not None else ("0.05" if sweep else None))
    opts = dict(uncertainty=unc, disturbance=dist, allocation=args.allocation, rate_hz=args.rate_hz,
                initial_error=args.initial_error)
    return prob, law, opts


def _cmd_track(args: argparse.Namespace) -> int:
    from .control.sweep import DEFAULT_DELTAS, delta_sweep
    from .control.tracking import track
    from .plots import plot_delta_sweep, plot_tracking

    prob, law, opts = _track_setup(args)
    out_dir = Path(args.out) / prob.name
    if args.delta_sweep is not None:
        deltas = args.delta_sweep or list(DEFAULT_DELTAS)
        sweep = delta_sweep(prob, deltas, law, grid=args.grid, progress=not args.json, **opts)
        files = [plot_delta_sweep(sweep, out_dir)] if args.plot else []
        if args.json:
            data = sweep.to_dict()
            data["files"] = [str(f) for f in files]
            _print_json(data)
        else:
            print(f"{prob.name}: {sweep.controller} tracking vs the tension reserve of the plan; "
                  f"{sweep.uncertainty}, disturbance {sweep.disturbance:g} of the peak force")
            print(sweep.table())
            best = sweep.best_delta()
            print("fastest plan tracked without saturation: "
                  + (f"delta = {best:g}" if best is not None else "none of these"))
            for f in files:
                print(f"wrote {f}")
        return EXIT_OK if any(r.status == "ok" for r in sweep.rows) else EXIT_FAIL
    res = track(prob, law, grid=args.grid, progress=not args.json, **opts)
    files = plot_tracking(res, out_dir) if args.plot else []
    if args.json:
        data = res.summary()
        data["files"] = [str(f) for f in files]
        _print_json(data)
    else:
        m = res.metrics
        print(f"{prob.name}: {res.controller}, {res.mode}, allocation '{res.allocation}', reference "
              f"planned with delta = {res.delta:g} and allocation '{res.plan_allocation}' "
              f"(T = {res.T_reference_s:.6g} s): {res.status}")
        print(f"  {res.uncertainty.describe()}; disturbance bound {res.disturbance_bound:.3g}")
        if m is not None:
            print(f"  error: max {m.max_error:.3g} ({m.worst_coordinate}), rms {m.rms_error:.3g}, "
                  f"final {m.final_error:.3g} (rad or m)")
            print(f"  tensions: [{m.min_tension_n:.4g}, {m.max_tension_n:.4g}] N commanded, saturated "
                  f"{m.saturated_s:.4g} s ({100 * m.saturated_fraction:.3g} %, by up to {m.max_clipped_n:.3g} N), effort {m.effort_n2_s:.4g} N^2 s, "
                  f"chattering {m.chattering_n_per_s:.4g} N/s")
        if res.gain is not None:
            g = res.gain
            design = "given" if np.isnan(g.design_required) else f"designed from {g.design_required:.4g}"
            print(f"  gain condition (5): |k_d| = {abs(g.k_d):.4g} ({design}), "
                  f"largest requirement on the run {g.run_required_max:.4g}, g_bar <= {g.g_bar_max:.3g}, "
                  f"holds at {100 * g.holds_fraction:.4g} % of the samples")
        print(f"  {res.stats['control_steps']} control steps, allocation {res.stats['allocation_wall_s']:.3g} s "
              f"of {res.stats['wall_s']:.3g} s")
        for w in res.warnings:
            print(f"  warning: {w}")
        for f in files:
            print(f"  wrote {f}")
    if not res.ok:  # the run failed, or did not follow the plan (the JSON's status says so too)
        print(f"tens-ocp: error: {prob.name}: {res.message}", file=sys.stderr)
    return EXIT_OK if res.ok else EXIT_FAIL


def _number(text: str, low: float, high: float = math.inf, low_open: bool = True) -> float:
    """A finite number in ``(low, high]`` (``[low, high]`` if not ``low_open``): argparse type."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    ok = math.isfinite(value) and (value > low if low_open else value >= low) and value <= high
    if not ok:
        lo = "(" if low_open else "["
        hi = "]" if math.isfinite(high) else ")"
        raise argparse.ArgumentTypeError(f"must lie in {lo}{low:g}, {high:g}{hi} (got {text})")
    return value


def _delta(text: str) -> float:
    """``--delta``: the saturation level δ ∈ (0, 1] (Theorem 1)."""
    return _number(text, 0.0, 1.0)


def _positive(text: str) -> float:
    return _number(text, 0.0)


def _finite(text: str) -> float:
    """A finite number (argparse type)."""
    return _number(text, -math.inf, low_open=True)


def _samples(text: str) -> int:
    """``--samples``: an integer >= 2 (argparse type)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 2, got {text!r}") from None
    if value < 2:
        raise argparse.ArgumentTypeError(f"must be >= 2 (got {value})")
    return value


def _grid_points(text: str) -> int:
    """``--grid`` value: an integer >= :data:`tens_ocp.problem.MIN_GRID` (argparse type)."""
    from .problem import MIN_GRID

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= {MIN_GRID}, got {text!r}") from None
    if value < MIN_GRID:
        raise argparse.ArgumentTypeError(f"must be >= {MIN_GRID} (got {value})")
    return value


# ---------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``tens-ocp``."""
    from .figures import FIGURES

    p = argparse.ArgumentParser(
        prog="tens-ocp",
        description="Minimum-time reconfiguration and control of tendon-driven structures.",
    )
    p.add_argument("--version", action="version", version=f"tens-ocp {__version__}")
    p.add_argument("-v", "--verbose", action="store_true", help="log progress to stderr")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    sp = sub.add_parser("list", help="list the named problems")
    sp.add_argument("--json", action="store_true", help="print one JSON object")
    sp.set_defaults(func=_cmd_list)

    sp = sub.add_parser("show", help="describe a problem: model, tendons, rank of G, self-stress")
    sp.add_argument("problem", metavar="NAME|FILE")
    sp.add_argument("--samples", type=_samples, default=101, help="path samples for the rank check, >= 2 (default 101)")
    sp.add_argument("--json", action="store_true", help="print one JSON object")
    sp.set_defaults(func=_cmd_show)

    from .mintime import METHODS

    sp = sub.add_parser("solve", help="minimum-time maneuver of a problem by one method")
    sp.add_argument("problem", metavar="NAME|FILE")
    sp.add_argument("--method", default="phase-plane", choices=list(METHODS), help="default: phase-plane")
    sp.add_argument("--grid", type=_grid_points, default=None, help="path grid points, >= 3 (default: the problem's)")
    sp.add_argument("--allocation", choices=["inf", "2"], default=None,
                    help="override the problem's allocation ('inf': eta free, '2': eta = eta_2*)")
    sp.add_argument("--solver", choices=["ipopt", "clarabel"], default=None,
                    help="convex method only: Ipopt on the NLP (default) or Clarabel on the SOCP")
    sp.add_argument("--json", action="store_true", help="print one JSON object")
    sp.add_argument("--plot", action="store_true", help="write the phase plane and tension plots")
    sp.add_argument("--out", default="results", help="folder for plots (default: results; files go to OUT/NAME/)")
    sp.set_defaults(func=_cmd_solve)

    sp = sub.add_parser("compare", help="solve a problem with every method and compare (the main job)")
    sp.add_argument("problem", metavar="NAME|FILE", nargs="?")
    sp.add_argument("--all", action="store_true", help="every named problem, with a progress bar")
    sp.add_argument("--methods", nargs="+", choices=list(METHODS), default=None,
                    help="methods to run (default: all)")
    sp.add_argument("--grid", type=_grid_points, default=None, help="grid points for every method, >= 3 (default: the problem's)")
    sp.add_argument("--json", action="store_true", help="print one JSON object: its 'results' list (one entry per method); with --all, a 'problems' list of those")
    sp.add_argument("--no-resim", action="store_true", help="skip the forward re-simulation")
    sp.add_argument("--update-golden", action="store_true",
                    help="also solve with both allocations and write OUT/mintimes.json (golden min-times)")
    sp.add_argument("--out", default="results", help="output folder (default: results; files go to OUT/NAME/)")
    sp.set_defaults(func=_cmd_compare)

    from .allocation import ALLOCATION_METHODS

    sp = sub.add_parser("track", help="closed-loop tracking of the min-time trajectory (tendons only)")
    sp.add_argument("problem", metavar="NAME|FILE")
    sp.add_argument("--controller", choices=["computed-torque", "robust"], default="computed-torque",
                    help="computed torque with integral action (seed eq. 1) or the robust Lyapunov law (seed 6)")
    sp.add_argument("--uncertainty", type=_finite, default=None, metavar="FRACTION",
                    help="relative mass error of the controller's model (default 0; 0.1 with --delta-sweep)")
    sp.add_argument("--length-error", type=_finite, default=0.0, metavar="FRACTION",
                    help="relative error of bar lengths and pulley radii in the controller's model")
    sp.add_argument("--anchor-error", type=_finite, default=0.0, metavar="FRACTION",
                    help="anchor displacement in the controller's model, as a fraction of the longest bar")
    sp.add_argument("--disturbance", default=None, metavar="FRACTION[@HZ]",
                    help="external force: amplitude relative to the peak reference force, sinusoid at HZ "
                         "(default 4/T; @0 is a constant bias); default none (0.05 with --delta-sweep)")
    sp.add_argument("--allocation", choices=list(ALLOCATION_METHODS), default=None,
                    help="allocation (default: the problem's): 'inf' and '2' apply to the plan (as "
                         "[limits] allocation) and to the real-time allocator alike; the min-force methods "
                         "to the real-time allocator only, the plan keeping the problem's")
    sp.add_argument("--delta", type=_delta, default=None,
                    help="plan the reference with this delta in (0, 1] (default: the problem's; not with --delta-sweep)")
    sp.add_argument("--rate-hz", type=_positive, default=None,
                    help="digital control rate, > 0, whose period 1/F must not exceed the run (the maneuver "
                         "plus T/4 of settling for a rest-to-rest one; a slower loop is a bad option, exit 2); "
                         "the run ends at the first sample at or after it (default: continuous-time feedback)")
    sp.add_argument("--robust-input", choices=["saturation", "sign"], default="saturation",
                    help="robust law: boundary layer (default) or sign (needs --rate-hz)")
    sp.add_argument("--anti-windup", action="store_true",
                    help="computed torque: freeze the error integral while a tension is clipped")
    sp.add_argument("--bandwidth", type=_positive, default=None, metavar="RAD_S",
                    help="closed-loop bandwidth omega (default 20/T)")
    sp.add_argument("--initial-error", type=_finite, default=0.0, help="initial error added to every coordinate (rad or m)")
    sp.add_argument("--grid", type=_grid_points, default=None, help="path grid of the phase-plane reference, >= 3 (default: the problem's)")
    sp.add_argument("--delta-sweep", type=_delta, nargs="*", default=None, metavar="D",
                    help="plan with each delta (default 0.5 ... 1.0) and report min time, tracking error and saturation")
    sp.add_argument("--json", action="store_true",
                    help="print one JSON object; its 'status' is 'ok', or 'failed' (exit 1, the reason on "
                         "stderr) when the run broke off or did not follow the plan: a final error above "
                         "10 %% of the reference's whole motion")
    sp.add_argument("--plot", action="store_true", help="write error and tension plots (or the sweep plot)")
    sp.add_argument("--out", default="results", help="output folder (default: results; files go to OUT/NAME/)")
    sp.set_defaults(func=_cmd_track)

    sp = sub.add_parser("figure", help="make a figure: " + ", ".join(sorted(FIGURES)))
    sp.add_argument("name", choices=sorted(FIGURES), metavar="NAME",
                    help="; ".join(f"{k}: {v[1]}" for k, v in sorted(FIGURES.items())))
    sp.add_argument("--out", default="results", help="output folder (default: results)")
    sp.add_argument("--json", action="store_true", help="print the figure's data as one JSON object")
    sp.add_argument("--no-progress", action="store_true", help="no progress bar")
    sp.add_argument("--max-stages", type=int, default=None, metavar="N",
                    help="fig7b only: sweep n = 1..N stages (a quick look; the full sweep to 20 takes ~30 min)")
    sp.set_defaults(func=_cmd_figure)
    return p


def _silence_stdout() -> None:
    """Point stdout at the null device after its reader went away (``| head``), so that
    the interpreter's final flush of the unwritten rest does not fail again at exit."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # no file descriptor (a captured stream): nothing to flush
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args))
    except ProblemFileError as exc:
        print(f"tens-ocp: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except OptionError as exc:  # an option value the command cannot use: exit 2, as argparse's own
        print(f"tens-ocp: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # output piped into head & co. (an OSError: caught before those)
        _silence_stdout()
        return EXIT_OK
    except OSError as exc:  # an output path that cannot be written (--out a file, no permission)
        print(f"tens-ocp: error: cannot write {exc.filename or '?'}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_USAGE
    except np.linalg.LinAlgError as exc:  # a ValueError: caught first, never a bare numpy message
        where = (getattr(args, "current_problem", None) or getattr(args, "problem", None)
                 or getattr(args, "name", None) or args.command)
        print(f"tens-ocp: error: {where}: numerical failure (numpy.linalg.LinAlgError): {exc}",
              file=sys.stderr)
        return EXIT_FAIL
    except (TensOcpError, ValueError) as exc:
        print(f"tens-ocp: error: {exc}", file=sys.stderr)
        return EXIT_FAIL
    except KeyboardInterrupt:  # pragma: no cover - interactive
        print("tens-ocp: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # ``python -m tens_ocp.cli``, like ``python -m tens_ocp``
    raise SystemExit(main())
