"""Symbolic models of tendon-driven bar structures (seed §8)."""

from .families import FAMILIES, Family, pulley_link, tensegrity_link
from .mcmp import MemberClearance, member_clearance, tube_mcmp
from .spec import Anchor, Bar, ModelSpec, Tendon, parse_node_ref
from .tendon_model import LinearizedModel, TendonModel

__all__ = [
    "Anchor",
    "Bar",
    "Tendon",
    "ModelSpec",
    "parse_node_ref",
    "TendonModel",
    "LinearizedModel",
    "Family",
    "FAMILIES",
    "pulley_link",
    "tensegrity_link",
    "tube_mcmp",
    "member_clearance",
    "MemberClearance",
]
