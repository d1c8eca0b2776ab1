"""C²-smooth joint-space paths through waypoints: cubic splines as CasADi expressions.

A cubic spline through waypoints ``q_0, …, q_K`` at knots ``0 = s_0 < … < s_K = 1`` is,
on segment ``k`` with ``h_k = s_{k+1} − s_k`` and ``τ = s − s_k``,

.. math::

    q(s) = q_k + b_k τ + \\tfrac12 c_k τ^2 + \\frac{c_{k+1} − c_k}{6 h_k} τ^3,
    \\qquad b_k = \\frac{q_{k+1} − q_k}{h_k} − \\frac{h_k (2 c_k + c_{k+1})}{6},

where the knot curvatures ``c_k = q″(s_k)`` solve the tridiagonal continuity equations
(q′ continuous at the interior knots)

.. math::

    h_{k−1} c_{k−1} + 2 (h_{k−1} + h_k) c_k + h_k c_{k+1}
    = 6 \\Big(\\frac{q_{k+1} − q_k}{h_k} − \\frac{q_k − q_{k−1}}{h_{k−1}}\\Big),
    \\quad k = 1, …, K − 1,

closed by the end conditions ``c_0 = c_K = 0`` (*natural*) or ``q′(0) = q′(1) = 0``
(*clamped*: ``2 h_0 c_0 + h_0 c_1 = 6 (q_1 − q_0)/h_0`` and
``h_{K−1} c_{K−1} + 2 h_{K−1} c_K = −6 (q_K − q_{K−1})/h_{K−1}``). The spline is C²:
q, q′ and q″ are continuous everywhere, q‴ jumps at the knots.

The pieces are joined with ``casadi.if_else``, so q′ and q″ of the resulting
:class:`GeometricPath` come from automatic differentiation of the active piece and are
exact. Outside [0, 1] the end pieces extend as cubics.

A clamped spline has q′ = 0 at both ends, so ``u(s) = M q′`` vanishes there: the ends
become zero-inertia points of the phase plane (ERRATA §5). The natural spline (default)
has no such points unless the waypoints force them.
"""

from __future__ import annotations

from typing import Sequence

import casadi as ca
import numpy as np

from ..errors import PathError
from .base import GeometricPath

__all__ = ["SplinePath", "joint_spline", "spline_knots", "KNOT_RULES", "END_CONDITIONS"]

KNOT_RULES = ("uniform", "chord-length")
END_CONDITIONS = ("natural", "clamped")


class SplinePath(GeometricPath):
    """A :class:`GeometricPath` of kind ``"joint-spline"`` that remembers its data.

    Attributes
    ----------
    waypoints : ndarray, shape (K + 1, n)
    knots : ndarray, shape (K + 1,)
        ``s_k`` with ``q(s_k) = q_k``.
    end_condition : str
    """

    def __init__(self, s: ca.SX, q: ca.SX, waypoints: np.ndarray, knots: np.ndarray,
                 end_condition: str) -> None:
        super().__init__(s, q, "joint-spline")
        self.waypoints = waypoints
        self.knots = knots
        self.end_condition = end_condition

    @property
    def breakpoints(self) -> np.ndarray:
        """The interior knots, where q‴ jumps."""
        return np.asarray(self.knots[1:-1], float)


def spline_knots(waypoints: np.ndarray, knots: str | Sequence[float] = "uniform") -> np.ndarray:
    """Knots ``s_0 = 0 < s_1 < … < s_K = 1`` of a spline through ``waypoints``.

    Parameters
    ----------
    waypoints : ndarray, shape (K + 1, n)
    knots : {"uniform", "chord-length"} or sequence of float
        ``"uniform"``: ``s_k = k/K``. ``"chord-length"``: ``s_k`` proportional to the
        cumulative Euclidean length ``Σ |q_{i+1} − q_i|`` of the waypoint polygon (in SI
        numbers: radians and metres). A sequence gives the knots explicitly: ``K + 1``
        strictly increasing values from 0 to 1.

    Raises
    ------
    PathError
        For an unknown rule or knots that are not strictly increasing from 0 to 1.
    """
    Q = np.asarray(waypoints, float)
    K = Q.shape[0] - 1
    if isinstance(knots, str):
        if knots == "uniform":
            return np.linspace(0.0, 1.0, K + 1)
        if knots == "chord-length":
            seg = np.linalg.norm(np.diff(Q, axis=0), axis=1)
            cum = np.concatenate([[0.0], np.cumsum(seg)])
            return cum / cum[-1]
        raise PathError(f"joint-spline: knots must be one of {', '.join(map(repr, KNOT_RULES))} "
                        f"or a list of numbers, got {knots!r}")
    s = np.asarray(knots, float).ravel()
    if s.size != K + 1:
        raise PathError(f"joint-spline: {K + 1} waypoints need {K + 1} knots, got {s.size}")
    if not np.all(np.isfinite(s)):
        raise PathError(f"joint-spline: knots must be finite, got {s.tolist()}")
    if s[0] != 0.0 or s[-1] != 1.0:
        raise PathError(f"joint-spline: knots must start at 0 and end at 1, got {s.tolist()}")
    if np.any(np.diff(s) <= 0):
        k = int(np.argmax(np.diff(s) <= 0))
        raise PathError(f"joint-spline: knots must be strictly increasing; knot {k + 1} ({s[k + 1]}) "
                        f"does not exceed knot {k} ({s[k]})")
    return s


def _knot_curvatures(s: np.ndarray, Q: np.ndarray, end_condition: str) -> np.ndarray:
    """Second derivatives ``c_k = q″(s_k)``, shape (K + 1, n) (module docstring)."""
    K = s.size - 1
    h = np.diff(s)
    slope = np.diff(Q, axis=0) / h[:, None]
    A = np.zeros((K + 1, K + 1))
    rhs = np.zeros_like(Q)
    for k in range(1, K):
        A[k, k - 1], A[k, k], A[k, k + 1] = h[k - 1], 2.0 * (h[k - 1] + h[k]), h[k]
        rhs[k] = 6.0 * (slope[k] - slope[k - 1])
    if end_condition == "natural":
        A[0, 0] = A[K, K] = 1.0
    else:  # clamped: q′(0) = q′(1) = 0
        A[0, 0], A[0, 1] = 2.0 * h[0], h[0]
        rhs[0] = 6.0 * slope[0]
        A[K, K - 1], A[K, K] = h[K - 1], 2.0 * h[K - 1]
        rhs[K] = -6.0 * slope[K - 1]
    return np.linalg.solve(A, rhs)


def joint_spline(
    waypoints: np.ndarray | Sequence[Sequence[float]],
    knots: str | Sequence[float] = "uniform",
    end_condition: str = "natural",
) -> GeometricPath:
    """Cubic C² spline ``q(s)`` through joint-space waypoints (module docstring).

    Parameters
    ----------
    waypoints : array_like, shape (K + 1, n)
        At least two configurations (radians for angles, metres for positions); no two
        consecutive ones may be equal.
    knots : {"uniform", "chord-length"} or sequence of float
        Path parameter of each waypoint (:func:`spline_knots`).
    end_condition : {"natural", "clamped"}
        ``q″ = 0`` or ``q′ = 0`` at both ends.

    Returns
    -------
    SplinePath
        A :class:`GeometricPath` of kind ``"joint-spline"`` with ``q(s_k) = q_k``.

    Raises
    ------
    PathError
        Fewer than two waypoints, ragged or non-finite waypoints, two consecutive equal
        waypoints (a zero-length segment), bad knots or an unknown end condition.
    """
    try:
        Q = np.array(waypoints, dtype=float)
    except (TypeError, ValueError):
        raise PathError("joint-spline: waypoints must be a rectangular list of numbers "
                        "(every waypoint with the same number of coordinates)") from None
    if Q.ndim != 2 or Q.shape[0] < 2 or Q.shape[1] < 1:
        raise PathError(f"joint-spline: need at least 2 waypoints of at least one coordinate, "
                        f"got an array of shape {Q.shape}")
    if not np.all(np.isfinite(Q)):
        raise PathError("joint-spline: waypoints must be finite")
    if end_condition not in END_CONDITIONS:
        raise PathError(f"joint-spline: end_condition must be one of "
                        f"{', '.join(map(repr, END_CONDITIONS))}, got {end_condition!r}")
    steps = np.max(np.abs(np.diff(Q, axis=0)), axis=1)
    scale = max(float(np.max(np.abs(Q))), 1.0)
    # equal up to round-off of the stored numbers (a few ulps of the largest coordinate)
    repeated = steps <= 8.0 * np.finfo(float).eps * scale
    if np.any(repeated):
        k = int(np.argmax(repeated))
        raise PathError(f"joint-spline: waypoints {k} and {k + 1} (0-based) are the same "
                        "configuration (zero-length segment); remove the repeated waypoint")
    s_knots = spline_knots(Q, knots)
    c = _knot_curvatures(s_knots, Q, end_condition)
    h = np.diff(s_knots)
    K = h.size
    s = ca.SX.sym("s")
    pieces = []
    for k in range(K):
        tau = s - s_knots[k]
        b = (Q[k + 1] - Q[k]) / h[k] - h[k] * (2.0 * c[k] + c[k + 1]) / 6.0
        d = (c[k + 1] - c[k]) / (6.0 * h[k])
        pieces.append(ca.DM(Q[k]) + ca.DM(b) * tau + ca.DM(0.5 * c[k]) * tau**2 + ca.DM(d) * tau**3)
    q = pieces[-1]
    for k in range(K - 2, -1, -1):
        q = ca.if_else(s < s_knots[k + 1], pieces[k], q)
    return SplinePath(s, q, Q, s_knots, end_condition)
