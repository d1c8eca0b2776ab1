"""Percent saturation and saturation margin (seed Theorem 1, Corollary 1, eq. 3).

With ``D = diag(2/f_y1, …, 2/f_ym)`` and ``e = (1, …, 1)``, a tension vector is admissible
(``t ∈ A = [0, f_y]``) exactly when the *percent saturation*

.. math::  S = \\|D t - e\\|_∞ = \\max_i \\left|\\frac{2 t_i}{f_{yi}} - 1\\right|

is at most 1 (Theorem 1 (ii)); for uniform tendons ``S = (2/f_y)‖t − t_d‖∞`` with
``t_d = (f_y/2) e``, which is eq. (3). The *saturation margin* of Corollary 1 (ii) (with
the ERRATA sign fix) is ``γ = f_y/2 − ‖t − t_d‖∞``; for non-uniform yield forces we use
the distance of the tensions to the boundary of ``A``,

.. math::  γ = \\min_i \\left(\\frac{f_{yi}}{2} - \\left|t_i - \\frac{f_{yi}}{2}\\right|\\right)
             = \\min_i \\min(t_i, f_{yi} - t_i),

which equals Corollary 1's γ for uniform tendons: ``t + d ∈ A`` for every
``‖d‖∞ < γ`` (Corollary 1 (iii)).
"""

from __future__ import annotations

import numpy as np

__all__ = ["percent_saturation", "saturation_margin"]


def percent_saturation(tensions: np.ndarray, yield_force: float | np.ndarray) -> np.ndarray:
    """``S = ‖D t − e‖∞`` (seed eq. 3, Theorem 1) over the last axis.

    Parameters
    ----------
    tensions : array_like, shape (..., m)
        Tendon tensions, N.
    yield_force : float or array_like, shape (m,) or (..., m)
        Yield forces ``f_y``, N (> 0).

    Returns
    -------
    ndarray, shape (...)
        1 means some tendon is slack (``t_i = 0``) or at yield (``t_i = f_yi``); the
        system is unsaturated when ``S < 1``.
    """
    return _saturation(*_checked(tensions, yield_force))


def _saturation(t: np.ndarray, fy: np.ndarray) -> np.ndarray:
    """:func:`percent_saturation` of checked arrays (the allocation's per-step path)."""
    return np.abs(2.0 * t / fy - 1.0).max(axis=-1)


def _margin(t: np.ndarray, fy: np.ndarray) -> np.ndarray:
    """:func:`saturation_margin` of checked arrays (the allocation's per-step path)."""
    half = 0.5 * fy
    return (half - np.abs(t - half)).min(axis=-1)


def _checked(tensions, yield_force) -> tuple[np.ndarray, np.ndarray]:
    """Tensions (at least one tendon on the last axis) and yield forces (finite, > 0)."""
    t = np.asarray(tensions, float)
    fy = np.asarray(yield_force, float)
    if t.ndim == 0 or t.shape[-1] == 0:
        raise ValueError(f"tensions must have at least one tendon on the last axis, got shape {t.shape}")
    if not np.all(np.isfinite(fy) & (fy > 0)):
        raise ValueError(f"yield_force must be finite and > 0 for every tendon, got {fy}")
    try:
        fy = np.broadcast_to(fy, t.shape)
    except ValueError:
        raise ValueError(f"yield_force of shape {fy.shape} does not match tensions of shape {t.shape}") from None
    return t, fy


def saturation_margin(tensions: np.ndarray, yield_force: float | np.ndarray) -> np.ndarray:
    """``γ = min_i (f_yi/2 − |t_i − f_yi/2|)`` (Corollary 1 (ii), ERRATA sign), N.

    Negative when some tension is outside ``[0, f_y]``.

    Parameters
    ----------
    tensions : array_like, shape (..., m)
    yield_force : float or array_like, shape (m,) or (..., m)

    Returns
    -------
    ndarray, shape (...)
    """
    return _margin(*_checked(tensions, yield_force))
