"""Mappings of the torque box tau_lb <= tau <= tau_ub onto the linear model's input v.

With tau = beta(x) v + alpha(x) (21), i.e. v = alpha_bar + beta_bar tau with
beta_bar = beta^-1, alpha_bar = -beta^-1 alpha (9), the torque box is the
parallelogram {v : tau_lb <= beta v + alpha <= tau_ub} in v, which depends
on the state. Each mapping turns it, at one state, into linear inequalities
on one move v (rows . v >= rhs) and reports a box (v_lb, v_ub) beside:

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
- "exact" (ours): the parallelogram itself, four inequalities per move,
  tau_lb - alpha <= beta v <= tau_ub - alpha. Its reported box is the
  bounding box of (10).

Plain floats: these run once per move and control step.
"""
from __future__ import annotations

import math
from typing import NamedTuple

UNIT_ROWS = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))


class MoveConstraints(NamedTuple):
    """rows[r][0] v1 + rows[r][1] v2 >= rhs[r] for r = 0..3, and the box reported for them."""

    rows: tuple
    rhs: tuple
    v_lb: tuple
    v_ub: tuple


def inverse_input_map(beta, alpha):
    """(beta_bar, alpha_bar) of eq. (9): v = alpha_bar + beta_bar tau."""
    (a, b), (c, d) = beta
    inv_det = 1.0 / (a * d - b * c)
    beta_bar = ((d * inv_det, -b * inv_det), (-c * inv_det, a * inv_det))
    alpha_bar = (-(beta_bar[0][0] * alpha[0] + beta_bar[0][1] * alpha[1]),
                 -(beta_bar[1][0] * alpha[0] + beta_bar[1][1] * alpha[1]))
    return beta_bar, alpha_bar


def _interval(scale: float, lo: float, hi: float):
    """The range of scale * u for u in [lo, hi]."""
    return (scale * lo, scale * hi) if scale >= 0 else (scale * hi, scale * lo)


def _box_constraints(v_lb, v_ub) -> MoveConstraints:
    return MoveConstraints(UNIT_ROWS, (v_lb[0], v_lb[1], -v_ub[0], -v_ub[1]), v_lb, v_ub)


def bounding_box(beta, alpha, tau_lb, tau_ub):
    """(v_lb, v_ub) of eq. (10): componentwise min and max of alpha_bar + beta_bar tau over the box."""
    beta_bar, alpha_bar = inverse_input_map(beta, alpha)
    lower, upper = [], []
    for row, offset in zip(beta_bar, alpha_bar):
        ranges = [_interval(row[j], tau_lb[j], tau_ub[j]) for j in (0, 1)]
        lower.append(offset + ranges[0][0] + ranges[1][0])
        upper.append(offset + ranges[0][1] + ranges[1][1])
    return tuple(lower), tuple(upper)


def box(beta, alpha, tau_lb, tau_ub) -> MoveConstraints:
    """Eq. (10): the bounding box of the admissible parallelogram."""
    return _box_constraints(*bounding_box(beta, alpha, tau_lb, tau_ub))


def decoupling_eigenvalues(beta_bar):
    """(d1, d2): the eigenvalues of the symmetric beta_bar, d_i the one of the eigenvector nearest joint i."""
    (a, b), (_, d) = beta_bar
    mean, radius = 0.5 * (a + d), math.hypot(0.5 * (a - d), b)
    # The eigenvector of mean + radius is dominated by the component with the larger diagonal entry.
    return (mean + radius, mean - radius) if a > d else (mean - radius, mean + radius)


def decoupled(beta, alpha, tau_lb, tau_ub) -> MoveConstraints:
    """Eq. (12), read as v_i in alpha_bar_i + d_i [tau_lb_i, tau_ub_i] (see the module docstring)."""
    beta_bar, alpha_bar = inverse_input_map(beta, alpha)
    ranges = [_interval(d, tau_lb[i], tau_ub[i]) for i, d in enumerate(decoupling_eigenvalues(beta_bar))]
    return _box_constraints((alpha_bar[0] + ranges[0][0], alpha_bar[1] + ranges[1][0]),
                            (alpha_bar[0] + ranges[0][1], alpha_bar[1] + ranges[1][1]))


def exact(beta, alpha, tau_lb, tau_ub) -> MoveConstraints:
    """The admissible parallelogram: beta v >= tau_lb - alpha and -beta v >= alpha - tau_ub."""
    (b11, b12), (b21, b22) = beta
    rows = ((b11, b12), (b21, b22), (-b11, -b12), (-b21, -b22))
    rhs = (tau_lb[0] - alpha[0], tau_lb[1] - alpha[1], alpha[0] - tau_ub[0], alpha[1] - tau_ub[1])
    return MoveConstraints(rows, rhs, *bounding_box(beta, alpha, tau_lb, tau_ub))


MAPPING_FUNCTIONS = {"box": box, "decoupled": decoupled, "exact": exact}
MAPPINGS = tuple(MAPPING_FUNCTIONS)


def torque(beta, alpha, v):
    """tau = beta v + alpha, eq. (21)."""
    return (beta[0][0] * v[0] + beta[0][1] * v[1] + alpha[0],
            beta[1][0] * v[0] + beta[1][1] * v[1] + alpha[1])


def torque_excess(tau, tau_lb, tau_ub) -> float:
    """How far tau lies beyond the limits: the max over joints, 0 when within them."""
    return max(0.0, *(max(lo - t, t - hi) for t, lo, hi in zip(tau, tau_lb, tau_ub)))
