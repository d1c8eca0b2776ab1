"""Closed-loop tracking of a min-time trajectory with tendons as the only actuators.

The plant is the true model ``M q̈ + V q̇ + g + d_w = G t`` with the applied tensions
physically limited to ``[0, f_y]`` (a tendon cannot push, nor carry more than its yield
force): a commanded allocation outside that box is clipped and the time it happens is
counted as saturated. The controller (:mod:`tens_ocp.control.laws`) computes with the
estimated model (:class:`~tens_ocp.control.uncertainty.Uncertainty`) and allocates its
generalized force ``τ`` to tensions with ``Ĝ(q)`` at every control step (real-time
allocation, seed §3–4: η∞* by default).

Two loop types:

``rate_hz=None`` — continuous-time feedback
    The law runs inside the right-hand side of an adaptive integrator (scipy DOP853):
    the ideal limit of a fast digital loop, in which the exact-model computed-torque loop
    reproduces the linear error dynamics to integrator tolerance.
``rate_hz=f`` — digital feedback
    The law runs every ``1/f`` seconds and its tensions are held (zero-order hold); the
    plant is integrated between samples by ``substeps`` classical Runge–Kutta steps with
    the held tensions, and ν by the controller's own rectangle rule. The sign law needs
    this mode.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp, trapezoid

from ..allocation import RealTimeAllocator, allocate_batch, batch_range_and_null_space
from ..gridmap import map_eval, point_eval
from ..errors import OptionError, TensOcpError
from ..linalg import pseudo_inverse
from ..model import TendonModel
from ..problem import REPRESENTABLE, Problem, load_problem
from ..progress import progress as show_progress
from ..solution import Solution
from .gain import GainCheck, gain_requirement
from .laws import CONTROLLERS, ComputedTorque, RobustLyapunov, _BoundRobust, _bandwidth
from .reference import Reference, joint_rates, reference_from_solution
from .uncertainty import Disturbance, DisturbanceSignal, Uncertainty

__all__ = ["TrackingMetrics", "TrackingResult", "track"]

logger = logging.getLogger(__name__)


# --------------------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TrackingMetrics:
    """Scalar measures of one closed-loop run (coordinate units: rad for angles, m for
    positions; tensions in N).

    The tension measures count the commands the plant received: a digital run's final
    sample has a command computed at that state that no period follows, and it is left
    out (it stays in :attr:`TrackingResult.tensions_cmd`).

    Attributes
    ----------
    rms_error : float
        Root mean square of ``z = q − q_d`` over the recorded samples (uniform in time)
        and the coordinates.
    max_error : float
        ``max_t max_i |z_i(t)|``.
    worst_coordinate : str
        Name of the coordinate where ``max_error`` occurs.
    final_error : float
        ``max_i |z_i|`` at the end of the run.
    saturated_s : float
        Time with some commanded tension outside ``[0, f_y]`` by more than
        :data:`SATURATION_RTOL` of max f_y (clipped), seconds, measured on the recorded
        samples.
    saturated_fraction : float
        ``saturated_s`` over the run's duration.
    max_clipped_n : float
        Largest amount by which a commanded tension was clipped, N: tells a saturation
        that matters from a plan at δ = 1 grazing its limits by the interpolation of its
        profile.
    max_tension_n, min_tension_n : float
        Extremes of the commanded tensions (before clipping).
    effort_n2_s : float
        Control effort ``∫ ‖t_applied‖₂² dt`` (digital runs: each applied vector held over
        its period).
    chattering_n_per_s : float
        Total variation of the commanded tensions per second, ``Σ_k ‖t_{k+1} − t_k‖₁ / T``:
        small for smooth laws, large when the sign law chatters.
    sign_switches_per_s : float
        Sign changes of the components of ``r`` per second (robust law; 0 otherwise).
    """

    rms_error: float
    max_error: float
    worst_coordinate: str
    final_error: float
    saturated_s: float
    saturated_fraction: float
    max_clipped_n: float
    max_tension_n: float
    min_tension_n: float
    effort_n2_s: float
    chattering_n_per_s: float
    sign_switches_per_s: float

    def summary(self) -> dict[str, float | str]:
        return dict(self.__dict__)


@dataclass
class TrackingResult:
    """A closed-loop tracking run.

    Attributes
    ----------
    problem, controller : str
    allocation : str
        The real-time allocation method of the controller.
    delta : float
        The tension-limit fraction the reference was planned with.
    T_reference_s : float
        Duration of the reference maneuver (its minimum time).
    status : str
        ``"ok"`` (the run reached its end and followed the plan) or ``"failed"``
        (integration failure or a non-finite state, or a final error beyond
        :data:`FOLLOW_RTOL` of the reference's whole motion; ``message`` says which).
    message : str
    mode : str
        ``"continuous"`` or ``"digital F Hz"``.
    t : ndarray, shape (K,)
        Recorded times, seconds.
    q, qd : ndarray, shape (K, n)
        Measured configuration and velocity ``q̇`` (not the reference).
    q_ref, error : ndarray, shape (K, n)
        Reference ``q_d`` and error ``z = q − q_d``.
    tensions_cmd, tensions_applied : ndarray, shape (K, m)
        Commanded allocation and the clipped tensions the plant received, N.
    yield_forces : ndarray, shape (m,)
    filtered_error : ndarray, shape (K, n)
        ``r = Λz + ż`` (robust law; empty otherwise).
    lyapunov : ndarray, shape (K,)
        ``V₁ = ½ rᵀ M r`` with the true M (robust law; empty otherwise).
    required_gain : ndarray, shape (K,)
        ``‖d_t‖∞ / (1 − ḡ)`` along the run (robust law; empty otherwise), with the clipping
        of the tensions counted in ``d_t`` where it exceeds the saturation tolerance
        (:data:`SATURATION_RTOL` of the largest f_y, as in the saturation metrics: below
        it a plan that uses its whole range grazes its limits between samples).
    gain_holds : ndarray of bool, shape (K,)
        Where ``|k_d|`` met ``required_gain`` (to round-off; robust law; empty otherwise).
    metrics : TrackingMetrics
    gain : GainCheck or None
        The gain condition (5) (robust law).
    uncertainty : Uncertainty
    disturbance_bound : float
        ``max ‖d_w‖∞`` (generalized-force units).
    stats : dict
        ``wall_s``; ``control_steps`` (law evaluations, including the re-evaluation at the
        recorded samples); ``control_wall_s`` (time in the law: reference, model,
        allocation) and ``allocation_wall_s`` (time in the real-time allocator);
        ``allocation_routes`` (how the allocator solved its steps).
    coordinate_names, tendon_names : tuple of str
    warnings : tuple of str
        Why a completed run may not be a good one: tendons saturated for more than
        ``SATURATED_WARN`` of the run (with the remedy when the plan has no tension
        reserve), or a largest error beyond the whole motion of the reference.
    plan_allocation : str
        The allocation the reference was planned with (``"inf"`` or ``"2"``, its
        Solution's).
    """

    problem: str
    controller: str
    allocation: str
    delta: float
    T_reference_s: float
    status: str
    message: str
    mode: str
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_ref: np.ndarray
    error: np.ndarray
    tensions_cmd: np.ndarray
    tensions_applied: np.ndarray
    yield_forces: np.ndarray
    filtered_error: np.ndarray
    lyapunov: np.ndarray
    required_gain: np.ndarray
    gain_holds: np.ndarray
    metrics: TrackingMetrics | None
    gain: GainCheck | None
    uncertainty: Uncertainty
    disturbance_bound: float
    stats: dict[str, Any] = field(default_factory=dict)
    coordinate_names: tuple[str, ...] = ()
    tendon_names: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    plan_allocation: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def summary(self) -> dict[str, Any]:
        """The fields ``tens-ocp track --json`` prints."""
        return {
            "problem": self.problem,
            "controller": self.controller,
            "allocation": self.allocation,
            "plan_allocation": self.plan_allocation,
            "delta": self.delta,
            "T_reference_s": self.T_reference_s,
            "duration_s": float(self.t[-1]) if self.t.size else 0.0,
            "mode": self.mode,
            "status": self.status,
            "message": self.message,
            "uncertainty": self.uncertainty.describe(),
            "disturbance_bound": self.disturbance_bound,
            "metrics": self.metrics.summary() if self.metrics else None,
            "gain_condition": self.gain.summary() if self.gain else None,
            "stats": {k: v for k, v in self.stats.items() if isinstance(v, (int, float, str, bool))},
            "warnings": list(self.warnings),
        }


# --------------------------------------------------------------------------------------
# the loop
# --------------------------------------------------------------------------------------
class _Allocator:
    """Real-time allocation with the controller's Ĝ (state kept along the run), timed."""

    def __init__(self, fy: np.ndarray, method: str, min_tension: float | None,
                 box: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """``box``: the plan's tension limits ``(lo, hi)`` for ``"inf"`` and ``"2"``, whose
        objective is then centred on the box centre as the plan's (``allocate_profile``):
        ``τ − G lo`` allocated on ``[0, hi − lo]``, ``lo`` added back. Without it the
        objective is centred on ``f_y/2`` (the same η where the box is centred there), and
        ``lo`` is zero."""
        self.method, self.min_tension = method, min_tension
        fy = np.asarray(fy, float)
        self.lo = np.zeros_like(fy) if box is None else np.asarray(box[0], float)
        self.width = fy if box is None else np.asarray(box[1], float) - self.lo
        self.shifted = box is not None  # without a box the shift is skipped (2.1 µs of a 67.6 µs step)
        self.rt = RealTimeAllocator(self.width, method, min_tension)
        self.wall = 0.0

    def __call__(self, G: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """The commanded tensions for ``τ``."""
        c0 = time.perf_counter()
        t = self.rt.step(G, tau - G @ self.lo if self.shifted else tau).tensions + self.lo
        self.wall += time.perf_counter() - c0
        return t

    def batch(self, G: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Tensions for a stack of ``(G, τ)`` by the same rule (no state kept)."""
        shifted = tau - np.einsum("knm,m->kn", G, self.lo) if self.shifted else tau
        return allocate_batch(G, shifted, self.width, self.method, self.min_tension).tensions + self.lo


def _parts_on(model: TendonModel, q: np.ndarray, v: np.ndarray) -> list[np.ndarray]:
    """``M, V, g, G`` at K states in one mapped call: (K, n, n), (K, n, n), (K, n), (K, n, m)."""
    M, V, g, G = map_eval(model.control_parts, q, v)
    return [M, V, g[:, :, 0], G]


class _Fused:
    """One CasADi call per control step: the controller's model parts at (q, q̇) and the
    path at s, stacked in one column (a single conversion to numpy)."""

    def __init__(self, model: TendonModel, path) -> None:
        n, m = model.n, model.m
        q, v, s = ca.MX.sym("q", n), ca.MX.sym("v", n), ca.MX.sym("s")
        M, V, g, G = model.control_parts(q, v)
        pq, pdq, pddq = path.function(s)
        self.fn = point_eval(ca.Function("tracking_step", [q, v, s],
                                         [ca.vertcat(ca.vec(M), ca.vec(V), g, ca.vec(G), pq, pdq, pddq)]).expand())
        self.n, self.m = n, m
        cuts = np.cumsum([n * n, n * n, n, n * m, n, n, n])
        self.cuts = [0, *cuts.tolist()]

    def __call__(self, q: np.ndarray, v: np.ndarray, s: float):
        out = self.fn(q, v, s)[0]
        c, n, m = self.cuts, self.n, self.m
        M = out[c[0]:c[1]].reshape(n, n, order="F")
        V = out[c[1]:c[2]].reshape(n, n, order="F")
        # C-ordered copy: the allocator's LAPACK calls would otherwise copy it at every use
        G = np.ascontiguousarray(out[c[3]:c[4]].reshape(n, m, order="F"))
        return M, V, out[c[2]:c[3]], G, out[c[4]:c[5]], out[c[5]:c[6]], out[c[6]:c[7]]


class _Plant:
    """The true model's forward dynamics ``q̈ = M⁻¹ (G t − V q̇ − g − d_w)`` in one call."""

    def __init__(self, model: TendonModel, d_w: DisturbanceSignal) -> None:
        n = model.n
        q, v, t = ca.MX.sym("q", n), ca.MX.sym("v", n), ca.MX.sym("t", model.m)
        M, rhs = model.dynamics_parts(q, v, t)
        self.fn = point_eval(ca.Function("plant", [q, v, t], [ca.vertcat(ca.vec(M), rhs)]))
        self.n, self.d_w = n, d_w

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        out = self.fn(q, v, tensions)[0]
        n = self.n
        rhs = out[n * n:] if self.d_w.zero else out[n * n:] - self.d_w(t)
        return np.linalg.solve(out[: n * n].reshape(n, n, order="F"), rhs)


@dataclass
class _Loop:
    """Everything one evaluation of the closed loop needs."""

    true: TendonModel
    est: TendonModel
    ref: Reference
    law: Any
    alloc: _Allocator
    d_w: DisturbanceSignal
    fy: np.ndarray
    steps: int = 0
    wall: float = 0.0

    def __post_init__(self) -> None:
        self.fused = _Fused(self.est, self.ref.path)
        self.plant_accel = _Plant(self.true, self.d_w)
        self.clip_tol = SATURATION_RTOL * float(self.fy.max())

    def nu_rate(self, z: np.ndarray, t_cmd: np.ndarray, t_app: np.ndarray) -> np.ndarray:
        """ν̇ = z, frozen while a tension is clipped when the law asks for anti-windup."""
        if getattr(self.law, "anti_windup", False) and np.any(np.abs(t_cmd - t_app) > self.clip_tol):
            return np.zeros_like(z)
        return z

    def control(self, t: float, q: np.ndarray, v: np.ndarray, nu: np.ndarray):
        """Commanded and applied tensions at one state, and the pieces for diagnostics."""
        c0 = time.perf_counter()
        s, sd, sdd = self.ref.path_state(t)
        M, V, g, G, q_ref, dq, ddq = self.fused(q, v, s)
        v_ref, a_ref = joint_rates(dq, ddq, sd, sdd)
        z, zd = q - q_ref, v - v_ref
        out = self.law(z, zd, nu, q_ref, v_ref, a_ref, v, M, V, g)
        t_cmd = self.alloc(G, out.tau)
        self.steps += 1
        t_app = np.clip(t_cmd, 0.0, self.fy)
        self.wall += time.perf_counter() - c0
        return t_cmd, t_app, z, zd, (q_ref, v_ref, a_ref), out, G


def _coerce_controller(controller: Any):
    if isinstance(controller, (ComputedTorque, RobustLyapunov)):
        return controller
    if controller == "computed-torque":
        return ComputedTorque()
    if controller == "robust":
        return RobustLyapunov()
    raise ValueError(f"unknown controller {controller!r}; choose one of {', '.join(CONTROLLERS)} "
                     "or pass a ComputedTorque / RobustLyapunov instance")


def _reference_torques(model: TendonModel, ref: Reference, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Reference velocities q̇_d and forces τ_d = M q̈_d + V q̇_d + g (true model), (K, n) each."""
    q, v, a = ref.sample(np.linspace(0.0, ref.T, samples))
    M, V, g, _ = _parts_on(model, q, v)
    return v, np.einsum("kij,kj->ki", M, a) + np.einsum("kij,kj->ki", V, v) + g


def _design_gain(loop: _Loop, law: RobustLyapunov, T: float, peak_speed: float, samples: int = 201):
    """|k_d| from (5) along the reference with zero error and d_w at its bound."""
    times = np.linspace(0.0, T, samples)
    q, v, a = loop.ref.sample(times)
    probe = law.bind(T, 0.0, peak_speed)
    worst, worst_t = 0.0, 0.0
    zero = np.zeros(loop.true.n)
    Mh, Vh, gh, Gh = _parts_on(loop.est, q, v)
    M, V, g, G = _parts_on(loop.true, q, v)
    tau_hat = np.array([probe(zero, zero, zero, q[k], v[k], a[k], v[k], Mh[k], Vh[k], gh[k]).tau
                        for k in range(samples)])
    t_nom = loop.alloc.batch(Gh, tau_hat)
    Gh_pinv = batch_range_and_null_space(Gh).G_pinv  # the package's rank rule
    for k, tk in enumerate(times):
        tau_true = probe.ideal(zero, zero, zero, v[k], a[k], v[k], M[k], V[k], g[k], Mh[k])
        _, g_bar, d_inf = gain_requirement(G[k], Gh_pinv[k], tau_true, t_nom[k], zero)
        if g_bar >= 1.0:
            raise TensOcpError(
                f"gain condition (5) cannot hold at t = {tk:.4g} s: ḡ = ‖G G̃⁺‖∞ = {g_bar:.3g} ≥ 1 "
                "(the estimated tendon geometry is too far from the plant's)")
        # ‖d_w + x‖∞ ≤ ‖x‖∞ + ‖d_w‖∞: the disturbance at its bound, whatever its phase
        req = (d_inf + loop.d_w.bound) / (1.0 - g_bar)
        if req > worst:
            worst, worst_t = req, tk
    logger.info("gain condition (5): |k_d| >= %.4g (worst at t = %.4g s)", worst, worst_t)
    return worst


def track(
    problem: Problem | str,
    controller: str | ComputedTorque | RobustLyapunov = "computed-torque",
    *,
    reference: Solution | None = None,
    uncertainty: Uncertainty | float | None = None,
    disturbance: Disturbance | float | None = None,
    allocation: str | None = None,
    rate_hz: float | None = None,
    settle_s: float | None = None,
    initial_error: float | np.ndarray = 0.0,
    samples: int = 2001,
    substeps: int = 1,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    grid: int | None = None,
    progress: bool = False,
    max_evaluations: int = 200_000,
) -> TrackingResult:
    """Simulate tracking control of a min-time trajectory (seed §3, §6).

    Parameters
    ----------
    problem : Problem or str
        A problem or the name/file of one.
    controller : {"computed-torque", "robust"} or a law instance
        :class:`~tens_ocp.control.laws.ComputedTorque` (seed eq. 1, integral action) or
        :class:`~tens_ocp.control.laws.RobustLyapunov` (seed §6), with default gains.
    reference : Solution, optional
        The trajectory to follow, a solution of a problem with ``problem``'s coordinates
        and tendons; default: the phase-plane min-time solution of ``problem`` (with its
        limits) on ``grid`` points.
    uncertainty : Uncertainty or float, optional
        Errors of the controller's model; a float is a relative mass error.
    disturbance : Disturbance or float, optional
        External generalized force d_w; a float is the amplitude relative to the peak
        reference generalized force (sinusoid, 4 periods per maneuver).
    allocation : str, optional
        Real-time allocation method (``"inf"``, ``"2"``, ``"inf-min-force"``,
        ``"2-min-force"``); default: the problem's.
    rate_hz : float, optional
        Digital control rate; ``None`` runs continuous-time feedback. Its period ``1/rate``
        must not exceed the run (``T + settle_s``): a slower loop would hold its first
        command through the whole run. The run ends at the first sample at or after
        ``T + settle_s``.
    settle_s : float, optional
        Time simulated after the maneuver (reference at rest), finite and >= 0; default
        ``T/4`` for rest-to-rest maneuvers, 0 otherwise.
    initial_error : float or ndarray, shape (n,)
        ``z(0)`` added to the start configuration (coordinate units).
    samples : int
        Recorded samples of a continuous run (uniform in time).
    substeps : int
        Runge–Kutta steps per control period of a digital run. The held tensions make
        the plant smooth within a period and it moves on the time scale of the maneuver,
        so one classical RK4 step of ``h = 1/rate`` has a local error ~ (h/T)⁵ relative
        (1e-10 at 1 kHz for T = 0.1 s), far below the zero-order-hold effect itself.
    rtol, atol : float
        DOP853 tolerances of a continuous run.
    grid : int, optional
        Grid of the default reference solve.
    progress : bool
        Show a progress bar on stderr (digital runs).
    max_evaluations : int
        Budget of closed-loop right-hand-side evaluations of a continuous run; beyond it the
        run stops with status ``"failed"`` (recorded up to the last jump of q̈_d before it)
        instead of crawling on. A boundary-layer law whose ``|k_d|/φ`` makes it a sign
        law chatters (``RobustLyapunov(gain=-1e100)`` on pulley-link had not ended after 30 min); the
        named problems' runs take at most ~46 000 (helix-mcmp, robust law, 10 % mass error,
        5 % disturbance; two-link-arm ~27 000), 0.3–0.6 ms each.

    Returns
    -------
    TrackingResult

    Raises
    ------
    TensOcpError
        The reference maneuver is infeasible or failed, or the gain condition (5) cannot
        hold (``ḡ ≥ 1``).
    OptionError
        A control period ``1/rate_hz`` longer than the run ``T + settle_s`` (known once the
        reference is planned); option values that would overflow the feedback law: an
        initial error or disturbance amplitude beyond
        :data:`~tens_ocp.problem.REPRESENTABLE` (1e150), a bandwidth beyond its cube root,
        model errors whose estimated model cannot be built or is not finite within it
        along the reference.
    ValueError
        Bad options (unknown controller or allocation, the sign law in a continuous run,
        non-positive rate, wrong initial-error shape, a non-finite or negative settle
        time, a reference of another structure).
    """
    wall0 = time.perf_counter()
    prob = load_problem(problem) if isinstance(problem, str) else problem
    law_spec = _coerce_controller(controller)
    if isinstance(law_spec, RobustLyapunov) and law_spec.robust_input == "sign" and rate_hz is None:
        raise ValueError("the sign law k_d sgn(r) is discontinuous: run it digitally (rate_hz, "
                         "--rate-hz) or use the boundary-layer law robust_input='saturation'")
    if rate_hz is not None and not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz must be a positive number, got {rate_hz}")
    if samples < 2 or substeps < 1 or max_evaluations < 1:
        raise ValueError(f"samples, substeps and max_evaluations must be >= 2, >= 1 and >= 1, got {samples}, "
                         f"{substeps} and {max_evaluations}")
    if settle_s is not None and not (math.isfinite(settle_s) and settle_s >= 0.0):
        raise ValueError(f"settle_s must be a finite number of seconds >= 0, got {settle_s}")
    unc = Uncertainty.coerce(uncertainty)
    dist = Disturbance.coerce(disturbance)
    method = allocation or prob.limits.allocation
    min_tension = prob.limits.min_tension_n if method.endswith("min-force") else None
    if method.endswith("min-force") and min_tension is None:
        raise ValueError(f"allocation {method!r} needs the problem's [limits] min_tension_n")

    n = prob.model.n
    z0 = np.broadcast_to(np.asarray(initial_error, float), (n,)).copy() if np.ndim(initial_error) == 0 \
        else np.asarray(initial_error, float)
    if z0.shape != (n,):
        raise ValueError(f"initial_error must be a number or have {n} entries, got shape {z0.shape}")
    _check_size(f"{prob.name}: initial_error (--initial-error)", z0, "rad or m")

    if reference is None:
        from ..mintime import solve

        opts = {} if grid is None else {"grid": grid}
        reference = solve(prob, method="phase-plane", **opts)
    else:
        _check_reference(prob, reference)
    if not reference.ok:
        lim = reference.source.limits if isinstance(reference.source, Problem) else prob.limits
        raise TensOcpError(f"{prob.name}: no reference to track (planned with delta = {lim.delta:g}, allocation "
                           f"'{lim.allocation}'): {reference.message}")
    ref = reference_from_solution(reference)
    T = ref.T
    true = prob.model
    est = true if unc.exact else _estimated_model(prob, unc, ref)
    fy = true.yield_forces

    v_s, tau_s = _reference_torques(true, ref, 201)
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused just below
        d_w = dist.resolve(np.abs(tau_s).max(axis=0), T)
    _check_size(f"{prob.name}: disturbance (--disturbance) amplitude", d_w.amplitude, "N·m or N")
    peak_speed = float(np.abs(v_s).max())
    # "inf" and "2" allocate as the plan does: centred on its tension box, which a
    # [limits] min_tension_n moves off f_y/2 (the same tensions for the plan's torque)
    plan = reference.source if isinstance(reference.source, Problem) else prob
    box = plan.tension_bounds() if method in ("inf", "2") and plan.limits.min_tension_n is not None else None
    alloc = _Allocator(fy, method, min_tension, box)
    loop = _Loop(true, est, ref, None, alloc, d_w, fy)
    w = _bandwidth(law_spec.bandwidth_rad_s, T)
    if w > _MAX_BANDWIDTH:  # the laws' gains reach w³ (computed torque's k_i)
        raise OptionError(f"{prob.name}: bandwidth (--bandwidth) = {w:g} rad/s: must be at most {_MAX_BANDWIDTH:.3g} "
                          f"rad/s, whose cube is {REPRESENTABLE:g} (larger gains overflow the feedback law)")
    if isinstance(law_spec, RobustLyapunov):
        if law_spec.gain is not None:  # given: nothing to design
            design, k_d = float("nan"), law_spec.gain
        else:
            # exact model, no disturbance: d_t of (5) is zero (round-off), so is k_d (a shortcut)
            design = 0.0 if unc.exact and d_w.zero else _design_gain(loop, law_spec, T, peak_speed)
            k_d = -law_spec.gain_margin * design
        loop.law = law_spec.bind(T, k_d, peak_speed)
    else:
        design, k_d = 0.0, 0.0
        loop.law = law_spec.bind(T)
    _check_gains(prob.name, loop.law, designed=isinstance(law_spec, RobustLyapunov) and law_spec.gain is None)

    if settle_s is None:
        settle_s = 0.25 * T if ref.end_at_rest else 0.0
    if settle_s > 0.0 and not ref.end_at_rest:
        raise ValueError(f"settle_s = {settle_s:g} s needs a maneuver that ends at rest; this one ends "
                         f"at ṡ = {ref.end_speed:.4g} 1/s and the reference is not defined after T")
    t_end = T + float(settle_s)
    if rate_hz is not None:
        _check_period(prob.name, float(rate_hz), T, float(settle_s))
    q0, v0, _ = ref.at(0.0)
    x0 = np.concatenate([q0 + z0, v0, np.zeros(n)])

    if rate_hz is None:
        rec, status, message = _run_continuous(loop, x0, t_end, samples, rtol, atol, max_evaluations)
        mode = "continuous"
    else:
        rec, status, message = _run_digital(loop, x0, t_end, float(rate_hz), substeps, progress)
        mode = f"digital {rate_hz:g} Hz"
    hold = _end_hold(plan) if settle_s > 0.0 else None
    result = _assemble(prob, law_spec, loop, rec, status, message, mode, reference, unc, d_w,
                       design, k_d, float(np.abs(tau_s).max()), hold)
    result.stats.update(wall_s=time.perf_counter() - wall0, control_steps=loop.steps,
                        control_wall_s=loop.wall, allocation_wall_s=alloc.wall,
                        allocation_routes=str(alloc.rt.route_counts))
    return result


#: Largest closed-loop bandwidth, rad/s: the laws' gains are powers of it up to the cube
#: (computed torque's ``k_i = ω³``), which must stay within REPRESENTABLE.
_MAX_BANDWIDTH = REPRESENTABLE ** (1.0 / 3.0)


def _check_size(what: str, values: np.ndarray, unit: str) -> None:
    """Refuse option values that are not finite or exceed :data:`~tens_ocp.problem.REPRESENTABLE`.

    Larger values overflow the feedback law's products (gains times errors, squares of
    speeds) into inf and NaN, which used to stop the run with a traceback or an unrelated
    message ("tau must be finite").

    Raises
    ------
    OptionError
        Naming ``what`` and its largest value.
    """
    v = np.abs(np.asarray(values, float))
    if not _representable(v):
        raise OptionError(f"{what} = {float(v.max()):g} {unit}: must be finite and at most "
                          f"{REPRESENTABLE:g} in magnitude (larger values overflow the feedback law)")


def _check_gains(name: str, law, designed: bool = False) -> None:
    """Refuse a bound law whose gains (explicit ones, or the designed ``k_d``) exceed
    :data:`~tens_ocp.problem.REPRESENTABLE`, as the bandwidth check does for the default
    gains: the law multiplies errors by them, and the allocation squares the torque
    (``ComputedTorque(kp=1e200)`` had commanded 8e195 N, with overflow warnings).

    Raises
    ------
    OptionError
        Naming the gain and its value (and, for a designed ``k_d``, where it came from).
    """
    for key, value in law.magnitudes().items():
        if not _representable(np.array([value])):
            how = (" (k_d designed from the gain condition (5): the model errors or the disturbance are too "
                   "large for it)") if designed and "k_d" in key else ""
            raise OptionError(f"{name}: controller gain {key} = {value:g}{how}: must be finite and at most "
                              f"{REPRESENTABLE:g} (larger gains overflow the feedback law)")


def _gains_text(law) -> str:
    """``"kp = 1, kv = 2, …"``: the bound law's gains, for messages."""
    return ", ".join(f"{key} = {value:.4g}" for key, value in law.magnitudes().items())


def _representable(x: np.ndarray) -> bool:
    """Every entry finite and at most :data:`~tens_ocp.problem.REPRESENTABLE` in magnitude."""
    x = np.abs(np.asarray(x, float))
    return bool(np.all(np.isfinite(x)) and x.max(initial=0.0) <= REPRESENTABLE)


def _estimated_model(prob: Problem, unc: Uncertainty, ref: Reference) -> TendonModel:
    """The controller's model, refused when the errors make it non-physical or overflow it.

    Its mass matrix, Coriolis matrix, gravity terms and coupling along the reference (201
    samples) must be finite and within :data:`~tens_ocp.problem.REPRESENTABLE`, as a problem file's are.

    Raises
    ------
    OptionError
        Naming the uncertainty options and what went wrong.
    """
    what = f"{prob.name}: uncertainty (--uncertainty, --length-error, --anchor-error: {unc.describe()})"
    try:
        est = TendonModel(unc.apply(prob.model_spec))
        q, v, _ = ref.sample(np.linspace(0.0, ref.T, 201))
        M, V, g, G = _parts_on(est, q, v)
    except (OverflowError, ValueError, TensOcpError) as exc:
        raise OptionError(f"{what}: the estimated model cannot be built: {exc}") from None
    for name, x in (("M", M), ("V", V), ("g", g), ("G", G)):
        if not _representable(x):
            raise OptionError(f"{what}: the estimated model's {name} along the reference is not finite or "
                              f"exceeds {REPRESENTABLE:g}: the errors are too large")
    return est


def _check_reference(prob: Problem, reference: Solution) -> None:
    """Refuse a ``reference`` solved for a structure other than ``prob``'s.

    The reference is followed along its own problem's path, in that problem's
    coordinates, and planned for its tendons: both must be ``prob``'s (same names in the
    same order). A solution without its problem is left to :func:`reference_from_solution`.

    Raises
    ------
    ValueError
        Naming ``reference`` and what differs.
    """
    src = reference.source
    if src is None:
        return
    for what, mine, theirs in (("coordinates", prob.model.coordinate_names, src.model.coordinate_names),
                               ("tendons", prob.model.tendon_names, src.model.tendon_names)):
        if tuple(mine) != tuple(theirs):
            raise ValueError(f"reference: the solution of {reference.problem!r} has the {what} "
                             f"({', '.join(theirs)}), {prob.name!r} has ({', '.join(mine)}): pass a "
                             "solution of this problem (tens_ocp.solve(problem))")


def _check_period(name: str, rate_hz: float, T: float, settle_s: float) -> None:
    """Refuse a digital loop whose period is longer than the run it controls.

    Raises
    ------
    OptionError
        If ``1/rate_hz > T + settle_s``: the first command would be held through the whole
        run, an open-loop experiment rather than feedback.
    """
    horizon = T + settle_s
    if 1.0 / rate_hz > horizon:
        raise OptionError(
            f"{name}: rate_hz (--rate-hz) = {rate_hz:g} Hz: its sample period {1.0 / rate_hz:.6g} s is longer than "
            f"the run it controls, {horizon:.6g} s (the maneuver T = {T:.6g} s plus the settle time "
            f"{settle_s:.6g} s): the loop would hold its first command through the whole run; give a rate "
            f">= {1.0 / horizon:.6g} Hz")


class _TooManyEvaluations(Exception):
    """The continuous run's right-hand-side budget is spent (at ``t``)."""

    def __init__(self, t: float) -> None:
        super().__init__(t)
        self.t = t


def _run_continuous(loop: _Loop, x0: np.ndarray, t_end: float, samples: int, rtol: float, atol: float,
                    max_evaluations: int):
    n = loop.true.n
    calls = [0]

    def rhs(t, x):
        calls[0] += 1
        if calls[0] > max_evaluations:
            raise _TooManyEvaluations(t)
        q, v, nu = x[:n], x[n:2 * n], x[2 * n:]
        t_cmd, t_app, z, *_ = loop.control(t, q, v, nu)
        return np.concatenate([v, loop.plant_accel(t, q, v, t_app), loop.nu_rate(z, t_cmd, t_app)])

    times = np.linspace(0.0, t_end, samples)
    # q̈_d jumps at the switching points and at T: integrate each smooth piece separately so
    # that no step straddles a jump (an error estimate is not reliable across one)
    cuts = sorted({0.0, t_end, *(x for x in (*loop.ref.switch_times, loop.ref.T) if 0.0 < x < t_end)})
    x, ts, xs = x0, [], []
    status, message = "ok", "reached the end of the run"
    for a, b in zip(cuts[:-1], cuts[1:]):
        inside = times[(times >= a) & ((times < b) | (b == t_end))]
        try:
            sol = solve_ivp(rhs, (a, b), x, method="DOP853", rtol=rtol, atol=atol, dense_output=True)
        except _TooManyEvaluations as stop:  # this piece is not recorded, the pieces before it are
            status = "failed"
            message = (f"the continuous run took more than max_evaluations = {max_evaluations} right-hand-side "
                       f"evaluations by t = {stop.t:.6g} s of {t_end:.6g} s: the closed loop is too stiff or "
                       f"chatters (gains {_gains_text(loop.law)}); run it digitally (rate_hz, --rate-hz) "
                       "or lower the gains")
            break
        if not sol.success or not np.all(np.isfinite(sol.y)):
            status, message = "failed", f"integration failed at t = {sol.t[-1]:.6g} s: {sol.message}"
            inside = inside[inside <= sol.t[-1]]
        if inside.size:  # DOP853's 7th-order dense output, within the step tolerance
            ts.append(inside)
            xs.append(sol.sol(inside).T)
        if status != "ok":
            break
        x = sol.y[:, -1]
    t_rec = np.concatenate(ts) if ts else np.zeros(0)
    X = np.concatenate(xs) if xs else np.zeros((0, x0.size))
    return _record(loop, t_rec, X), status, message


def _run_digital(loop: _Loop, x0: np.ndarray, t_end: float, rate: float, substeps: int, progress: bool):
    n = loop.true.n
    h = 1.0 / rate
    K = int(math.ceil(t_end * rate - 1e-9))
    q, v, nu = x0[:n].copy(), x0[n:2 * n].copy(), x0[2 * n:].copy()
    times, states, controls = [], [], []
    steps = show_progress(range(K + 1), "track", progress)
    hs = h / substeps
    status, message = "ok", "reached the end of the run"
    for k in steps:
        tk = k * h
        times.append(tk)
        states.append(np.concatenate([q, v, nu]))
        if k == K:
            break
        controls.append(loop.control(tk, q, v, nu))
        t_cmd, t_app, z, *_ = controls[-1]
        nu_rate = loop.nu_rate(z, t_cmd, t_app)
        ts = tk
        for _ in range(substeps):  # classical RK4 with the held tensions
            a1 = loop.plant_accel(ts, q, v, t_app)
            q2, v2 = q + 0.5 * hs * v, v + 0.5 * hs * a1
            a2 = loop.plant_accel(ts + 0.5 * hs, q2, v2, t_app)
            q3, v3 = q + 0.5 * hs * v2, v + 0.5 * hs * a2
            a3 = loop.plant_accel(ts + 0.5 * hs, q3, v3, t_app)
            q4, v4 = q + hs * v3, v + hs * a3
            a4 = loop.plant_accel(ts + hs, q4, v4, t_app)
            q = q + hs / 6.0 * (v + 2 * v2 + 2 * v3 + v4)
            v = v + hs / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
            ts += hs
        nu = nu + h * nu_rate
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            status, message = "failed", f"the state became non-finite at t = {tk:.6g} s"
            break
    return _record(loop, np.array(times), np.array(states), controls), status, message


@dataclass
class _Record:
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_ref: np.ndarray
    z: np.ndarray
    t_cmd: np.ndarray
    t_app: np.ndarray
    r: np.ndarray
    lyapunov: np.ndarray
    required: np.ndarray
    g_bar: np.ndarray
    applied: int = -1
    """Leading samples whose commands the plant received (-1: all). A digital run's final
    sample has a command, computed at that state, that no period follows."""

    def sent(self, x: np.ndarray) -> np.ndarray:
        """The rows of a per-sample array ``x`` whose commands the plant received."""
        return x if self.applied < 0 else x[:self.applied]


def _record(loop: _Loop, times: np.ndarray, X: np.ndarray, controls: list | None = None) -> _Record:
    """The law's outputs at the recorded states (tensions, r, V₁, the gain condition).

    ``controls[k]`` is what the loop applied at sample k (digital runs: the very tensions
    the plant received, and no second pass through the stateful real-time allocator);
    samples without one (continuous runs, a digital run's final sample) are evaluated here.
    With ``controls`` given, only those samples count as applied (:attr:`_Record.applied`).
    """
    applied = -1 if controls is None else len(controls)
    controls = controls or []
    n = loop.true.n
    robust = isinstance(loop.law, _BoundRobust)
    cols: dict[str, list] = {k: [] for k in ("q_ref", "z", "t_cmd", "t_app", "r", "V", "req", "gbar")}
    if robust and times.size:
        M_all, V_all, g_all, G_all = _parts_on(loop.true, X[:, :n], X[:, n:2 * n])
        Mh_all = map_eval(loop.est.M, X[:, :n])[0]
    for k, (tk, x) in enumerate(zip(times, X)):
        q, v, nu = x[:n], x[n:2 * n], x[2 * n:]
        step = controls[k] if k < len(controls) else loop.control(float(tk), q, v, nu)
        t_cmd, t_app, z, zd, (q_ref, v_ref, a_ref), out, Gh = step
        cols["q_ref"].append(q_ref)
        cols["z"].append(z)
        cols["t_cmd"].append(t_cmd)
        cols["t_app"].append(t_app)
        if robust:
            M, G = M_all[k], G_all[k]
            tau_true = loop.law.ideal(z, zd, nu, v_ref, a_ref, v, M, V_all[k], g_all[k], Mh_all[k])
            Gh_pinv = pseudo_inverse(Gh)
            # what the plant receives beyond the robust part: the nominal tensions and the
            # clipping, G(t_app − t_cmd), which adds to the total disturbance d_t; clipping
            # within the saturation tolerance is left out, as from the saturation metrics (a
            # plan at δ = 1 grazes its limits between its samples: tensegrity-link with the
            # exact model was clipped by 8e-6 N, and condition (5) with the designed
            # k_d = 0 "failed" at 72 % of the samples)
            grazing = np.abs(t_app - t_cmd) <= loop.clip_tol
            t_nom = np.where(grazing, t_cmd, t_app) - Gh_pinv @ out.tau_robust
            req, g_bar, _ = gain_requirement(G, Gh_pinv, tau_true, t_nom, loop.d_w(float(tk)))
            cols["r"].append(out.r)
            cols["V"].append(0.5 * float(out.r @ M @ out.r))
            cols["req"].append(req)
            cols["gbar"].append(g_bar)
    def arr(key, shape):
        return np.array(cols[key]) if cols[key] else np.zeros(shape)
    K = times.size
    return _Record(times, X[:, :n], X[:, n:2 * n], arr("q_ref", (K, n)), arr("z", (K, n)),
                   arr("t_cmd", (K, loop.true.m)), arr("t_app", (K, loop.true.m)),
                   arr("r", (0, n)), arr("V", (0,)), arr("req", (0,)), arr("gbar", (0,)), applied)


#: Clipping by less than this fraction of the largest yield force is not counted as
#: saturation (it is still reported by ``max_clipped_n``): a plan at δ = 1 touches the
#: limits, and its interpolated profile grazes them by up to ~0.06 % of f_y at N = 300
#: (0.015 % at N = 1000, measured on two-link-pulley-arm).
SATURATION_RTOL = 1e-3


def saturated(t_cmd: np.ndarray, fy: np.ndarray) -> np.ndarray:
    """Per sample (rows of ``t_cmd``, N): is some commanded tension outside ``[0, f_y]`` by
    more than :data:`SATURATION_RTOL` of the largest f_y (the metrics and the plots)."""
    tol = SATURATION_RTOL * float(np.max(fy))
    return np.any((t_cmd < -tol) | (t_cmd > fy + tol), axis=1)


def _metrics(rec: _Record, fy: np.ndarray, names: tuple[str, ...]) -> TrackingMetrics:
    t, z = rec.t, rec.z
    duration = float(t[-1] - t[0]) if t.size > 1 else 0.0
    absz = np.abs(z)
    i_max = np.unravel_index(int(np.argmax(absz)), absz.shape) if absz.size else (0, 0)
    sat = saturated(rec.t_cmd, fy)
    dt = np.diff(t)
    # a sample's saturation flag stands for the interval that follows it
    sat_s = float(np.sum(dt[sat[:-1]])) if t.size > 1 else 0.0
    # the commands the plant received: a digital run's final one is never applied
    cmd, app = rec.sent(rec.t_cmd), rec.sent(rec.t_app)
    power = (app ** 2).sum(axis=1)
    if rec.applied < 0:  # continuous: the tensions vary along the run
        effort = float(trapezoid(power, t)) if t.size > 1 else 0.0
    else:  # digital: each held over the period that follows its sample
        effort = float(np.sum(power[:dt.size] * dt[:power.size]))
    tv = float(np.abs(np.diff(cmd, axis=0)).sum()) / duration if duration > 0 else 0.0
    switches = 0.0
    if rec.r.size and duration > 0:
        # components at round-off level (exact-model runs) have no meaningful sign
        noise = 1e-9 * (1.0 + float(np.abs(rec.qd).max()))
        sg = np.where(np.abs(rec.r) > noise, np.sign(rec.r), 0.0)
        switches = float(np.sum(sg[1:] * sg[:-1] < 0)) / duration
    return TrackingMetrics(
        rms_error=float(np.sqrt(np.mean(z ** 2))),
        max_error=float(absz.max()),
        worst_coordinate=names[int(i_max[1])] if names else "",
        final_error=float(absz[-1].max()),
        saturated_s=sat_s,
        saturated_fraction=sat_s / duration if duration > 0 else 0.0,
        max_clipped_n=float(np.abs(cmd - app).max()) if cmd.size else 0.0,
        max_tension_n=float(cmd.max()) if cmd.size else float("nan"),
        min_tension_n=float(cmd.min()) if cmd.size else float("nan"),
        effort_n2_s=effort,
        chattering_n_per_s=tv,
        sign_switches_per_s=switches,
    )


def _assemble(prob, law_spec, loop, rec, status, message, mode, reference, unc, d_w, design, k_d,
              tau_scale, hold=None):
    gain, gain_holds = None, np.zeros(0, dtype=bool)
    if rec.required.size:
        # d_t is a difference of two torque evaluations; with the exact model it is
        # round-off (~1e-15 of the torque scale). 1e-9 of the peak reference torque separates
        # that from any model error that matters.
        holds = np.abs(k_d) >= rec.required - 1e-9 * tau_scale
        gain_holds = holds
        gain = GainCheck(k_d=float(k_d), design_required=float(design),
                         run_required_max=float(rec.required.max()),
                         g_bar_max=float(rec.g_bar.max()), holds_fraction=float(holds.mean()))
    metrics = _metrics(rec, loop.fy, loop.true.coordinate_names) if rec.t.size else None
    delta = reference.source.limits.delta if reference.source is not None else prob.limits.delta
    warnings = _warnings(metrics, rec, float(delta), hold) if metrics is not None else ()
    if status == "ok" and metrics is not None:
        off = _off_plan(rec, loop.true.coordinate_names)
        if off is not None:
            status, message = "failed", off
    return TrackingResult(
        problem=prob.name, controller=law_spec.name, allocation=loop.alloc.method, delta=float(delta),
        T_reference_s=loop.ref.T, status=status, message=message, mode=mode,
        t=rec.t, q=rec.q, qd=rec.qd, q_ref=rec.q_ref, error=rec.z,
        tensions_cmd=rec.t_cmd, tensions_applied=rec.t_app, yield_forces=loop.fy.copy(),
        filtered_error=rec.r, lyapunov=rec.lyapunov, gain_holds=gain_holds, required_gain=rec.required, metrics=metrics, gain=gain,
        uncertainty=unc, disturbance_bound=d_w.bound,
        coordinate_names=loop.true.coordinate_names, tendon_names=loop.true.tendon_names,
        warnings=warnings, plan_allocation=reference.allocation,
    )


SATURATED_WARN = 0.05
"""Fraction of a run with clipped tensions above which :class:`TrackingResult` warns."""

FOLLOW_RTOL = 0.1
"""A run that reaches its end follows the plan when its final error (after the settle
time) is at most this fraction of the reference's whole motion (the largest range of a
coordinate along it); beyond, its status is ``"failed"``. Conservative: the documented
runs that track (10 % mass error and 5 % disturbance on plans with δ = 0.8) end within
0.04 % (link) and 0.1 % (arm) of their motion, the exact-model runs of the named problems
with default options within 4e-5 %; plans with δ = 1 under the same errors end 41 %
(link) and 14 % (arm) off, after 98.5 % and 96 % of the run saturated."""


def _motion(rec: "_Record") -> float:
    """The reference's whole motion: the largest range of a coordinate along it."""
    return float(np.max(np.ptp(rec.q_ref, axis=0), initial=0.0)) if rec.q_ref.size else 0.0


def _off_plan(rec: "_Record", names: tuple[str, ...]) -> str | None:
    """Why a completed run did not follow the plan (:data:`FOLLOW_RTOL`), or None."""
    motion = _motion(rec)
    end = np.abs(rec.z[-1])
    final = float(end.max())
    if not final > FOLLOW_RTOL * motion:
        return None
    worst = names[int(np.argmax(end))] if names else "?"
    return (f"the structure did not follow the plan: its final error {final:.3g} ({worst}) is more than "
            f"{100 * FOLLOW_RTOL:g} % of the reference's whole motion {motion:.3g} (rad or m)")


def _end_hold(plan: Problem) -> tuple[float, float] | None:
    """The s̈ the plan's limits admit at rest at the path's end, ``(lo, hi)``, where they
    exclude 0 (the end configuration cannot be held statically: a minimum-time profile
    may still arrive there at rest, decelerating), else None."""
    from ..mintime.common import path_dynamics, region_of

    hp = region_of(plan).halfplanes_from(*path_dynamics(plan).at(1.0))
    if not hp.feasible:
        return None
    lo, hi = hp.accel_bounds(0.0)
    return (float(lo), float(hi)) if lo <= hi and not lo <= 0.0 <= hi else None


def _warnings(m: TrackingMetrics, rec: "_Record", delta: float,
              hold: tuple[float, float] | None = None) -> tuple[str, ...]:
    """The :attr:`TrackingResult.warnings` of a run (``hold``: :func:`_end_hold`)."""
    out = []
    if hold is not None and m.saturated_fraction > 0.0:
        out.append(f"the end configuration cannot be held at rest within the plan's limits (at rest there s̈ "
                   f"must lie in [{hold[0]:.4g}, {hold[1]:.4g}] 1/s², not 0): the hold after T saturates whatever "
                   "the feedback (track(..., settle_s=0) leaves it out)")
    if m.saturated_fraction > SATURATED_WARN:
        why = (" The plan (δ = 1) uses the whole tension range and leaves no reserve for the "
               "feedback: plan with δ < 1 (--delta, Problem.with_limits)." if delta >= 1.0 else
               f" The plan's reserve (δ = {delta:g}) does not cover the feedback: lower δ.")
        out.append(f"the tendons were saturated {100 * m.saturated_fraction:.3g} % of the run (clipped by up "
                   f"to {m.max_clipped_n:.3g} N): the loop could not apply what it commanded.{why}")
    motion = _motion(rec)
    if motion > 0 and m.max_error > motion:
        out.append(f"the largest tracking error ({m.max_error:.3g}, {m.worst_coordinate}) exceeds the whole "
                   f"motion of the reference ({motion:.3g}): the structure did not follow the plan")
    return tuple(out)
