"""The linear model of the MPC: FL identity (21)-(22), discretization (4), prediction (6) against brute force."""
import math

import numpy as np
import pytest
from scipy.linalg import expm

from controller_fmu.prediction import (
    TAILS,
    advance,
    discrete_double_integrator,
    inverse_state_transform,
    predicted_states,
    prediction_matrices,
    state_transform,
)
from plant_fmu.model import ArmParameters, acceleration_law, linearizing_terms

RNG = np.random.default_rng(7)


def random_states(n):
    return [tuple(x) for x in RNG.uniform([-math.pi, -8, -math.pi, -8], [math.pi, 8, math.pi, 8], (n, 4))]


@pytest.mark.parametrize("params", [ArmParameters(), ArmParameters(m1=3.0, m2=7.5, l1=0.7, lc1=0.2, I2=0.05)])
def test_feedback_linearization_gives_qdd_equal_v(params):
    c = params.coefficients()
    qdd = acceleration_law(c)
    for x in random_states(200):
        v = RNG.uniform(-50, 50, 2)
        beta, alpha = linearizing_terms(c, x)
        tau = (beta[0][0] * v[0] + beta[0][1] * v[1] + alpha[0], beta[1][0] * v[0] + beta[1][1] * v[1] + alpha[1])
        assert np.allclose(qdd(*x, *tau), v, rtol=0, atol=1e-11 * (1 + np.abs(v).max()))


def test_zero_order_hold_of_the_double_integrator_is_exact():
    Ts = 0.013
    Ad, Bd, _ = discrete_double_integrator(Ts)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [np.zeros((2, 2)), np.zeros((2, 2))]])
    B = np.vstack([np.zeros((2, 2)), np.eye(2)])
    M = expm(np.block([[A, B], [np.zeros((2, 6))]]) * Ts)  # Van Loan: [[Ad, Bd], [0, I]]
    assert np.allclose(Ad, M[:4, :4], atol=1e-14) and np.allclose(Bd, M[:4, 4:], atol=1e-14)


def rollout(Ad, Bd, C, z, moves, N2, tail):
    """y(k+1..k+N2) of the discrete model with the moves then the tail."""
    outputs, z = [], np.array(z, dtype=float)
    for j in range(N2):
        v = moves[j] if j < len(moves) else (moves[-1] if tail == "hold" else np.zeros(2))
        z = Ad @ z + Bd @ v
        outputs.append(C @ z)
    return np.array(outputs)


@pytest.mark.parametrize("tail", TAILS)
@pytest.mark.parametrize("Ts, N1, N2, Nu", [(0.01, 2, 20, 2), (0.05, 1, 7, 3), (0.02, 4, 4, 1), (0.01, 1, 5, 5)])
def test_prediction_matches_a_rollout_of_the_discrete_model(tail, Ts, N1, N2, Nu):
    Ad, Bd, C = discrete_double_integrator(Ts)
    F, H = prediction_matrices(Ts, N1, N2, Nu, tail)
    for _ in range(20):
        z, moves = RNG.normal(size=4), RNG.normal(scale=30, size=(Nu, 2))
        expected = rollout(Ad, Bd, C, z, moves, N2, tail)[N1 - 1:].ravel()
        assert np.allclose(F @ z + H @ moves.ravel(), expected, rtol=1e-12, atol=1e-12)
        assert np.allclose(F @ z, rollout(Ad, Bd, C, z, np.zeros((Nu, 2)), N2, tail)[N1 - 1:].ravel())


def test_tails_differ_only_after_the_moves():
    F0, H0 = prediction_matrices(0.01, 1, 20, 2, "zero")
    F1, H1 = prediction_matrices(0.01, 1, 20, 2, "hold")
    assert np.array_equal(F0, F1)
    assert np.allclose(H0[:4], H1[:4])  # y(k+1), y(k+2) do not see the tail
    assert not np.allclose(H0[4:], H1[4:])


def test_unknown_tail_is_refused():
    with pytest.raises(ValueError, match="tail 'x': must be one of zero, hold"):
        prediction_matrices(0.01, 2, 20, 2, "x")


def test_state_transform_and_its_inverse():
    x = (1.0, 2.0, 3.0, 4.0)
    assert state_transform(x) == (1.0, 3.0, 2.0, 4.0)  # eq. (19)
    assert inverse_state_transform(state_transform(x)) == x  # eq. (20)


def test_advance_and_predicted_states_follow_Ad_Bd():
    Ts = 0.01
    Ad, Bd, _ = discrete_double_integrator(Ts)
    z, moves = RNG.normal(size=4), RNG.normal(scale=20, size=(3, 2))
    states = predicted_states(tuple(z), [tuple(v) for v in moves], Ts)  # eq. (15)
    expected = [z]
    for v in moves:
        expected.append(Ad @ expected[-1] + Bd @ v)
    assert len(states) == 4
    assert np.allclose(states, expected, rtol=1e-14, atol=1e-14)
    assert np.allclose(advance(tuple(z), tuple(moves[0]), Ts), expected[1], rtol=1e-14, atol=1e-14)
