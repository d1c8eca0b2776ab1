"""Structure/control co-design of self-similar tensegrity structures (seed §9, Fig. 7).

``mass``: minimal mass of the cantilevered beam, eqs. (8)–(10); ``beam``: the beam as a
tendon model at its prestressed equilibrium; ``energy``: minimal control energy of the
terminal controller (seed §7) vs the number of stages.
"""

from __future__ import annotations

from .beam import BeamModel, bar_compressions, beam_configuration, beam_spec, bottom_node, build_beam, pretension, top_node
from .energy import EnergyPoint, EnergyStudy, EnergySweep, beam_plant, minimal_energy, sweep
from .mass import (
    CARBON,
    SEED_BEAM,
    STEEL,
    MassBreakdown,
    Material,
    MemberForces,
    SelfSimilarBeam,
    analytic_optimum,
    eq10_masses,
    integer_optimum,
    mass_breakdown,
    member_forces,
)

__all__ = [
    "Material",
    "SelfSimilarBeam",
    "MemberForces",
    "MassBreakdown",
    "STEEL",
    "CARBON",
    "SEED_BEAM",
    "member_forces",
    "mass_breakdown",
    "eq10_masses",
    "analytic_optimum",
    "integer_optimum",
    "BeamModel",
    "beam_spec",
    "beam_configuration",
    "build_beam",
    "pretension",
    "bar_compressions",
    "top_node",
    "bottom_node",
    "EnergyStudy",
    "EnergyPoint",
    "EnergySweep",
    "beam_plant",
    "minimal_energy",
    "sweep",
]
