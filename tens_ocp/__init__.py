"""tens_ocp: minimum-time reconfiguration and control of tendon-driven structures.

The data flow follows the package layout: ``problem`` (TOML files) → ``model``
(symbolic CasADi bars and tendons) → ``path`` (q(s) and path-following dynamics) →
``allocation`` (tensions in the null space of G) → min-time solvers → ``Solution`` →
``control`` (tracking the min-time trajectory with tendons only; the terminal LMI).
"""

from __future__ import annotations

from .errors import (
    InfeasibleError,
    ModelError,
    PathError,
    ProblemFileError,
    SolverError,
    TensOcpError,
)

from .allocation import (
    AllocationResult,
    AllocationStatus,
    BatchAllocationResult,
    RealTimeAllocation,
    RealTimeAllocator,
    allocate,
    allocate_batch,
    percent_saturation,
    saturation_margin,
)
from .compare import CompareResult, compare
from .control import (
    ComputedTorque,
    DeltaSweep,
    Disturbance,
    RobustLyapunov,
    TrackingResult,
    Uncertainty,
    delta_sweep,
    track,
)
from .dynamics import PathDynamics
from .mintime import METHODS, solve
from .model import LinearizedModel, ModelSpec, TendonModel
from .path import GeometricPath
from .problem import Problem, list_problems, load_problem, problem_from_dict
from .region import AdmissibleRegion
from .resimulate import Resimulation, resimulate
from .solution import AccelJumps, Solution, Status, SwitchingPoint

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "TensOcpError",
    "ProblemFileError",
    "ModelError",
    "PathError",
    "InfeasibleError",
    "SolverError",
    "ModelSpec",
    "TendonModel",
    "LinearizedModel",
    "GeometricPath",
    "Problem",
    "load_problem",
    "problem_from_dict",
    "list_problems",
    "allocate",
    "allocate_batch",
    "AllocationResult",
    "BatchAllocationResult",
    "AllocationStatus",
    "RealTimeAllocator",
    "RealTimeAllocation",
    "percent_saturation",
    "saturation_margin",
    "PathDynamics",
    "AdmissibleRegion",
    "METHODS",
    "solve",
    "Solution",
    "AccelJumps",
    "Status",
    "SwitchingPoint",
    "resimulate",
    "Resimulation",
    "compare",
    "CompareResult",
    "track",
    "TrackingResult",
    "ComputedTorque",
    "RobustLyapunov",
    "Uncertainty",
    "Disturbance",
    "delta_sweep",
    "DeltaSweep",
]
