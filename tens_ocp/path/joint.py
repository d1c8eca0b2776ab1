"""Paths defined directly in joint (generalized) coordinates."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import PathError
from .base import GeometricPath

__all__ = ["joint_line"]


def joint_line(q_start: np.ndarray, q_end: np.ndarray) -> GeometricPath:
    """Straight line in coordinates: ``q(s) = q₀ + s (q₁ − q₀)``, s ∈ [0, 1].

    Parameters
    ----------
    q_start, q_end : array_like, shape (n,)
        End configurations (radians for angles, metres for positions).
    """
    q0 = np.asarray(q_start, float).ravel()
    q1 = np.asarray(q_end, float).ravel()
    if q0.shape != q1.shape:
        raise PathError(f"joint-line: start has {q0.size} coordinates, end has {q1.size}")
    if np.allclose(q0, q1):
        raise PathError("joint-line: start and end are the same configuration (zero-length path)")
    s = ca.SX.sym("s")
    return GeometricPath(s, ca.DM(q0) + s * ca.DM(q1 - q0), "joint-line")
