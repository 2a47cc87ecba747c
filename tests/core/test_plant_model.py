"""The arm's equations and integrators, without FMI."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.integrate._ivp import dop853_coefficients as _dop853

from plant_fmu.integrators import RK4, RK8, ButcherTableau
from plant_fmu.model import ArmParameters, acceleration_law, derivatives, linearizing_terms, total_energy
from plant_fmu.plant import NonFiniteInput, Plant, PlantSettings

P = ArmParameters()
C = P.coefficients()


def printed_matrices(q1, qd1, q2, qd2, p=P):
    """H, C(q, qd) and g of eq. (17)-(18), written out as printed, independently of plant_fmu.model."""
    H11 = p.m1 * p.lc1**2 + p.m2 * p.l1**2 + p.I1
    H22 = p.m2 * p.lc2**2 + p.I2
    H12 = p.m2 * p.l1 * p.lc2
    h = p.m2 * p.l1 * p.lc2
    g11 = -(p.m1 * p.lc1 + p.m2 * p.l1) * p.g
    g22 = -p.m2 * p.lc2 * p.g
    H = np.array([[H11, H12 * math.cos(q1 - q2)], [H12 * math.cos(q1 - q2), H22]])
    Cm = np.array([[0.0, h * math.sin(q1 - q2) * qd2], [-h * math.sin(q1 - q2) * qd1, 0.0]])
    g = np.array([g11 * math.sin(q1), g22 * math.sin(q2)])
    return H, Cm, g


def reference_rhs(t, x, tau=(0.0, 0.0)):
    H, Cm, g = printed_matrices(*x)
    qdd = np.linalg.solve(H, np.asarray(tau) - Cm @ x[[1, 3]] - g)
    return [x[1], qdd[0], x[3], qdd[1]]


def test_table1_coefficients():
    assert (C.H11, C.H22, C.H12) == pytest.approx((8.333, 1.667, 2.5))
    assert (C.g11, C.g22) == pytest.approx((-98.0, -24.5))


def test_accelerations_satisfy_eq17_at_random_states():
    rng = np.random.default_rng(1)
    qdd = acceleration_law(C)
    for _ in range(200):
        x = rng.uniform(-10, 10, 4)
        tau = rng.uniform(-300, 300, 2)
        H, Cm, g = printed_matrices(*x)
        a = np.array(qdd(*x, *tau))
        np.testing.assert_allclose(H @ a + Cm @ x[[1, 3]] + g, tau, rtol=0, atol=1e-10)


def test_linearizing_terms_are_H_and_bias():
    rng = np.random.default_rng(2)
    for _ in range(50):
        x = rng.uniform(-5, 5, 4)
        beta, alpha = linearizing_terms(C, x)
        H, Cm, g = printed_matrices(*x)
        np.testing.assert_allclose(beta, H, atol=1e-12)
        np.testing.assert_allclose(alpha, Cm @ x[[1, 3]] + g, atol=1e-12)


def test_gravity_is_the_gradient_of_the_potential():
    rng = np.random.default_rng(3)
    for _ in range(20):
        q1, q2 = rng.uniform(-4, 4, 2)
        eps = 1e-6
        dV1 = (total_energy(C, (q1 + eps, 0, q2, 0)) - total_energy(C, (q1 - eps, 0, q2, 0))) / (2 * eps)
        dV2 = (total_energy(C, (q1, 0, q2 + eps, 0)) - total_energy(C, (q1, 0, q2 - eps, 0))) / (2 * eps)
        _, _, g = printed_matrices(q1, 0, q2, 0)
        np.testing.assert_allclose((dV1, dV2), g, atol=1e-6)


def free_swing(x0, steps=1000, **settings):
    plant = Plant(settings=PlantSettings.from_state(x0, saturate=False, **settings))
    states = [plant.x]
    for _ in range(steps):
        states.append(plant.step(0.0, 0.0, 0.01))
    return plant, np.array(states)


def test_energy_is_conserved_over_the_chaotic_swing():
    x0 = (0.5, 0.0, -0.3, 0.0)
    plant, states = free_swing(x0)
    energies = np.array([total_energy(C, x) for x in states])
    drift = np.max(np.abs(energies - energies[0])) / abs(energies[0])
    assert drift <= 1e-8, drift
    assert np.ptp(states[:, 0]) > 3.0  # it is a large swing, not a rest


HANGING_SWING = (math.pi - 0.5, 0.0, math.pi + 0.3, 0.0)


@pytest.fixture(scope="module")
def hanging_swing_reference():
    """The swing about the hanging position by LSODA (multistep, rtol 1e-12) on the printed equations."""
    ref = solve_ivp(reference_rhs, (0, 10), HANGING_SWING, method="LSODA", rtol=1e-12, atol=1e-12,
                    t_eval=np.arange(1001) * 0.01)
    assert ref.success
    return ref.y[[0, 2]].T


@pytest.mark.parametrize("settings", [dict(), dict(integrator="rk4", substeps=20),
                                      dict(integrator="dop853", rtol=1e-12, atol=1e-12)],
                         ids=["rk8-default", "rk4x20", "dop853"])
def test_trajectory_matches_an_independent_tight_integration(settings, hanging_swing_reference):
    _, states = free_swing(HANGING_SWING, **settings)
    error = np.max(np.abs(states[:, [0, 2]] - hanging_swing_reference))
    assert error <= 1e-8, error


def test_fixed_step_methods_have_their_order():
    qdd = acceleration_law(C)
    x0 = (0.5, 1.0, -0.3, -2.0)
    exact = solve_ivp(reference_rhs, (0, 0.2), x0, method="DOP853", rtol=1e-13, atol=1e-14).y[:, -1]
    for tableau, order in ((RK4, 4), (RK8, 8)):
        errors = []
        for n in (4, 8):
            x, step = x0, tableau.compiled_step(0.2 / n)
            for _ in range(n):
                x = step(qdd, x, 0.0, 0.0)
            errors.append(np.max(np.abs(np.array(x) - exact)))
        assert math.log2(errors[0] / errors[1]) > order - 0.6, errors


def test_rk8_coefficients_are_scipys_dop853():
    """plant_fmu/dop853_tableau.py holds the literals; scipy is the reference."""
    assert RK8 == ButcherTableau.from_dense(_dop853.A[:_dop853.N_STAGES, :_dop853.N_STAGES], _dop853.B)


@pytest.mark.parametrize("tableau, A, b", [(RK8, _dop853.A[:_dop853.N_STAGES, :_dop853.N_STAGES], _dop853.B),
                                           (RK4, [[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1, 0]],
                                            [1 / 6, 1 / 3, 1 / 3, 1 / 6])])
def test_unrolled_step_equals_the_textbook_runge_kutta_loop(tableau, A, b):
    """The generated source of compiled_step against k_i = f(x + h sum_j a_ij k_j), x + h sum_i b_i k_i."""
    qdd, h, tau = acceleration_law(C), 0.01, (120.0, -40.0)
    f = lambda x: np.array(derivatives(qdd, x, *tau))  # noqa: E731
    x = np.array([0.5, 1.0, -0.3, -2.0])
    k = []
    for i in range(len(b)):
        k.append(f(x + h * sum(A[i][j] * k[j] for j in range(i))))
    textbook = x + h * sum(bi * ki for bi, ki in zip(b, k))
    np.testing.assert_allclose(tableau.compiled_step(h)(qdd, tuple(x), *tau), textbook, rtol=1e-14, atol=1e-15)


def test_work_done_by_the_torque_is_the_energy_gained():
    plant = Plant(settings=PlantSettings.from_state((math.pi, 0.0, math.pi, 0.0), saturate=False, integrator="dop853", rtol=1e-12, atol=1e-12))
    tau = (20.0, -5.0)
    work, x = 0.0, plant.x
    E0 = plant.energy
    for _ in range(100):
        q_before = (x[0], x[2])
        x = plant.step(*tau, 0.01)
        work += tau[0] * (x[0] - q_before[0]) + tau[1] * (x[2] - q_before[1])
    assert plant.energy - E0 == pytest.approx(work, rel=1e-9)


def test_actuators_saturate_and_report_what_they_applied():
    plant = Plant()
    plant.step(500.0, -250.0, 0.01)
    assert plant.tau_applied == (200.0, -100.0)
    plant = Plant(settings=PlantSettings(saturate=False))
    plant.step(500.0, -250.0, 0.01)
    assert plant.tau_applied == (500.0, -250.0)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_torque_is_refused_and_the_state_kept(bad):
    plant = Plant(settings=PlantSettings.from_state((0.1, 0.0, 0.2, 0.0)))
    plant.step(1.0, 1.0, 0.01)
    kept = plant.x
    with pytest.raises(NonFiniteInput, match=r"tau\[2\]"):
        plant.step(0.0, bad, 0.01)
    assert plant.x == kept


@pytest.mark.parametrize("kwargs, name", [
    (dict(params=dict(m1=0.0)), "m1"), (dict(params=dict(m2=-5.0)), "m2"),
    (dict(params=dict(l1=0.0)), "l1"), (dict(params=dict(I2=-1.0)), "I2"),
    (dict(params=dict(lc1=1.5)), "lc1"), (dict(params=dict(lc2=2.0, l2=1.0)), "lc2"),
    (dict(params=dict(g=math.nan)), "g"), (dict(tau_max=(200.0, 0.0)), r"tau_max\[2\]"),
    (dict(substeps=0), "substeps"), (dict(integrator="dop853", rtol=0.0), "rtol"),
    (dict(integrator="euler"), "integrator"),
])
def test_invalid_settings_are_named(kwargs, name):
    if "params" in kwargs:
        with pytest.raises(ValueError, match=name):
            ArmParameters(**kwargs["params"])
        return
    with pytest.raises(ValueError, match=name):
        PlantSettings(**kwargs)
