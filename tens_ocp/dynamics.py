"""Path-following dynamics τ(s, ṡ, s̈) = u(s) s̈ + v(s, ṡ) (seed §5).

With ``q = q(s)``, ``q̇ = q′ṡ`` and ``q̈ = q′s̈ + q″ṡ²`` the equations of motion
``M q̈ + V(q, q̇) q̇ + g = G t`` become

.. math::

    u(s)\\,\\ddot s + v_2(s)\\,\\dot s^2 + v_0(s) = G(q(s))\\,t,
    \\quad u = M q', \\quad v_2 = M q'' + V(q, q') q', \\quad v_0 = g(q)

(ERRATA §5: this equals the seed's ``u = M r_q⁻¹ r̃_s`` where r_q is invertible, and it
is linear in (s̈, ṡ²); ``V(q, q′ṡ) q′ṡ = V(q, q′) q′ ṡ²`` because V is linear in q̇.)
The whole chain is one CasADi Function of s, built once and mapped over grids.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import casadi as ca
import numpy as np

from .errors import PathError
from .gridmap import map_eval, point_eval
from .model.tendon_model import TendonModel
from .path.base import GeometricPath

__all__ = ["PathDynamics", "PathDynamicsGrid"]


@dataclass(frozen=True)
class PathDynamicsGrid:
    """Path-following dynamics on a grid of N path points.

    Attributes
    ----------
    s : ndarray, shape (N,)
    q, dq, ddq : ndarray, shape (N, n)
        ``q(s)``, ``q′(s)``, ``q″(s)``.
    u, v2, v0 : ndarray, shape (N, n)
        ``τ = u s̈ + v2 ṡ² + v0``.
    G : ndarray, shape (N, n, m)
        Tendon coupling along the path.
    """

    s: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    u: np.ndarray
    v2: np.ndarray
    v0: np.ndarray
    G: np.ndarray

    def take(self, idx: np.ndarray) -> "PathDynamicsGrid":
        """The same dynamics at the grid points ``idx`` (an index array or mask)."""
        return PathDynamicsGrid(*(getattr(self, f.name)[idx] for f in fields(self)))

    def tau(self, sdd: np.ndarray, sd: np.ndarray) -> np.ndarray:
        """Generalized forces ``u s̈ + v2 ṡ² + v0`` at every grid point, shape (N, n)."""
        sdd = np.asarray(sdd, float)[:, None]
        sd = np.asarray(sd, float)[:, None]
        return self.u * sdd + self.v2 * sd**2 + self.v0


class PathDynamics:
    """u(s), v₂(s), v₀(s) and G(s) of a model moving along a path.

    Parameters
    ----------
    model : TendonModel
    path : GeometricPath
        Must have ``path.dof == model.n``.

    Attributes
    ----------
    function : casadi.Function
        ``function(s) -> (q, dq, ddq, u, v2, v0, G)`` with named outputs.
    """

    def __init__(self, model: TendonModel, path: GeometricPath) -> None:
        if path.dof != model.n:
            raise PathError(
                f"the path has {path.dof} coordinates but the model has {model.n} "
                f"({', '.join(model.coordinate_names)})"
            )
        self.model = model
        self.path = path
        s = path.s_symbol
        q, dq, ddq = path.q_expr, path.dq_expr, path.ddq_expr
        M = model.M(q)
        u = M @ dq
        v2 = M @ ddq + model.V(q, dq) @ dq
        v0 = model.g(q)
        G = model.G(q)
        # common subexpressions merged at build: the chain rule repeats many (measured on the
        # helix-mcmp path: 11662 -> 4963 instructions, 47 -> 16 ms per 1000 points, 28 ms once)
        cse = {"cse": True}
        self.function = ca.Function(
            "path_dynamics", [s], [q, dq, ddq, u, v2, v0, G],
            ["s"], ["q", "dq", "ddq", "u", "v2", "v0", "G"], cse,
        )
        # one flat output for single-point queries (through the buffer interface, point_eval),
        # from the merged graph (a call of it on the symbol keeps its shared nodes)
        _q, _dq, _ddq, u_, v2_, v0_, G_ = self.function(s)
        self._flat = point_eval(ca.Function("path_dynamics_flat", [s], [ca.vertcat(u_, v2_, v0_, ca.vec(G_))]))
        self._n, self._m = model.n, model.m

    def evaluate(self, s: np.ndarray) -> PathDynamicsGrid:
        """Evaluate on a grid (one mapped CasADi call)."""
        s = np.atleast_1d(np.asarray(s, float)).ravel()
        q, dq, ddq, u, v2, v0, G = map_eval(self.function, s)
        return PathDynamicsGrid(s, q[:, :, 0], dq[:, :, 0], ddq[:, :, 0], u[:, :, 0], v2[:, :, 0],
                                v0[:, :, 0], G)

    def at(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(u, v2, v0, G)`` at one path point (shapes (n,), (n,), (n,), (n, m))."""
        x = self._flat(float(s))[0]
        n, m = self._n, self._m
        return x[:n], x[n:2 * n], x[2 * n:3 * n], x[3 * n:].reshape(m, n).T
