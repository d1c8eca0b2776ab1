"""Minimal control energy of the self-similar beam vs the number of stages (seed §9, Fig. 7b).

Set-up (seed §9, ERRATA §9)
---------------------------
The ``n``-stage beam of :mod:`tens_ocp.design.beam` at its prestressed equilibrium
(horizontal tendons at ``F``), linearized by Hooke's law (seed eq. 7; no damping), with

* actuators: linear-displacement actuators on the ``n`` top horizontal tendons: the input
  ``u`` is the change of their rest lengths (metres);
* actuator noise: white, intensity ``σ_a²`` per actuator (m²), entering where the actuator
  does (the ``B_u`` columns in ``B_w``); the seed gives one level, 2×10⁻⁷ m²; the other two
  are our choice (default 2×10⁻⁸ and 2×10⁻⁶ m²);
* a vertical random force at the tip (the free-end top node), intensity 10 N²;
* sensors: both displacement components of every moving node (``4n`` channels), noise
  intensity 10⁻⁷ m² each;
* the bound: tip vertical standard deviation ≤ 10⁻² m, i.e. ``Ω = 10⁻⁴ m²`` on ``z``, the
  tip vertical displacement.

For each ``n`` the minimal ``E(uᵀu)`` (m²) is computed two ways: by the LQG dual
(:func:`tens_ocp.control.terminal.lqg_design`, exact by strong duality for a scalar ``z``,
cheap for any ``n``) and, for ``n ≤ sdp_max_stages``, by the SDP of seed §7
(:func:`tens_ocp.control.terminal.design`, the separated form by default: the seed's LMI
with ``Y`` at its Kalman supremum). Both controllers are verified by a Lyapunov solve.
The problem is conditioned by scaled modal coordinates
(:func:`~tens_ocp.control.terminal.modal_state_transform`) and, in the SDP, by whitening
with the state covariance of a near-optimal LQG design (``balance="lqg"``).
"""

from __future__ import annotations

import logging
import math
import numbers
import time
from dataclasses import dataclass, field
from typing import Callable, Literal

import numpy as np

from ..control.terminal import (
    ModelPlant,
    TerminalDesign,
    design,
    lqg_design,
    modal_state_transform,
    plant_from_model,
)
from .beam import BeamModel, build_beam
from .mass import SEED_BEAM, SelfSimilarBeam

__all__ = ["EnergyStudy", "EnergyPoint", "EnergySweep", "beam_plant", "minimal_energy", "sweep"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class EnergyStudy:
    """Parameters of the Fig. 7b study (module docstring).

    Attributes
    ----------
    beam : SelfSimilarBeam
    stages : tuple of int
        Numbers of stages to compute.
    actuator_noise_m2 : tuple of float
        Actuator noise intensities, m² (one curve each).
    sensor_noise_m2 : float
    tip_force_intensity_n2 : float
    tip_std_bound_m : float
        ``Ω = tip_std_bound_m²``.
    sdp_max_stages : int
        Solve the SDP too for ``n ≤ sdp_max_stages`` (0: never; default 20, every n of the
        default range). The separated SDP took about 1 s at n = 5, 5 s at n = 9, 33 s at
        n = 14 and 160 s at n = 20 on 2 cores (about half an hour for the whole default
        study); the LQG dual gives the same curve in seconds, so ``sdp_max_stages=10``
        makes a one-minute version.
    sdp_method : {"separated", "lmi"}
        Form of the SDP (see :func:`~tens_ocp.control.terminal.design`).
    """

    beam: SelfSimilarBeam = field(default=SEED_BEAM)
    stages: tuple[int, ...] = tuple(range(1, 21))
    actuator_noise_m2: tuple[float, ...] = (2e-8, 2e-7, 2e-6)
    sensor_noise_m2: float = 1e-7
    tip_force_intensity_n2: float = 10.0
    tip_std_bound_m: float = 1e-2
    sdp_max_stages: int = 20
    sdp_method: Literal["separated", "lmi"] = "separated"

    def __post_init__(self) -> None:
        if not self.stages or any(isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1 for n in self.stages):
            raise ValueError(f"EnergyStudy.stages must be integers >= 1, got {self.stages!r}")
        if not self.actuator_noise_m2 or any(not (math.isfinite(v) and v > 0) for v in self.actuator_noise_m2):
            raise ValueError(f"EnergyStudy.actuator_noise_m2 must be > 0 m², got {self.actuator_noise_m2!r}")
        for name in ("sensor_noise_m2", "tip_force_intensity_n2", "tip_std_bound_m"):
            v = getattr(self, name)
            if not (isinstance(v, numbers.Real) and math.isfinite(v) and v > 0):
                raise ValueError(f"EnergyStudy.{name} must be > 0, got {v!r}")
        if not (isinstance(self.sdp_max_stages, numbers.Integral) and self.sdp_max_stages >= 0):
            raise ValueError(f"EnergyStudy.sdp_max_stages must be an integer >= 0, got {self.sdp_max_stages!r}")
        if self.sdp_method not in ("separated", "lmi"):
            raise ValueError(f"EnergyStudy.sdp_method must be 'separated' or 'lmi', got {self.sdp_method!r}")

    @property
    def omega_m2(self) -> float:
        """``Ω`` on the tip vertical displacement."""
        return self.tip_std_bound_m**2


def beam_plant(
    n: int, actuator_noise_m2: float, study: EnergyStudy = EnergyStudy()
) -> tuple[BeamModel, ModelPlant, np.ndarray, np.ndarray]:
    """The plant of the study for ``n`` stages.

    Returns
    -------
    beam : BeamModel
    plant : ModelPlant
    T : ndarray, shape (4n, 4n)
        Scaled modal state transformation (conditioning of the SDP).
    omega : ndarray, shape (2n,)
        Natural frequencies of the prestressed beam, rad/s.
    """
    bm = build_beam(n, study.beam)
    mp = plant_from_model(
        bm.model,
        bm.q_bar,
        bm.tensions_n,
        actuators=bm.top_tendons,
        sensors=bm.free_nodes,
        outputs=[(bm.tip_node, 1)],
        sensor_noise_m2=study.sensor_noise_m2,
        actuator_noise_m2=actuator_noise_m2,
        forces=[(bm.tip_node, 1)],
        force_intensity_n2=study.tip_force_intensity_n2,
    )
    T, omega = modal_state_transform(mp.linear.M, mp.linear.K)
    return bm, mp, T, omega


@dataclass(frozen=True)
class EnergyPoint:
    """One ``(n, σ_a²)`` point of the sweep.

    Attributes
    ----------
    n : int
    actuator_noise_m2 : float
    state_dimension : int
    frequency_range_rad_s : tuple of float
        Lowest and highest natural frequency (a measure of the conditioning).
    energy_m2 : float
        Minimal ``E(uᵀu)`` from the LQG dual (verified primal value; ``inf`` if infeasible).
    energy_lower_bound_m2 : float or None
        Dual lower bound (the gap certifies the optimum).
    lqg_status : str
    lqg_time_s : float
    tip_std_m : float
        Verified tip standard deviation of the optimal loop.
    sdp_energy_m2 : float or None
        ``tr U`` of the SDP, when solved.
    sdp_energy_verified_m2 : float or None
    sdp_status : str or None
    sdp_time_s : float or None
    sdp_iterations : int or None
    sdp_message : str or None
    """

    n: int
    actuator_noise_m2: float
    state_dimension: int
    frequency_range_rad_s: tuple[float, float]
    energy_m2: float
    energy_lower_bound_m2: float | None
    lqg_status: str
    lqg_time_s: float
    tip_std_m: float
    sdp_energy_m2: float | None = None
    sdp_energy_verified_m2: float | None = None
    sdp_status: str | None = None
    sdp_time_s: float | None = None
    sdp_iterations: int | None = None
    sdp_message: str | None = None

    @property
    def sdp_relative_difference(self) -> float | None:
        """``(tr U_SDP − E_LQG) / E_LQG``, when both exist."""
        if self.sdp_energy_m2 is None or not math.isfinite(self.energy_m2) or self.energy_m2 == 0:
            return None
        return (self.sdp_energy_m2 - self.energy_m2) / self.energy_m2

    def as_dict(self) -> dict[str, object]:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["frequency_range_rad_s"] = list(self.frequency_range_rad_s)
        d["sdp_relative_difference"] = self.sdp_relative_difference
        return d


def minimal_energy(
    n: int,
    actuator_noise_m2: float,
    study: EnergyStudy = EnergyStudy(),
    *,
    sdp: bool | None = None,
) -> tuple[EnergyPoint, TerminalDesign, TerminalDesign | None]:
    """Minimal control energy of the ``n``-stage beam at one actuator-noise level.

    Parameters
    ----------
    n : int
    actuator_noise_m2 : float
    study : EnergyStudy
    sdp : bool, optional
        Solve the SDP too; default ``n ≤ study.sdp_max_stages``.

    Returns
    -------
    point : EnergyPoint
    lqg : TerminalDesign
        The LQG-dual design.
    sdp : TerminalDesign or None
        The SDP design, when solved.
    """
    _, mp, T, omega = beam_plant(n, actuator_noise_m2, study)
    Om = study.omega_m2
    t0 = time.perf_counter()
    lq = lqg_design(mp.plant, Om, state_transform=T)
    t_lqg = time.perf_counter() - t0
    tip_std = math.sqrt(float(lq.output_covariance[0, 0])) if lq.output_covariance is not None else math.nan
    if sdp is None:
        sdp = n <= study.sdp_max_stages
    sd = None
    extra: dict[str, object] = {}
    if sdp:
        scale = lq.energy if lq.ok and lq.energy > 0 else None
        sd = design(mp.plant, Om, method=study.sdp_method, state_transform=T, energy_scale=scale)
        extra = dict(
            sdp_energy_m2=sd.energy if math.isfinite(sd.energy) else None,
            sdp_energy_verified_m2=sd.energy_verified if math.isfinite(sd.energy_verified) else None,
            sdp_status=str(sd.status),
            sdp_time_s=sd.solver.solve_time_s,
            sdp_iterations=sd.solver.iterations,
            sdp_message=sd.message,
        )
    point = EnergyPoint(
        n=n,
        actuator_noise_m2=actuator_noise_m2,
        state_dimension=mp.plant.nx,
        frequency_range_rad_s=(float(omega[0]), float(omega[-1])),
        energy_m2=lq.energy,
        energy_lower_bound_m2=lq.energy_lower_bound,
        lqg_status=str(lq.status),
        lqg_time_s=t_lqg,
        tip_std_m=tip_std,
        **extra,  # type: ignore[arg-type]
    )
    logger.info("fig7b n=%d σa²=%.1e: E=%.6g m² (%s), SDP %s", n, actuator_noise_m2, lq.energy, lq.status,
                extra.get("sdp_status", "-"))
    return point, lq, sd


@dataclass(frozen=True)
class EnergySweep:
    """All points of the study.

    Attributes
    ----------
    study : EnergyStudy
    points : tuple of EnergyPoint
        In the order ``noise level``-major, ``n``-minor.
    """

    study: EnergyStudy
    points: tuple[EnergyPoint, ...]

    def curve(self, actuator_noise_m2: float) -> list[EnergyPoint]:
        """Points of one noise level, ordered by ``n``."""
        return sorted((p for p in self.points if p.actuator_noise_m2 == actuator_noise_m2), key=lambda p: p.n)

    def optimal_stages(self, actuator_noise_m2: float) -> int | None:
        """The ``n`` of minimal energy for one noise level (``None`` if all infeasible)."""
        pts = [p for p in self.curve(actuator_noise_m2) if math.isfinite(p.energy_m2)]
        return min(pts, key=lambda p: p.energy_m2).n if pts else None


def sweep(
    study: EnergyStudy = EnergyStudy(),
    *,
    progress: Callable[[int, float, EnergyPoint], None] | None = None,
) -> EnergySweep:
    """Run the study: every ``n`` in ``study.stages`` for every noise level.

    ``progress(n, noise, point)`` is called after each point.
    """
    points = []
    for noise in study.actuator_noise_m2:
        for n in study.stages:
            point, _, _ = minimal_energy(n, noise, study)
            points.append(point)
            if progress is not None:
                progress(n, noise, point)
    return EnergySweep(study=study, points=tuple(points))
