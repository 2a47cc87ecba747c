"""Edges the rest of the suite leaves open (found by mutation testing, docs/mutation.md): the adaptive
integrator's tolerances over a long step, the inclusive lc <= l, admits' tolerance band, torque_excess
within the limits, and the decoupling eigenvalues when joint 1's diagonal entry is the larger one."""
import math

import numpy as np
import pytest
import scipy.integrate
from scipy.integrate import solve_ivp
from test_plant_model import reference_rhs  # eq. (17)-(18) as printed, solved by numpy

from controller_fmu.mappings import IDENTITY, MoveConstraints, admits, decoupling_eigenvalues, torque_excess
from plant_fmu.integrators import make_integrator
from plant_fmu.model import ArmParameters, acceleration_law

C = ArmParameters().coefficients()
X0 = (math.pi - 0.5, 0.0, math.pi + 0.3, 1.0)


@pytest.fixture(scope="module")
def long_step_reference():
    return solve_ivp(reference_rhs, (0.0, 2.0), np.array(X0), method="LSODA", rtol=1e-13, atol=1e-13).y[:, -1]


def test_dop853_meets_tight_tolerances_over_one_long_step(long_step_reference):
    """One 2 s step: the tolerances, not the 10 ms step, set the error here (scipy's defaults give ~1e-4)."""
    x = make_integrator(acceleration_law(C), "dop853", rtol=1e-12, atol=1e-12).step(X0, 0.0, 0.0, 2.0)
    assert np.max(np.abs(np.array(x) - long_step_reference)) < 1e-8


def test_dop853_failure_is_reported_with_scipy_message(monkeypatch):
    class Failed:
        success, message = False, "step size became too small"
    # dop853 imports scipy's solve_ivp within its step (the FMUs import no scipy by default): patched at scipy.
    monkeypatch.setattr(scipy.integrate, "solve_ivp", lambda *args, **kwargs: Failed())
    with pytest.raises(RuntimeError, match="^DOP853 failed: step size became too small$"):
        make_integrator(acceleration_law(C), "dop853").step(X0, 0.0, 0.0, 0.01)


@pytest.mark.parametrize("rtol, atol", [(0.0, 1e-12), (1e-10, 0.0), (-1e-10, 1e-12)])
def test_dop853_refuses_tolerances_that_are_not_positive(rtol, atol):
    with pytest.raises(ValueError, match="both must be > 0"):
        make_integrator(acceleration_law(C), "dop853", rtol=rtol, atol=atol)


def test_centre_of_mass_at_the_link_end_is_allowed():
    """lc in (0, l]: a point mass at the tip is a valid arm."""
    arm = ArmParameters(lc1=1.0, lc2=1.0)
    assert (arm.lc1, arm.lc2) == (arm.l1, arm.l2)
    with pytest.raises(ValueError, match=r"^lc2 = 1\.000000001: must be <= l2 = 1\.0$"):
        ArmParameters(lc2=1.0 + 1e-9)


BOX = MoveConstraints(IDENTITY, (-10.0, -2.0), (10.0, 2.0))


@pytest.mark.parametrize("v, tol, admitted", [
    ((-10.0, 2.0), 0.0, True),            # on the bounds, no tolerance: inside (closed set)
    ((10.0, -2.0), 0.0, True),
    ((-10.0 - 1e-12, 0.0), 0.0, False),
    ((0.0, 2.0 + 1e-12), 0.0, False),
    ((-10.1, 0.0), 0.01, True),           # the band is tol (1 + |bound|) = 0.11 wide at -10
    ((10.1, 0.0), 0.01, True),
    ((-10.12, 0.0), 0.01, False),
    ((10.12, 0.0), 0.01, False),
    ((0.0, -2.025), 0.01, True),          # 0.03 at -2
    ((0.0, 2.035), 0.01, False),
])
def test_admits_is_closed_and_widens_each_side_by_tol_times_one_plus_the_bound(v, tol, admitted):
    assert admits(BOX, v, tol) is admitted


def test_torque_excess_is_zero_within_the_limits_not_the_negative_margin():
    assert torque_excess((0.0, 0.0), (-200.0, -100.0), (200.0, 100.0)) == 0.0
    assert torque_excess((150.0, -20.0), (-200.0, -100.0), (200.0, 100.0)) == 0.0
    assert torque_excess((150.0, -130.0), (-200.0, -100.0), (200.0, 100.0)) == 30.0


@pytest.mark.parametrize("beta_bar", [((5.0, 1.0), (1.0, 2.0)), ((2.0, 1.0), (1.0, 5.0)),
                                      ((3.0, -0.5), (-0.5, 0.2)), ((0.2, 0.3), (0.3, 4.0))])
def test_decoupling_eigenvalue_i_belongs_to_the_eigenvector_nearest_joint_i(beta_bar):
    values, vectors = np.linalg.eigh(np.array(beta_bar))
    expected = [values[np.argmax(np.abs(vectors[i]))] for i in (0, 1)]  # row i: joint i's component
    assert decoupling_eigenvalues(beta_bar) == pytest.approx(expected, rel=1e-12)
