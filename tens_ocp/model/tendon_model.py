"""Symbolic CasADi model of a tendon-driven bar structure (seed §8).

The equations of motion are

.. math::  M(q)\\ddot q + V(q, \\dot q)\\dot q + g(q) = G(q)\\,t

with the mass matrix from the exact kinetic energy of uniform thin rods, ``V`` from the
Christoffel symbols of ``M`` (seed eq. 6), ``g`` the gradient of the gravitational
potential and ``G = −(∂ℓ/∂q)ᵀ = H Cᵀ D`` the tendon coupling (virtual work).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..errors import ModelError
from .spec import Bar, ModelSpec, NodeRef, parse_node_ref

__all__ = ["TendonModel", "LinearizedModel"]


@dataclass(frozen=True)
class LinearizedModel:
    """Linearization of the model about a static operating point (seed eq. 7).

    ``M̃ q̃̈ + D̃ q̃̇ + K̃ q̃ = B̃ ũ`` with ``ũ = u − ū`` the change of the tendons' rest
    (unstretched) lengths and Hooke's law ``t = S (ℓ(q) − u)``.

    Attributes
    ----------
    M, D, K : ndarray, shape (n, n)
        Mass, damping (zero, as in the seed) and stiffness matrices.
    B : ndarray, shape (n, m)
        Input matrix ``B̃ = −G(q̄) S``.
    q_bar : ndarray, shape (n,)
    u_bar : ndarray, shape (m,)
        Rest lengths at the operating point, metres.
    tensions_n : ndarray, shape (m,)
        Tendon tensions ``S (ℓ(q̄) − ū)`` at the operating point.
    equilibrium_residual : ndarray, shape (n,)
        ``G(q̄) t̄ − g(q̄)``: zero when (q̄, ū) is a static equilibrium.
    """

    M: np.ndarray
    D: np.ndarray
    K: np.ndarray
    B: np.ndarray
    q_bar: np.ndarray
    u_bar: np.ndarray
    tensions_n: np.ndarray
    equilibrium_residual: np.ndarray

    def state_space(self) -> tuple[np.ndarray, np.ndarray]:
        """First-order form ``ẋ = A x + B u`` with ``x = [q̃; q̃̇]``.

        Returns
        -------
        A : ndarray, shape (2n, 2n)
        B : ndarray, shape (2n, m)
        """
        n = self.M.shape[0]
        Minv = np.linalg.inv(self.M)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ self.K, -Minv @ self.D]])
        B = np.vstack([np.zeros((n, self.B.shape[1])), Minv @ self.B])
        return A, B


def _direction(angles: ca.SX, dimension: int) -> ca.SX:
    """Unit direction β of a bar: [cθ, sθ] in 2-D, [cθ cφ, sθ cφ, −sφ] in 3-D (seed §8)."""
    if dimension == 2:
        th = angles[0]
        return ca.vertcat(ca.cos(th), ca.sin(th))
    th, ph = angles[0], angles[1]
    return ca.vertcat(ca.cos(th) * ca.cos(ph), ca.sin(th) * ca.cos(ph), -ca.sin(ph))


class TendonModel:
    """CasADi functions of a tendon-driven structure, built once from a :class:`ModelSpec`.

    Generalized coordinates are stacked bar by bar in the order of ``spec.bars``:
    a serial bar contributes its absolute angles (θ in 2-D; θ, φ in 3-D), a free bar its
    centre position followed by the angles. ``coordinate_names`` and ``coordinate_units``
    say which is which.

    Functions (each a ``casadi.Function`` with named inputs and outputs)
    --------------------------------------------------------------------
    M(q) -> M : (n, n)
        Mass matrix ``Σ m J_cᵀJ_c + (m a²/12) J_βᵀJ_β`` (exact for thin uniform rods; equals
        the seed's ``𝓘 + Σ m Ψ_cᵀ Ψ_c`` for serial chains).
    V(q, qd) -> V : (n, n)
        Coriolis/centripetal matrix from the Christoffel symbols (seed eq. 6), computed as
        ``½ (Ṁ + ∂(M q̇)/∂q − (∂(M q̇)/∂q)ᵀ)``, which is eq. (6) written with Jacobians.
    g(q) -> g : (n,)
        Gravity ``∂U/∂q`` with ``U = −Σ m gravityᵀ p_c``.
    h(q, qd) -> h : (n,)
        ``V q̇ + g``.
    G(q) -> G : (n, m)
        Tendon coupling ``−(∂ℓ/∂q)ᵀ``: generalized force of unit tensions.
    lengths(q) -> l : (m,)
        Tendon lengths ℓ in metres.
    nodes(q) -> p : (dimension, N)
        Node positions, columns in the order of ``node_names``.
    H(q) -> H : (n, dimension·N)
        ``(∂p/∂q)ᵀ`` with p the stacked node positions (seed §8).
    D(q) -> D : (dimension·m_c, m_c)
        Direction cosines of the cable tendons: block ``i`` is the unit vector along which
        cable ``i`` pulls its ``from`` node (towards its ``to`` node).
    kinetic_energy(q, qd) -> T, potential_energy(q) -> U
    dynamics_parts(q, qd, t) -> (M, G t − h)
        Both sides of the forward dynamics in one call (``q̈ = M⁻¹ (G t − h)``).
    control_parts(q, qd) -> (M, V, g, G)
        What a model-based controller needs at one state, in one call.

    Attributes
    ----------
    C : ndarray, shape (m_c, N)
        Cable connectivity: +1 at the ``from`` node, −1 at the ``to`` node. With this sign
        the nodal forces of tensions are ``f = (C ⊗ I)ᵀ D t`` and the cable columns of G
        equal ``H (C ⊗ I)ᵀ D`` (seed §8, G = H Cᵀ D).
    """

    def __init__(self, spec: ModelSpec) -> None:
        self.spec = spec
        self.dimension = spec.dimension
        dim = spec.dimension
        n_ang = 1 if dim == 2 else 2
        names: list[str] = []
        units: list[str] = []
        slices: dict[str, slice] = {}
        for bar in spec.bars:
            start = len(names)
            if bar.kind == "free":
                for ax in "xyz"[:dim]:
                    names.append(f"{bar.name}.{ax}")
                    units.append("m")
            for ang in ("theta", "phi")[:n_ang]:
                names.append(f"{bar.name}.{ang}")
                units.append("rad")
            slices[bar.name] = slice(start, len(names))
        self.coordinate_names: tuple[str, ...] = tuple(names)
        self.coordinate_units: tuple[str, ...] = tuple(units)
        self._slices = slices
        n = len(names)
        self.n = n
        self.m = len(spec.tendons)
        self.tendon_names: tuple[str, ...] = tuple(t.name for t in spec.tendons)
        self.bar_names: tuple[str, ...] = tuple(b.name for b in spec.bars)
        self.yield_forces = np.array([t.yield_force_n for t in spec.tendons], dtype=float)
        self.stiffness = np.array([t.stiffness_n_per_m for t in spec.tendons], dtype=float)

        q = ca.SX.sym("q", n)
        qd = ca.SX.sym("qd", n)
        self._q, self._qd = q, qd
        bars = {b.name: b for b in spec.bars}
        anchors = {a.name: ca.DM(list(a.position_m)) for a in spec.anchors}

        # --- bar kinematics -------------------------------------------------------------
        directions: dict[str, ca.SX] = {}
        bases: dict[str, ca.SX] = {}

        def angles_of(bar: Bar) -> ca.SX:
            sl = slices[bar.name]
            return q[sl.stop - n_ang : sl.stop]

        def direction(name: str) -> ca.SX:
            if name not in directions:
                directions[name] = _direction(angles_of(bars[name]), dim)
            return directions[name]

        def base(name: str, stack: tuple[str, ...] = ()) -> ca.SX:
            if name in bases:
                return bases[name]
            bar = bars[name]
            if bar.kind == "free":
                sl = slices[name]
                centre = q[sl.start : sl.start + dim]
                bases[name] = centre - 0.5 * bar.length_m * direction(name)
            else:
                bases[name] = node_expr(parse_node_ref(bar.base or ""), stack + (name,))
            return bases[name]

        def node_expr(ref: NodeRef, stack: tuple[str, ...] = ()) -> ca.SX:
            if ref.anchor is not None:
                return ca.SX(anchors[ref.anchor])
            if ref.bar is None:  # unreachable: a NodeRef names an anchor or a bar
                raise ModelError(f"node reference {ref.text!r} names neither an anchor nor a bar")
            if ref.bar in stack:  # guarded by ModelSpec, kept for safety
                raise ModelError(f"serial bars form a cycle through {ref.bar!r}")
            b = bars[ref.bar]
            return base(ref.bar, stack) + ref.fraction * b.length_m * direction(ref.bar)

        # --- nodes: anchors, every bar's base and tip, and any fraction node used --------
        node_names: list[str] = [a.name for a in spec.anchors]
        for b in spec.bars:
            node_names += [f"{b.name}.base", f"{b.name}.tip"]
        for t in spec.tendons:
            if t.kind == "cable":
                for ref_text in (t.from_node, t.to_node):
                    ref = parse_node_ref(ref_text or "")
                    canon = self._canonical(ref)
                    if canon not in node_names:
                        node_names.append(canon)
        self.node_names: tuple[str, ...] = tuple(node_names)
        node_cols = [node_expr(parse_node_ref(nm)) for nm in node_names]
        P = ca.horzcat(*node_cols)  # dim x N

        # --- energies and mass matrix --------------------------------------------------
        grav = ca.DM(list(spec.gravity_m_per_s2))
        M = ca.SX.zeros(n, n)
        U = ca.SX(0)
        for b in spec.bars:
            beta = direction(b.name)
            pc = base(b.name) + 0.5 * b.length_m * beta
            Jc = ca.jacobian(pc, q)
            Jb = ca.jacobian(beta, q)
            M += b.mass_kg * (Jc.T @ Jc) + (b.mass_kg * b.length_m**2 / 12.0) * (Jb.T @ Jb)
            U -= b.mass_kg * ca.dot(grav, pc)
        M = 0.5 * (M + M.T)
        g = ca.gradient(U, q)
        Mqd = M @ qd
        Jmq = ca.jacobian(Mqd, q)
        Mdot = ca.reshape(ca.jacobian(ca.vec(M), q) @ qd, n, n)
        V = 0.5 * (Mdot + Jmq - Jmq.T)
        h = V @ qd + g
        T = 0.5 * ca.dot(qd, Mqd)

        # --- tendons ---------------------------------------------------------------------
        lengths = []
        cable_rows = []
        dirs = []
        for t in spec.tendons:
            if t.kind == "cable":
                pa = node_expr(parse_node_ref(t.from_node or ""))
                pb = node_expr(parse_node_ref(t.to_node or ""))
                vec = pb - pa
                L = ca.sqrt(ca.dot(vec, vec))
                lengths.append(L)
                dirs.append(vec / L)
                row = np.zeros(len(node_names))
                row[node_names.index(self._canonical(parse_node_ref(t.from_node or "")))] = 1.0
                row[node_names.index(self._canonical(parse_node_ref(t.to_node or "")))] = -1.0
                cable_rows.append(row)
            else:
                bsl = slices[t.bar or ""]
                k_ang = bsl.stop - n_ang + (0 if t.angle == "theta" else 1)
                ang = q[k_ang]
                if t.relative_to is not None:
                    rsl = slices[t.relative_to]
                    ang = ang - q[rsl.stop - n_ang + (0 if t.angle == "theta" else 1)]
                lengths.append(t.length_at_zero_m - t.sign * t.radius_m * ang)
        ell = ca.vertcat(*lengths)
        G = -ca.jacobian(ell, q).T
        self.cable_indices: tuple[int, ...] = tuple(
            i for i, t in enumerate(spec.tendons) if t.kind == "cable"
        )
        self.C = np.array(cable_rows) if cable_rows else np.zeros((0, len(node_names)))
        Pvec = ca.vec(P)
        H = ca.jacobian(Pvec, q).T
        mc = len(dirs)
        Dm = ca.SX.zeros(dim * mc, mc)
        for i, d in enumerate(dirs):
            Dm[dim * i : dim * (i + 1), i] = d

        self._expr = {"M": M, "V": V, "g": g, "h": h, "G": G, "l": ell, "P": P, "U": U, "T": T}
        self.M = ca.Function("M", [q], [M], ["q"], ["M"])
        self.V = ca.Function("V", [q, qd], [V], ["q", "qd"], ["V"])
        self.g = ca.Function("g", [q], [g], ["q"], ["g"])
        self.h = ca.Function("h", [q, qd], [h], ["q", "qd"], ["h"])
        self.G = ca.Function("G", [q], [G], ["q"], ["G"])
        self.lengths = ca.Function("lengths", [q], [ell], ["q"], ["l"])
        self.nodes = ca.Function("nodes", [q], [P], ["q"], ["p"])
        self.H = ca.Function("H", [q], [H], ["q"], ["H"])
        self.D = ca.Function("D", [q], [Dm], ["q"], ["D"])
        tt = ca.SX.sym("t", self.m)
        self.dynamics_parts = ca.Function("dynamics_parts", [q, qd, tt], [M, G @ tt - h],
                                          ["q", "qd", "t"], ["M", "rhs"])
        self.control_parts = ca.Function("control_parts", [q, qd], [M, V, g, G],
                                         ["q", "qd"], ["M", "V", "g", "G"])
        self.kinetic_energy = ca.Function("kinetic_energy", [q, qd], [T], ["q", "qd"], ["T"])
        self.potential_energy = ca.Function("potential_energy", [q], [U], ["q"], ["U"])

    # ------------------------------------------------------------------------------------
    @staticmethod
    def _canonical(ref: NodeRef) -> str:
        if ref.anchor is not None:
            return ref.anchor
        if ref.fraction == 0.0:
            return f"{ref.bar}.base"
        if ref.fraction == 1.0:
            return f"{ref.bar}.tip"
        # the shortest text that reads back as the same float: two fractions that differ
        # name two nodes (":g" rounded to 6 digits and merged them)
        return f"{ref.bar}@{ref.fraction!r}"

    def coordinate_slice(self, bar: str) -> slice:
        """Slice of ``q`` that holds the coordinates of bar ``bar``."""
        try:
            return self._slices[bar]
        except KeyError:
            raise ModelError(f"unknown bar {bar!r}; bars: {list(self.bar_names)}") from None

    @property
    def angle_mask(self) -> np.ndarray:
        """Boolean mask of the coordinates that are angles (radians)."""
        return np.array([u == "rad" for u in self.coordinate_units])

    def accelerations(self, q: np.ndarray, qd: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        """Forward dynamics ``q̈ = M⁻¹ (G t − h)`` at one state.

        Parameters
        ----------
        q, qd : ndarray, shape (n,)
        tensions : ndarray, shape (m,)
            Tendon tensions in newtons.
        """
        Mv, rhs = self.dynamics_parts(q, qd, np.asarray(tensions, float))
        return np.linalg.solve(np.array(Mv), np.array(rhs).ravel())

    @cached_property
    def _linearize_fn(self) -> ca.Function:
        q = self._q
        u = ca.SX.sym("u", self.m)
        S = np.diag(self.stiffness)
        G, ell, g = self._expr["G"], self._expr["l"], self._expr["g"]
        # seed eq. (7): K̃ = ∂g/∂q − G S ∂ℓ/∂q − Σ_k ∂(G S[:, k])/∂q (ℓ_k − ū_k)
        K = ca.jacobian(g, q) - G @ S @ ca.jacobian(ell, q)
        for k in range(self.m):
            K -= ca.jacobian(G[:, k] * self.stiffness[k], q) * (ell[k] - u[k])
        t = S @ (ell - u)
        return ca.Function(
            "linearize",
            [q, u],
            [self._expr["M"], K, -G @ S, t, G @ t - g],
            ["q", "u"],
            ["M", "K", "B", "t", "residual"],
        )

    def rest_lengths(self, q_bar: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        """Rest lengths ``ū = ℓ(q̄) − S⁻¹ t`` that give tensions ``t`` at ``q̄`` (Hooke).

        Raises
        ------
        ValueError
            If ``tensions`` is not m finite values ≥ 0 (a tendon cannot push), or a tension
            would need a rest length ≤ 0 (it stretches the tendon more than its length).
        """
        t = np.asarray(tensions, float).ravel()
        if t.shape != (self.m,) or not np.all(np.isfinite(t)) or np.any(t < 0):
            raise ValueError(f"tensions must be {self.m} finite values >= 0 N (tendons pull only), got {tensions!r}")
        ell = np.array(self.lengths(q_bar)).ravel()
        u = ell - t / self.stiffness
        bad = np.nonzero(u <= 0)[0]
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"tendon {self.tendon_names[i]!r}: a tension of {t[i]:.6g} N stretches it by "
                             f"{t[i] / self.stiffness[i]:.6g} m, more than its length {ell[i]:.6g} m "
                             "(rest length <= 0): lower the tension or raise the stiffness")
        return u

    def linearize(self, q_bar: np.ndarray, u_bar: np.ndarray) -> LinearizedModel:
        """Linearize about the operating point ``(q̄, ū)`` (seed eq. 7).

        Parameters
        ----------
        q_bar : array_like, shape (n,)
            Configuration.
        u_bar : array_like, shape (m,)
            Rest lengths of the tendons in metres (see :meth:`rest_lengths`).

        Returns
        -------
        LinearizedModel
        """
        q_bar = np.asarray(q_bar, float).ravel()
        u_bar = np.asarray(u_bar, float).ravel()
        if q_bar.shape != (self.n,) or u_bar.shape != (self.m,):
            raise ValueError(
                f"linearize expects q_bar of length {self.n} and u_bar of length {self.m}, "
                f"got {q_bar.shape} and {u_bar.shape}"
            )
        Mv, K, B, t, res = (np.array(x) for x in self._linearize_fn(q_bar, u_bar))
        return LinearizedModel(
            M=Mv,
            D=np.zeros_like(Mv),
            K=K,
            B=B,
            q_bar=q_bar,
            u_bar=u_bar,
            tensions_n=t.ravel(),
            equilibrium_residual=res.ravel(),
        )

    def __repr__(self) -> str:
        return (
            f"TendonModel({self.dimension}-D, n={self.n} coordinates, {len(self.spec.bars)} bars, "
            f"m={self.m} tendons)"
        )
