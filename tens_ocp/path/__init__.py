"""Paths q(s) in the model's coordinates, with derivatives by automatic differentiation."""

from .base import GeometricPath
from .joint import joint_line
from .spline import SplinePath, joint_spline, spline_knots
from .tube import (
    CURVES,
    SpaceCurve,
    Tube,
    TubePath,
    cell_angle,
    helix_curve,
    helix_tube_path,
    tube_path,
)

__all__ = [
    "GeometricPath",
    "joint_line",
    "SplinePath",
    "joint_spline",
    "spline_knots",
    "SpaceCurve",
    "Tube",
    "TubePath",
    "CURVES",
    "helix_curve",
    "tube_path",
    "helix_tube_path",
    "cell_angle",
]
