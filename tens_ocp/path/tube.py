"""Task-space paths on a tubular surface around a space curve (seed §5, eq. 4).

The seed builds the deployment path of a multi-cell multi-path (MCMP) structure from a
tube of radius γ around a curve α parametrized by arclength σ:

.. math::

    x(σ, v) = α(σ) + γ(σ)\\,[N(σ) \\cos v + B(σ) \\sin v],
    \\qquad σ ∈ I,\\; v ∈ [0, 2π],

with the Frenet frame ``T = α′/|α′|``, ``B = α′ × α″ / |α′ × α″|``, ``N = B × T`` (for
an arclength parametrization ``N = α″/|α″|``, the seed's definition). The frame is
computed here by differentiating α with CasADi, never from printed formulas: the seed's
helix binormal has a sign error in its second component (ERRATA §5).

The tips of stage ``j`` of cell ``i`` (``i = 1..m`` cells around the tube, ``j = 1..n``
stages along it) are prescribed at ``x(σ_j, v_i)`` with (ERRATA reading of the garbled
"s_j = s_n^j")

.. math::

    σ_j = (j/n)\\,σ(s), \\qquad v_i = 2iπ/m, \\qquad
    σ(s) = σ_0 + s\\,(σ_1 − σ_0),\\; s ∈ [0, 1],

so the chords ``r̃_ij(s) = x(σ_j, v_i) − x(σ_{j−1}, v_i)`` (seed §5) describe the whole
structure as one function of the path parameter. Bars are rigid while chords change
length with s, so (ERRATA) each bar's *direction* follows its chord: the 3-D serial bar
angles (seed §8, ``β = [cθ cφ, sθ cφ, −sφ]``) are

.. math::

    θ = \\operatorname{atan2}(r_y, r_x), \\qquad
    φ = \\operatorname{atan2}(−r_z, \\sqrt{r_x^2 + r_y^2}),

which gives ``β(θ, φ) = r̃/|r̃|`` exactly. The bar tips therefore lie on the tube only
where a bar's length equals its chord's length (and, for stage ``j > 1``, the bars below
it also match); elsewhere the chain keeps the chord directions with its own lengths.

Smoothness: ``σ = 0`` makes every chord vanish (all tips at ``x(0, v_i)``), so both ends
of the arclength range must be > 0. ``θ`` is undefined for a vertical chord and jumps by
2π across the branch cut of atan2; the path measures it from a reference angle ψ(s)
that is linear in s (fitted to the unwrapped angle), so q(s) is analytic as long as the
chord never turns by π away from ψ(s). Both conditions are checked numerically on a
dense grid when the path is built (:class:`~tens_ocp.errors.PathError` otherwise).
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import casadi as ca
import numpy as np

from ..errors import PathError
from .base import GeometricPath

__all__ = [
    "SpaceCurve",
    "Tube",
    "TubePath",
    "CURVES",
    "helix_curve",
    "tube_path",
    "helix_tube_path",
    "cell_angle",
]

# Grid used to check a tube path when it is built (chord lengths, vertical chords, the
# θ branch): 2001 samples resolve every quantity the checks look at to well below their
# thresholds for the smooth, slowly varying chords of a deployment path.
_CHECK_SAMPLES = 2001
# cos φ = ρ/|r̃| below this means a chord within 0.06° of vertical: θ is ill defined there
# and the model's mass matrix (its θ inertia ∝ cos²φ, seed §8) degenerates.
_MIN_HORIZONTAL_FRACTION = 1.0e-3


class SpaceCurve:
    """A curve ``α(σ)`` in R³ given as a CasADi expression of its parameter σ.

    Parameters
    ----------
    sigma : casadi.SX
        Scalar symbol of the curve parameter (arclength for the seed's curves, metres).
    alpha : casadi.SX
        3 × 1 expression of ``sigma``.
    name : str
        Name used in messages.
    curvature_radius_m : float, optional
        Smallest radius of curvature along the curve if known in closed form; a
        :class:`Tube` checks its radius against it.

    Attributes
    ----------
    frame : casadi.Function
        ``frame(sigma) -> (alpha, T, N, B)``, the point and its Frenet frame by automatic
        differentiation: ``T = α′/|α′|``, ``B = α′ × α″/|α′ × α″|``, ``N = B × T``.
        Requires nonzero slope and curvature (the seed's condition on α).
    """

    def __init__(
        self, sigma: ca.SX, alpha: ca.SX, name: str, curvature_radius_m: float | None = None
    ) -> None:
        if alpha.shape != (3, 1):
            raise PathError(f"curve {name!r}: α(σ) must be a 3 × 1 expression, got shape {alpha.shape}")
        self.name = name
        self.curvature_radius_m = curvature_radius_m
        self.sigma = sigma
        self.alpha = alpha
        d1 = ca.jacobian(alpha, sigma)
        d2 = ca.jacobian(d1, sigma)
        T = d1 / ca.norm_2(d1)
        bn = ca.cross(d1, d2)
        B = bn / ca.norm_2(bn)
        N = ca.cross(B, T)
        self.T, self.N, self.B = T, N, B
        self.frame = ca.Function("frame", [sigma], [alpha, T, N, B], ["sigma"], ["alpha", "T", "N", "B"])

    def __repr__(self) -> str:
        return f"SpaceCurve({self.name!r})"


def helix_curve(radius_m: float, pitch_m: float) -> SpaceCurve:
    """The seed's helix (§5), parametrized by arclength σ.

    .. math::

        α(σ) = [a \\cos(σ/c) − a,\\; a \\sin(σ/c),\\; b σ/c], \\qquad c = \\sqrt{a^2 + b^2},

    with ``a = radius_m`` and ``b = pitch_m / (2π)`` (the rise per radian; ``pitch_m``
    is the rise per turn, its sign the handedness). It starts at the origin, its axis is
    the vertical line through ``(−a, 0)``, its curvature is ``a/c²`` and (ERRATA) its
    frame is ``N = −[cos(σ/c), sin(σ/c), 0]``,
    ``B = [(b/c) sin(σ/c), −(b/c) cos(σ/c), a/c]``.
    """
    if not (math.isfinite(radius_m) and radius_m > 0):
        raise PathError(f"helix: radius must be > 0 m, got {radius_m}")
    if not math.isfinite(pitch_m):
        raise PathError(f"helix: pitch must be finite, got {pitch_m}")
    a = float(radius_m)
    b = float(pitch_m) / (2.0 * math.pi)
    c = math.hypot(a, b)
    sig = ca.SX.sym("sigma")
    alpha = ca.vertcat(a * ca.cos(sig / c) - a, a * ca.sin(sig / c), b * sig / c)
    return SpaceCurve(sig, alpha, "helix", curvature_radius_m=c * c / a)


#: Curves a tube path can be built around: name -> builder of keyword parameters.
CURVES: dict[str, Callable[..., SpaceCurve]] = {"helix": helix_curve}


class Tube:
    """The tubular surface ``x(σ, v) = α(σ) + γ [N cos v + B sin v]`` (seed §5).

    Parameters
    ----------
    curve : SpaceCurve
    radius_m : float
        Tube radius γ (constant), metres. It must be smaller than the curve's radius of
        curvature for the surface to be regular.

    Attributes
    ----------
    function : casadi.Function
        ``function(sigma, v) -> x``, the surface point (3 × 1).
    """

    def __init__(self, curve: SpaceCurve, radius_m: float) -> None:
        if not (math.isfinite(radius_m) and radius_m > 0):
            raise PathError(f"tube around {curve.name!r}: radius must be > 0 m, got {radius_m}")
        rc = curve.curvature_radius_m
        if rc is not None and not radius_m < rc:
            raise PathError(
                f"tube around {curve.name!r}: radius {radius_m} m must be smaller than the "
                f"curve's radius of curvature {rc!r} m (the tube would fold onto itself)"
            )
        self.curve = curve
        self.radius_m = float(radius_m)
        sig = curve.sigma
        v = ca.SX.sym("v")
        x = curve.alpha + self.radius_m * (curve.N * ca.cos(v) + curve.B * ca.sin(v))
        self.function = ca.Function("tube", [sig, v], [x], ["sigma", "v"], ["x"])

    def point(self, sigma: float, v: float) -> np.ndarray:
        """``x(σ, v)`` as an array of shape (3,)."""
        return np.array(self.function(sigma, v)).ravel()

    def __repr__(self) -> str:
        return f"Tube({self.curve.name!r}, radius_m={self.radius_m:g})"


def cell_angle(cell: int, cells: int) -> float:
    """Angle ``v_i = 2iπ/m`` of cell ``i`` (1-based) around the tube (seed §5)."""
    return 2.0 * math.pi * cell / cells


class TubePath(GeometricPath):
    """Bar angles q(s) of an MCMP structure whose chords follow a tube (module docstring).

    Attributes
    ----------
    tube : Tube
    cells, stages : int
        ``m`` and ``n``.
    bar_order : tuple of (int, int)
        ``(cell, stage)`` (1-based) of each bar in coordinate order; bar ``k`` owns
        ``q[2k]`` (θ) and ``q[2k + 1]`` (φ).
    arclength_m : tuple of float
        ``(σ₀, σ₁)``: σ at s = 0 and s = 1.
    chords : casadi.Function
        ``chords(s) -> (r, x_base, x_tip)``, each 3 × K in ``bar_order``: the chord
        ``r̃_ij``, and its ends ``x(σ_{j−1}, v_i)`` and ``x(σ_j, v_i)`` on the tube.
    """

    def __init__(
        self,
        tube: Tube,
        cells: int,
        stages: int,
        arclength_start_m: float,
        arclength_end_m: float,
        bar_order: Sequence[tuple[int, int]] | None = None,
        kind: str = "tube",
    ) -> None:
        for label, val in (("cells", cells), ("stages", stages)):
            if isinstance(val, bool) or not isinstance(val, int) or val < 1:
                raise PathError(f"{kind}: {label} must be an integer >= 1, got {val!r}")
        s0, s1 = float(arclength_start_m), float(arclength_end_m)
        for label, val in (("start", s0), ("end", s1)):
            if not (math.isfinite(val) and val > 0):
                raise PathError(
                    f"{kind}: the {label} arclength must be > 0 m (at σ = 0 every chord has zero "
                    f"length and the bar directions are undefined), got {val}"
                )
        if s0 == s1:
            raise PathError(f"{kind}: start and end arclength are equal ({s0} m): zero-length path")
        if bar_order is None:
            bar_order = [(i, j) for i in range(1, cells + 1) for j in range(1, stages + 1)]
        order = tuple((int(i), int(j)) for i, j in bar_order)
        expected = {(i, j) for i in range(1, cells + 1) for j in range(1, stages + 1)}
        if len(order) != len(expected) or set(order) != expected:
            raise PathError(
                f"{kind}: bar_order must list every (cell, stage) with cell in 1..{cells} and "
                f"stage in 1..{stages} exactly once, got {list(order)}"
            )
        s = ca.SX.sym("s")
        sigma = s0 + s * (s1 - s0)
        x = tube.function
        chords, bases, tips = [], [], []
        for i, j in order:
            v = cell_angle(i, cells)
            xb = x((j - 1) / stages * sigma, v)
            xt = x(j / stages * sigma, v)
            bases.append(xb)
            tips.append(xt)
            chords.append(xt - xb)
        R = ca.horzcat(*chords)
        chord_fn = ca.Function("chords", [s], [R, ca.horzcat(*bases), ca.horzcat(*tips)],
                               ["s"], ["r", "x_base", "x_tip"])
        psi0, psi1 = self._check_and_reference(chord_fn, kind, order)
        q = []
        for k in range(len(order)):
            r = R[:, k]
            rho = ca.sqrt(r[0] ** 2 + r[1] ** 2)
            psi = psi0[k] + s * (psi1[k] - psi0[k])
            c, sn = ca.cos(psi), ca.sin(psi)
            # θ = ψ + angle of the horizontal chord measured from direction ψ (smooth: the
            # relative angle stays away from ±π, checked in _check_and_reference)
            theta = psi + ca.atan2(c * r[1] - sn * r[0], c * r[0] + sn * r[1])
            phi = ca.atan2(-r[2], rho)
            q += [theta, phi]
        self.tube = tube
        self.cells, self.stages = cells, stages
        self.bar_order = order
        self.arclength_m = (s0, s1)
        self.chords = chord_fn
        super().__init__(s, ca.vertcat(*q), kind)

    @staticmethod
    def _check_and_reference(
        chord_fn: ca.Function, kind: str, order: tuple[tuple[int, int], ...]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Check the chords on a dense grid; return the reference angles ψ(0), ψ(1)."""
        grid = np.linspace(0.0, 1.0, _CHECK_SAMPLES)
        R = np.array(chord_fn.map(grid.size).call([ca.DM(grid[None, :])])[0]).reshape(3, grid.size, len(order))
        lengths = np.linalg.norm(R, axis=0)  # (N, K)
        scale = float(np.max(lengths))
        # chord lengths are differences of tube points; below 1e-9 of the largest chord the
        # difference is round-off and the direction is meaningless
        bad = lengths <= 1e-9 * scale
        if np.any(bad):
            k, b = np.argwhere(bad.T)[0]
            raise PathError(f"{kind}: chord of cell {order[k][0]} stage {order[k][1]} has zero length "
                            f"at s = {grid[b]:.4g}")
        rho = np.hypot(R[0], R[1])
        frac = rho / lengths
        if np.any(frac < _MIN_HORIZONTAL_FRACTION):
            k, b = np.argwhere((frac < _MIN_HORIZONTAL_FRACTION).T)[0]
            raise PathError(
                f"{kind}: chord of cell {order[k][0]} stage {order[k][1]} is vertical at "
                f"s = {grid[b]:.4g} (bar angle θ undefined); change the curve or the arclength range"
            )
        theta = np.unwrap(np.arctan2(R[1], R[0]), axis=0)  # (N, K), continuous in s
        psi0, psi1 = theta[0], theta[-1]
        psi = psi0[None, :] + grid[:, None] * (psi1 - psi0)[None, :]
        step = np.max(np.abs(np.diff(theta, axis=0)), axis=0)
        # the relative angle θ − ψ must stay below π in magnitude between samples too:
        # the largest change over one grid step bounds the variation between samples
        worst = np.max(np.abs(theta - psi), axis=0) + step
        if np.any(worst >= math.pi):
            k = int(np.argmax(worst))
            raise PathError(
                f"{kind}: the chord of cell {order[k][0]} stage {order[k][1]} turns by more than "
                f"π about the vertical relative to a uniform turn; shorten the arclength range"
            )
        return psi0, psi1


def tube_path(
    tube: Tube,
    cells: int,
    stages: int,
    arclength_start_m: float,
    arclength_end_m: float,
    bar_order: Sequence[tuple[int, int]] | None = None,
    kind: str = "tube",
) -> TubePath:
    """Bar angles ``q(s)`` of an ``m × n`` MCMP structure following a tube (seed eq. 4).

    Parameters
    ----------
    tube : Tube
        The tubular surface ``x(σ, v)``.
    cells, stages : int
        ``m`` cells around the tube (``v_i = 2iπ/m``), ``n`` stages along it.
    arclength_start_m, arclength_end_m : float
        ``σ₀, σ₁ > 0``: the curve arclength at s = 0 and s = 1; the stage-``j`` tips are
        prescribed at ``σ_j = (j/n)σ(s)``, ``σ(s) = σ₀ + s(σ₁ − σ₀)``.
    bar_order : sequence of (cell, stage), optional
        Which bar owns each pair of coordinates, in coordinate order; default cell by
        cell, stage by stage (``(1, 1), (1, 2), …, (m, n)``).
    kind : str
        Name of the path kind (messages).

    Returns
    -------
    TubePath
        A :class:`GeometricPath` of dimension ``2mn`` (θ, φ of each bar) with the chord
        function attached.

    Raises
    ------
    PathError
        If an arclength is ≤ 0 or both are equal, a chord vanishes or becomes vertical, or
        a bar turns too far about the vertical for a smooth θ (module docstring).
    """
    return TubePath(tube, cells, stages, arclength_start_m, arclength_end_m, bar_order, kind)


def helix_tube_path(
    *,
    helix_radius_m: float,
    helix_pitch_m: float,
    tube_radius_m: float,
    cells: int,
    stages: int,
    arclength_start_m: float,
    arclength_end_m: float,
    bar_order: Sequence[tuple[int, int]] | None = None,
) -> TubePath:
    """:func:`tube_path` around the seed's helix (:func:`helix_curve`), kind ``helix-tube``."""
    tube = Tube(helix_curve(helix_radius_m, helix_pitch_m), tube_radius_m)
    return tube_path(tube, cells, stages, arclength_start_m, arclength_end_m, bar_order, "helix-tube")
