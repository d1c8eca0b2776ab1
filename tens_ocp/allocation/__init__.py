"""Tendon force allocation in the null space of G (seed §2–4).

``t = G⁺τ + G⊥η`` (seed eq. 2) with η from one of the four minimizers of seed §4, the
percent saturation S (eq. 3) and the saturation margin γ (Corollary 1), for one problem
(:func:`allocate`), a whole grid at once (:func:`allocate_batch`), or one control step at a
time with state kept along a trajectory (:class:`RealTimeAllocator`).
"""

from .core import ALLOCATION_METHODS, allocate, allocate_batch
from .minmax import EpigraphSolution, chebyshev_batch, min_max_tension_batch
from .nullspace import NullSpaceStack, batch_range_and_null_space
from .realtime import RealTimeAllocation, RealTimeAllocator
from .result import AllocationResult, AllocationStatus, BatchAllocationResult
from .saturation import percent_saturation, saturation_margin

__all__ = [
    "ALLOCATION_METHODS",
    "allocate",
    "allocate_batch",
    "AllocationResult",
    "BatchAllocationResult",
    "AllocationStatus",
    "percent_saturation",
    "saturation_margin",
    "batch_range_and_null_space",
    "NullSpaceStack",
    "chebyshev_batch",
    "min_max_tension_batch",
    "EpigraphSolution",
    "RealTimeAllocator",
    "RealTimeAllocation",
]
