"""The self-similar cantilevered beam as a :class:`~tens_ocp.model.TendonModel` (seed §9, Fig. 6b).

Topology (``n`` stages, stage width ``a = L/n``, height ``H``; :mod:`tens_ocp.design.mass`)
-------------------------------------------------------------------------------------
* Anchors ``wall_bottom = (0, 0)`` and ``wall_top = (0, H)``: the wall nodes.
* Two zig-zag chains of serial bars. Chain ``a`` starts at ``wall_bottom``: bar ``a1``
  goes up to ``(a, H)``, ``a2`` down to ``(2a, 0)``, … Chain ``b`` starts at ``wall_top``
  and zig-zags the other way. In stage ``j`` the bars ``a{j}`` and ``b{j}`` are the two
  crossing diagonals; each boundary node is the joint of two consecutive bars of the same
  chain (a pin, as in the seed's serial-link model). Coordinates: the absolute bar angles.
* Tendons ``top{j}`` and ``bot{j}`` between the top (bottom) nodes of boundaries ``j − 1``
  and ``j``, and ``ver{j}`` between the top and bottom nodes of boundary ``j``.

Members are sized as in :func:`~tens_ocp.design.mass.mass_breakdown` (to fail together at
the pretension ``F``): bar masses from buckling (eq. 8), tendon areas ``S = T/σ_y`` (eq. 9)
with stiffness ``E_s S/ℓ`` and yield force ``σ_y S``. The beam lies in a horizontal plane
(no gravity), so the static tensions are a pure self-stress, ``G(q̄) t = 0``.

With the ``2n`` bar angles and ``3n`` tendons, ``null(G)`` has dimension ``n`` (one self-
stress per stage); :func:`pretension` picks the one with every horizontal tendon at ``F``
(least squares in the null space), which is the load case of eq. (10).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from ..errors import ModelError
from ..linalg import range_and_null_space
from ..model import Anchor, Bar, ModelSpec, Tendon, TendonModel
from .mass import SEED_BEAM, SelfSimilarBeam, mass_breakdown, member_forces

__all__ = [
    "BeamModel",
    "beam_spec",
    "beam_configuration",
    "build_beam",
    "pretension",
    "bar_compressions",
    "top_node",
    "bottom_node",
]

logger = logging.getLogger(__name__)

# Relative residual of the horizontal-tendon equations accepted by `pretension`: the
# least-squares solve is an SVD of a well-conditioned 2n × n system (accurate to ~1e3 ulps).
_PRETENSION_RTOL = 1e-9


def top_node(j: int) -> str:
    """Name of the top node of boundary ``j`` (``j = 0`` is the wall)."""
    if j == 0:
        return "wall_top"
    return f"a{j}.tip" if j % 2 == 1 else f"b{j}.tip"


def bottom_node(j: int) -> str:
    """Name of the bottom node of boundary ``j`` (``j = 0`` is the wall)."""
    if j == 0:
        return "wall_bottom"
    return f"b{j}.tip" if j % 2 == 1 else f"a{j}.tip"


def beam_spec(n: int, beam: SelfSimilarBeam = SEED_BEAM) -> ModelSpec:
    """:class:`ModelSpec` of the ``n``-stage beam with sized members (module docstring)."""
    sizing = mass_breakdown(beam, n)
    forces = member_forces(beam, n)
    a = beam.length_m / n
    H = beam.height_m
    sigma_y = beam.tendon_yield_stress_pa
    Es = beam.tendon.youngs_modulus_pa
    bars = []
    for chain, start in (("a", "wall_bottom"), ("b", "wall_top")):
        for j in range(1, n + 1):
            base = start if j == 1 else f"{chain}{j - 1}.tip"
            bars.append(Bar(f"{chain}{j}", "serial", sizing.bar_length_m, sizing.bar_mass_kg, base=base))
    tendons = []
    s_h = sizing.horizontal_area_m2
    for j in range(1, n + 1):
        tendons.append(Tendon(f"top{j}", "cable", sigma_y * s_h, Es * s_h / a, from_node=top_node(j - 1), to_node=top_node(j)))
        tendons.append(Tendon(f"bot{j}", "cable", sigma_y * s_h, Es * s_h / a, from_node=bottom_node(j - 1), to_node=bottom_node(j)))
        s_v = forces.vertical_tensions_n[j - 1] / sigma_y
        tendons.append(Tendon(f"ver{j}", "cable", sigma_y * s_v, Es * s_v / H, from_node=top_node(j), to_node=bottom_node(j)))
    return ModelSpec(
        dimension=2,
        gravity_m_per_s2=(0.0, 0.0),
        anchors=(Anchor("wall_bottom", (0.0, 0.0)), Anchor("wall_top", (0.0, H))),
        bars=tuple(bars),
        tendons=tuple(tendons),
    )


def beam_configuration(model: TendonModel, beam: SelfSimilarBeam, n: int) -> np.ndarray:
    """Bar angles ``q̄`` of the undeformed beam: ``±atan(H n / L)``, zig-zagging."""
    up = math.atan2(beam.height_m, beam.length_m / n)
    q = np.zeros(model.n)
    for j in range(1, n + 1):
        # chain a goes up in odd stages, chain b goes down in odd stages
        q[model.coordinate_slice(f"a{j}")] = up if j % 2 == 1 else -up
        q[model.coordinate_slice(f"b{j}")] = -up if j % 2 == 1 else up
    return q


def pretension(model: TendonModel, q_bar: np.ndarray, horizontal_tension_n: float) -> np.ndarray:
    """Self-stress ``t ∈ null(G(q̄))`` with every horizontal tendon at ``F``.

    ``t = G⊥ η`` with ``η`` the least-squares solution of ``E_h G⊥ η = F 1`` (``E_h``
    selects the ``top*``/``bot*`` tendons). No gravity, so ``G⁺ g = 0``.

    Raises
    ------
    ModelError
        If no self-stress has all horizontal tendons at ``F`` (residual above rounding).
    """
    G = np.array(model.G(q_bar), dtype=float)
    g = np.array(model.g(q_bar), dtype=float).ravel()
    if np.linalg.norm(g) > 0:
        raise ModelError("pretension() assumes a beam without gravity (g(q̄) = 0)")
    _, _, G_perp = range_and_null_space(G)
    horiz = [i for i, nm in enumerate(model.tendon_names) if nm.startswith(("top", "bot"))]
    E = G_perp[horiz]
    rhs = np.full(len(horiz), float(horizontal_tension_n))
    eta, *_ = np.linalg.lstsq(E, rhs, rcond=None)
    t = G_perp @ eta
    res = np.linalg.norm(E @ eta - rhs)
    if res > _PRETENSION_RTOL * np.linalg.norm(rhs):
        raise ModelError(
            f"no self-stress puts every horizontal tendon at {horizontal_tension_n:g} N "
            f"(residual {res:.3g} N, null-space dimension {G_perp.shape[1]})"
        )
    return t


def bar_compressions(model: TendonModel, q_bar: np.ndarray, tensions_n: np.ndarray) -> dict[str, float]:
    """Axial compressions of the bars implied by the tendon tensions (no gravity).

    A serial bar carries, through its base joint, the resultant ``R_k`` of the tendon
    forces on the nodes outboard of it (its own tip and every later tip of its chain). At
    equilibrium the ``θ_k`` row of ``G t = 0`` says ``R_k`` is parallel to the bar, so the
    bar is a two-force member with compression ``C_k = −β_kᵀ R_k`` (``β_k`` the unit vector
    from base to tip). Nodal tendon forces are ``f = Σ_i t_i d_i C_{i,·}`` with the
    direction cosines ``d_i`` (``model.D``) and the connectivity ``model.C`` (seed §8).

    Returns
    -------
    dict
        Bar name → compression in N (positive in compression).
    """
    dim = model.dimension
    D = np.array(model.D(q_bar), dtype=float)
    t = np.asarray(tensions_n, float)[list(model.cable_indices)]
    dirs = np.stack([D[dim * i : dim * (i + 1), i] for i in range(len(t))])  # (m_c, dim)
    nodal = (model.C.T * t) @ dirs  # (N, dim): Σ_i C[i, k] t_i d_i
    P = np.array(model.nodes(q_bar), dtype=float)
    index = {nm: k for k, nm in enumerate(model.node_names)}
    # chains: children of each bar through "BAR.tip" bases
    child = {}
    for b in model.spec.bars:
        if b.base and b.base.endswith(".tip"):
            child[b.base[: -len(".tip")]] = b.name
    out = {}
    for b in model.spec.bars:
        R = np.zeros(dim)
        cur: str | None = b.name
        while cur is not None:
            R += nodal[index[f"{cur}.tip"]]
            cur = child.get(cur)
        beta = P[:, index[f"{b.name}.tip"]] - P[:, index[f"{b.name}.base"]]
        beta /= np.linalg.norm(beta)
        out[b.name] = float(-beta @ R)
    return out


@dataclass(frozen=True)
class BeamModel:
    """The ``n``-stage beam at its prestressed equilibrium.

    Attributes
    ----------
    n : int
    beam : SelfSimilarBeam
    spec : ModelSpec
    model : TendonModel
    q_bar : ndarray, shape (2n,)
    tensions_n : ndarray, shape (3n,)
        The self-stress of :func:`pretension` (horizontals at ``F``).
    rest_lengths_m : ndarray, shape (3n,)
    tip_node : str
        The free-end top node, ``top_node(n)``, where the random force acts.
    free_nodes : tuple of str
        The ``2n`` bar-tip nodes (every node that moves).
    """

    n: int
    beam: SelfSimilarBeam
    spec: ModelSpec
    model: TendonModel
    q_bar: np.ndarray
    tensions_n: np.ndarray
    rest_lengths_m: np.ndarray
    tip_node: str
    free_nodes: tuple[str, ...]

    @property
    def top_tendons(self) -> tuple[str, ...]:
        return tuple(f"top{j}" for j in range(1, self.n + 1))


def build_beam(n: int, beam: SelfSimilarBeam = SEED_BEAM) -> BeamModel:
    """Build the ``n``-stage beam model at its prestressed equilibrium."""
    spec = beam_spec(n, beam)
    model = TendonModel(spec)
    q = beam_configuration(model, beam, n)
    t = pretension(model, q, beam.pretension_n)
    if np.min(t) <= 0:
        k = int(np.argmin(t))
        raise ModelError(f"the pretension leaves tendon {model.tendon_names[k]!r} slack ({t[k]:.3g} N)")
    free = tuple(nm for j in range(1, n + 1) for nm in (top_node(j), bottom_node(j)))
    return BeamModel(
        n=n,
        beam=beam,
        spec=spec,
        model=model,
        q_bar=q,
        tensions_n=t,
        rest_lengths_m=model.rest_lengths(q, t),
        tip_node=top_node(n),
        free_nodes=free,
    )
