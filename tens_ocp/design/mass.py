"""Minimal mass of the self-similar cantilevered tensegrity beam (seed §9, eqs. 8–10, Fig. 7a).

The structure (ERRATA §9) is a planar beam of length ``L`` and height ``H`` cantilevered
from a wall, divided into ``n`` rectangular stages of width ``a = L/n``. Each stage has two
crossing diagonal bars of length ``L_b = √(a² + H²)``, a top and a bottom horizontal tendon
of length ``a`` and a vertical tendon of length ``H`` at its outer (wall-far) side; the
two wall nodes are fixed. The horizontal tendons carry the pretension ``F``.

Member forces (derived here, used by :func:`member_forces`)
-----------------------------------------------------------
Let ``C_j`` be the compression of the bars of stage ``j`` (both diagonals, by the mirror
symmetry of the stage about the mid-height line), ``V_j`` the tension of the vertical
tendon at the outer side of stage ``j`` and ``F`` the tension of every horizontal tendon.
A diagonal bar pushes each of its end nodes along its own axis, away from its other end,
with a force of magnitude ``C``; its axis has components ``(a, H)/L_b`` (up to signs).

* Free-end top node (``j = n``): the bar of stage ``n`` arrives from the bottom-left and
  pushes with ``C_n (a, H)/L_b``; the top tendon pulls with ``(−F, 0)``, the vertical
  with ``(0, −V_n)``. Horizontal balance gives ``C_n a/L_b = F``, i.e.

  .. math::  C = \\frac{F L_b}{a} = \\frac{F\\,n\\,L_b}{L},

  and vertical balance ``V_n = C H/L_b = F n H/L``. The free-end bottom node gives the
  same two equations with the other diagonal (so both diagonals carry ``C``).
* Interior top node ``j < n``: the bar of stage ``j`` pushes with ``C_j (a, H)/L_b``, the
  bar of stage ``j + 1`` (leaving towards the bottom-right) with ``C_{j+1} (−a, H)/L_b``,
  the tendons pull with ``(F_{j+1} − F_j, −V_j)``. With equal horizontal tensions the
  horizontal balance gives ``C_j = C_{j+1}``, so every bar carries ``C``, and the vertical
  balance gives ``V_j = 2 C H/L_b = 2 F n H/L``.

Masses
------
Tendons are sized to yield at their load, ``S = T/σ_y`` (eq. 9), so a tendon of length
``ℓ`` weighs ``ρ_s ℓ T/σ_y``. The ``2n`` horizontals (total length ``2L``, tension ``F``)
and the ``n`` verticals (length ``H``) give

.. math::  M_{tendons} = \\frac{2ρ_s L F}{σ_y}
           + \\frac{ρ_s H}{σ_y}\\Big[(n - 1)\\frac{2FnH}{L} + \\frac{FnH}{L}\\Big]
           = \\frac{2ρ_s F H^2}{σ_y L}\\,n\\,(n - ½) + \\frac{2ρ_s L F}{σ_y},

the printed tendon term of eq. (10). A tube of outer radius ``r`` and inner radius
``βr`` buckles (eq. 8) at ``π³ E r⁴ (1 − β⁴)/(4 L_b²)``; equating it to ``C`` gives
``r² = 2 L_b √(C / (π³ E (1 − β⁴)))`` and a bar mass
``ρ_b π r² (1 − β²) L_b = 2 ρ_b L_b² √(C (1 − β²)/(π E (1 + β²)))``. With
``C = F n L_b / L`` and ``L_b = √(n²H² + L²)/n`` the ``2n`` bars weigh

.. math::  M_{bars} = \\frac{4ρ_b}{n}\\sqrt{\\frac{F(1 - β^2)}{π E L (1 + β^2)}}\\,
           (n^2H^2 + L^2)^{5/4},

the printed bar term of eq. (10). :func:`mass_breakdown` computes the masses member by
member from these forces; :func:`eq10_masses` evaluates the printed closed forms, and the
tests check that the two agree.

Optimum
-------
``d/dn [(n²H² + L²)^{5/4}/n] = 0`` gives ``(5/2) n²H² = n²H² + L²``, i.e.
``n* = (L/H)√(2/3)`` (the minimum of ``M_bars``). ``M_tendons`` increases with ``n`` and
``M_bars`` increases for ``n > n*``, so the integer minimizer of ``M_total`` lies in
``1 … ⌈n*⌉`` and :func:`integer_optimum` searches exactly that range.
"""

from __future__ import annotations

import logging
import math
import numbers
from dataclasses import dataclass, field

__all__ = [
    "Material",
    "SelfSimilarBeam",
    "MemberForces",
    "MassBreakdown",
    "STEEL",
    "CARBON",
    "SEED_BEAM",
    "member_forces",
    "mass_breakdown",
    "eq10_masses",
    "analytic_optimum",
    "integer_optimum",
]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class Material:
    """An isotropic material.

    Attributes
    ----------
    youngs_modulus_pa : float
        Young's modulus ``E`` in N/m².
    density_kg_per_m3 : float
        Density ``ρ``.
    yield_stress_pa : float or None
        Yield stress ``σ_y`` in N/m² (needed for tendons, eq. 9).
    """

    youngs_modulus_pa: float
    density_kg_per_m3: float
    yield_stress_pa: float | None = None

    def __post_init__(self) -> None:
        for name in ("youngs_modulus_pa", "density_kg_per_m3"):
            v = getattr(self, name)
            if not (isinstance(v, numbers.Real) and math.isfinite(v) and v > 0):
                raise ValueError(f"Material.{name} must be a finite number > 0, got {v!r}")
        if self.yield_stress_pa is not None and not (
            math.isfinite(self.yield_stress_pa) and self.yield_stress_pa > 0
        ):
            raise ValueError(f"Material.yield_stress_pa must be > 0 or None, got {self.yield_stress_pa!r}")


#: Steel bars of the seed's example (§9).
STEEL = Material(youngs_modulus_pa=2.1e11, density_kg_per_m3=7850.0)
#: Carbon tendons of the seed's example (§9).
CARBON = Material(youngs_modulus_pa=2.3e11, density_kg_per_m3=1750.0, yield_stress_pa=3.5e8)


@dataclass(frozen=True)
class SelfSimilarBeam:
    """The cantilevered beam of seed §9 (Fig. 6b): geometry, load and materials.

    Attributes
    ----------
    length_m, height_m : float
        ``L`` and ``H``.
    pretension_n : float
        Tension ``F`` of the horizontal tendons.
    bar, tendon : Material
        Bar and tendon materials; the tendon material needs a yield stress.
    beta : float
        Inner/outer radius ratio ``β`` of the tubular bars, in [0, 1). The seed does not
        give it; ``0.8`` reproduces its 0.5 % tendon share at ``n = 20`` (ERRATA §9).
    """

    length_m: float = 10.0
    height_m: float = 1.0
    pretension_n: float = 50.0
    bar: Material = field(default=STEEL)
    tendon: Material = field(default=CARBON)
    beta: float = 0.8

    def __post_init__(self) -> None:
        for name in ("length_m", "height_m", "pretension_n"):
            v = getattr(self, name)
            if not (isinstance(v, numbers.Real) and math.isfinite(v) and v > 0):
                raise ValueError(f"SelfSimilarBeam.{name} must be a finite number > 0, got {v!r}")
        if not (isinstance(self.beta, numbers.Real) and 0.0 <= self.beta < 1.0):
            raise ValueError(f"SelfSimilarBeam.beta must lie in [0, 1), got {self.beta!r}")
        if self.tendon.yield_stress_pa is None:
            raise ValueError("SelfSimilarBeam.tendon needs a yield_stress_pa (eq. 9 sizes tendons by it)")

    @property
    def tendon_yield_stress_pa(self) -> float:
        """``σ_y`` of the tendon material (validated to exist)."""
        return float(self.tendon.yield_stress_pa or 0.0)

    def bar_length_m(self, n: int) -> float:
        """``L_b = √((L/n)² + H²)``."""
        return math.hypot(self.length_m / _check_stages(n), self.height_m)


def _check_stages(n: int) -> int:
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
        raise ValueError(f"number of stages must be an integer >= 1, got {n!r}")
    return int(n)  # numpy integers too


#: The seed's example: L = 10 m, H = 1 m, F = 50 N, steel bars, carbon tendons, β = 0.8.
SEED_BEAM = SelfSimilarBeam()


@dataclass(frozen=True)
class MemberForces:
    """Member forces of the ``n``-stage beam under pretension ``F`` (see the module docstring).

    Attributes
    ----------
    n : int
    bar_compression_n : float
        ``C = F n L_b / L``, the same in all ``2n`` bars.
    horizontal_tension_n : float
        ``F``, the same in all ``2n`` horizontal tendons.
    vertical_tensions_n : tuple of float, length n
        ``V_j``: ``2 F n H / L`` for ``j < n``, ``F n H / L`` at the free end.
    """

    n: int
    bar_compression_n: float
    horizontal_tension_n: float
    vertical_tensions_n: tuple[float, ...]


def member_forces(beam: SelfSimilarBeam, n: int) -> MemberForces:
    """Member forces of the ``n``-stage beam (node equilibrium, module docstring)."""
    n = _check_stages(n)
    F, L, H = beam.pretension_n, beam.length_m, beam.height_m
    Lb = beam.bar_length_m(n)
    C = F * n * Lb / L
    V = tuple([2.0 * F * n * H / L] * (n - 1) + [F * n * H / L])
    return MemberForces(n=n, bar_compression_n=C, horizontal_tension_n=F, vertical_tensions_n=V)


@dataclass(frozen=True)
class MassBreakdown:
    """Members sized to fail simultaneously, and their masses.

    Attributes
    ----------
    n : int
    forces : MemberForces
    bar_length_m : float
    bar_outer_radius_m : float
        ``r`` from Euler buckling (eq. 8) at the compression ``C``.
    bar_mass_kg : float
        Mass of one bar, ``ρ_b π r² (1 − β²) L_b``.
    horizontal_area_m2 : float
        ``F/σ_y`` (eq. 9).
    vertical_areas_m2 : tuple of float
        ``V_j/σ_y``.
    mass_bars_kg, mass_horizontal_kg, mass_vertical_kg : float
    """

    n: int
    forces: MemberForces
    bar_length_m: float
    bar_outer_radius_m: float
    bar_mass_kg: float
    horizontal_area_m2: float
    vertical_areas_m2: tuple[float, ...]
    mass_bars_kg: float
    mass_horizontal_kg: float
    mass_vertical_kg: float

    @property
    def mass_tendons_kg(self) -> float:
        return self.mass_horizontal_kg + self.mass_vertical_kg

    @property
    def mass_total_kg(self) -> float:
        return self.mass_bars_kg + self.mass_tendons_kg

    @property
    def tendon_share(self) -> float:
        """``M_tendons / M_total`` (a fraction, not a percentage)."""
        return self.mass_tendons_kg / self.mass_total_kg


def mass_breakdown(beam: SelfSimilarBeam, n: int) -> MassBreakdown:
    """Size every member of the ``n``-stage beam and add up the masses (eqs. 8–9).

    Independent of the closed form (10): it sums member masses from :func:`member_forces`.
    """
    f = member_forces(beam, n)
    Lb = beam.bar_length_m(n)
    E, rho_b, beta = beam.bar.youngs_modulus_pa, beam.bar.density_kg_per_m3, beam.beta
    # eq. (8): C = π³ E r⁴ (1 − β⁴) / (4 L_b²)
    r = (4.0 * f.bar_compression_n * Lb**2 / (math.pi**3 * E * (1.0 - beta**4))) ** 0.25
    bar_mass = rho_b * math.pi * r**2 * (1.0 - beta**2) * Lb
    sigma_y = beam.tendon_yield_stress_pa
    rho_s = beam.tendon.density_kg_per_m3
    a = beam.length_m / n
    s_h = f.horizontal_tension_n / sigma_y
    s_v = tuple(v / sigma_y for v in f.vertical_tensions_n)
    return MassBreakdown(
        n=n,
        forces=f,
        bar_length_m=Lb,
        bar_outer_radius_m=r,
        bar_mass_kg=bar_mass,
        horizontal_area_m2=s_h,
        vertical_areas_m2=s_v,
        mass_bars_kg=2 * n * bar_mass,
        mass_horizontal_kg=2 * n * rho_s * s_h * a,
        mass_vertical_kg=sum(rho_s * s * beam.height_m for s in s_v),
    )


def eq10_masses(beam: SelfSimilarBeam, n: int) -> tuple[float, float]:
    """The printed closed forms of eq. (10): ``(M_bars, M_tendons)`` in kg."""
    n = _check_stages(n)
    F, L, H, beta = beam.pretension_n, beam.length_m, beam.height_m, beam.beta
    sigma_y = beam.tendon_yield_stress_pa
    rho_b, rho_s, E = beam.bar.density_kg_per_m3, beam.tendon.density_kg_per_m3, beam.bar.youngs_modulus_pa
    m_bars = (4.0 * rho_b / n) * math.sqrt(F * (1 - beta**2) / (math.pi * E * L * (1 + beta**2))) * (
        n**2 * H**2 + L**2
    ) ** 1.25
    m_tendons = 2.0 * rho_s * F * H**2 / (sigma_y * L) * n * (n - 0.5) + 2.0 * rho_s * L * F / sigma_y
    return m_bars, m_tendons


def analytic_optimum(beam: SelfSimilarBeam) -> float:
    """``n* = (L/H)√(2/3)``, the minimizer of ``M_bars(n)`` over real ``n`` (seed §9)."""
    return beam.length_m / beam.height_m * math.sqrt(2.0 / 3.0)


def integer_optimum(beam: SelfSimilarBeam) -> int:
    """The integer number of stages that minimizes ``M_total`` (eqs. 8–10).

    Searches ``1 … ⌈n*⌉``, which contains the minimizer (module docstring).
    """
    n_hi = max(1, math.ceil(analytic_optimum(beam)))
    masses = {n: mass_breakdown(beam, n).mass_total_kg for n in range(1, n_hi + 1)}
    n_best = min(masses, key=masses.__getitem__)
    logger.debug("integer optimum %d of M_total over 1..%d", n_best, n_hi)
    return n_best
