"""Mappings of the torque box tau_lb <= tau <= tau_ub onto the linear model's input v.

With tau = beta(x) v + alpha(x) (21), i.e. v = alpha_bar + beta_bar tau with
beta_bar = beta^-1, alpha_bar = -beta^-1 alpha (9), the torque box is the
parallelogram {v : tau_lb <= beta v + alpha <= tau_ub} in v, which depends
on the state. Each mapping turns it, at one state, into two-sided bounds
lower <= M v <= upper on one move v (MoveConstraints; M = I for a box):

- "box", eq. (10): the per-component min and max of v over the torque box,
  i.e. the bounding box of the parallelogram. An OUTER approximation: a v at
  its corners needs torques far beyond the limits (benchmarks/mapping_study.py).
- "decoupled", eq. (12): the paper diagonalizes beta_bar by its eigenvectors
  and bounds v with the eigenvalues, without saying how alpha_bar and the
  eigen-coordinates enter. The reading implemented: (12) is (10) with
  beta_bar replaced by its diagonal form beta_bar_d = diag(d1, d2), the
  offset alpha_bar of (9) kept, and the eigen-coordinates read as the joint
  coordinates (no rotation back): v_i in alpha_bar_i + d_i [tau_lb_i, tau_ub_i].
  Eigenvalue d_i is the one whose eigenvector is closest to joint i's axis.
  beta_bar is symmetric positive definite with H11 != H22, so the
  eigenvalues are real, positive and distinct (Assumption 1 is not needed).
  At cos(q1 - q2) = 0 it equals "box" and "exact"; elsewhere it is neither
  inside nor outside the exact set.
- "exact" (ours): the parallelogram itself, M = beta:
  tau_lb - alpha <= beta v <= tau_ub - alpha. The box reported for it
  (reported_box) is the bounding box of (10).

Plain floats: these run once per move and control step (their numpy forms, which they must
equal: tests/core/test_mappings.py).
"""
from __future__ import annotations

import math
from typing import NamedTuple

IDENTITY = ((1.0, 0.0), (0.0, 1.0))


class MoveConstraints(NamedTuple):
    """lower <= M v <= upper for one move v; M a 2x2 nested tuple."""

    M: tuple
    lower: tuple
    upper: tuple


def inverse_input_map(beta, alpha):
    """(beta_bar, alpha_bar) of eq. (9): v = alpha_bar + beta_bar tau."""
    b11, b12, b21, b22, a1, a2 = _inverse_entries(beta, alpha)
    return ((b11, b12), (b21, b22)), (a1, a2)


def _inverse_entries(beta, alpha):
    """inverse_input_map flat, (b11, b12, b21, b22, a1, a2): no nested tuples on the step's hot path."""
    (a, b), (c, d) = beta
    inv_det = 1.0 / (a * d - b * c)
    b11, b12, b21, b22 = d * inv_det, -b * inv_det, -c * inv_det, a * inv_det
    return b11, b12, b21, b22, -(b11 * alpha[0] + b12 * alpha[1]), -(b21 * alpha[0] + b22 * alpha[1])


def bounding_box(beta, alpha, tau_lb, tau_ub):
    """(v_lb, v_ub) of eq. (10): componentwise min and max of alpha_bar + beta_bar tau over the box."""
    b11, b12, b21, b22, a1, a2 = _inverse_entries(beta, alpha)
    (l1, l2), (u1, u2) = tau_lb, tau_ub
    # (lo_ij, hi_ij): the min and max of b_ij tau_j over [l_j, u_j]
    if b11 >= 0:
        lo11, hi11 = b11 * l1, b11 * u1
    else:
        lo11, hi11 = b11 * u1, b11 * l1
    if b12 >= 0:
        lo12, hi12 = b12 * l2, b12 * u2
    else:
        lo12, hi12 = b12 * u2, b12 * l2
    if b21 >= 0:
        lo21, hi21 = b21 * l1, b21 * u1
    else:
        lo21, hi21 = b21 * u1, b21 * l1
    if b22 >= 0:
        lo22, hi22 = b22 * l2, b22 * u2
    else:
        lo22, hi22 = b22 * u2, b22 * l2
    return (a1 + lo11 + lo12, a2 + lo21 + lo22), (a1 + hi11 + hi12, a2 + hi21 + hi22)


def box(beta, alpha, tau_lb, tau_ub) -> MoveConstraints:
    """Eq. (10): the bounding box of the admissible parallelogram."""
    return MoveConstraints(IDENTITY, *bounding_box(beta, alpha, tau_lb, tau_ub))


def decoupling_eigenvalues(beta_bar):
    """(d1, d2): the eigenvalues of the symmetric beta_bar, d_i the one of the eigenvector nearest joint i."""
    (a, b), (_, d) = beta_bar
    mean, radius = 0.5 * (a + d), math.hypot(0.5 * (a - d), b)
    # The eigenvector of mean + radius is dominated by the component with the larger diagonal entry.
    return (mean + radius, mean - radius) if a > d else (mean - radius, mean + radius)


def decoupled(beta, alpha, tau_lb, tau_ub) -> MoveConstraints:
    """Eq. (12), read as v_i in alpha_bar_i + d_i [tau_lb_i, tau_ub_i] (see the module docstring)."""
    beta_bar, alpha_bar = inverse_input_map(beta, alpha)
    ends = [sorted((d * tau_lb[i], d * tau_ub[i])) for i, d in enumerate(decoupling_eigenvalues(beta_bar))]
    return MoveConstraints(IDENTITY, (alpha_bar[0] + ends[0][0], alpha_bar[1] + ends[1][0]),
                           (alpha_bar[0] + ends[0][1], alpha_bar[1] + ends[1][1]))


def exact(beta, alpha, tau_lb, tau_ub) -> MoveConstraints:
    """The admissible parallelogram: tau_lb - alpha <= beta v <= tau_ub - alpha."""
    return MoveConstraints(beta, (tau_lb[0] - alpha[0], tau_lb[1] - alpha[1]),
                           (tau_ub[0] - alpha[0], tau_ub[1] - alpha[1]))


def reported_box(constraints: MoveConstraints, beta, alpha, tau_lb, tau_ub):
    """(v_lb, v_ub) shown for a move: the box itself for "box" and "decoupled", the bounding box (10) for "exact"."""
    if constraints.M is IDENTITY:
        return constraints.lower, constraints.upper
    return bounding_box(beta, alpha, tau_lb, tau_ub)


def admits(constraints: MoveConstraints, v, tol: float = 0.0) -> bool:
    """Whether v satisfies the constraints, each side to tol (1 + |bound|)."""
    Mv = torque(constraints.M, (0.0, 0.0), v)
    return all(lo - tol * (1 + abs(lo)) <= m <= hi + tol * (1 + abs(hi))
               for m, lo, hi in zip(Mv, constraints.lower, constraints.upper))


MAPPING_FUNCTIONS = {"box": box, "decoupled": decoupled, "exact": exact}
MAPPINGS = tuple(MAPPING_FUNCTIONS)


def torque(beta, alpha, v):
    """tau = beta v + alpha, eq. (21)."""
    return (beta[0][0] * v[0] + beta[0][1] * v[1] + alpha[0],
            beta[1][0] * v[0] + beta[1][1] * v[1] + alpha[1])


def torque_excess(tau, tau_lb, tau_ub) -> float:
    """How far tau lies beyond the limits: the max over joints, 0 when within them."""
    return max(0.0, *(max(lo - t, t - hi) for t, lo, hi in zip(tau, tau_lb, tau_ub)))
