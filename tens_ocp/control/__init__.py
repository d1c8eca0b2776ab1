"""Feedback control of the linearized models.

``terminal``: the terminal-configuration controller of seed §7 — minimum control energy
under an output covariance bound, as an LMI (cvxpy), with the corrected controller
recovery (ERRATA §7) verified by a Lyapunov solve; plants built from tendon models.
"""

from __future__ import annotations

from .terminal import (
    ClosedLoop,
    DesignStatus,
    ModelPlant,
    Plant,
    SolverStats,
    TerminalDesign,
    Verification,
    closed_loop,
    design,
    lqg_design,
    modal_state_transform,
    plant_from_model,
    static_tensions,
)

__all__ = [
    "Plant",
    "DesignStatus",
    "Verification",
    "SolverStats",
    "TerminalDesign",
    "ClosedLoop",
    "design",
    "lqg_design",
    "closed_loop",
    "static_tensions",
    "ModelPlant",
    "plant_from_model",
    "modal_state_transform",
]
