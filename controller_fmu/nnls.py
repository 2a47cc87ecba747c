"""Lawson-Hanson non-negative least squares: min ||E x - f|| subject to x >= 0.

Lawson & Hanson, "Solving Least Squares Problems", ch. 23, algorithm NNLS (ref. [3]
of the paper); the controller uses it to solve the LDP of eq. (6), see qp.py.

The controller's problems are tiny (E is 5 x m, m <= 8), so the algorithm works on
the Gram matrix E^T E in plain Python floats: numpy's per-call overhead is larger than the
arithmetic at these sizes (docs/studies.md: 35 us against 268 us on numpy arrays). The passive-set least squares is a Cholesky
factorization of the passive block of E^T E, grown by one column per step (a column
numerically dependent on the passive ones is rejected, Lawson & Hanson's guard) and
rebuilt when columns leave. Working on E^T E squares the condition number of the
passive columns; qp.py checks and, where it matters, recomputes the LDP solution.
The numpy reference it must agree with: scipy's nnls and the KKT conditions in tests/core/test_nnls.py.

An iteration cap (default 3 m + 10 passive-set solves) bounds the run time: the
result then says converged=False instead of looping.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np

DUAL_TOL = 100 * sys.float_info.epsilon   # w_j > DUAL_TOL * ||e_j|| * ||f|| lets column j in
RANK_TOL = 1e-14                          # squared sine of the angle below which a column is dependent


@dataclass(frozen=True)
class NnlsResult:
    x: np.ndarray       # the solution (m,), x >= 0
    rnorm: float        # ||E x - f||
    iterations: int     # passive-set least-squares solves
    converged: bool     # False when the iteration cap was hit


def nnls(E, f, max_iter: int | None = None) -> NnlsResult:
    """min ||E x - f|| subject to x >= 0, for a (k x m) array E and a (k,) array f."""
    E = np.asarray(E, dtype=float)
    f = np.asarray(f, dtype=float)
    x, _, iterations, converged = nnls_gram((E.T @ E).tolist(), (E.T @ f).tolist(),
                                            float(np.linalg.norm(f)), max_iter)
    x = np.array(x)
    return NnlsResult(x, float(np.linalg.norm(E @ x - f)), iterations, converged)


def nnls_gram(gram: list, etf: list, fnorm: float, max_iter: int | None = None, start=()):
    """NNLS given gram = E^T E (m lists of m floats), etf = E^T f and fnorm = ||f||.

    start: indices to try as the initial passive set (a warm start, e.g. the previous
    solution's); used only if their least-squares solution is positive.
    Returns (x, passive, iterations, converged): x the solution as a list, passive the
    indices with x > 0 (in the order they entered).
    """
    m = len(etf)
    max_iter = 3 * m + 10 if max_iter is None else max_iter
    dual_tol2 = (DUAL_TOL * fnorm) ** 2
    x, passive, chol, w = _initial(gram, etf, [j for j in start if j < m])
    rejected: set[int] = set()
    iterations = 1 if passive else 0
    while True:
        t = _entering(w, gram, dual_tol2, passive, rejected)
        if t is None:
            return x, passive, iterations, True
        if iterations >= max_iter:
            return x, passive, iterations, False
        if not _append(chol, gram, passive, t):
            rejected.add(t)
            continue
        passive.append(t)
        iterations += 1
        s = _solve(chol, etf, passive)
        if s[-1] <= 0.0:                   # roundoff: the entering column must grow
            passive.pop()
            chol.pop()
            rejected.add(t)
            continue
        while s and min(s) <= 0.0:         # step back to the boundary, drop zeroed columns
            if iterations >= max_iter:
                return x, passive, iterations, False
            _step_to_boundary(x, passive, s)
            chol, passive = _factor(gram, [j for j in passive if x[j] > 0.0])
            iterations += 1
            s = _solve(chol, etf, passive)
        x, w = _primal_dual(gram, etf, passive, s)
        rejected.clear()


def _initial(gram, etf, start):
    """(x, passive, chol, w) from the warm start if its least squares is positive, else from x = 0."""
    if start:
        chol, passive = _factor(gram, start)
        s = _solve(chol, etf, passive)
        if passive and min(s) > 0.0:
            x, w = _primal_dual(gram, etf, passive, s)
            return x, passive, chol, w
    return [0.0] * len(etf), [], [], list(etf)


def _primal_dual(gram, etf, passive, s):
    """x with x[passive] = s, 0 elsewhere, and the dual w = E^T f - E^T E x."""
    x = [0.0] * len(etf)
    w = etf
    for j, value in zip(passive, s):
        x[j] = value
        w = [wi - g * value for wi, g in zip(w, gram[j])]
    return x, w


def solve_subset(gram: list, rhs: list, indices: list):
    """Solves gram[indices, indices] s = rhs[indices] by Cholesky, skipping dependent indices.

    Returns (s, kept): the solution for the kept indices, in their order."""
    chol, kept = _factor(gram, indices)
    return _solve(chol, rhs, kept), kept


def _entering(w, gram, dual_tol2, passive, rejected):
    """Index of the largest dual component w_j > DUAL_TOL ||e_j|| ||f|| outside the passive set."""
    best, best_w = None, 0.0
    for j, wj in enumerate(w):
        if wj > best_w and wj * wj > dual_tol2 * gram[j][j] and j not in passive and j not in rejected:
            best, best_w = j, wj
    return best


def _step_to_boundary(x, passive, s):
    """x <- x + alpha (s - x) with the largest alpha keeping x >= 0; the blocking entries become 0."""
    alpha, blocking = min((x[j] / (x[j] - sj), j) for j, sj in zip(passive, s) if sj <= 0.0)
    for j, sj in zip(passive, s):
        x[j] += alpha * (sj - x[j])
        if x[j] <= 0.0:
            x[j] = 0.0
    x[blocking] = 0.0


def _append(chol, gram, passive, t) -> bool:
    """Grows the Cholesky factor of gram[passive, passive] by column t; False if t is dependent."""
    row = gram[t]
    l: list[float] = []
    d2 = row[t]
    for i, li in enumerate(chol):
        acc = row[passive[i]]
        for k in range(i):
            acc -= li[k] * l[k]
        acc /= li[i]
        l.append(acc)
        d2 -= acc * acc
    if d2 <= RANK_TOL * row[t]:
        return False
    l.append(math.sqrt(d2))
    chol.append(l)
    return True


def _factor(gram, passive):
    """Cholesky factor of gram[passive, passive], rebuilt, and the passive columns kept."""
    chol, kept = [], []
    for t in passive:
        if _append(chol, gram, kept, t):
            kept.append(t)
    return chol, kept


def _solve(chol, rhs, indices):
    """(L L^T) s = rhs[indices] by forward and back substitution."""
    n = len(chol)
    s = [0.0] * n
    for i in range(n):
        acc = rhs[indices[i]]
        li = chol[i]
        for k in range(i):
            acc -= li[k] * s[k]
        s[i] = acc / li[i]
    for i in range(n - 1, -1, -1):
        acc = s[i]
        for k in range(i + 1, n):
            acc -= chol[k][i] * s[k]
        s[i] = acc / chol[i][i]
    return s
