"""The terminal designs do not depend on the units of the inputs.

Replacing ``B_u`` by ``c B_u`` (actuators in other units) maps every controller to one with
``u/c``: the same loop, with ``E(uᵀu)`` divided by ``c²``. The reference optimum is computed
here, independently of the package, by the LQG dual with scipy's Riccati solvers.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import minimize_scalar

from tens_ocp.control.terminal import Plant, design, lqg_design

A = np.array([[0.0, 1.0], [-2.0, -0.1]])
BU = np.array([[1.0], [0.5]])
BW = np.array([[0.0], [1.0]])
C = np.array([[1.0, 0.0]])
W, V = np.eye(1), 0.01 * np.eye(1)
OMEGA = 1.0


def _dual_optimum() -> float:
    """max over λ ≥ 0 of J_LQG(λ) − λΩ for the plant with B_u = BU (strong duality, scalar z).

    J_LQG(λ) = λ C Q C ᵀ + tr(P L V Lᵀ) with the filter Riccati solution Q, the Kalman gain
    L = Q Cᵀ V⁻¹ and the control Riccati solution P for the weights (λ CᵀC, I).
    """
    Q = sla.solve_continuous_are(A.T, C.T, BW @ W @ BW.T, V)
    L = Q @ C.T @ np.linalg.inv(V)

    def minus_dual(log_lam: float) -> float:
        lam = np.exp(log_lam)
        P = sla.solve_continuous_are(A, BU, lam * C.T @ C, np.eye(1))
        return -(lam * float((C @ Q @ C.T)[0, 0]) + float(np.trace(P @ L @ V @ L.T)) - lam * OMEGA)

    res = minimize_scalar(minus_dual, bounds=(-20.0, 20.0), method="bounded", options={"xatol": 1e-10})
    return -float(res.fun)


@pytest.mark.parametrize("c", [1.0, 1e-12, 1e12])
def test_optimal_energy_scales_with_the_input_unit(c):
    """E*(c B_u) = E*(B_u)/c² for lqg_design and both SDP forms.

    With c = 1e-12 lqg_design had declared the plant infeasible (its output weight was
    bracketed over 1e-20 … 1e20 in any units, and this plant needs ~1e24); with c = 1e12 the
    LMI reported "optimal; verified" at 700 times the optimum (its conditioning proxy, the
    same bracket, failed, and the energy check's absolute tolerance then exceeded the
    energy). Tolerance 1e-6 relative: the SDP optimum agrees with the dual to ~4e-8 here
    (the separated form), and the designs' own verification tolerance is 1e-5.
    """
    ref = _dual_optimum()
    plant = Plant(A=A, Bu=c * BU, Bw=BW, Cy=C, Cz=C, W=W, V=V)
    runs = {"lqg": lqg_design(plant, OMEGA), "lmi": design(plant, OMEGA),
            "separated": design(plant, OMEGA, method="separated")}
    for name, d in runs.items():
        assert d.status == "optimal", (name, d.message)
        assert d.energy * c**2 == pytest.approx(ref, rel=1e-6), name
        assert d.energy_verified * c**2 == pytest.approx(ref, rel=1e-6), name


@pytest.mark.parametrize("eps", [1e-4, 1e-10, 1e-15])
def test_a_nearly_static_plant_is_designed(eps):
    """ẋ = −ε x + u + w, z = y = x (W = 1, V = 0.01), Ω = 1: the optimum is independent of
    ε to O(ε). Its reference here is the LQG dual at A = −ε computed with scipy's Riccati
    solvers (scalar closed forms). The output weight's bracket had started at
    (‖A‖/‖B_u‖)² ~ ε², where the control Riccati equation has no numerical solution:
    lqg_design raised for ε ≤ 1e-10, where λ = 1 (the old start) gives the optimum.
    Tolerance 1e-6 relative: the designs' verification tolerance is 1e-5, the bisection's
    bracket far tighter."""
    a = np.array([[-eps]])
    one = np.eye(1)
    Q = sla.solve_continuous_are(a.T, one, one, 0.01 * one)
    L = Q / 0.01

    def minus_dual(log_lam: float) -> float:
        lam = np.exp(log_lam)
        P = sla.solve_continuous_are(a, one, lam * one, one)
        return -(lam * float(Q[0, 0]) + float(P[0, 0] * L[0, 0] ** 2 * 0.01) - lam)

    ref = -float(minimize_scalar(minus_dual, bounds=(-20.0, 20.0), method="bounded", options={"xatol": 1e-10}).fun)
    d = lqg_design(Plant(A=a, Bu=one, Bw=one, Cy=one, Cz=one, W=one, V=0.01 * one), 1.0)
    assert d.status == "optimal", d.message
    assert d.energy == pytest.approx(ref, rel=1e-6)
