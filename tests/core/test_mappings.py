"""The mappings of the torque box onto v (eq. (10), (12) and the exact polytope), property-based."""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from controller_fmu.mappings import (
    MAPPINGS,
    admits,
    bounding_box,
    box,
    decoupled,
    decoupling_eigenvalues,
    exact,
    inverse_input_map,
    reported_box,
    torque,
    torque_excess,
)
from plant_fmu.model import ArmParameters, linearizing_terms

C = ArmParameters().coefficients()
TAU_LB, TAU_UB = (-200.0, -100.0), (200.0, 100.0)
TOL = 1e-9

angles = st.floats(-2 * math.pi, 2 * math.pi)
rates = st.floats(-10.0, 10.0)
states = st.tuples(angles, rates, angles, rates)
fractions = st.tuples(st.floats(0.0, 1.0), st.floats(0.0, 1.0))


def within_limits(tau, tol=TOL):
    return torque_excess(tau, TAU_LB, TAU_UB) <= tol * 200


def torque_in_box(u):
    return tuple(lo + f * (hi - lo) for f, lo, hi in zip(u, TAU_LB, TAU_UB))


def v_of(beta, alpha, tau):
    beta_bar, alpha_bar = inverse_input_map(beta, alpha)
    return torque(beta_bar, alpha_bar, tau)  # v = alpha_bar + beta_bar tau, eq. (9)


@given(states, fractions)
def test_every_torque_within_the_limits_maps_into_the_exact_set(x, u):
    beta, alpha = linearizing_terms(C, x)
    assert admits(exact(beta, alpha, TAU_LB, TAU_UB), v_of(beta, alpha, torque_in_box(u)), TOL)


@settings(max_examples=300)
@given(states, st.tuples(st.floats(-0.25, 1.25), st.floats(-0.25, 1.25)))
def test_every_v_of_the_exact_set_needs_torques_within_the_limits(x, u):
    beta, alpha = linearizing_terms(C, x)
    v = v_of(beta, alpha, torque_in_box(u))  # torques up to 25 % of the range beyond the limits
    excess = torque_excess(torque(beta, alpha, v), TAU_LB, TAU_UB)
    if admits(exact(beta, alpha, TAU_LB, TAU_UB), v, TOL):
        assert excess <= 1e-6
    else:
        assert excess > 0.0


@given(states, fractions)
def test_box_contains_the_exact_set(x, u):
    beta, alpha = linearizing_terms(C, x)
    v = v_of(beta, alpha, torque_in_box(u))
    assert admits(box(beta, alpha, TAU_LB, TAU_UB), v, TOL)


@given(states)
def test_box_is_the_tight_bounding_box_of_eq_10(x):
    beta, alpha = linearizing_terms(C, x)
    corners = np.array([v_of(beta, alpha, (t1, t2)) for t1 in (TAU_LB[0], TAU_UB[0]) for t2 in (TAU_LB[1], TAU_UB[1])])
    v_lb, v_ub = bounding_box(beta, alpha, TAU_LB, TAU_UB)
    assert np.allclose(v_lb, corners.min(axis=0), rtol=1e-12, atol=1e-9)
    assert np.allclose(v_ub, corners.max(axis=0), rtol=1e-12, atol=1e-9)
    constraints = exact(beta, alpha, TAU_LB, TAU_UB)
    assert reported_box(constraints, beta, alpha, TAU_LB, TAU_UB) == (v_lb, v_ub)  # exact shows it


entries = st.floats(-3.0, 3.0)


@given(st.tuples(st.tuples(entries, entries), st.tuples(entries, entries)), st.tuples(rates, rates))
def test_bounding_box_of_any_invertible_beta_is_the_corners_min_and_max(beta, alpha):
    """Every sign pattern of beta_bar (the arm's beta is symmetric positive definite, so not all are reached)."""
    (a, b), (c, d) = beta
    if abs(a * d - b * c) < 1e-3:
        return
    corners = np.array([v_of(beta, alpha, (t1, t2)) for t1 in (TAU_LB[0], TAU_UB[0]) for t2 in (TAU_LB[1], TAU_UB[1])])
    v_lb, v_ub = bounding_box(beta, alpha, TAU_LB, TAU_UB)
    assert np.allclose(v_lb, corners.min(axis=0), rtol=1e-12, atol=1e-9)
    assert np.allclose(v_ub, corners.max(axis=0), rtol=1e-12, atol=1e-9)

def test_box_admits_torques_far_beyond_the_limits():
    beta, alpha = linearizing_terms(C, (0.0, 0.0, 0.0, 0.0))  # q1 - q2 = 0: the strongest coupling
    v_lb, v_ub = bounding_box(beta, alpha, TAU_LB, TAU_UB)
    worst = max(torque_excess(torque(beta, alpha, (a, b)), TAU_LB, TAU_UB) for a in (v_lb[0], v_ub[0])
                for b in (v_lb[1], v_ub[1]))
    assert worst > 500.0


@given(states)
def test_decoupling_eigenvalues_are_those_of_beta_bar_paired_by_eigenvector(x):
    beta, _ = linearizing_terms(C, x)
    beta_bar, _ = inverse_input_map(beta, (0.0, 0.0))
    d = decoupling_eigenvalues(beta_bar)
    values, vectors = np.linalg.eigh(np.array(beta_bar))
    nearest_joint = np.argmax(np.abs(vectors), axis=0)  # the axis each eigenvector is closest to
    assert sorted(nearest_joint) == [0, 1]
    for value, joint in zip(values, nearest_joint):
        assert math.isclose(d[joint], value, rel_tol=1e-12)


def box_of(name, beta, alpha):
    constraints = {"box": box, "decoupled": decoupled, "exact": exact}[name](beta, alpha, TAU_LB, TAU_UB)
    return constraints, reported_box(constraints, beta, alpha, TAU_LB, TAU_UB)


@given(angles, rates, rates)
def test_decoupled_box_and_exact_agree_without_coupling(q1, qd1, qd2):
    x = (q1, qd1, q1 + math.pi / 2, qd2)  # cos(q1 - q2) = 0: beta is diagonal
    beta, alpha = linearizing_terms(C, x)
    boxes = [np.array(box_of(name, beta, alpha)[1]) for name in MAPPINGS]
    assert np.allclose(boxes[0], boxes[1], atol=1e-9) and np.allclose(boxes[0], boxes[2], atol=1e-9)


@given(states)
def test_decoupled_reading_keeps_alpha_bar_and_the_eigenvalue_widths(x):
    beta, alpha = linearizing_terms(C, x)
    beta_bar, alpha_bar = inverse_input_map(beta, alpha)
    d = decoupling_eigenvalues(beta_bar)
    v_lb, v_ub = box_of("decoupled", beta, alpha)[1]
    for i in (0, 1):
        assert math.isclose(v_lb[i], alpha_bar[i] + d[i] * TAU_LB[i], rel_tol=1e-12, abs_tol=1e-9)
        assert math.isclose(v_ub[i], alpha_bar[i] + d[i] * TAU_UB[i], rel_tol=1e-12, abs_tol=1e-9)


def test_box_mappings_bound_v_itself():
    beta, alpha = linearizing_terms(C, (0.3, 1.0, -0.4, 2.0))
    for name in ("box", "decoupled"):
        m, (v_lb, v_ub) = box_of(name, beta, alpha)
        inside = tuple(0.5 * (lo + hi) for lo, hi in zip(v_lb, v_ub))
        assert admits(m, inside) and admits(m, v_lb, TOL) and admits(m, v_ub, TOL)
        assert not admits(m, (v_ub[0] + 1e-3, inside[1])) and not admits(m, (inside[0], v_lb[1] - 1e-3))
    assert MAPPINGS == ("box", "decoupled", "exact")


def test_torque_excess():
    assert torque_excess((200.0, -100.0), TAU_LB, TAU_UB) == 0.0
    assert torque_excess((250.0, -130.0), TAU_LB, TAU_UB) == 50.0
    assert torque_excess((0.0, -130.0), TAU_LB, TAU_UB) == 30.0
