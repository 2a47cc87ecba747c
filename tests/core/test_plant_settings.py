"""Plant and make_integrator: their default settings and the messages that name a bad setting or input
(the FMU passes these messages on to the user). Found open by mutation testing (docs/mutation.md)."""
import math
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from test_plant_model import reference_rhs  # eq. (17)-(18) as printed, solved by numpy

from plant_fmu.integrators import RK8, FixedStepIntegrator, make_integrator
from plant_fmu.model import ArmParameters, acceleration_law
from plant_fmu.plant import NonFiniteInput, Plant, PlantSettings

QDD = acceleration_law(ArmParameters().coefficients())
X0 = (math.pi - 0.5, 0.0, math.pi + 0.3, 1.0)


@pytest.fixture(scope="module")
def long_step_reference():
    return solve_ivp(reference_rhs, (0.0, 2.0), np.array(X0), method="LSODA", rtol=1e-13, atol=1e-13).y[:, -1]


def test_dop853_defaults_are_tight_in_plant_and_make_integrator(long_step_reference):
    """rtol 1e-10, atol 1e-12 by default: one 2 s step within 1e-7 (scipy's own defaults miss by ~1e-4)."""
    plant = Plant(settings=PlantSettings.from_state(X0, saturate=False, integrator="dop853"))
    assert np.max(np.abs(np.array(plant.step(0.0, 0.0, 2.0)) - long_step_reference)) < 1e-7
    x = make_integrator(QDD, "dop853").step(X0, 0.0, 0.0, 2.0)
    assert np.max(np.abs(np.array(x) - long_step_reference)) < 1e-7


def test_fixed_step_default_is_one_substep():
    x = make_integrator(QDD, "rk8").step(X0, 3.0, -1.0, 0.05)
    assert x == RK8.compiled_step(0.05)(QDD, X0, 3.0, -1.0)


def test_nothing_is_applied_before_the_first_step():
    assert Plant().tau_applied == (0.0, 0.0)


def test_small_positive_torque_limits_are_allowed_and_others_refused_by_name():
    plant = Plant(settings=PlantSettings(tau_max=(0.5, 0.25)))
    plant.step(1.0, -1.0, 0.01)
    assert plant.tau_applied == (0.5, -0.25)
    with pytest.raises(ValueError, match=r"^tau_max\[2\] = 0.0: must be > 0 and <= 1e\+06$"):
        PlantSettings(tau_max=(200.0, 0.0))


def test_rtol_down_to_scipys_floor_is_allowed_and_below_it_refused_by_name():
    assert PlantSettings(integrator="dop853", rtol=1e-13).rtol == 1e-13
    with pytest.raises(ValueError, match="^rtol = 9e-14: must be >= 1e-13 and <= 0.1$"):
        PlantSettings(integrator="dop853", rtol=9e-14)


@pytest.mark.parametrize("index, name", [(0, "q_start[1]"), (1, "qd_start[1]"), (2, "q_start[2]"), (3, "qd_start[2]")])
def test_a_non_finite_start_is_refused_naming_the_parameter(index, name):
    x0 = [0.0] * 4
    x0[index] = math.nan
    with pytest.raises(ValueError, match=r"^" + re.escape(name) + " = nan: must be a finite number$"):
        PlantSettings.from_state(x0)


@pytest.mark.parametrize("tau, name", [((math.inf, 0.0), r"tau\[1\] = inf"), ((0.0, math.nan), r"tau\[2\] = nan")])
def test_a_non_finite_torque_is_refused_naming_the_input(tau, name):
    with pytest.raises(NonFiniteInput, match=f"^input {name} is not finite$"):
        Plant().step(*tau, 0.01)


@pytest.mark.parametrize("integrator", ["rk8", "rk4"])
@pytest.mark.parametrize("speed", [1e100, 1e150, 1e200])
def test_a_state_that_overflows_is_an_arithmetic_error_and_the_state_kept(integrator, speed):
    """Whether the overflow ends in nan (checked after the step) or in sin(inf) within it (a ValueError). Such a
    speed is no start state (qd_start <= 1e3 rad/s) but a state an FMU state may restore."""
    plant = Plant(settings=PlantSettings(integrator=integrator))
    plant.x = (0.3, speed, 0.0, 0.0)
    message = f"the arm's state diverged over the step of 0.01 s from x = {(0.3, speed, 0.0, 0.0)} with the torque " \
              "(0.0, 0.0) applied; the state is kept"
    with pytest.raises(ArithmeticError, match="^" + re.escape(message) + "$"):
        plant.step(0.0, 0.0, 0.01)
    assert plant.x == (0.3, speed, 0.0, 0.0)


def test_unknown_integrators_are_refused_listing_the_choices():
    with pytest.raises(ValueError, match="^integrator 'euler': must be one of rk8, rk4, dop853$"):
        make_integrator(QDD, "euler")
    with pytest.raises(ValueError, match="^integrator = 'euler': must be one of rk8, rk4, dop853$"):
        PlantSettings(integrator="euler")
    with pytest.raises(ValueError, match=r"^integrator 'dop853': must be one of \['rk4', 'rk8'\]$"):
        FixedStepIntegrator(QDD, "dop853", 1)


def test_coefficients_of_an_arm_whose_lengths_are_not_one():
    """Eq. (18) by hand for l1 = 2 (Table 1's l1 = 1 hides l1 against l1^2 or 1 / l1)."""
    arm = ArmParameters(m1=10.0, m2=5.0, l1=2.0, l2=1.5, lc1=0.8, lc2=0.6, I1=1.0, I2=0.5, g=9.81)
    c = arm.coefficients()
    assert c.H11 == pytest.approx(10 * 0.64 + 5 * 4 + 1.0)   # m1 lc1^2 + m2 l1^2 + I1 = 27.4
    assert c.H22 == pytest.approx(5 * 0.36 + 0.5)            # m2 lc2^2 + I2 = 2.3
    assert c.H12 == pytest.approx(5 * 2 * 0.6) and c.h == pytest.approx(6.0)  # m2 l1 lc2
    assert c.g11 == pytest.approx(-(10 * 0.8 + 5 * 2) * 9.81)  # -176.58
    assert c.g22 == pytest.approx(-5 * 0.6 * 9.81)            # -29.43


@pytest.mark.parametrize("rtol, atol", [(1e-12, 1e-3), (1e-3, 1e-12)])
def test_the_plants_tolerances_reach_its_integrator(rtol, atol):
    """Loose on one side, tight on the other: each setting changes a 2 s step, and the plant's is the one used."""
    plant = Plant(settings=PlantSettings.from_state(X0, saturate=False, integrator="dop853", rtol=rtol, atol=atol))
    x = plant.step(0.0, 0.0, 2.0)
    assert x == make_integrator(QDD, "dop853", rtol=rtol, atol=atol).step(X0, 0.0, 0.0, 2.0)
    assert x != make_integrator(QDD, "dop853").step(X0, 0.0, 0.0, 2.0)
