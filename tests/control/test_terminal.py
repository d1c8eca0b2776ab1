"""Terminal controller of seed §7: the LMI, the corrected recovery and its verification.

Reference plants (known answers side by side with their tolerances):

* ``oscillator``: lightly damped mass-spring, one input, one measured position;
* ``pendulum``: open-loop unstable (eigenvalues ±√2), same channels;
* ``two_mass``: 4 states, 2 inputs, correlated process noise (non-diagonal W), 2 outputs
  with a full 2×2 bound Ω;
* ``scalar_unstable``: ẋ = x + u + w, y = x + v, whose minimum-energy stabilizing
  controller has the closed form E(u²) = 2a Q²/V with Q = V (a + √(a² + W/V)).

The independent cross-check is an LQG design written here with scipy only: for a scalar
output the optimum is the LQG controller whose output weight λ makes the bound active
(Lagrangian duality).
"""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np
import pytest
import scipy.linalg as sla

from tens_ocp.control import terminal
from tens_ocp.control.terminal import DesignStatus, Plant, closed_loop, design, lqg_design
from tens_ocp.errors import SolverError


# ---------------------------------------------------------------------------------------
# reference plants
# ---------------------------------------------------------------------------------------
def oscillator() -> Plant:
    A = np.array([[0.0, 1.0], [-1.0, -0.2]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    return Plant(A=A, Bu=B, Bw=B, Cy=C, Cz=C, W=np.eye(1), V=0.01 * np.eye(1))


def pendulum() -> Plant:
    A = np.array([[0.0, 1.0], [2.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    return Plant(A=A, Bu=B, Bw=B, Cy=C, Cz=C, W=np.eye(1), V=0.01 * np.eye(1))


def two_mass() -> Plant:
    k, c = 1.0, 0.05
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2:, :2] = -np.array([[2 * k, -k], [-k, k]])
    A[2:, 2:] = -np.array([[2 * c, -c], [-c, c]])
    Bu = np.vstack([np.zeros((2, 2)), np.eye(2)])
    Bw = np.vstack([np.zeros((2, 2)), np.array([[1.0, 0.0], [0.5, 1.0]])])
    Cy = np.hstack([np.eye(2), np.zeros((2, 2))])
    return Plant(A=A, Bu=Bu, Bw=Bw, Cy=Cy, Cz=Cy.copy(), W=np.array([[1.0, 0.3], [0.3, 0.5]]),
                 V=np.diag([0.01, 0.02]))


TWO_MASS_OMEGA = np.array([[0.5, 0.1], [0.1, 0.8]])  # active (open loop gives ~34 and ~87)

# (name, plant factory, Ω): the bound is active in every case
ACTIVE_CASES = [
    ("oscillator", oscillator, 0.5),
    ("pendulum", pendulum, 0.5),
    ("two_mass", two_mass, TWO_MASS_OMEGA),
]

# Tolerance of the energy comparisons with an independent optimum: the SDP is solved to
# Clarabel's 1e-8 gap/feasibility; on these plants the recovered energies were measured to
# agree with the LQG optimum to ≤ 1.3e-6 (the ε = 1e-9 margins and the inverses in the
# recovery amplify the solver tolerance), so 1e-5 is the design's own verification rtol.
ENERGY_RTOL = 1e-5


def lyapunov_covariance(plant: Plant, Ac: np.ndarray, Bc: np.ndarray, Cc: np.ndarray) -> np.ndarray:
    """Steady-state covariance of [x; x_c], computed here independently of the package."""
    nx = plant.nx
    Acl = np.block([[plant.A, plant.Bu @ Cc], [Bc @ plant.Cy, Ac]])
    Bcl = np.block([[plant.Bw, np.zeros((nx, plant.ny))], [np.zeros((Ac.shape[0], plant.nw)), Bc]])
    assert np.max(np.linalg.eigvals(Acl).real) < 0
    Wcl = sla.block_diag(plant.W, plant.V)
    P = sla.solve_continuous_lyapunov(Acl, -Bcl @ Wcl @ Bcl.T)
    return 0.5 * (P + P.T)


def lqg_reference(plant: Plant, omega: float) -> float:
    """Minimal E(uᵀu) for a scalar z: LQG with output weight λ tuned until E(z²) = Ω."""
    Q = sla.solve_continuous_are(plant.A.T, plant.Cy.T, plant.Bw @ plant.W @ plant.Bw.T, plant.V)
    L = Q @ plant.Cy.T @ np.linalg.inv(plant.V)

    def loop(lam: float) -> tuple[float, float]:
        P = sla.solve_continuous_are(plant.A, plant.Bu, lam * plant.Cz.T @ plant.Cz, np.eye(plant.nu))
        F = -plant.Bu.T @ P
        Ac = plant.A + plant.Bu @ F - L @ plant.Cy
        S = lyapunov_covariance(plant, Ac, L, F)
        nx = plant.nx
        return float((plant.Cz @ S[:nx, :nx] @ plant.Cz.T)[0, 0]), float(np.trace(F @ S[nx:, nx:] @ F.T))

    lo, hi = 1e-8, 1e8  # E(z²)(lo) > Ω ≥ E(z²)(hi) on the plants used here
    assert loop(lo)[0] > omega >= loop(hi)[0]
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        if loop(mid)[0] > omega:
            lo = mid
        else:
            hi = mid
        if hi / lo < 1 + 1e-12:
            break
    return loop(hi)[1]


# ---------------------------------------------------------------------------------------
# the recovered controller matches the LMI and meets the bound
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["lmi", "separated"])
@pytest.mark.parametrize("name,factory,omega", ACTIVE_CASES, ids=[c[0] for c in ACTIVE_CASES])
def test_recovered_loop_matches_lmi(name: str, factory, omega, method: str) -> None:
    plant = factory()
    d = design(plant, omega, method=method)
    assert d.status == DesignStatus.OPTIMAL, d.message
    assert d.verification is not None and d.verification.passed
    P = lyapunov_covariance(plant, d.Ac, d.Bc, d.Cc)
    # the package's verified covariance is the same Lyapunov solution in other (exactly
    # equivalent) coordinates: agreement to rounding (condition numbers here < 1e4)
    np.testing.assert_allclose(d.closed_loop_covariance, P, rtol=1e-7, atol=1e-9 * np.abs(P).max())
    nx = plant.nx
    # E(uᵀu) equals the LMI's tr U (solver tolerance, see ENERGY_RTOL)
    e_true = float(np.trace(d.Cc @ P[nx:, nx:] @ d.Cc.T))
    assert e_true == pytest.approx(float(np.trace(d.lmi["U"])), rel=ENERGY_RTOL)
    assert d.energy == pytest.approx(e_true, rel=ENERGY_RTOL)
    # the bound holds and is active: λ_max(Ω^-½ E(zzᵀ) Ω^-½) = 1 to the feasibility
    # tolerance (1e-8, amplified as above)
    Om = np.atleast_2d(omega)
    Lo = np.linalg.cholesky(Om)
    Ez = plant.Cz @ P[:nx, :nx] @ plant.Cz.T
    lam = np.linalg.eigvalsh(sla.solve_triangular(Lo, sla.solve_triangular(Lo, Ez, lower=True).T, lower=True))
    assert lam.max() <= 1 + ENERGY_RTOL
    assert lam.max() == pytest.approx(1.0, abs=ENERGY_RTOL)
    # the LMI's covariance P = [[X, X̂], [X̂, X̂]] bounds the true one (module derivation)
    X = d.lmi["X"]
    Xhat = X - np.linalg.inv(d.lmi["Y"])
    P_lmi = np.block([[X, Xhat], [Xhat, Xhat]])
    assert np.linalg.eigvalsh(P_lmi - P).min() >= -ENERGY_RTOL * np.abs(P).max()


def test_unstable_plant_is_stabilized() -> None:
    d = design(pendulum(), 0.5)
    assert max(np.linalg.eigvals(pendulum().A).real) > 0
    assert d.verification.max_real_eig < 0


@pytest.mark.parametrize("method", ["lmi", "separated"])
@pytest.mark.parametrize("name,factory,omega", ACTIVE_CASES[:2], ids=[c[0] for c in ACTIVE_CASES[:2]])
def test_lqg_cross_check(name: str, factory, omega: float, method: str) -> None:
    plant = factory()
    ref = lqg_reference(plant, omega)
    assert design(plant, omega, method=method).energy == pytest.approx(ref, rel=ENERGY_RTOL)


@pytest.mark.parametrize("name,factory,omega", ACTIVE_CASES[:2], ids=[c[0] for c in ACTIVE_CASES[:2]])
def test_package_lqg_dual_matches_reference(name: str, factory, omega: float) -> None:
    plant = factory()
    d = lqg_design(plant, omega)
    assert d.ok
    # both bisect to ≤ 1e-8 relative (duality gap / λ bracket), so 1e-7 is safe
    assert d.energy == pytest.approx(lqg_reference(plant, omega), rel=1e-7)
    assert d.energy_lower_bound <= d.energy * (1 + 1e-12)
    assert d.energy - d.energy_lower_bound <= 1e-8 * d.energy


def test_tightening_omega_never_lowers_the_energy() -> None:
    plant = oscillator()
    omegas = [10.0, 2.0, 1.0, 0.5, 0.2, 0.1, 0.05]
    energies = [design(plant, om).energy for om in omegas]
    for a, b in zip(energies, energies[1:]):
        # consecutive optima may not decrease by more than the solver accuracy
        # (relative 1e-6, absolute 1e-8 for the zero-energy optimum)
        assert b >= a - 1e-6 * abs(a) - 1e-8
    assert energies[-1] > 100 * energies[2]  # and it really grows as the bound tightens


def test_loose_bound_on_stable_plant_gives_open_loop() -> None:
    plant = oscillator()
    # open-loop E(x₁²) of the stable plant: below Ω = 10, so no control is needed
    P = sla.solve_continuous_lyapunov(plant.A, -plant.Bw @ plant.W @ plant.Bw.T)
    assert P[0, 0] < 10.0
    for method in ("lmi", "separated"):
        d = design(plant, 10.0, method=method)
        assert d.ok
        # zero to the solver's absolute gap tolerance (1e-8) at energy scale 1
        assert abs(d.energy) <= 1e-8
        assert d.energy_verified <= 1e-8
    assert lqg_design(plant, 10.0).energy == 0.0  # λ = 0 meets the bound: the zero controller


def test_minimum_energy_stabilization_closed_form() -> None:
    a, w, v = 1.0, 1.0, 0.1
    plant = Plant(A=[[a]], Bu=[[1.0]], Bw=[[1.0]], Cy=[[1.0]], Cz=[[1.0]], W=[[w]], V=[[v]])
    q = v * (a + math.sqrt(a * a + w / v))
    expected = 2 * a * q * q / v
    for d in (design(plant, 100.0), design(plant, 100.0, method="separated"), lqg_design(plant, 100.0)):
        assert d.ok
        # the bound is inactive (E(x²) ≈ 1.1 ≪ 100): the optimum is the cheapest stabilization
        assert float(d.output_covariance[0, 0]) < 10.0
        assert d.energy == pytest.approx(expected, rel=ENERGY_RTOL)


@pytest.mark.parametrize("method", ["lmi", "separated"])
def test_infeasible_bound_is_a_result(method: str) -> None:
    plant = oscillator()
    # Ω below the Kalman error variance C_z Q₀ C_zᵀ of x₁: no controller can meet it
    Q = sla.solve_continuous_are(plant.A.T, plant.Cy.T, plant.Bw @ plant.Bw.T, plant.V)
    omega = 0.5 * Q[0, 0]
    d = design(plant, omega, method=method)
    assert d.status == "infeasible"
    assert d.energy == math.inf and d.Ac is None and not d.ok
    assert lqg_design(plant, omega).status == "infeasible"


def test_scs_option() -> None:
    plant = oscillator()
    ref = design(plant, 0.5).energy
    d = design(plant, 0.5, solver="scs")
    assert d.solver.solver == "scs"
    assert d.status in ("optimal", "inaccurate", "verification_failed")
    if d.ok:
        # SCS is first order and stops on scaled residuals (eps 1e-9), not on the
        # objective; it agreed to ~1e-8 here, 1e-4 allows for its termination rule
        assert d.energy_verified == pytest.approx(ref, rel=1e-4)


def test_state_transform_does_not_change_the_optimum() -> None:
    plant = two_mass()
    T = np.diag([10.0, 0.1, 3.0, 0.5]) @ sla.expm(np.array([[0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 1], [0, 0, -1, 0.0]]))
    a = design(plant, TWO_MASS_OMEGA)
    b = design(plant, TWO_MASS_OMEGA, state_transform=T, balance="none")
    assert b.energy == pytest.approx(a.energy, rel=ENERGY_RTOL)


@pytest.mark.parametrize("balance", ["lqg", "filter", "none"])
@pytest.mark.parametrize("method", ["lmi", "separated"])
def test_balancing_does_not_change_the_optimum(method: str, balance: str) -> None:
    plant = pendulum()
    d = design(plant, 0.5, method=method, balance=balance)
    assert d.ok
    assert d.energy == pytest.approx(lqg_reference(plant, 0.5), rel=ENERGY_RTOL)


# ---------------------------------------------------------------------------------------
# the verification catches a wrong recovery: the seed's printed formulas
# ---------------------------------------------------------------------------------------
def test_printed_recovery_fails_verification(monkeypatch: pytest.MonkeyPatch) -> None:
    def printed_recovery(nd, sol, solver):
        # seed §7 as printed: Φ = YA + AᵀY + Y B Bᵀ Y + C_yᵀV⁻¹C_y, B_c = Y⁻¹C_yᵀ
        # (in the normalized data V = W = I, so only the sign of C_yᵀC_y differs)
        Y, X, K = sol.Y, sol.X, sol.K
        Q = np.linalg.inv(Y)
        Cc = K @ np.linalg.inv(X - Q)
        Bc = Q @ nd.Cy.T
        Phi = Y @ nd.A + nd.A.T @ Y + Y @ nd.Bw @ nd.Bw.T @ Y + nd.Cy.T @ nd.Cy
        Ac = nd.A + nd.Bu @ Cc - Bc @ nd.Cy - Q @ Phi @ np.linalg.inv(np.eye(len(X)) - X @ Y)
        return Ac, Bc, Cc

    monkeypatch.setattr(terminal, "_recover", printed_recovery)
    for _, factory, omega in ACTIVE_CASES:
        d = design(factory(), omega)
        assert d.status == DesignStatus.VERIFICATION_FAILED
        assert not d.ok and d.verification.reasons


def test_solver_crash_raises(monkeypatch: pytest.MonkeyPatch) -> None:
    """Clarabel and then SCS both crash: a SolverError naming both, never a number."""
    def crash(self, *args, **kwargs):
        raise cp.error.SolverError("simulated crash")

    monkeypatch.setattr(cp.Problem, "solve", crash)
    with pytest.raises(SolverError, match="clarabel failed .*simulated crash.*and so did SCS"):
        design(oscillator(), 0.5)


def test_a_clarabel_crash_falls_back_to_scs(monkeypatch: pytest.MonkeyPatch) -> None:
    """Clarabel breaking down (seen at the infeasibility boundary) hands the LMI to SCS,
    whose answer the verification judges as usual: against the Clarabel optimum of the
    same plant (SCS's 1e-4 as in test_scs_option)."""
    ref = design(oscillator(), 0.5).energy
    solve = cp.Problem.solve

    def clarabel_crashes(self, *args, **kwargs):
        if kwargs.get("solver") == cp.CLARABEL:
            raise cp.error.SolverError("simulated crash")
        return solve(self, *args, **kwargs)

    monkeypatch.setattr(cp.Problem, "solve", clarabel_crashes)
    d = design(oscillator(), 0.5)
    assert d.solver.solver == "scs"
    assert d.status in ("optimal", "inaccurate", "verification_failed")
    if d.ok:
        assert d.energy_verified == pytest.approx(ref, rel=1e-4)


def test_closed_loop_of_unstable_controller_has_no_covariance() -> None:
    plant = pendulum()
    cl = closed_loop(plant, np.zeros((2, 2)), np.zeros((2, 1)), np.zeros((1, 2)))
    assert not cl.stable and math.isnan(cl.energy)


# ---------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------
def _plant_kwargs(**over):
    base = dict(A=np.array([[0.0, 1.0], [-1.0, -0.2]]), Bu=[[0.0], [1.0]], Bw=[[0.0], [1.0]],
                Cy=[[1.0, 0.0]], Cz=[[1.0, 0.0]], W=[[1.0]], V=[[0.01]])
    base.update(over)
    return base


@pytest.mark.parametrize(
    "over,match",
    [
        (dict(A=np.ones((2, 3))), "A must be square"),
        (dict(A=[[np.nan, 1.0], [0.0, 0.0]]), "A has non-finite"),
        (dict(Bu=[[1.0]]), "Bu must have 2 rows"),
        (dict(Bw=np.ones((3, 1))), "Bw must have 2 rows"),
        (dict(Cy=[[1.0, 0.0, 0.0]]), "Cy must have 2 columns"),
        (dict(Cz=np.zeros((1, 3))), "Cz must have 2 columns"),
        (dict(W=np.eye(2)), "W must be 1×1"),
        (dict(V=np.eye(2)), "V must be 1×1"),
        (dict(W=[[-1.0]]), "W must be positive definite"),
        (dict(V=[[0.0]]), "V must be positive definite"),
        (dict(Bw=np.eye(2), W=[[1.0, 0.5], [0.0, 1.0]]), "W must be symmetric"),
        (dict(A=np.ones((2, 2, 2))), "A must be a 2-D matrix"),
        (dict(Cy="abc"), "Cy must be a real matrix"),
    ],
)
def test_bad_plant(over, match) -> None:
    with pytest.raises(ValueError, match=match):
        Plant(**_plant_kwargs(**over))


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(Omega=np.eye(2)), "Omega must be 1×1"),
        (dict(Omega=-1.0), "Omega must be positive definite"),
        (dict(Omega=0.5, solver="mosek"), "unknown solver 'mosek'; solvers: clarabel, scs"),
        (dict(Omega=0.5, method="riccati"), "unknown method 'riccati'; methods: lmi, separated"),
        (dict(Omega=0.5, balance=True), "unknown balance True; choices: lqg, filter, none"),
        (dict(Omega=0.5, eps=0.0), "eps must be a finite number > 0"),
        (dict(Omega=0.5, rtol=2.0), r"rtol must lie in \(0, 1\)"),
        (dict(Omega=0.5, energy_scale=-1.0), "energy_scale must be a finite number > 0"),
        (dict(Omega=0.5, state_transform=np.zeros((2, 2))), "state_transform is singular"),
        (dict(Omega=0.5, state_transform=np.eye(3)), "state_transform must be 2×2"),
    ],
)
def test_bad_design_arguments(kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        design(oscillator(), **kwargs)


def test_bad_design_plant_and_keywords() -> None:
    with pytest.raises(ValueError, match="plant must be a tens_ocp.control.terminal.Plant"):
        design("plant", 0.5)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        design(oscillator(), 0.5, solvr="scs")  # type: ignore[call-arg]
    with pytest.raises(ValueError, match="scalar output only"):
        lqg_design(two_mass(), TWO_MASS_OMEGA)


@pytest.mark.parametrize("w2", [1.0, 3.0])
def test_an_undamped_plant_gets_a_damping_controller_not_a_zero_one(w2):
    """Undamped oscillator driven by noise: with u = 0 its covariance is unbounded, so the
    zero controller is infeasible. Its closed loop has eigenvalues ±iω computed with real
    parts ~1e-16, which the stability test used to accept: lqg_design then reported the
    zero controller as 'optimal' with energy 0 and E(zzᵀ) ≈ -2e14, and design() raised a
    bare LinAlgError on its negative LQG proxy covariance. Against each other: both
    methods must now agree on a positive energy, with a stable, verified loop."""
    A = np.array([[0.0, 1.0], [-w2, 0.0]])
    B = np.array([[0.0], [1.0]])
    plant = Plant(A=A, Bu=B, Bw=B, Cy=np.array([[1.0, 0.0]]), Cz=np.array([[1.0, 0.0]]), W=np.eye(1),
                  V=1e-4 * np.eye(1))
    assert not closed_loop(plant, np.zeros((2, 2)), np.zeros((2, 1)), np.zeros((1, 2))).stable
    lqg = lqg_design(plant, 1.0)
    sdp = design(plant, 1.0)
    for d in (lqg, sdp):
        assert d.status is DesignStatus.OPTIMAL and d.verification.passed
        assert closed_loop(plant, d.Ac, d.Bc, d.Cc).stable and d.energy > 0.0
    # the two optima agree to the SDP's verified accuracy (rtol 1e-5 of the verification)
    assert sdp.energy == pytest.approx(lqg.energy, rel=1e-5)
