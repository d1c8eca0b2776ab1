"""Feedback control: tracking of min-time trajectories and the terminal controller.

``tracking``: closed-loop tracking of a min-time reference with tendons as the only
actuators (seed §3, §6): computed torque with integral action and the robust Lyapunov law
(``laws``), the gain condition (5) (``gain``), model errors and disturbances
(``uncertainty``), the reference trajectory (``reference``) and the tension-reserve sweep
over δ (``sweep``).

``terminal``: the terminal-configuration controller of seed §7 — minimum control energy
under an output covariance bound, as an LMI (cvxpy), with the corrected controller
recovery (ERRATA §7) verified by a Lyapunov solve; plants built from tendon models.
"""

from __future__ import annotations

from .gain import GainCheck, gain_requirement
from .laws import CONTROLLERS, ComputedTorque, RobustLyapunov
from .reference import Reference, reference_from_solution
from .sweep import DeltaSweep, DeltaSweepRow, delta_sweep
from .tracking import TrackingMetrics, TrackingResult, track
from .uncertainty import Disturbance, Uncertainty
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
    "track",
    "TrackingResult",
    "TrackingMetrics",
    "CONTROLLERS",
    "ComputedTorque",
    "RobustLyapunov",
    "Uncertainty",
    "Disturbance",
    "GainCheck",
    "gain_requirement",
    "Reference",
    "reference_from_solution",
    "delta_sweep",
    "DeltaSweep",
    "DeltaSweepRow",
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
