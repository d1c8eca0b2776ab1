"""Pieces the two Ipopt transcriptions share (:mod:`.collocation`, :mod:`.convex`).

- the tendon box in scaled form ``t = t_c + r ∘ w``, ``w ∈ [−1, 1]^m`` with
  ``t_c = (lo + hi)/2`` and ``r = (hi − lo)/2`` (seed Theorem 1: ``‖D t − e‖∞ ≤ δ`` is
  this box for ``lo, hi = (1 ∓ δ) f_y/2``), so every tension variable is O(1);
- the rank test of G along the path, the same rule as :func:`.common.make_region`;
- quiet, deterministic Ipopt options and the translation of Ipopt's return status into a
  :class:`~tens_ocp.solution.Status` (a failure is a result with Ipopt's message, never
  a number).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..dynamics import PathDynamicsGrid
from ..problem import Problem
from ..region import AdmissibleRegion
from ..solution import Solution, Status
from .common import path_dynamics

__all__ = [
    "TensionBox",
    "tension_box",
    "bare_region",
    "ipopt_options",
    "IpoptOutcome",
    "run_ipopt",
    "not_solved",
    "decision_check",
    "sparse_dm",
]

log = logging.getLogger(__name__)

#: Ipopt return statuses that mean "the constraints cannot be satisfied".
IPOPT_INFEASIBLE = ("Infeasible_Problem_Detected",)


@dataclass(frozen=True)
class TensionBox:
    """Tendon limits of a problem and their scaled form.

    Attributes
    ----------
    lower, upper : ndarray, shape (m,)
        ``problem.tension_bounds()`` in newtons.
    centre, radius : ndarray, shape (m,)
        ``t_c = (lo + hi)/2`` and ``r = (hi − lo)/2``: ``t = t_c + r ∘ w``, ``|w| ≤ 1``.
        ``t_c`` is also the centre of the η₂* allocation (allocation ``"2"``, seed
        Corollary 2, as in :func:`.common.make_region`).
    """

    lower: np.ndarray
    upper: np.ndarray
    centre: np.ndarray
    radius: np.ndarray


def tension_box(problem: Problem) -> TensionBox:
    """The :class:`TensionBox` of ``problem``."""
    lo, hi = problem.tension_bounds()
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return TensionBox(lo, hi, 0.5 * (lo + hi), 0.5 * (hi - lo))


def bare_region(problem: Problem, box: TensionBox) -> AdmissibleRegion:
    """An :class:`AdmissibleRegion` that only carries the limits (no polygon is formed).

    :func:`.common.finish_solution` reads the limits from it; the transcriptions impose
    the tendon constraint on the tensions directly and never need the polygons.
    """
    return AdmissibleRegion(path_dynamics(problem), box.lower, box.upper, problem.limits.allocation,
                            center=box.centre)


def ipopt_options(tol: float, max_iter: int, *, linear: bool = False, exact_bounds: bool = False,
                  expand: bool = True) -> dict[str, Any]:
    """``nlpsol`` options: Ipopt silent (print_level 0, no timing, no banner), deterministic.

    Parameters
    ----------
    tol : float
        Ipopt's ``tol`` and ``constr_viol_tol`` (scaled NLP error).
    max_iter : int
    linear : bool
        All constraints are linear: tell Ipopt their Jacobian is constant.
    exact_bounds : bool
        ``bound_relax_factor = 0``: iterates stay strictly inside the variable bounds
        (needed where the objective contains ``√b`` with ``b ≥ 0``).
    expand : bool
        Expand the CasADi graph to scalar form (faster evaluation).

    Notes
    -----
    MUMPS (shipped with CasADi) is sequential, so two runs give the same iterates.
    """
    ip: dict[str, Any] = {
        "print_level": 0,
        "sb": "yes",
        "tol": tol,
        "constr_viol_tol": tol,
        "max_iter": int(max_iter),
        "linear_solver": "mumps",
        "honor_original_bounds": "yes",
        # "acceptable" termination only a little above the requested tolerance
        "acceptable_tol": 100.0 * tol,
        "acceptable_constr_viol_tol": 100.0 * tol,
        "acceptable_dual_inf_tol": 100.0 * tol,
        "acceptable_compl_inf_tol": 100.0 * tol,
        # MUMPS workspace: 5 % over its own estimate instead of Ipopt's default 1000 %
        # (Ipopt enlarges it and refactorizes if MUMPS reports it too small). The oversized
        # block was allocated and released at every factorization; together with no
        # forced refinement step (below) helix-mcmp convex at N = 1000 went from 0.99 to
        # 0.86 s (best of 6, interleaved in one process), with the same iterates.
        "mumps_mem_percent": 5,
        # iterative refinement only when the residual asks for it (residual_ratio_max),
        # not one forced step per linear solve: on every named problem, convex at N = 100 and
        # 1000 and collocation at N = 50 and 100, the iteration counts and T are unchanged
        "min_refinement_steps": 0,
    }
    if linear:
        ip["jac_c_constant"] = "yes"
        ip["jac_d_constant"] = "yes"
    if exact_bounds:
        ip["bound_relax_factor"] = 0.0
    # a trial point with √ of a negative round-off or 1/0 evaluates to NaN: Ipopt rejects
    # it and shortens the step by itself, so CasADi's warning about it (printed on stderr
    # during e.g. convex's infeasibility proofs) reports nothing to act on
    return {"ipopt": ip, "print_time": False, "expand": expand, "error_on_fail": False,
            "show_eval_warnings": False}


@dataclass(frozen=True)
class IpoptOutcome:
    """What an Ipopt run reported.

    Attributes
    ----------
    success : bool
        Ipopt's own success flag (``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``).
    return_status : str
    iterations : int
    wall_s : float
        Wall time of the solver call (iterations and function evaluations).
    """

    success: bool
    return_status: str
    iterations: int
    wall_s: float

    @property
    def infeasible(self) -> bool:
        """Ipopt converged to a point that minimizes the constraint violation."""
        return self.return_status in IPOPT_INFEASIBLE

    def stats(self) -> dict[str, Any]:
        """The fields put into ``Solution.stats``."""
        return {"solver": "ipopt", "iterations": self.iterations, "return_status": self.return_status,
                "ipopt_wall_s": self.wall_s}


def run_ipopt(solver: ca.Function, **args: Any) -> tuple[dict[str, Any], IpoptOutcome]:
    """Call an Ipopt ``nlpsol`` Function; its result and :class:`IpoptOutcome`.

    The wall time is measured around the call (Ipopt's iterations and the CasADi function
    evaluations; the graph was built before).
    """
    t0 = time.perf_counter()
    res = solver(**args)
    wall = time.perf_counter() - t0
    st = solver.stats()
    out = IpoptOutcome(bool(st.get("success", False)), str(st.get("return_status", "unknown")),
                       int(st.get("iter_count", -1)), wall)
    return res, out


def not_solved(problem: Problem, method: str, status: Status, message: str, box: TensionBox,
               stats: dict[str, Any], s: np.ndarray | None = None,
               infeasible_at: float | None = None) -> Solution:
    """A :class:`Solution` without a time: infeasible or failed, with the reason."""
    return Solution(problem=problem.name, method=method, status=status, message=message,
                    s=np.zeros(0) if s is None else s, tension_lower=box.lower, tension_upper=box.upper,
                    allocation=problem.limits.allocation, stats=stats, infeasible_at=infeasible_at)


def decision_check(g: PathDynamicsGrid, tensions: np.ndarray, sd: np.ndarray, sdd: np.ndarray,
                   box: TensionBox) -> tuple[float, float]:
    """Largest limit violation and largest ``|G t − τ|`` (N, N·m) of NLP tensions.

    Parameters
    ----------
    g : PathDynamicsGrid
        Path dynamics at the points where the tensions are decision variables.
    tensions : ndarray, shape (K, m)
    sd, sdd : ndarray, shape (K,)
        ṡ and s̈ at those points (``τ = u s̈ + v2 ṡ² + v0``, seed §5).
    box : TensionBox
    """
    viol = float(np.max(np.maximum(box.lower - tensions, tensions - box.upper), initial=0.0))
    resid = np.einsum("knm,km->kn", g.G, tensions) - g.tau(sdd, sd)
    return max(viol, 0.0), float(np.max(np.abs(resid), initial=0.0))


def sparse_dm(A: sp.spmatrix) -> ca.DM:
    """A CasADi sparse ``DM`` from a scipy sparse matrix (built from its CSC arrays)."""
    A = sp.csc_matrix(A)
    A.sort_indices()
    pattern = ca.Sparsity(A.shape[0], A.shape[1], A.indptr.astype(np.int64).tolist(),
                          A.indices.astype(np.int64).tolist())
    return ca.DM(pattern, A.data.astype(float).tolist())
