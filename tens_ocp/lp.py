"""Linear programs by HiGHS (``scipy.optimize.linprog``) whose "infeasible" is confirmed.

HiGHS's presolve can declare a feasible but degenerate LP infeasible. Measured on a
three-link arm's admissible polygon where it shrinks to the point (s̈, ṡ²) = (0, 0) (a
clamped straight spline, s = 0.96211432, no gravity, so the tensions t = 0 are
feasible by construction): maximizing s̈ or ṡ² over {G t = u s̈ + v₂ ṡ², 0 ≤ t ≤ f_y,
ṡ² ≥ 0} came back infeasible (status 2) from "highs" and "highs-ds" with presolve, and
optimal at (0, 0) without it. The path was then reported to have "no admissible tensions
at any speed" there. Wherever an infeasible status is a verdict, :func:`linprog` solves
the LP again with presolve off and returns that answer (the first one otherwise): the
cost is one more LP where an LP is infeasible, nothing where it is not.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.optimize import OptimizeResult
from scipy.optimize import linprog as _linprog

__all__ = ["linprog", "INFEASIBLE"]

#: scipy's status code of an infeasible LP.
INFEASIBLE = 2


def linprog(c: np.ndarray, **kwargs: Any) -> OptimizeResult:
    """``scipy.optimize.linprog(c, method="highs", **kwargs)``, an infeasible status
    confirmed with presolve off (see the module docstring). Every argument after ``c``
    is given by keyword, as scipy names them.

    Returns
    -------
    scipy.optimize.OptimizeResult
        The first solve's result; where it was infeasible, the second one's if that is an
        answer (optimal or unbounded: the LP is feasible), else the first (an iteration
        limit or a numerical failure of the second solve does not replace the verdict).
    """
    kwargs.setdefault("method", "highs")
    res = _linprog(c, **kwargs)
    options = dict(kwargs.pop("options", None) or {})
    if res.status != INFEASIBLE or options.get("presolve") is False:
        return res
    again = _linprog(c, options={**options, "presolve": False}, **kwargs)
    return again if again.status in (0, 3) else res
