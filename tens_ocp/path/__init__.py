"""Paths q(s) in the model's coordinates, with derivatives by automatic differentiation."""

from .base import GeometricPath
from .joint import joint_line

__all__ = ["GeometricPath", "joint_line"]
