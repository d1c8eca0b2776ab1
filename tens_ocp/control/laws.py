"""Tracking control laws: computed torque with integral action (seed §3) and the robust
Lyapunov design (seed §6).

Both laws produce a generalized force ``τ`` from the state ``(q, q̇)``, the integral of
the error ``ν`` and the reference ``(q_d, q̇_d, q̈_d)``, computed with the controller's
(estimated) model ``M̂, V̂, ĝ``; the tracking loop then allocates ``τ`` to tendon tensions
with ``Ĝ``. Notation: ``z = q − q_d = ν̇`` (ERRATA §2–4).

Computed torque (seed eq. 1)
    ``τ = M̂ (q̈_d − K_v ż − K_p z − K_i ν) + V̂ q̇ + ĝ``; with the exact model and no
    saturation the error obeys ``z̈ + K_v ż + K_p z + K_i ν = 0``. Gains by pole placement:
    the triple pole ``−ω`` gives ``K_v = 3ω``, ``K_p = 3ω²``, ``K_i = ω³``.
Robust Lyapunov design (seed §6)
    ``r = Λz + ż``, ``q̇_r = q̇_d − Λz``, ``q̈_r = q̈_d − Λż``; nominal input in its
    computed-torque form ``τ̂ = M̂ q̈_r + V̂ q̇_r + ĝ − K_r r`` with ``K_r = κ M̂(q)``
    (positive definite), i.e. ``−Yφ̂ − K_r r`` of the seed written with the regressor
    product evaluated; robust input ``k_d sgn(r)`` (``k_d < 0``) or its boundary-layer
    version ``k_d sat(r/φ)``, added to ``τ̂`` before the allocation so that its range part
    is exactly ``u_r = k_d Ĝ⁺ sgn(r)`` and η is optimized for the total. With
    ``V₁ = ½ rᵀ M r``: ``V̇₁ ≤ −rᵀ K_r r`` when ``|k_d|`` satisfies the gain condition (5)
    (see :mod:`tens_ocp.control.gain`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

__all__ = ["ComputedTorque", "RobustLyapunov", "LawOutput", "CONTROLLERS"]

#: Controller names accepted by :func:`tens_ocp.track` and ``tens-ocp track``.
CONTROLLERS = ("computed-torque", "robust")


def _bandwidth(value: float | None, T: float) -> float:
    """The laws' bandwidth, rad/s: the given one, or 20/T (errors settle within the maneuver)."""
    return value if value is not None else 20.0 / T


@dataclass(frozen=True)
class LawOutput:
    """One evaluation of a control law.

    Attributes
    ----------
    tau : ndarray, shape (n,)
        Total commanded generalized force (to be allocated with ``Ĝ``).
    tau_robust : ndarray, shape (n,)
        The robust part ``k_d sgn(r)`` (zeros for computed torque).
    r : ndarray or None
        The filtered error ``r = Λz + ż`` (robust law only).
    """

    tau: np.ndarray
    tau_robust: np.ndarray
    r: np.ndarray | None


def _check_positive(name: str, value: float | None) -> None:
    if value is not None and not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be a positive number, got {value}")


@dataclass(frozen=True)
class ComputedTorque:
    """Computed torque with integral action (seed §3, eq. 1).

    Attributes
    ----------
    bandwidth_rad_s : float or None
        ``ω`` of the triple closed-loop pole; ``None`` means ``20 / T`` (errors settle in
        about a quarter of the maneuver).
    kp, kv, ki : float or None
        Explicit scalar gains (``K = k I``; 1/s², 1/s, 1/s³), overriding the pole placement.
    anti_windup : bool
        Freeze the error integral ν while a commanded tension is clipped (conditional
        integration). Off by default: the seed's law integrates always, and a saturated
        loop then winds up.
    """

    bandwidth_rad_s: float | None = None
    kp: float | None = None
    kv: float | None = None
    ki: float | None = None
    anti_windup: bool = False
    name: str = "computed-torque"

    def __post_init__(self) -> None:
        _check_positive("bandwidth_rad_s", self.bandwidth_rad_s)
        for key in ("kp", "kv"):
            _check_positive(key, getattr(self, key))
        if self.ki is not None and not (math.isfinite(self.ki) and self.ki >= 0.0):
            raise ValueError(f"ki must be >= 0, got {self.ki}")

    def gains(self, T: float) -> tuple[float, float, float]:
        """``(k_p, k_v, k_i)`` for a maneuver of duration ``T``."""
        w = _bandwidth(self.bandwidth_rad_s, T)
        kp = 3.0 * w * w if self.kp is None else self.kp
        kv = 3.0 * w if self.kv is None else self.kv
        ki = w**3 if self.ki is None else self.ki
        return kp, kv, ki

    def bind(self, T: float) -> "_BoundComputedTorque":
        return _BoundComputedTorque(*self.gains(T), anti_windup=self.anti_windup)


@dataclass(frozen=True)
class _BoundComputedTorque:
    kp: float
    kv: float
    ki: float
    anti_windup: bool = False

    def magnitudes(self) -> dict[str, float]:
        """The gains the law multiplies errors by (see :meth:`_BoundRobust.magnitudes`)."""
        return {"kp": self.kp, "kv": self.kv, "ki": self.ki}

    def __call__(self, z, zd, nu, q_ref, v_ref, a_ref, v, M, V, g) -> LawOutput:
        a_cmd = a_ref - self.kv * zd - self.kp * z - self.ki * nu
        tau = M @ a_cmd + V @ v + g
        return LawOutput(tau, np.zeros_like(tau), None)


@dataclass(frozen=True)
class RobustLyapunov:
    """Robust Lyapunov tracking law (seed §6).

    Attributes
    ----------
    bandwidth_rad_s : float or None
        Default for ``lambda_rad_s`` and ``kappa_per_s``; ``None`` means ``20 / T``.
    lambda_rad_s : float or None
        ``Λ = λ I`` in ``r = Λz + ż``.
    kappa_per_s : float or None
        ``K_r = κ M̂(q)``.
    robust_input : {"saturation", "sign"}
        ``k_d sat(r/φ)`` (finite bandwidth, the default) or ``k_d sgn(r)`` (needs a
        sampled loop: the sign law is discontinuous).
    boundary_layer : float or None
        ``φ`` (coordinate units per second); ``None`` means ``1e-2 × max |q̇_d|`` (a thinner
        layer tracks closer but makes the continuous loop stiff: ``|k_d|/φ`` is its gain).
    gain : float or None
        ``k_d`` (< 0, generalized-force units). ``None``: designed from the gain condition
        (5) along the reference, times ``gain_margin``.
    gain_margin : float
        Safety factor (≥ 1) on the designed ``|k_d|``.
    """

    bandwidth_rad_s: float | None = None
    lambda_rad_s: float | None = None
    kappa_per_s: float | None = None
    robust_input: Literal["saturation", "sign"] = "saturation"
    boundary_layer: float | None = None
    gain: float | None = None
    gain_margin: float = 1.5
    name: str = "robust"

    def __post_init__(self) -> None:
        for key in ("bandwidth_rad_s", "lambda_rad_s", "kappa_per_s", "boundary_layer"):
            _check_positive(key, getattr(self, key))
        if self.robust_input not in ("saturation", "sign"):
            raise ValueError(f"robust_input must be 'saturation' or 'sign', got {self.robust_input!r}")
        if self.gain is not None and not (math.isfinite(self.gain) and self.gain <= 0.0):
            raise ValueError(f"gain k_d must be <= 0 (seed §6: k_d < 0), got {self.gain}")
        if not (math.isfinite(self.gain_margin) and self.gain_margin >= 1.0):
            raise ValueError(f"gain_margin must be >= 1, got {self.gain_margin}")

    def bind(self, T: float, k_d: float, peak_speed: float) -> "_BoundRobust":
        w = _bandwidth(self.bandwidth_rad_s, T)
        lam = self.lambda_rad_s if self.lambda_rad_s is not None else w
        kap = self.kappa_per_s if self.kappa_per_s is not None else w
        phi = self.boundary_layer if self.boundary_layer is not None else max(1e-2 * peak_speed, 1e-12)
        return _BoundRobust(lam, kap, float(k_d), self.robust_input == "sign", phi)


@dataclass(frozen=True)
class _BoundRobust:
    lam: float
    kappa: float
    k_d: float
    sign: bool
    phi: float

    def magnitudes(self) -> dict[str, float]:
        """The factors the law multiplies errors by: ``λ``, ``κ``, their product (``κ r``
        holds ``κλz``), ``|k_d|`` and, for the boundary-layer law, its gain ``|k_d|/φ``."""
        gains = {"lambda_rad_s": self.lam, "kappa_per_s": self.kappa,
                 "lambda_rad_s * kappa_per_s": self.lam * self.kappa, "|k_d|": abs(self.k_d)}
        if not self.sign:  # the sign law has no layer
            gains["|k_d| / boundary_layer"] = abs(self.k_d) / self.phi
        return gains

    def switching(self, r: np.ndarray) -> np.ndarray:
        return np.sign(r) if self.sign else np.clip(r / self.phi, -1.0, 1.0)

    def filtered(self, z, zd, v_ref, a_ref) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``r = Λz + ż``, ``q̇_r = q̇_d − Λz`` and ``q̈_r = q̈_d − Λż``."""
        return zd + self.lam * z, v_ref - self.lam * z, a_ref - self.lam * zd

    def __call__(self, z, zd, nu, q_ref, v_ref, a_ref, v, M, V, g) -> LawOutput:
        r, v_r, a_r = self.filtered(z, zd, v_ref, a_ref)
        tau_nom = M @ (a_r - self.kappa * r) + V @ v_r + g
        tau_rob = self.k_d * self.switching(r)
        return LawOutput(tau_nom + tau_rob, tau_rob, r)

    def ideal(self, z, zd, nu, v_ref, a_ref, v, M_true, V_true, g_true, M_est) -> np.ndarray:
        """The nominal law with the true ``M, V, g`` and the same gain matrix ``K_r = κ M̂``."""
        r, v_r, a_r = self.filtered(z, zd, v_ref, a_ref)
        return M_true @ a_r + V_true @ v_r + g_true - self.kappa * (M_est @ r)
