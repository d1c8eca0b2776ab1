"""Model uncertainty and external disturbances for tracking studies (seed §6).

The plant is the true model; the controller computes with an *estimated* model whose
bar masses, bar lengths (and pulley radii) and anchor positions are off by given
fractions. Length and anchor errors move the tendon attachment geometry, so the
estimated coupling ``Ĝ(q)`` and with it ``Ĝ⁺`` and ``Ĝ⊥`` differ from the plant's
(the pseudoinverse and null-space errors ``G̃⁺``, ``G̃⊥`` of seed §6).

The external disturbance ``d_w(t)`` enters the plant as
``M q̈ + V q̇ + g + d_w = G t`` (seed §6), in generalized-force units (N·m for angle
coordinates, N for positions).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..model.spec import Anchor, ModelSpec

__all__ = ["Uncertainty", "Disturbance", "DisturbanceSignal"]


@dataclass(frozen=True)
class Uncertainty:
    """Relative errors of the controller's model.

    Attributes
    ----------
    mass : float
        Every bar's estimated mass is ``(1 + mass)`` times the true mass (``mass = 0.1``:
        the controller overestimates all masses by 10 %). Must be > −1.
    length : float
        Every bar length and pulley radius is estimated as ``(1 + length)`` times the
        true one. Must be > −1.
    anchor : float
        Every anchor is displaced by ``anchor × L`` in a random direction, with ``L`` the
        longest bar (m); the directions come from ``seed``.
    seed : int
        Seed of the anchor directions (reproducible runs).
    """

    mass: float = 0.0
    length: float = 0.0
    anchor: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for key in ("mass", "length", "anchor"):
            v = getattr(self, key)
            if not math.isfinite(v):
                raise ValueError(f"uncertainty {key!r} must be finite, got {v}")
        for key in ("mass", "length"):
            if getattr(self, key) <= -1.0:
                raise ValueError(f"uncertainty {key!r} must be > -1 (a fraction of the true value), "
                                 f"got {getattr(self, key)}")
        if self.anchor < 0.0:
            raise ValueError(f"uncertainty 'anchor' must be >= 0 (a fraction of the longest bar), got {self.anchor}")

    @classmethod
    def coerce(cls, value: "Uncertainty | float | None") -> "Uncertainty":
        """An :class:`Uncertainty` as given, or a relative mass error (a number or None)."""
        return value if isinstance(value, cls) else cls(mass=float(value or 0.0))

    @property
    def exact(self) -> bool:
        """True when the estimated model equals the true one."""
        return self.mass == 0.0 and self.length == 0.0 and self.anchor == 0.0

    def apply(self, spec: ModelSpec) -> ModelSpec:
        """The estimated model: ``spec`` with the errors applied."""
        if self.exact:
            return spec
        k_m, k_l = 1.0 + self.mass, 1.0 + self.length
        bars = tuple(replace(b, mass_kg=b.mass_kg * k_m, length_m=b.length_m * k_l) for b in spec.bars)
        tendons = tuple(
            replace(t, radius_m=t.radius_m * k_l) if t.kind == "joint" else t for t in spec.tendons
        )
        anchors: tuple[Anchor, ...] = spec.anchors
        if self.anchor > 0.0 and spec.anchors:
            rng = np.random.default_rng(self.seed)
            L = max(b.length_m for b in spec.bars)
            moved = []
            for a in spec.anchors:
                d = rng.standard_normal(spec.dimension)
                d /= np.linalg.norm(d)
                moved.append(replace(a, position_m=tuple(np.asarray(a.position_m) + self.anchor * L * d)))
            anchors = tuple(moved)
        return replace(spec, anchors=anchors, bars=bars, tendons=tendons)  # any other field kept

    def describe(self) -> str:
        """One line for reports."""
        if self.exact:
            return "exact model"
        parts = []
        if self.mass:
            parts.append(f"mass {self.mass:+.3g}")
        if self.length:
            parts.append(f"length {self.length:+.3g}")
        if self.anchor:
            parts.append(f"anchors moved {self.anchor:.3g} x longest bar (seed {self.seed})")
        return "estimated model: " + ", ".join(parts)


@dataclass(frozen=True)
class Disturbance:
    """External generalized force ``d_w(t)`` (seed §6), described relative to the maneuver.

    ``d_w,i(t) = a_i sin(2π f t + 2π i / n)`` for ``f > 0``, and ``d_w,i = a_i`` (a
    constant bias) for ``f = 0``. The amplitudes are ``a_i = fraction × max_t |τ_d,i(t)|``
    with ``τ_d`` the generalized force of the reference, unless ``amplitude`` gives them
    directly.

    Attributes
    ----------
    fraction : float
        Amplitude relative to the peak reference generalized force per coordinate.
    frequency_hz : float or None
        Frequency ``f``; ``None`` means ``4 / T`` (four periods per maneuver).
    amplitude : tuple of float or None
        Absolute amplitudes ``a_i`` (N·m for angles, N for positions), overriding
        ``fraction``.
    """

    fraction: float = 0.0
    frequency_hz: float | None = None
    amplitude: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.fraction) and self.fraction >= 0.0):
            raise ValueError(f"disturbance fraction must be >= 0, got {self.fraction}")
        if self.frequency_hz is not None and not (math.isfinite(self.frequency_hz) and self.frequency_hz >= 0.0):
            raise ValueError(f"disturbance frequency must be >= 0 Hz, got {self.frequency_hz}")
        if self.amplitude is not None:
            _check_amplitude(self.amplitude)

    @classmethod
    def coerce(cls, value: "Disturbance | float | None") -> "Disturbance":
        """A :class:`Disturbance` as given, or a relative amplitude (a number or None)."""
        return value if isinstance(value, cls) else cls(fraction=float(value or 0.0))

    def resolve(self, tau_peak: np.ndarray, T: float) -> "DisturbanceSignal":
        """The concrete signal for a maneuver of duration ``T`` with peak forces ``tau_peak``."""
        n = tau_peak.size
        if self.amplitude is not None:
            amp = np.asarray(self.amplitude, float)
            if amp.shape != (n,):
                raise ValueError(f"disturbance amplitude must have {n} entries (one per coordinate), got {amp.size}")
        else:
            amp = self.fraction * np.abs(tau_peak)
        f = 4.0 / T if self.frequency_hz is None else float(self.frequency_hz)
        return DisturbanceSignal(amp, f, 2.0 * np.pi * np.arange(n) / n)


def _check_amplitude(amplitude: object) -> None:
    """``Disturbance.amplitude``: a sequence of finite numbers (one per coordinate).

    Raises
    ------
    ValueError
        Naming the amplitude and what it got.
    """
    try:
        amp = np.asarray(amplitude, dtype=float)
    except (TypeError, ValueError):
        amp = None
    if amp is None or amp.ndim != 1 or amp.size == 0 or not np.all(np.isfinite(amp)):
        raise ValueError("disturbance amplitude must be a sequence of finite numbers, one per coordinate "
                         f"(N·m for angles, N for positions), got {amplitude!r}")


@dataclass(frozen=True)
class DisturbanceSignal:
    """``d_w(t)`` with fixed amplitudes (see :class:`Disturbance`)."""

    amplitude: np.ndarray
    frequency_hz: float
    phase_rad: np.ndarray

    def __call__(self, t: float) -> np.ndarray:
        if self.frequency_hz == 0.0:
            return self.amplitude.copy()
        return self.amplitude * np.sin(2.0 * np.pi * self.frequency_hz * t + self.phase_rad)

    @property
    def bound(self) -> float:
        """``max_t ‖d_w(t)‖∞``, the bound used in the gain condition (5)."""
        return float(np.max(np.abs(self.amplitude), initial=0.0))

    @property
    def zero(self) -> bool:
        return not np.any(self.amplitude)
