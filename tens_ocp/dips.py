"""Zeros of a nonnegative function of the path parameter, found from samples.

The path checks (G losing rank, the path at rest in the coordinates, a cable whose ends
meet) sample a nonnegative quantity along s and must not miss a zero between two
samples: :func:`refined_zeros` refines the sampled minima that may hide one.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.optimize import minimize_scalar

__all__ = ["refined_zeros"]


def refined_zeros(grid: np.ndarray, values: np.ndarray, f: Callable[[float], float], zero: float,
                  dip: float = 0.0) -> list[tuple[float, float]]:
    """The points where a nonnegative function sampled as ``values`` on ``grid`` reaches
    ``zero`` or less: ``[(s, f(s))]``, in increasing s.

    Each sampled local minimum that may hide a zero between its neighbouring samples is
    refined by golden-section search in their bracket (to ~1e-16 in s), so that a zero
    between samples (a V-shaped dip ``f ∝ |s − s*|``) is found; bounded Brent where the
    samples are no strict bracket (an end sample, a flat minimum). A minimum may hide one
    where it lies below ``dip``, or, whatever the scale, where it is at most twice its
    larger change to a neighbour (a V of slope c puts the nearer sample at ``c·d`` with
    ``d ≤ h/2`` and its neighbours ``c·h`` higher), which catches a path that turns so
    fast that the samples beside a zero are far from it (a bar spun through many turns).
    """
    left = np.r_[np.inf, values[:-1]]
    right = np.r_[values[1:], np.inf]
    with np.errstate(invalid="ignore"):  # inf − inf at the ends: no change there
        change = np.fmax(np.where(np.isfinite(left), left - values, 0.0),
                         np.where(np.isfinite(right), right - values, 0.0))
    deep = (values < dip) | (values <= 2.0 * change)
    out = []
    for k in np.nonzero((values <= left) & (values <= right) & deep)[0]:
        best_s, best = float(grid[k]), float(values[k])
        if best > zero:
            a, b = float(grid[max(k - 1, 0)]), float(grid[min(k + 1, grid.size - 1)])
            x, fx, inside = best_s, best, False
            if 0 < k < grid.size - 1:  # an end sample has no bracket around it
                try:  # golden section inside the sampled bracket: reaches |s − s*| ~ 1e-16
                    r = minimize_scalar(f, bracket=(a, best_s, b), method="golden", options={"xtol": 1e-15})
                    x, fx, inside = float(r.x), float(r.fun), a <= r.x <= b
                except ValueError:  # not a strict bracket (a flat minimum)
                    pass
            if not inside:
                # bounded Brent in the offset u = s − s_k: its tolerance is relative to |u|, so
                # it reaches a zero next to an end sample to ~1e-14 (in s it would stop at
                # ~1.5e-8 · |s|, where a V-shaped function is still far above a small zero)
                r = minimize_scalar(lambda u: f(best_s + u), bounds=(a - best_s, b - best_s), method="bounded",
                                    options={"xatol": 1e-14})
                x, fx = best_s + float(r.x), float(r.fun)
            if fx < best:
                best_s, best = x, fx
        if best <= zero:
            out.append((best_s, best))
    return out
