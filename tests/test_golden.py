"""Regression on the golden minimum times in results/mintimes.json.

The file is regenerated on purpose only, by ``tens-ocp compare --all --update-golden``.
Two kinds of check:

- *reproduction*: re-solving at the stored grid gives the stored T to the solver's own
  tolerance (a changed min-time fails here until the file is regenerated);
- *agreement*: every method's golden T is within its measured discretization error of the
  phase-plane T (the accuracy reference, exact to ~1e-11 on the continuous path).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tens_ocp.mintime import METHODS, solve
from tens_ocp.problem import list_problems, load_problem

GOLDEN = Path(__file__).resolve().parents[1] / "results" / "mintimes.json"
ENTRIES = json.loads(GOLDEN.read_text())["entries"]

# Same-grid reproduction tolerances (relative), from each solver's own tolerance:
REPRODUCE = {
    "phase-plane": 1e-8,   # DOP853 at rtol 1e-10 + Gauss–Legendre time quadrature (~1e-11)
    "toppra": 1e-7,        # seidel LPs on polygons certified to ~1e-9
    "convex": 1e-6,        # Ipopt tol 1e-8 on a convex problem; BLAS threading changes iterates
    "collocation": 1e-6,   # same, nonconvex: the same local optimum from the same warm start
}
# Agreement with phase-plane (relative) at the golden grids (N = 1000; 100 collocation
# intervals), the issue acceptance levels. Measured worst cases: toppra (collocation
# discretization) 5.7e-4 (two-link-arm, first order in 1/N), convex 5.7e-5
# (tensegrity-link-vertical, midpoint rows, order 1.5), collocation 5.1e-5
# (two-link-pulley-arm) — all inside with margin.
AGREE = {"toppra": 1e-3, "convex": 1e-3, "collocation": 5e-3}


def _id(e):
    return f"{e['problem']}-{e['method']}-{e['allocation']}"


def test_golden_file_covers_every_named_problem_method_and_allocation():
    have = {(e["problem"], e["method"], e["allocation"]) for e in ENTRIES}
    for name in list_problems():
        for method in METHODS:
            for alloc in ("inf", "2"):
                assert (name, method, alloc) in have, f"regenerate: {name} {method} {alloc} missing"


@pytest.mark.parametrize("entry", [e for e in ENTRIES if e["method"] in REPRODUCE], ids=_id)
def test_minimum_time_reproduces_golden(entry):
    prob = load_problem(entry["problem"]).with_limits(allocation=entry["allocation"])
    opts = {} if entry.get("grid_option") is None else {"grid": entry["grid_option"]}
    sol = solve(prob, method=entry["method"], **opts)
    assert sol.status.value == entry["status"], sol.message
    if entry["status"] == "ok":
        assert sol.T == pytest.approx(entry["T"], rel=REPRODUCE[entry["method"]])


@pytest.mark.parametrize("entry", [e for e in ENTRIES if e["method"] in AGREE], ids=_id)
def test_golden_methods_agree_with_phase_plane(entry):
    ref = next(e for e in ENTRIES if e["problem"] == entry["problem"] and e["method"] == "phase-plane"
               and e["allocation"] == entry["allocation"])
    if ref["status"] == "ok":
        assert entry["status"] == "ok"
        assert abs(entry["T"] - ref["T"]) / ref["T"] <= AGREE[entry["method"]]
    else:  # no admissible maneuver: no method may claim a minimum time
        assert entry["status"] != "ok"
