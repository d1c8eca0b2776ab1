"""Built-in model families: parametrized generators of :class:`ModelSpec`.

Each family is a function of keyword parameters (SI units, names carry the unit) that
returns a ``ModelSpec``; :data:`FAMILIES` maps the family name used in problem files to
its :class:`Family` (builder, documented parameters and defaults).

``pulley-link`` and ``tensegrity-link`` are systems 1 and 2 of the seed's Fig. 2
(a = √3/2, b = 1/2, r = 1/10; ERRATA for the anchor geometry): one bar of length a pinned
at the origin at angle θ, driven either by two tendons on a pulley of radius r
(G₁ = r[1, −1]) or by two tendons from its tip to anchors at (∓b, 0)
(G₂ = a e sin θ [c₁^(−1/2), −c₂^(−1/2)], e = b/a).

``tube-mcmp`` (:mod:`tens_ocp.model.mcmp`) is the seed §5 multi-cell multi-path
structure: m cells × n stages of 3-D serial bars deploying along a tube around a helix,
with rings, diagonals, guy tendons to ground anchors and spare verticals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from ..errors import ModelError
from .mcmp import TUBE_MCMP_PARAMETERS, tube_mcmp
from .spec import Anchor, Bar, ModelSpec, Tendon

__all__ = ["Family", "FAMILIES", "pulley_link", "tensegrity_link", "STANDARD_GRAVITY"]

STANDARD_GRAVITY = 9.80665  # m/s², the conventional value


def _plane_gravity(plane: str) -> tuple[float, float]:
    if plane == "horizontal":
        return (0.0, 0.0)
    if plane == "vertical":
        return (0.0, -STANDARD_GRAVITY)
    raise ModelError(f"plane must be 'horizontal' or 'vertical', got {plane!r}")


def pulley_link(
    *,
    bar_length_m: float = math.sqrt(3) / 2,
    mass_kg: float = 1.0,
    pulley_radius_m: float = 0.1,
    yield_force_n: float = 10.0,
    stiffness_n_per_m: float = 1.0e4,
    plane: str = "horizontal",
) -> ModelSpec:
    """System 1 of the seed's Fig. 2: a pinned bar turned by two tendons on a pulley.

    ``G₁ = r [1, −1]``, independent of θ. With ``plane="vertical"`` gravity acts along −y.
    """
    return ModelSpec(
        dimension=2,
        gravity_m_per_s2=_plane_gravity(plane),
        anchors=(Anchor("pin", (0.0, 0.0)),),
        bars=(Bar("bar", "serial", bar_length_m, mass_kg, base="pin"),),
        tendons=(
            Tendon("t1", "joint", yield_force_n, stiffness_n_per_m, bar="bar", radius_m=pulley_radius_m,
                   sign=1, length_at_zero_m=math.pi * pulley_radius_m),
            Tendon("t2", "joint", yield_force_n, stiffness_n_per_m, bar="bar", radius_m=pulley_radius_m,
                   sign=-1, length_at_zero_m=math.pi * pulley_radius_m),
        ),
    )


def tensegrity_link(
    *,
    bar_length_m: float = math.sqrt(3) / 2,
    anchor_offset_m: float = 0.5,
    mass_kg: float = 1.0,
    yield_force_n: float = 10.0,
    stiffness_n_per_m: float = 1.0e4,
    plane: str = "horizontal",
) -> ModelSpec:
    """System 2 of the seed's Fig. 2: a pinned bar held by two tendons from its tip.

    Tendon ``t1`` runs from the tip to the anchor at ``(−b, 0)``, ``t2`` to ``(+b, 0)``.
    """
    b = anchor_offset_m
    if not b > 0:
        raise ModelError(f"anchor_offset_m must be > 0, got {b}")
    return ModelSpec(
        dimension=2,
        gravity_m_per_s2=_plane_gravity(plane),
        anchors=(Anchor("pin", (0.0, 0.0)), Anchor("left", (-b, 0.0)), Anchor("right", (b, 0.0))),
        bars=(Bar("bar", "serial", bar_length_m, mass_kg, base="pin"),),
        tendons=(
            Tendon("t1", "cable", yield_force_n, stiffness_n_per_m, from_node="bar.tip", to_node="left"),
            Tendon("t2", "cable", yield_force_n, stiffness_n_per_m, from_node="bar.tip", to_node="right"),
        ),
    )


@dataclass(frozen=True)
class Family:
    """A named model family.

    Attributes
    ----------
    name : str
    build : callable
        Keyword-only builder returning a ``ModelSpec``.
    parameters : dict
        Parameter name -> (default, description); the names carry their unit. The yield
        force is not a family parameter: problem files give it in ``[limits]``.
    """

    name: str
    build: Callable[..., ModelSpec]
    parameters: dict[str, tuple[object, str]]


_LINK_COMMON = {
    "bar_length_m": (math.sqrt(3) / 2, "bar length a (seed: √3/2)"),
    "mass_kg": (1.0, "bar mass"),
    "stiffness_n_per_m": (1.0e4, "tendon spring constant (Hooke's law, eq. 7)"),
    "plane": ("horizontal", "'horizontal' (no gravity) or 'vertical' (gravity along −y)"),
}

FAMILIES: dict[str, Family] = {
    "pulley-link": Family(
        "pulley-link",
        pulley_link,
        {**_LINK_COMMON, "pulley_radius_m": (0.1, "pulley radius r (seed: 1/10)")},
    ),
    "tensegrity-link": Family(
        "tensegrity-link",
        tensegrity_link,
        {**_LINK_COMMON, "anchor_offset_m": (0.5, "anchor distance b from the pin (seed: 1/2)")},
    ),
    # seed §5: m cells x n stages of serial bars on a tube around a helix (tens_ocp.model.mcmp)
    "tube-mcmp": Family("tube-mcmp", tube_mcmp, TUBE_MCMP_PARAMETERS),
}
