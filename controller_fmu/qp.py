"""The constrained QP of the MPC, eq. (6): min ||Gamma v - b||^2 subject to S v >= h.

Gamma (p x n, full column rank) is fixed per controller configuration; b, S (0 to
max_constraints rows) and h change every step. Two independent implementations
with one API, `make_qp_solver(name, Gamma, max_constraints, backend)`:

- "ldp": the paper's algorithm (Lawson & Hanson ch. 23). Gamma = U Sigma V^T is
  factored once; v0 = V Sigma^-1 U^T b is the unconstrained minimum and is
  returned when S v0 >= h. Otherwise, with v = v0 + K z, K = V Sigma^-1, the QP
  is the Least Distance Programming problem min ||z|| s.t. G z >= h~, G = S K,
  h~ = h - S v0, solved by NNLS on E = [G^T; h~^T], f = [0, .., 0, 1]: a zero
  residual r = E x - f means infeasible, else z = -r[:n] / r[n]. Only
  G G^T = S (Gamma^T Gamma)^-1 S^T is needed, so v = v0 + (Gamma^T Gamma)^-1 S^T x s / rho
  with rho = ||r||^2 = 1 - h~^T x / s. h~ is scaled by s = max_i h~_i / ||g_i||
  (the distance to the farthest violated half-space) so that the NNLS sees
  columns and f of similar size whatever the units.
- "cvxpy": the same problem built once with cvxpy Parameters (DPP) and re-solved
  with warm start; unused constraint rows are padded with 0 v >= -1.

  The objective is written as w' A'A w - 2 (A'b)' w with v = D w, D = diag(1 / ||Gamma_j||)
  and the rows of S normalized: with sum_squares and raw units the backends were off
  by up to 2e-3 relative (v is ~1e3 for the MPC's tiny Gamma).

ldp details: z = -r[:n] / r[n] is used when rho >= ACCURATE_RHO; below, 1 - h~^T x / s
has lost digits and mu = s x / rho is recomputed from G_A G_A^T mu = h~_A on the
NNLS's active set A. Every LDP solution is checked against S v >= h: a violated
check means the NNLS's nonzero residual was roundoff, i.e. infeasible. The NNLS is
warm-started from the previous step's active set.

Default cvxpy backend: DAQP, by measurement (benchmarks/qp_agreement.py --backend X,
2,000 problems each, 400 for SCS, against the daqp package called directly;
benchmarks/bench_qp.py for the times, MPC problems, this 2-core machine):
  DAQP      max rel. difference 1e-10, infeasibility always agreed, ~2.8 ms per solve
  CLARABEL  3e-5 (36 problems above 1e-6) even with tolerances 1e-10, ~2.7 ms
  OSQP      3e-8, but 1 error and 1 false "infeasible" at eps 1e-10, ~3.1 ms
  SCS       8e-9 on 400 problems, ~3.0 ms
  HIGHS     hung (no answer within 120 s) on the first agreement problem: not offered
  SCIPY     no QP support
DAQP is an active-set method, so it solves these small QPs exactly rather than to a
tolerance. (The reference in the tests is the same DAQP library called without cvxpy;
ldp is the independent implementation.)
"""
from __future__ import annotations

import math
from operator import mul
from typing import NamedTuple

import numpy as np

from controller_fmu.nnls import nnls_gram, solve_subset

QP_SOLVERS = ("ldp", "cvxpy")
OPTIMAL, INFEASIBLE, ERROR = "optimal", "infeasible", "error"

FEASIBILITY_TOL = 1e-9     # S v0 >= h - FEASIBILITY_TOL (1 + |h|) accepts the unconstrained minimum
INFEASIBILITY_TOL = 1e-10  # NNLS residual rho = ||r||^2 below this: the LDP is infeasible
ACCURATE_RHO = 1e-3       # below, 1 - h~^T x / s loses digits: the solution is recomputed on the active set
SOLUTION_TOL = 1e-7        # an LDP solution violating S v >= h by more: the NNLS residual was roundoff, infeasible

# cvxpy backends able to solve this QP, with the settings that make them accurate to 1e-6.
BACKEND_SETTINGS = {
    "CLARABEL": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
    "OSQP": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100000, "polish": False},
    "SCS": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iters": 100000},
    "DAQP": {},
}
DEFAULT_CVXPY_BACKEND = "DAQP"


class QpResult(NamedTuple):  # immutable; a NamedTuple is cheaper to create than a frozen dataclass
    v: np.ndarray    # the solution (n,); for infeasible/error: the unconstrained minimum
    status: str      # "optimal" | "infeasible" | "error"
    iterations: int  # NNLS iterations (ldp) or solver iterations if known (cvxpy), 0 if none


def make_qp_solver(name: str, Gamma: np.ndarray, max_constraints: int, backend: str | None = None):
    """The QP solver `name` (one of QP_SOLVERS) for eq. (6) with this Gamma.

    backend: the cvxpy backend (default DEFAULT_CVXPY_BACKEND); the ldp solver has none and ignores it.
    """
    if name not in QP_SOLVERS:
        raise ValueError(f"solver {name!r}: must be one of {', '.join(QP_SOLVERS)}")
    Gamma = np.array(Gamma, dtype=float)
    if name == "ldp":
        return LdpSolver(Gamma, max_constraints)
    return CvxpySolver(Gamma, max_constraints, DEFAULT_CVXPY_BACKEND if backend is None else backend)


def cvxpy_backends() -> tuple:
    """The installed cvxpy backends that can solve eq. (6)."""
    import cvxpy
    return tuple(name for name in BACKEND_SETTINGS if name in cvxpy.installed_solvers())


class _QpSolverBase:
    def __init__(self, Gamma: np.ndarray, max_constraints: int):
        U, sigma, Vt = np.linalg.svd(Gamma, full_matrices=False)   # Gamma = U Sigma V^T, once
        self._K = Vt.T / sigma
        self._unconstrained = self._K @ U.T                           # v0 = V Sigma^-1 U^T b
        self.max_constraints = max_constraints

    def _check_rows(self, m: int) -> None:
        if m > self.max_constraints:
            raise ValueError(f"constraints: {m} rows, more than max_constraints = {self.max_constraints}")


class LdpSolver(_QpSolverBase):
    """Eq. (6) by SVD + LDP + NNLS (the paper's algorithm)."""

    def __init__(self, Gamma: np.ndarray, max_constraints: int):
        super().__init__(Gamma, max_constraints)
        self._metric = self._K @ self._K.T                            # (Gamma^T Gamma)^-1
        self._active = ()                                             # last active set: NNLS warm start

    def solve(self, b, S, h) -> QpResult:
        m = len(h)
        self._check_rows(m)
        v0 = self._unconstrained @ b
        if m == 0:
            return QpResult(v0, OPTIMAL, 0)
        violation = (h - S @ v0).tolist()                               # h~ = h - S v0
        h = h.tolist()
        if _satisfied(violation, h, FEASIBILITY_TOL):
            return QpResult(v0, OPTIMAL, 0)
        v, status, iterations = self._solve_ldp(v0.tolist(), S, violation, h)
        return QpResult(np.array(v), status, iterations)

    def solve_moves(self, v0: list, moves) -> QpResult:
        """Eq. (6) with the MPC's constraints, given its unconstrained minimum v0 (a list) instead of b.

        moves[j] = (M, lower, upper): lower <= M (v[2j], v[2j+1]) <= upper, M a 2x2 nested tuple; the
        rows of S v >= h are [M; -M] v(k+j) >= [lower; -upper], move by move. Returns v as a list.
        The same algorithm as `solve`, in plain floats where numpy's call overhead would dominate.
        """
        self._check_rows(4 * len(moves))
        violation, h = _move_violations(v0, moves)
        if _satisfied(violation, h, FEASIBILITY_TOL):
            return QpResult(v0, OPTIMAL, 0)
        return QpResult(*self._solve_ldp(v0, _move_rows(moves, len(v0)), violation, h))

    def _solve_ldp(self, v0, S, violation, h):
        """(v, status, iterations) of the QP whose unconstrained minimum v0 violates S v >= h (violation = h - S v0).

        The LDP in the coordinates of the module docstring: with W = (Gamma^T Gamma)^-1, G G^T = S W S^T
        and v = v0 + W S^T mu; the residual h - S v = h~ - G G^T mu then needs no S.
        """
        S = np.asarray(S)
        metric_st = self._metric @ S.T
        ggt = (S @ metric_st).tolist()                                  # G G^T
        directions = metric_st.T.tolist()                               # row i of S, through W
        scale = _ldp_scale(violation, [row[i] for i, row in enumerate(ggt)])
        if not math.isfinite(scale):
            return v0, ERROR, 0
        c = [d / scale for d in violation]                              # E^T f
        gram = [[g + ci * cj for g, cj in zip(row, c)] for row, ci in zip(ggt, c)]  # E^T E, E = [G^T; h~^T / s]
        x, active, iterations, converged = nnls_gram(gram, c, 1.0, start=self._active)
        rho = 1.0 - sum(map(mul, c, x))                                 # ||E x - f||^2
        if not converged or not math.isfinite(rho):
            return v0, ERROR, iterations
        if rho <= INFEASIBILITY_TOL:
            return v0, INFEASIBLE, iterations
        if rho >= ACCURATE_RHO:
            multipliers = [xi * (scale / rho) for xi in x]              # z = -r[:n] / r[n]
        else:
            multipliers = _active_set_multipliers(ggt, violation, active)
        if multipliers is None or not _satisfied(_plus_combination(violation, ggt, [-mu for mu in multipliers]),
                                                 h, SOLUTION_TOL):
            return v0, INFEASIBLE, iterations
        self._active = active
        return _plus_combination(v0, directions, multipliers), OPTIMAL, iterations


def _move_violations(v0, moves):
    """(h - S v0, h) for the rows [M; -M] v(k+j) >= [lower; -upper] of each move j (see solve_moves)."""
    violation, h = [], []
    for j, (((m11, m12), (m21, m22)), (l1, l2), (u1, u2)) in enumerate(moves):
        v1, v2 = v0[2 * j], v0[2 * j + 1]
        a1, a2 = m11 * v1 + m12 * v2, m21 * v1 + m22 * v2
        violation += (l1 - a1, l2 - a2, a1 - u1, a2 - u2)
        h += (l1, l2, -u1, -u2)
    return violation, h


def _move_rows(moves, n: int) -> list:
    """The rows of S (lists of n floats) for the moves' constraints (see solve_moves)."""
    rows = []
    for j, ((m1, m2), _, _) in enumerate(moves):
        for sign, (a, b) in ((1.0, m1), (1.0, m2), (-1.0, m1), (-1.0, m2)):
            row = [0.0] * n
            row[2 * j], row[2 * j + 1] = sign * a, sign * b
            rows.append(row)
    return rows


def _active_set_multipliers(ggt, violation, active):
    """mu with G_A G_A^T mu_A = h~_A, 0 elsewhere: the LDP solution's multipliers on the NNLS's active set A,
    without the cancellation in rho; None if one is negative."""
    mu, kept = solve_subset(ggt, violation, active)
    if min(mu) < 0.0:
        return None
    multipliers = [0.0] * len(violation)
    for i, value in zip(kept, mu):
        multipliers[i] = value
    return multipliers


def _plus_combination(base, vectors, weights) -> list:
    """base + sum_i weights[i] vectors[i], skipping zero weights."""
    result = list(base)
    for vector, weight in zip(vectors, weights):
        if weight:
            result = [r + weight * e for r, e in zip(result, vector)]
    return result


def _satisfied(violation, h, tol: float) -> bool:
    """h - S v <= tol (1 + |h|), row by row."""
    for d, hi in zip(violation, h):
        if not d <= tol * (1.0 + abs(hi)):  # not >: a NaN fails
            return False
    return True


def _ldp_scale(violation, squared_norms) -> float:
    """max_i h~_i / ||g_i|| over violated rows: the distance to the farthest violated half-space."""
    distances = [d / math.sqrt(g) for d, g in zip(violation, squared_norms) if d > 0.0 and g > 0.0]
    return max(distances, default=1.0)


class CvxpySolver(_QpSolverBase):
    """Eq. (6) with cvxpy: built once with Parameters (DPP), re-solved with warm start."""

    def __init__(self, Gamma: np.ndarray, max_constraints: int, backend: str):
        import cvxpy as cp
        allowed = cvxpy_backends()
        if backend not in allowed:
            raise ValueError(f"cvxpy backend {backend!r}: must be one of {', '.join(allowed)}")
        super().__init__(Gamma, max_constraints)
        p, n = Gamma.shape
        self._cp, self._backend, self._settings = cp, backend, BACKEND_SETTINGS[backend]
        column_scale = 1.0 / np.linalg.norm(Gamma, axis=0)            # v = D w, D = diag(1 / ||Gamma_j||)
        self._w = cp.Variable(n)
        self._v = cp.multiply(column_scale, self._w)
        self._b = cp.Parameter(p)
        self._S = np.zeros((max_constraints, n))
        self._h = np.full(max_constraints, -1.0)
        constraints = []
        if max_constraints:
            self._S_param = cp.Parameter((max_constraints, n))
            self._h_param = cp.Parameter(max_constraints)
            constraints = [self._S_param @ self._v >= self._h_param]
        scaled = Gamma * column_scale
        # ||Gamma v - b||^2 = w' A'A w - 2 (A'b)' w + b'b with A = Gamma D: a positive definite Hessian
        # (sum_squares would add the residual as variables with no quadratic cost).
        objective = cp.quad_form(self._w, scaled.T @ scaled) - 2 * (scaled.T @ self._b) @ self._w
        self._problem = cp.Problem(cp.Minimize(objective), constraints)

    def solve(self, b, S, h) -> QpResult:
        m = len(h)
        self._check_rows(m)
        try:
            self._set_parameters(b, S, h, m)
            self._problem.solve(solver=self._backend, warm_start=True, **self._settings)
        except (self._cp.error.SolverError, ArithmeticError, ValueError):
            return QpResult(self._unconstrained @ b, ERROR, 0)
        iterations = self._problem.solver_stats.num_iters or 0
        status = self._problem.status
        if status == self._cp.OPTIMAL:
            return QpResult(np.array(self._v.value), OPTIMAL, iterations)
        if status in (self._cp.INFEASIBLE, self._cp.INFEASIBLE_INACCURATE):
            return QpResult(self._unconstrained @ b, INFEASIBLE, iterations)
        return QpResult(self._unconstrained @ b, ERROR, iterations)

    def _set_parameters(self, b, S, h, m: int) -> None:
        self._b.value = b
        if self.max_constraints:
            norms = np.linalg.norm(S, axis=1)
            row_scale = 1.0 / np.where(norms > 0.0, norms, 1.0)                 # unit rows
            self._S[:m], self._S[m:] = S * row_scale[:, None], 0.0           # padding rows: 0 v >= -1
            self._h[:m], self._h[m:] = h * row_scale, -1.0
            self._S_param.value, self._h_param.value = self._S, self._h
