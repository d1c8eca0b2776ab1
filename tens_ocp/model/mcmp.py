"""Multi-cell multi-path (MCMP) tensegrity structures on a tube around a helix (seed §5).

``m`` cells are spaced around the tube ``x(σ, v) = α(σ) + γ [N cos v + B sin v]`` of
radius γ around the seed's helix α (:func:`tens_ocp.path.tube.helix_curve`), at
``v_i = 2iπ/m``; cell ``i`` is a serial chain of ``n`` 3-D bars (seed §8, Fig. 5b):

- bar ``c{i}s1`` is based at the ground anchor ``a{i}`` at ``x(0, v_i)`` and bar
  ``c{i}s{j}`` on the tip of ``c{i}s{j−1}``;
- bar lengths equal the chords ``|x(σ_j, v_i) − x(σ_{j−1}, v_i)|`` at the *deployed*
  arclength σ_d (``σ_j = (j/n) σ_d``), so the tips lie on the tube there (the end of the
  seed's Fig. 4 deployment); at any other arclength only the bar directions follow the
  chords (ERRATA §5).

The bars of one cell belong to no other cell, so each cell's configuration can be
assigned independently (the MCMP property). Tendons (names; ``i + 1`` wraps around):

- ``ring{i}s{j}``: tip of ``c{i}s{j}`` to tip of ``c{i+1}s{j}`` (a ring per stage);
- ``diag{i}s{j}``: tip of ``c{i}s{j}`` to tip of ``c{i+1}s{j−1}`` (anchor ``a{i+1}`` for
  j = 1);
- ``vert{i}s{j}`` (optional spares, j ≥ 2): tip of ``c{i}s{j}`` to tip of ``c{i}s{j−2}``
  (anchor ``a{i}`` for j = 2), along the cell;
- ``guy{i}s{j}``: tip of ``c{i}s{j}`` to the ground anchor ``g{i}s{j}`` at
  ``α(σ_g) + R [N(σ_g) cos v_i + B(σ_g) sin v_i]``, ``σ_g = (j/n) σ_guy``: radially
  outside the tube, in line with the tip, at the anchor radius ``R > γ``.

Why guys (ERRATA §5, checked numerically): with rings, diagonals and verticals alone, G
can have full row rank but never a strictly positive self-stress: the top bars can
always fold further into the curl while every tendon shortens. A guy pulling each tip
radially outward closes that cone. Taking σ_guy in the middle of the deployment keeps
the guys near-radial along the whole path; the margin is worst at the curled end and
grows with R. With ``3 × 2`` cells and stages there are 6 rings, 6 diagonals, 6 guys
(18 tendons, nullity 6 for 12 coordinates) plus 3 verticals.

Gravity (optional) acts along −z, the helix axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ModelError, PathError
from ..path.tube import Tube, cell_angle, helix_curve
from .spec import Anchor, Bar, ModelSpec, Tendon, parse_node_ref

if TYPE_CHECKING:
    from .tendon_model import TendonModel

__all__ = ["tube_mcmp", "TUBE_MCMP_PARAMETERS", "bar_name", "MemberClearance", "member_clearance"]


def bar_name(cell: int, stage: int) -> str:
    """Name of the bar of stage ``stage`` in cell ``cell`` (both 1-based): ``c{i}s{j}``."""
    return f"c{cell}s{stage}"


def tube_mcmp(
    *,
    cells: int = 3,
    stages: int = 2,
    helix_radius_m: float = 0.5,
    helix_pitch_m: float = 1.5,
    tube_radius_m: float = 0.1,
    deployed_arclength_m: float = 0.8,
    bar_mass_kg: float = 0.2,
    anchor_radius_m: float = 1.0,
    guy_arclength_m: float = 0.45,
    verticals: bool = True,
    yield_force_n: float = 50.0,
    guy_yield_factor: float = 1.0,
    stiffness_n_per_m: float = 1.0e4,
    gravity: bool = True,
) -> ModelSpec:
    """An ``m × n`` MCMP structure of serial bars on a tube around the helix (module doc).

    Parameters
    ----------
    cells, stages : int
        ``m ≥ 3`` cells around the tube (fewer cannot close a ring), ``n ≥ 1`` stages.
    helix_radius_m, helix_pitch_m : float
        Helix radius ``a`` and rise per turn ``2πb`` (seed §5: α(σ) =
        [a cos(σ/c) − a, a sin(σ/c), bσ/c], c = √(a² + b²)).
    tube_radius_m : float
        Tube radius γ (smaller than the helix's radius of curvature c²/a).
    deployed_arclength_m : float
        σ_d > 0: bars are as long as their chords there, so the tips lie on the tube.
    bar_mass_kg : float
        Mass of every bar (uniform thin rods).
    anchor_radius_m : float
        Distance R of the guy anchors from the helix, R > γ.
    guy_arclength_m : float
        σ_guy > 0: the guy anchors of stage j sit at arclength (j/n) σ_guy.
    verticals : bool
        Add the spare ``vert`` tendons along each cell.
    yield_force_n : float
        f_y of every ring, diagonal and vertical.
    guy_yield_factor : float
        The guys' f_y is this times ``yield_force_n``.
    stiffness_n_per_m : float
        Spring constant of every tendon (Hooke's law, seed eq. 7).
    gravity : bool
        Gravity 9.80665 m/s² along −z (the helix axis) or none.

    Returns
    -------
    ModelSpec
        3-D, bars ``c{i}s{j}`` in the order cell by cell, stage by stage (2mn coordinates
        ``c{i}s{j}.theta``, ``c{i}s{j}.phi``).

    Raises
    ------
    ModelError
        For out-of-range parameters, naming the parameter.
    """
    for name, val, low in (("cells", cells, 3), ("stages", stages, 1)):
        if isinstance(val, bool) or not isinstance(val, int) or val < low:
            raise ModelError(f"tube-mcmp: '{name}' must be an integer >= {low}, got {val!r}")
    positive = {
        "helix_radius_m": helix_radius_m,
        "tube_radius_m": tube_radius_m,
        "deployed_arclength_m": deployed_arclength_m,
        "bar_mass_kg": bar_mass_kg,
        "anchor_radius_m": anchor_radius_m,
        "guy_arclength_m": guy_arclength_m,
        "yield_force_n": yield_force_n,
        "guy_yield_factor": guy_yield_factor,
        "stiffness_n_per_m": stiffness_n_per_m,
    }
    for name, val in positive.items():
        if not (math.isfinite(val) and val > 0):
            raise ModelError(f"tube-mcmp: '{name}' must be > 0, got {val}")
    if not math.isfinite(helix_pitch_m):
        raise ModelError(f"tube-mcmp: 'helix_pitch_m' must be finite, got {helix_pitch_m}")
    if not anchor_radius_m > tube_radius_m:
        raise ModelError(
            f"tube-mcmp: 'anchor_radius_m' ({anchor_radius_m}) must exceed 'tube_radius_m' "
            f"({tube_radius_m}): guy anchors sit outside the tube"
        )
    try:
        tube = Tube(helix_curve(helix_radius_m, helix_pitch_m), tube_radius_m)
    except PathError as exc:
        raise ModelError(f"tube-mcmp: {exc}") from None
    frame = tube.curve.frame
    m, n = cells, stages
    anchors: list[Anchor] = []
    bars: list[Bar] = []
    for i in range(1, m + 1):
        v = cell_angle(i, m)
        anchors.append(Anchor(f"a{i}", tuple(float(x) for x in tube.point(0.0, v))))
        for j in range(1, n + 1):
            chord = tube.point(j / n * deployed_arclength_m, v) - tube.point((j - 1) / n * deployed_arclength_m, v)
            base = f"a{i}" if j == 1 else f"{bar_name(i, j - 1)}.tip"
            bars.append(Bar(bar_name(i, j), "serial", float(np.linalg.norm(chord)), bar_mass_kg, base=base))
            alpha, _T, N, B = (np.array(x).ravel() for x in frame(j / n * guy_arclength_m))
            g = alpha + anchor_radius_m * (N * math.cos(v) + B * math.sin(v))
            anchors.append(Anchor(f"g{i}s{j}", tuple(float(x) for x in g)))

    def tip(i: int, j: int) -> str:
        """Tip of stage j of cell i (cells wrap around); stage 0 is the cell's anchor."""
        i = (i - 1) % m + 1
        return f"a{i}" if j == 0 else f"{bar_name(i, j)}.tip"

    fy_guy = guy_yield_factor * yield_force_n
    tendons: list[Tendon] = []
    for i in range(1, m + 1):
        for j in range(1, n + 1):
            here = tip(i, j)
            tendons.append(Tendon(f"ring{i}s{j}", "cable", yield_force_n, stiffness_n_per_m,
                                  from_node=here, to_node=tip(i + 1, j)))
            tendons.append(Tendon(f"diag{i}s{j}", "cable", yield_force_n, stiffness_n_per_m,
                                  from_node=here, to_node=tip(i + 1, j - 1)))
            if verticals and j >= 2:
                tendons.append(Tendon(f"vert{i}s{j}", "cable", yield_force_n, stiffness_n_per_m,
                                      from_node=here, to_node=tip(i, j - 2)))
            tendons.append(Tendon(f"guy{i}s{j}", "cable", fy_guy, stiffness_n_per_m,
                                  from_node=here, to_node=f"g{i}s{j}"))
    from .families import STANDARD_GRAVITY  # here: families imports this module

    grav = (0.0, 0.0, -STANDARD_GRAVITY) if gravity else (0.0, 0.0, 0.0)
    return ModelSpec(3, grav, tuple(anchors), tuple(bars), tuple(tendons))


#: Documented parameters of the ``tube-mcmp`` family: name -> (default, description).
#: ``yield_force_n`` is not listed: problem files give it in ``[limits]``.
TUBE_MCMP_PARAMETERS: dict[str, tuple[object, str]] = {
    "cells": (3, "number m of cells around the tube (>= 3), v_i = 2 i pi / m"),
    "stages": (2, "number n of stages (bars) per cell"),
    "helix_radius_m": (0.5, "helix radius a"),
    "helix_pitch_m": (1.5, "helix rise per turn 2 pi b (sign = handedness)"),
    "tube_radius_m": (0.1, "tube radius gamma (< c^2/a)"),
    "deployed_arclength_m": (0.8, "arclength where the bar tips lie on the tube (bar length = chord)"),
    "bar_mass_kg": (0.2, "mass of every bar"),
    "anchor_radius_m": (1.0, "distance of the guy anchors from the helix (> tube radius)"),
    "guy_arclength_m": (0.45, "guy anchors of stage j at arclength (j/n) times this"),
    "verticals": (True, "add spare tendons along each cell (tip j to tip j-2)"),
    "guy_yield_factor": (1.0, "yield force of the guys = this times [limits] yield_force_n"),
    "stiffness_n_per_m": (1.0e4, "tendon spring constant (Hooke's law, eq. 7)"),
    "gravity": (True, "gravity 9.80665 m/s^2 along -z (the helix axis)"),
}


# ---------------------------------------------------------------------------------------
# member clearance
# ---------------------------------------------------------------------------------------
def _segment_distance(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """Distance between segments ``p0p1`` and ``q0q1``, batched over the leading axis.

    Minimizes ``|p0 + u d₁ − q0 − w d₂|`` over ``u, w ∈ [0, 1]``: the minimum is either at
    the interior stationary point or on one of the four edges of the unit square, where
    the other parameter is the clamped projection. All five candidates are evaluated
    and the smallest distance is kept, which is exact for every pair including parallel
    segments (then the interior point does not exist and an edge attains the minimum).
    """
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a = np.einsum("...i,...i", d1, d1)
    e = np.einsum("...i,...i", d2, d2)
    b = np.einsum("...i,...i", d1, d2)
    c = np.einsum("...i,...i", d1, r)
    f = np.einsum("...i,...i", d2, r)
    den = a * e - b * b
    tiny = np.finfo(float).tiny

    def dist(u: np.ndarray, w: np.ndarray) -> np.ndarray:
        u = np.clip(u, 0.0, 1.0)[..., None]
        w = np.clip(w, 0.0, 1.0)[..., None]
        return np.linalg.norm(r + u * d1 - w * d2, axis=-1)

    with np.errstate(divide="ignore", invalid="ignore"):
        u_in = np.where(den > tiny, (b * f - c * e) / np.maximum(den, tiny), 0.0)
        w_in = np.where(den > tiny, (a * f - b * c) / np.maximum(den, tiny), 0.0)
        cands = [dist(u_in, w_in)]
        for w_edge in (0.0, 1.0):  # w fixed, u = clamped projection
            u = (b * w_edge - c) / np.maximum(a, tiny)
            cands.append(dist(u, np.full_like(u, w_edge)))
        for u_edge in (0.0, 1.0):  # u fixed, w = clamped projection
            w = (b * u_edge + f) / np.maximum(e, tiny)
            cands.append(dist(np.full_like(w, u_edge), w))
    return np.min(np.stack(cands), axis=0)


@dataclass(frozen=True)
class MemberClearance:
    """Smallest distances between members over a set of configurations.

    Attributes
    ----------
    bar_bar_m : float
        Minimum distance between bar segments of different cells (``c{i}…``).
    bar_bar_pair : tuple of str
        The two bars where it occurs.
    tendon_bar_m : float
        Minimum distance between a tendon and a bar it is not attached to (tendons that
        share an end point with the bar are skipped).
    tendon_bar_pair : tuple of str
        The tendon and the bar where it occurs.
    """

    bar_bar_m: float
    bar_bar_pair: tuple[str, str]
    tendon_bar_m: float
    tendon_bar_pair: tuple[str, str]


def member_clearance(model: TendonModel, q: np.ndarray) -> MemberClearance:
    """Bar–bar (different cells) and tendon–bar clearance over configurations ``q``.

    Parameters
    ----------
    model : TendonModel
        A model whose bars are named ``c{i}s{j}`` (the cell is the text before ``s``).
    q : ndarray, shape (N, n)
        Configurations, e.g. ``path.evaluate(s)[0]``.
    """
    from ..gridmap import map_eval

    q = np.atleast_2d(np.asarray(q, float))
    P = np.transpose(map_eval(model.nodes, q)[0], (0, 2, 1))  # (N, nodes, 3)
    idx = {nm: k for k, nm in enumerate(model.node_names)}
    bars = [(b.name, idx[f"{b.name}.base"], idx[f"{b.name}.tip"]) for b in model.spec.bars]

    def cell(name: str) -> str:
        return name.split("s", 1)[0]

    best_bb, pair_bb = math.inf, ("", "")
    for k, (n1, b1, t1) in enumerate(bars):
        for n2, b2, t2 in bars[k + 1:]:
            if cell(n1) == cell(n2):
                continue
            d = float(np.min(_segment_distance(P[:, b1], P[:, t1], P[:, b2], P[:, t2])))
            if d < best_bb:
                best_bb, pair_bb = d, (n1, n2)
    best_tb, pair_tb = math.inf, ("", "")
    for t in model.spec.tendons:
        if t.kind != "cable":
            continue
        f = idx[model._canonical(parse_node_ref(t.from_node or ""))]
        g = idx[model._canonical(parse_node_ref(t.to_node or ""))]
        for name, b, tp in bars:
            ends = np.stack([P[:, f], P[:, g]], axis=1)[:, :, None, :]
            bar_ends = np.stack([P[:, b], P[:, tp]], axis=1)[:, None, :, :]
            # attached: a tendon end coincides with a bar end (nodes are exact copies of
            # the same expression, so they agree to round-off of the node positions)
            shared = np.min(np.linalg.norm(ends - bar_ends, axis=-1), axis=(1, 2)) < 1e-9
            if np.all(shared):
                continue
            d = _segment_distance(P[:, f], P[:, g], P[:, b], P[:, tp])
            d = float(np.min(d[~shared]))
            if d < best_tb:
                best_tb, pair_tb = d, (t.name, name)
    return MemberClearance(best_bb, pair_bb, best_tb, pair_tb)
