"""Geometric paths q(s), s ∈ [0, 1], in a model's generalized coordinates.

A :class:`GeometricPath` wraps a CasADi expression ``q(s)``; its first and second
derivatives come from automatic differentiation. The calling convention follows toppra's
geometric paths: ``path(s, order)`` evaluates ``q``, ``q′`` or ``q″`` at scalar or array
``s`` and ``path.path_interval`` is ``[0, 1]``.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ..errors import PathError

__all__ = ["GeometricPath"]


class GeometricPath:
    """A smooth path ``q(s)`` defined by a CasADi expression of the scalar ``s``.

    Parameters
    ----------
    s : casadi.SX
        Scalar symbol of the path parameter.
    q : casadi.SX
        Column expression of ``s`` with the path's coordinates (length ``dof``).
    kind : str
        Name of the path kind (for messages and ``show``).

    Attributes
    ----------
    function : casadi.Function
        ``function(s) -> (q, dq, ddq)`` with named outputs; ``dq = q′``, ``ddq = q″``.
    """

    path_interval = np.array([0.0, 1.0])

    def __init__(self, s: ca.SX, q: ca.SX, kind: str) -> None:
        if q.shape[1] != 1:
            raise PathError(f"path expression must be a column, got shape {q.shape}")
        dq = ca.jacobian(q, s)
        ddq = ca.jacobian(dq, s)
        self.kind = kind
        self.dof = int(q.shape[0])
        self.s_symbol = s
        self.q_expr, self.dq_expr, self.ddq_expr = q, dq, ddq
        self.function = ca.Function("path", [s], [q, dq, ddq], ["s"], ["q", "dq", "ddq"])

    @property
    def breakpoints(self) -> np.ndarray:
        """Interior path points where a derivative of q jumps (q‴ at a cubic spline's
        knots; none for a smooth path): there the path dynamics' derivatives jump, which
        a Runge–Kutta step across one does not resolve (its error estimate may not see
        it), so the phase-plane integration ends its steps at them."""
        return np.zeros(0)

    @lru_cache(maxsize=8)
    def _mapped(self, N: int) -> ca.Function:
        return self.function.map(N)

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q, q′, q″`` on a grid.

        Parameters
        ----------
        s : array_like, shape (N,)

        Returns
        -------
        q, dq, ddq : ndarray, shape (N, dof) each
        """
        s = _checked_s(s)
        out = self._mapped(s.size)(s[None, :])
        return tuple(np.array(o).T for o in out)  # type: ignore[return-value]

    def __call__(self, s: float | np.ndarray, order: int = 0) -> np.ndarray:
        """Evaluate the ``order``-th derivative (0, 1 or 2) at ``s`` (toppra convention).

        Returns shape ``(dof,)`` for scalar ``s`` and ``(N, dof)`` for an array.
        """
        if order not in (0, 1, 2):
            raise ValueError(f"order must be 0, 1 or 2, got {order}")
        scalar = np.ndim(s) == 0
        vals = self.evaluate(np.asarray(s, float))[order]
        return vals[0] if scalar else vals

    def __repr__(self) -> str:
        return f"GeometricPath(kind={self.kind!r}, dof={self.dof})"


# integration round-off beyond the ends that is still evaluated (the path extends smoothly;
# a re-integrated reference overshoots s = 1 by ~1e-9 at its end event)
_S_SLACK = 1e-6


def _checked_s(s) -> np.ndarray:
    """Path parameters as a flat float array: finite, within [0, 1] (to 1e-6), at least one."""
    a = np.atleast_1d(np.asarray(s, float)).ravel()
    if a.size == 0:
        raise ValueError("no path parameter given (an empty array)")
    if not np.all(np.isfinite(a)):
        raise ValueError("path parameters must be finite (no NaN or inf)")
    if a.min() < -_S_SLACK or a.max() > 1.0 + _S_SLACK:
        raise ValueError(f"path parameters must lie in [0, 1], got values in [{a.min():.9g}, {a.max():.9g}]")
    return a
