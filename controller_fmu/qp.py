"""The constrained QP of the MPC, eq. (6), with one contract for every solver.

min ||Gamma v - b||^2 = (v - v0)^T Gamma^T Gamma (v - v0) + const, v0 = Gamma^+ b the
unconstrained minimum, subject to the constraints of the first moves: move j,
v_j = (v[2j], v[2j+1]), keeps lower_j <= M_j v_j <= upper_j (M_j 2x2; the
(M, lower, upper) of controller_fmu.mappings.MoveConstraints). Gamma (p x n, full
column rank, n = 2 Nu) is fixed per controller; v0 and the moves change every step.

The contract: `make_qp_solver(name, Gamma, backend)` builds QP_SOLVERS[name], whose
`solve(v0, moves)` (v0 a list of n floats, 0 to n/2 moves) returns QpResult(v, status,
iterations), v a list (v0 when not optimal). Adding a solver is one class with this
method and one QP_SOLVERS entry. The moves' rows are built in one place, `move_rows`:
lower <= A v <= upper (two-sided, OSQP-style); the one-sided form S v >= h of eq. (6)
is S = [A; -A], h = [lower; -upper].

- "ldp": the paper's algorithm (Lawson & Hanson ch. 23). Gamma = U Sigma V^T is
  factored once; v0 is returned when S v0 >= h. Otherwise, with v = v0 + K z,
  K = V Sigma^-1, ||Gamma v - b||^2 = ||z||^2 + const and the QP is the Least Distance
  Programming problem min ||z|| s.t. G z >= h~, G = S K, h~ = h - S v0, solved by NNLS
  on E = [G^T; h~^T], f = [0, .., 0, 1]: a zero residual r = E x - f means infeasible,
  else z = -r[:n] / r[n]. Only G G^T = S W S^T, W = K K^T = (Gamma^T Gamma)^-1, is
  needed (with S = [A; -A] it is [[P, -P], [-P, P]], P = A W A^T), so
  v = v0 + W S^T x s / rho with rho = ||r||^2 = 1 - h~^T x / s. h~ is scaled by
  s = max_i h~_i / ||g_i|| (the distance to the farthest violated half-space) so that
  the NNLS sees columns and f of similar size whatever the units.
- "cvxpy": the same problem built once with cvxpy Parameters (DPP: v0's linear term
  and the rows), canonicalized once to cvxpy's parametric program; each step applies the
  parameter values to it and calls the backend on the data (CvxpySolver: the fast path,
  else problem.solve()); unused rows are padded with -1 <= 0 v <= 1.
  The objective is written as w' D Gamma^T Gamma D w - 2 (D Gamma^T Gamma v0)' w with v = D w,
  D = diag(1 / ||Gamma_j||), and the rows normalized: with
  sum_squares and raw units the backends were off by up to 2e-3 relative (v is ~1e3
  for the MPC's tiny Gamma).
- "daqp": DAQP (a dual active-set method) called directly on
  1/2 v' Gamma^T Gamma v - (Gamma^T Gamma v0)' v with the two-sided rows.

ldp details: z = -r[:n] / r[n] is used when rho >= ACCURATE_RHO; below, 1 - h~^T x / s
has lost digits and mu = s x / rho is recomputed from G_A G_A^T mu = h~_A on the
NNLS's active set A. Every LDP solution is checked against S v >= h: a violated
check means the NNLS's nonzero residual was roundoff, i.e. infeasible. The NNLS is
warm-started from the previous step's active set. The feasibility test of v0 runs on
the moves in plain floats (it is all a step costs when no constraint binds); the
LDP's small lists too, where numpy's per-call overhead would dominate.

Default cvxpy backend: DAQP, the one that agreed with the daqp package on every problem of
benchmarks/qp_agreement.py (docs/studies.md has the comparison of the backends). The tests' reference
is the daqp package on the one-sided rows; ldp is the independent implementation.
"""
from __future__ import annotations

import math
from operator import mul
from typing import Any, NamedTuple

import numpy as np

from controller_fmu.nnls import nnls_gram, solve_subset
from twolink_shared.data import integer

OPTIMAL, INFEASIBLE, ERROR = "optimal", "infeasible", "error"

FEASIBILITY_TOL = 1e-9     # S v0 >= h - FEASIBILITY_TOL (1 + |h|) accepts the unconstrained minimum
INFEASIBILITY_TOL = 1e-10  # NNLS residual rho = ||r||^2 below this: the LDP is infeasible
ACCURATE_RHO = 1e-3       # below, 1 - h~^T x / s loses digits: the solution is recomputed on the active set
SOLUTION_TOL = 1e-7        # an LDP solution violating S v >= h by more: the NNLS residual was roundoff, infeasible

# cvxpy backends able to solve this QP, with the settings that make them accurate to 1e-6.
BACKEND_SETTINGS = {
    "CLARABEL": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
    "OSQP": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100000, "polishing": False},
    "SCS": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iters": 100000},
    "DAQP": {},
}
DEFAULT_CVXPY_BACKEND = "DAQP"


class QpResult(NamedTuple):  # immutable; a NamedTuple is cheaper to create than a frozen dataclass
    v: list          # the solution (n floats); for infeasible/error: the unconstrained minimum v0
    status: str      # "optimal" | "infeasible" | "error"
    iterations: int  # NNLS passive-set solves (ldp) or the solver's iterations (cvxpy if known, daqp), 0 if none


def make_qp_solver(name: str, Gamma, backend: str | None = None):
    """The QP solver QP_SOLVERS[name] for eq. (6) with this Gamma; backend: only for cvxpy (None: its default)."""
    if name not in QP_SOLVERS:
        raise ValueError(f"solver = {name!r}: must be one of {', '.join(QP_SOLVERS)}")
    solver = QP_SOLVERS[name]
    Gamma = np.array(Gamma, dtype=float)
    if backend is None:
        return solver(Gamma)
    if not solver.has_backend:
        raise ValueError(f"backend = {backend!r}: only the cvxpy solver has a backend, not {name}")
    with_backend: Any = solver  # a solver class whose __init__ takes the backend too (has_backend)
    return with_backend(Gamma, backend)


def cvxpy_backends() -> tuple:
    """The installed cvxpy backends that can solve eq. (6)."""
    import cvxpy
    return tuple(name for name in BACKEND_SETTINGS if name in cvxpy.installed_solvers())


def move_rows(moves, n: int):
    """(A, lower, upper): the moves' constraints as the rows lower <= A v <= upper, v of n entries.

    Move j's M is A[2j:2j+2, 2j:2j+2]; lower and upper are lists.
    """
    A = np.zeros((2 * len(moves), n))
    lower, upper = [], []
    for j, (M, low, high) in enumerate(moves):
        A[2 * j:2 * j + 2, 2 * j:2 * j + 2] = M
        lower += low
        upper += high
    return A, lower, upper


class QpSolver:
    """The contract (module docstring): solve(v0, moves) -> QpResult."""

    has_backend = False
    checks_its_solution = False  # True: an "optimal" v satisfies the moves' constraints, checked by solve itself

    def __init__(self, Gamma: np.ndarray):
        self.n = Gamma.shape[1]
        if self.n % 2:
            raise ValueError(f"Gamma: {self.n} columns, must be two per move")

    def solve(self, v0: list, moves) -> QpResult:
        """Eq. (6) from its unconstrained minimum v0 (n floats) with the first len(moves) moves constrained."""
        raise NotImplementedError

    def state(self):
        """What the solver carries from one solve to the next (a warm start), as plain data; None if nothing."""
        return None

    def restore(self, state) -> None:
        """Continue from a state() of a solver for the same Gamma; ValueError (and nothing changed) if it does
        not fit."""
        if state is not None:
            raise ValueError(f"solver state {str(state)[:80]!r}: this solver carries none")

    def _check(self, v0, moves) -> None:
        if len(v0) != self.n:
            raise ValueError(f"v0: {len(v0)} entries, must be n = {self.n}")
        if 2 * len(moves) > self.n:
            raise ValueError(f"moves: {len(moves)}, more than the n / 2 = {self.n // 2} moves of v")


class LdpSolver(QpSolver):
    """Eq. (6) by SVD + LDP + NNLS (the paper's algorithm)."""

    checks_its_solution = True  # v0 by _satisfied, an LDP solution against S v >= h (SOLUTION_TOL)

    def __init__(self, Gamma: np.ndarray):
        super().__init__(Gamma)
        _, sigma, Vt = np.linalg.svd(Gamma, full_matrices=False)    # Gamma = U Sigma V^T, once
        K = Vt.T / sigma
        self.metric = K @ K.T                                        # W = (Gamma^T Gamma)^-1 (the compiled step's too)
        self._active: tuple[int, ...] = ()                           # last active set: NNLS warm start

    def state(self) -> list:
        return list(self._active)

    def restore(self, state) -> None:
        if not isinstance(state, list):
            raise ValueError(f"solver state {str(state)[:80]!r}: must be a list of rows (the active set)")
        active = tuple(integer(i, "active set row", 0, 2 * self.n - 1) for i in state)
        if len(set(active)) < len(active):
            raise ValueError(f"state: active set {active}: must be distinct rows of S, 0 to {2 * self.n - 1}")
        self._active = active

    def solve(self, v0: list, moves) -> QpResult:
        self._check(v0, moves)
        violation, h = _move_violations(v0, moves)
        if _satisfied(violation, h, FEASIBILITY_TOL):
            return QpResult(v0, OPTIMAL, 0)
        return QpResult(*self._solve_ldp(v0, move_rows(moves, self.n)[0], violation, h))

    def _solve_ldp(self, v0, A, violation, h):
        """(v, status, iterations) of the QP whose v0 violates S v >= h, S = [A; -A] (violation = h - S v0).

        The LDP in the coordinates of the module docstring: v = v0 + W S^T mu; the residual
        h - S v = h~ - G G^T mu then needs no S.
        """
        metric_at = self.metric @ A.T
        p = (A @ metric_at).tolist()                                    # P = A W A^T
        ggt = [row + [-g for g in row] for row in p] + [[-g for g in row] + row for row in p]  # G G^T
        directions = metric_at.T.tolist()                               # row i of A, through W
        directions += [[-e for e in row] for row in directions]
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
    """(h - S v0, h) of S = [A; -A], h = [lower; -upper] (move_rows), from the moves in plain floats."""
    below, above, lower, minus_upper = [], [], [], []
    for j, (((m11, m12), (m21, m22)), (l1, l2), (u1, u2)) in enumerate(moves):
        v1, v2 = v0[2 * j], v0[2 * j + 1]
        a1, a2 = m11 * v1 + m12 * v2, m21 * v1 + m22 * v2
        below += (l1 - a1, l2 - a2)
        above += (a1 - u1, a2 - u2)
        lower += (l1, l2)
        minus_upper += (-u1, -u2)
    return below + above, lower + minus_upper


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


def _first_violated_row(violation, h, tol: float) -> int | None:
    """The first row i where h - S v <= tol (1 + |h|) fails (a NaN fails), else None."""
    for i, (d, hi) in enumerate(zip(violation, h)):
        if not d <= tol * (1.0 + abs(hi)):  # not >: a NaN fails
            return i
    return None


def _satisfied(violation, h, tol: float) -> bool:
    """h - S v <= tol (1 + |h|), row by row."""
    return _first_violated_row(violation, h, tol) is None


def violated_move(v, moves, tol: float) -> int | None:
    """The first move j (1-based) of v outside lower <= M v_j <= upper by more than tol (1 + |bound|), else None:
    the check any solver's answer can be held to (the rows of move_rows)."""
    violation, h = _move_violations(v, moves)
    row = _first_violated_row(violation, h, tol)
    return None if row is None else row % (2 * len(moves)) // 2 + 1


def _ldp_scale(violation, squared_norms) -> float:
    """max_i h~_i / ||g_i|| over violated rows: the distance to the farthest violated half-space."""
    distances = [d / math.sqrt(g) for d, g in zip(violation, squared_norms) if d > 0.0 and g > 0.0]
    return max(distances, default=1.0)


class CvxpySolver(QpSolver):
    """Eq. (6) with cvxpy: built once with Parameters (DPP); solved through its parametric program (fast path).

    Fast path: the problem is canonicalized once (`get_problem_data`) to cvxpy's parametric program,
    whose data (q, A, b) is affine in the parameters' values; its map is read once from the program
    (`apply_parameters` at each parameter's unit values, as cvxpylayers applies parameters) and
    evaluated each step as one matrix product. The backend is called on the data (DAQP directly;
    another QP backend through its cvxpy interface, `solve_via_data` and `invert`) and the solution
    mapped back to the variable (`split_solution`). Where that is not available (a conic backend,
    a cvxpy without the interface) `fast_path` is False, `fallback_reason` says why, once, through
    `logger` (a callable of one string) or the logging module, and every step runs `problem.solve()`.
    """

    has_backend = True

    def __init__(self, Gamma: np.ndarray, backend: str = DEFAULT_CVXPY_BACKEND, fast_path: bool = True, logger=None):
        import cvxpy as cp
        allowed = cvxpy_backends()
        if backend not in allowed:
            raise ValueError(f"backend = {backend!r}: must be one of the installed cvxpy backends {', '.join(allowed)}")
        super().__init__(Gamma)
        n = self.n
        self._cp, self._backend, self._settings = cp, backend, BACKEND_SETTINGS[backend]
        self._column_scale = column_scale = 1.0 / np.linalg.norm(Gamma, axis=0)  # v = D w, D = diag(1 / ||Gamma_j||)
        scaled = Gamma * column_scale
        self._gradient_map = scaled.T @ Gamma                         # v0 -> D Gamma^T Gamma v0
        self._w = cp.Variable(n)
        self._v = cp.multiply(column_scale, self._w)
        self._gradient = cp.Parameter(n)
        self._A, self._lower, self._upper = np.zeros((n, n)), np.full(n, -1.0), np.ones(n)  # n rows: n/2 moves
        self._A_param, self._lower_param, self._upper_param = cp.Parameter((n, n)), cp.Parameter(n), cp.Parameter(n)
        Av = self._A_param @ self._v
        # (v - v0)' Gamma'Gamma (v - v0) = w' (Gamma D)'(Gamma D) w - 2 (D Gamma'Gamma v0)' w + const: a positive
        # definite Hessian (sum_squares would add the residual as variables with no quadratic cost).
        objective = cp.quad_form(self._w, scaled.T @ scaled) - 2 * self._gradient @ self._w
        self._problem = cp.Problem(cp.Minimize(objective), [Av >= self._lower_param, Av <= self._upper_param])
        self.fallback_reason: str | None = "fast path not asked for"
        self.logger, self.fast_path = logger, False
        if fast_path:
            try:
                self._program = _ParametricQp(self._problem, backend, self._settings, self._w,
                                              (self._gradient, self._A_param, self._lower_param, self._upper_param))
                self.fast_path, self.fallback_reason = True, None
            except _NoFastPath as reason:
                self.fallback_reason = f"cvxpy solver: fast path unavailable ({reason}); every step runs problem.solve()"
                self._warn_once()

    def _warn_once(self):
        if self.logger is not None:
            self.logger(self.fallback_reason)
        else:
            import logging
            logging.getLogger(__name__).warning(self.fallback_reason)

    def solve(self, v0: list, moves) -> QpResult:
        self._check(v0, moves)
        try:
            self._set_parameters(v0, moves)
            if self.fast_path:
                w, status, iterations = self._program.solve(self._gradient_value, self._A, self._lower, self._upper)
            else:
                w, status, iterations = self._solve_problem()
        except (self._cp.error.SolverError, ArithmeticError, ValueError):
            return QpResult(v0, ERROR, 0)
        if status == OPTIMAL and np.isfinite(w).all():
            return QpResult((self._column_scale * w).tolist(), OPTIMAL, iterations)
        return QpResult(v0, INFEASIBLE if status == INFEASIBLE else ERROR, iterations)

    def _solve_problem(self):
        """(w, status, iterations) by problem.solve(): the path without the parametric program."""
        cp = self._cp
        self._gradient.value = self._gradient_value
        self._A_param.value, self._lower_param.value, self._upper_param.value = self._A, self._lower, self._upper
        self._problem.solve(solver=self._backend, warm_start=True, **self._settings)
        return self._w.value, _cvxpy_status(cp, self._problem.status), self._problem.solver_stats.num_iters or 0

    def _set_parameters(self, v0, moves) -> None:
        self._gradient_value = self._gradient_map @ np.asarray(v0, dtype=float)
        A, lower, upper = move_rows(moves, self.n)
        m = len(lower)
        norms = np.linalg.norm(A, axis=1)
        row_scale = 1.0 / np.where(norms > 0.0, norms, 1.0)                   # unit rows
        self._A[:m], self._A[m:] = A * row_scale[:, None], 0.0              # padding rows: -1 <= 0 v <= 1
        self._lower[:m], self._upper[:m] = np.multiply(lower, row_scale), np.multiply(upper, row_scale)
        self._lower[m:], self._upper[m:] = -1.0, 1.0
        if not (np.isfinite(self._gradient_value).all() and np.isfinite(self._A).all()
                and not np.isnan(self._lower).any() and not np.isnan(self._upper).any()):
            raise ValueError("non-finite QP data")


def _cvxpy_status(cp, status) -> str:
    if status == cp.OPTIMAL:
        return OPTIMAL
    if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        return INFEASIBLE
    return ERROR


class _NoFastPath(Exception):
    """The parametric program or the backend's QP interface is not available."""


class _ParametricQp:
    """A DPP problem's parametric program (cvxpy's canonicalization, once) with its data as an affine map.

    min 1/2 x' P x + q' x s.t. F x <= g, x the variable (one), P constant; q, F, g affine in the
    parameters' values p: [q; F.ravel(); g] = base + slopes @ p, read from the program's
    apply_parameters at p = 0 and at each unit vector (exact: the program's tensor is linear).
    """

    def __init__(self, problem, backend: str, settings: dict, variable, parameters):
        try:
            import cvxpy.settings as s
            from cvxpy.reductions.solvers.qp_solvers.qp_solver import QpSolver as CvxpyQpSolver

            for parameter in parameters:            # canonicalization needs values; any will do
                parameter.value = np.zeros(parameter.shape)
            data, chain, _ = problem.get_problem_data(solver=backend)
            program, backend_solver = data[s.PARAM_PROB], chain.solver
            if not isinstance(backend_solver, CvxpyQpSolver):
                raise _NoFastPath(f"{backend} is not a QP backend of cvxpy")
            if program.cone_dims.zero or len(program.variables) != 1 or program.lower_bounds is not None \
                    or program.upper_bounds is not None:
                raise _NoFastPath("the canonical program is not min 1/2 x'Px + q'x s.t. F x <= g")
            sizes = [parameter.size for parameter in parameters]
            columns = []
            for k in range(-1, sum(sizes)):           # p = 0, then each unit vector
                flat = np.zeros(sum(sizes))
                if k >= 0:
                    flat[k] = 1.0
                values, start = {}, 0
                for parameter, size in zip(parameters, sizes):
                    values[parameter.id] = flat[start:start + size].reshape(parameter.shape)
                    start += size
                P, q, _, AF, bg = program.apply_parameters(values, quad_obj=True, keep_zeros=True)
                columns.append(np.concatenate([q, -np.asarray(AF.todense()).ravel(), bg]))
                if k < 0:
                    P0, rows = np.asarray(P.todense()), AF.shape[0]
                elif not np.array_equal(np.asarray(P.todense()), P0):
                    raise _NoFastPath("the Hessian depends on the parameters")
        except _NoFastPath:
            raise
        except Exception as error:  # an interface that differs in this cvxpy version
            raise _NoFastPath(f"{type(error).__name__}: {error}") from None
        base = columns[0]
        self._base, self._slopes = base, np.column_stack([c - base for c in columns[1:]])
        self._n, self._rows = variable.size, rows
        self._hessian = P0
        self._split = lambda x: program.split_solution(x, [variable.id])[variable.id]
        self._backend, self._backend_solver, self._settings, self._s = backend, backend_solver, dict(settings), s
        self._program = program
        if backend == "DAQP":
            import daqp
            self._daqp, self._status_map = daqp.solve, getattr(backend_solver, "STATUS_MAP")  # cvxpy's DAQP
            self._lower_rows = np.full(rows, -np.inf)
            self._sense = np.zeros(rows, dtype=np.intc)

    def solve(self, *values):
        """(x, status, iterations) for the parameters' values, in their order."""
        p = np.concatenate([np.ravel(v) for v in values])
        data = self._base + self._slopes @ p
        n, rows = self._n, self._rows
        q, F, g = data[:n], data[n:n + rows * n].reshape(rows, n), data[n + rows * n:]
        if self._backend == "DAQP":
            x, _, exitflag, info = self._daqp(self._hessian, q, F, g, self._lower_rows, self._sense)
            status = self._status_map.get(exitflag)
            x, iterations = np.asarray(x), info["iterations"]
        else:
            x, status, iterations = self._solve_via_interface(q, F, g)
        if status == self._s.OPTIMAL:
            return self._split(x), OPTIMAL, iterations
        return None, INFEASIBLE if status == self._s.INFEASIBLE else ERROR, iterations

    def _solve_via_interface(self, q, F, g):
        import scipy.sparse as sp
        s, n = self._s, self._n
        data = {s.P: sp.csc_array(self._hessian), s.Q: q, s.A: sp.csc_array((0, n)), s.B: np.zeros(0),
                s.F: sp.csc_array(F), s.G: g, s.BOOL_IDX: [], s.INT_IDX: [], s.LOWER_BOUNDS: None,
                s.UPPER_BOUNDS: None, "n_var": n, "n_eq": 0, "n_ineq": len(g), s.PARAM_PROB: self._program,
                self._backend_solver.DIMS: self._program.cone_dims}
        inverse = {self._backend_solver.VAR_ID: self._program.x.id, s.OFFSET: 0.0,
                   self._backend_solver.DIMS: self._program.cone_dims, self._backend_solver.IS_MIP: False,
                   self._backend_solver.EQ_CONSTR: [], self._backend_solver.NEQ_CONSTR: []}
        raw = self._backend_solver.solve_via_data(data, False, False, dict(self._settings))
        solution = self._backend_solver.invert(raw, inverse)
        x = solution.primal_vars.get(self._backend_solver.VAR_ID) if solution.primal_vars else None
        return x, solution.status, solution.attr.get(s.NUM_ITERS) or 0


class DaqpSolver(QpSolver):
    """Eq. (6) by DAQP called directly, on the two-sided rows."""

    def __init__(self, Gamma: np.ndarray):
        import daqp
        super().__init__(Gamma)
        self._daqp = daqp.solve
        self._hessian = Gamma.T @ Gamma

    def solve(self, v0: list, moves) -> QpResult:
        self._check(v0, moves)
        A, lower, upper = move_rows(moves, self.n)
        bounds = np.array([upper, lower]).reshape(2, len(lower))
        if np.isnan(bounds).any():                  # DAQP reports optimal for a NaN bound
            return QpResult(v0, ERROR, 0)
        v, _, exitflag, info = self._daqp(self._hessian, -self._hessian @ np.asarray(v0, dtype=float), A, *bounds)
        if exitflag == 1 and np.isfinite(v).all():  # and for a NaN v0
            return QpResult(v.tolist(), OPTIMAL, info["iterations"])
        return QpResult(v0, INFEASIBLE if exitflag == -1 else ERROR, info["iterations"])


QP_SOLVERS: dict[str, type[QpSolver]] = {"ldp": LdpSolver, "cvxpy": CvxpySolver, "daqp": DaqpSolver}  # the registry
