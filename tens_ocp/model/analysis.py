"""Static analysis of a tendon network along a path: rank of G and self-stress.

A tendon network can hold every generalized force with positive tensions exactly when G
has full row rank and a strictly positive self-stress ``t > 0, G t = 0`` exists (then any
τ is reached by adding enough prestress). These are the checks ``tens-ocp show`` prints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..gridmap import map_eval
from ..linalg import numerical_rank
from ..lp import linprog
from ..path.base import GeometricPath
from .tendon_model import TendonModel

__all__ = ["SelfStress", "NetworkReport", "self_stress", "network_report"]


@dataclass(frozen=True)
class SelfStress:
    """Most uniform non-negative self-stress of a tendon network at one configuration.

    Solves ``max μ  s.t.  G t = 0,  t ≥ μ,  Σ t = m`` (an LP).

    Attributes
    ----------
    exists : bool
        A strictly positive self-stress exists (``μ > 0``).
    margin : float
        ``μ``: the smallest tension of the normalized self-stress (mean tension 1);
        0 when only a partly slack (or no) self-stress exists.
    tensions : ndarray, shape (m,)
        The normalized self-stress (zeros if none exists).
    """

    exists: bool
    margin: float
    tensions: np.ndarray


def self_stress(G: np.ndarray) -> SelfStress:
    """Find the most uniform self-stress of ``G`` (n × m); see :class:`SelfStress`."""
    G = np.asarray(G, float)
    n, m = G.shape
    c = np.zeros(m + 1)
    c[-1] = -1.0
    A_eq = np.zeros((n + 1, m + 1))
    A_eq[:n, :m] = G
    A_eq[n, :m] = 1.0
    b_eq = np.zeros(n + 1)
    b_eq[n] = m
    A_ub = np.hstack([-np.eye(m), np.ones((m, 1))])  # μ − t_i ≤ 0
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(m), A_eq=A_eq, b_eq=b_eq,
                  bounds=[(0, None)] * m + [(None, None)], method="highs")
    if res.status != 0:
        return SelfStress(False, 0.0, np.zeros(m))
    mu = float(res.x[-1])
    # μ is a ratio to the mean tension; below 1e-9 it is LP round-off, not prestress
    exists = mu > 1e-9
    return SelfStress(exists, max(mu, 0.0), res.x[:m])


@dataclass(frozen=True)
class NetworkReport:
    """Rank of G and self-stress along a path.

    Attributes
    ----------
    s : ndarray, shape (N,)
        Path samples.
    rank : ndarray of int, shape (N,)
        Numerical rank of G(q(s)): its singular values above ``tolerance``.
    nullity : ndarray of int, shape (N,)
        ρ(G) = m − rank.
    full_row_rank : bool
        rank == n at every sample.
    self_stress : dict
        ``{"start": SelfStress, "middle": ..., "end": ...}`` at s = 0, ½, 1.
    tolerance : float or None
        The absolute threshold the ranks were counted with; None: each sample's own
        :func:`~tens_ocp.linalg.rank_tolerance`.
    """

    s: np.ndarray
    rank: np.ndarray
    nullity: np.ndarray
    full_row_rank: bool
    self_stress: dict[str, SelfStress]
    tolerance: float | None = None


def network_report(model: TendonModel, path: GeometricPath, samples: int = 101,
                   tol: float | None = None) -> NetworkReport:
    """Rank of G and ρ(G) at ``samples`` points of the path, self-stress at start/middle/end.

    ``tol`` is the absolute rank threshold (a singular value ``≤ tol`` is zero); by default
    each sample's own :func:`~tens_ocp.linalg.rank_tolerance`. ``tens-ocp show`` passes the
    solvers' rule, ``RANK_RTOL`` times the largest singular value of G along the path
    (:func:`tens_ocp.mintime.common.rank_scale`), so that its ranks and its verdict agree.
    """
    s = np.linspace(0.0, 1.0, samples)
    q = path.evaluate(s)[0]
    Gs = map_eval(model.G, q)[0]
    ranks = np.array([numerical_rank(Gk, tol) for Gk in Gs])
    stresses = {}
    for label, sk in (("start", 0.0), ("middle", 0.5), ("end", 1.0)):
        stresses[label] = self_stress(np.array(model.G(path(sk))))
    return NetworkReport(s, ranks, model.m - ranks, bool(np.all(ranks == model.n)), stresses, tol)
