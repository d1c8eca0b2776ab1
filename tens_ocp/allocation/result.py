"""Result objects of the tendon force allocation."""

from __future__ import annotations

from dataclasses import dataclass, fields
from enum import Enum

import numpy as np

__all__ = ["AllocationStatus", "AllocationResult", "BatchAllocationResult"]


class AllocationStatus(str, Enum):
    """Outcome of one allocation, most serious first.

    ``OUT_OF_RANGE``
        τ is not in the range of G (``G_L τ ≠ 0``, seed §3): no tension vector produces
        it. The result allocates the projection ``G G⁺ τ`` with the requested method.
        Only for a rank-deficient G (a G of full row rank produces every τ).
    ``INFEASIBLE``
        Min-force methods only: no η gives ``t ≥ t_min``. The result is the min-max
        allocation η∞* (the best achievable saturation).
    ``SATURATED``
        The allocation exists but ``S > 1``: some tendon is outside ``A = [0, f_y]``.
        For ``"inf"`` no η at all keeps ``t`` in ``A`` (``S`` is the best achievable).
    ``OK``
        ``S ≤ 1``: the tensions are admissible.
    """

    OK = "ok"
    SATURATED = "saturated"
    OUT_OF_RANGE = "out_of_range"
    INFEASIBLE = "infeasible"

    def __str__(self) -> str:
        return self.value


def _freeze(obj: object) -> None:
    for f in fields(obj):  # type: ignore[arg-type]
        v = getattr(obj, f.name)
        if isinstance(v, np.ndarray):
            v.flags.writeable = False


@dataclass(frozen=True)
class AllocationResult:
    """Tendon tensions for one ``(G, τ)`` (seed eq. 2): ``t = G⁺τ + G⊥η``.

    Attributes
    ----------
    tensions : ndarray, shape (m,)
        Tendon tensions ``t``, N.
    eta : ndarray, shape (ρ,)
        Free parameters η, ``ρ = m − rank G``, in the basis ``G_perp``.
    saturation : float
        Percent saturation ``S = ‖D t − e‖∞`` (seed eq. 3; 1 = at the boundary of A).
    margin : float
        Saturation margin ``γ = min_i (f_yi/2 − |t_i − f_yi/2|)``, N (Corollary 1).
    feasible : bool
        ``status is AllocationStatus.OK``.
    status : AllocationStatus
    method : str
        ``"inf"``, ``"2"``, ``"inf-min-force"`` or ``"2-min-force"``.
    rank : int
        Numerical rank of G.
    G_pinv : ndarray, shape (m, n)
        ``G⁺``.
    G_perp : ndarray, shape (m, ρ)
        Orthonormal basis of null(G).
    range_residual : float
        ``‖(I − G G⁺) τ‖₂``: zero when τ is in the range of G.
    optimality_gap : float
        Certified optimality gap of the LP/QP (primal minus dual objective, in the units
        of the objective: saturation for ``"inf"``, N for ``"inf-min-force"``, N² for
        ``"2-min-force"``); 0 for the closed form ``"2"``.
    active_set : tuple of int
        Lines of the optimal LP basis (``"inf"``: ``i`` means ``t_i`` at the upper end
        ``t_i − t_di = +θ t_di``, ``m + i`` the lower end; ``"inf-min-force"``: ``i`` means
        ``t_i = max t``, ``m + i`` means ``t_i = t_min,i``). Empty when not applicable.
        Pass the result as ``warm_start`` to start the next LP from this basis.
    message : str
        A sentence for a person.
    """

    tensions: np.ndarray
    eta: np.ndarray
    saturation: float
    margin: float
    feasible: bool
    status: AllocationStatus
    method: str
    rank: int
    G_pinv: np.ndarray
    G_perp: np.ndarray
    range_residual: float
    optimality_gap: float
    active_set: tuple[int, ...]
    message: str

    def __post_init__(self) -> None:
        _freeze(self)

    @property
    def nullity(self) -> int:
        """``ρ(G) = m − rank G`` (seed §3)."""
        return int(self.G_perp.shape[1])


@dataclass(frozen=True)
class BatchAllocationResult:
    """Tendon tensions for a stack of ``N`` problems ``(G_k, τ_k)``.

    Where the ranks differ, ``ρ_max = m − min_k rank G_k`` and the trailing columns of
    ``eta``/``G_perp`` beyond ``ρ_k`` are zero, so ``tensions = G⁺τ + G⊥η`` still holds.

    Attributes
    ----------
    tensions : ndarray, shape (N, m)
    eta : ndarray, shape (N, ρ_max)
    saturation : ndarray, shape (N,)
    margin : ndarray, shape (N,)
    feasible : ndarray of bool, shape (N,)
    status : ndarray of str, shape (N,)
        Values of :class:`AllocationStatus` (compare with ``AllocationStatus.OK`` or
        ``"ok"``).
    method : str
    rank : ndarray of int, shape (N,)
    G_pinv : ndarray, shape (N, m, n)
    G_perp : ndarray, shape (N, m, ρ_max)
    range_residual : ndarray, shape (N,)
    optimality_gap : ndarray, shape (N,)
    active_set : ndarray of int, shape (N, ρ_max + 1)
        Optimal LP basis lines per item (see :class:`AllocationResult`), −1 padded.

    Indexing ``result[k]`` gives the :class:`AllocationResult` of problem ``k``.
    """

    tensions: np.ndarray
    eta: np.ndarray
    saturation: np.ndarray
    margin: np.ndarray
    feasible: np.ndarray
    status: np.ndarray
    method: str
    rank: np.ndarray
    G_pinv: np.ndarray
    G_perp: np.ndarray
    range_residual: np.ndarray
    optimality_gap: np.ndarray
    active_set: np.ndarray

    def __post_init__(self) -> None:
        _freeze(self)

    def __len__(self) -> int:
        return int(self.tensions.shape[0])

    @property
    def nullity(self) -> np.ndarray:
        """``ρ_k = m − rank G_k``, shape (N,)."""
        return self.tensions.shape[1] - self.rank

    def status_counts(self) -> dict[str, int]:
        """Number of problems per status value."""
        values, counts = np.unique(self.status, return_counts=True)
        return {str(v): int(c) for v, c in zip(values, counts)}

    def __getitem__(self, k: int) -> AllocationResult:
        if not isinstance(k, (int, np.integer)):
            raise TypeError(f"index must be an int, got {type(k).__name__}")
        n_items = len(self)
        if not -n_items <= k < n_items:
            raise IndexError(f"index {k} out of range for {n_items} problems")
        rho = int(self.nullity[k])
        status = AllocationStatus(str(self.status[k]))
        basis = tuple(int(j) for j in self.active_set[k] if j >= 0)
        return AllocationResult(
            tensions=self.tensions[k].copy(),
            eta=self.eta[k, :rho].copy(),
            saturation=float(self.saturation[k]),
            margin=float(self.margin[k]),
            feasible=bool(self.feasible[k]),
            status=status,
            method=self.method,
            rank=int(self.rank[k]),
            G_pinv=self.G_pinv[k].copy(),
            G_perp=self.G_perp[k, :, :rho].copy(),
            range_residual=float(self.range_residual[k]),
            optimality_gap=float(self.optimality_gap[k]),
            active_set=basis,
            message=_message(status, float(self.saturation[k]), self.method),
        )


def _message(status: AllocationStatus, saturation: float, method: str) -> str:
    if status is AllocationStatus.OK:
        return f"admissible tensions ({method}): percent saturation S = {saturation:.4g} ≤ 1"
    if status is AllocationStatus.SATURATED:
        return f"saturated ({method}): S = {saturation:.4g} > 1, some tension leaves [0, f_y]"
    if status is AllocationStatus.OUT_OF_RANGE:
        return "τ is not in the range of G (G_L τ ≠ 0): allocated its projection G G⁺ τ instead"
    return "no η gives t ≥ t_min: returned the min-max allocation η∞* instead"
