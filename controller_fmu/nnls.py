"""Lawson-Hanson non-negative least squares: min ||E x - f|| subject to x >= 0.

Lawson & Hanson, "Solving Least Squares Problems", ch. 23, algorithm NNLS (ref. [3]
of the paper); the controller uses it to solve the LDP of eq. (6), see qp.py.

The controller's problems are tiny (E is 5 x m, m <= 8), so the algorithm works on
the Gram matrix E^T E in plain Python floats: numpy's per-call overhead (1-2 us per
call here) is larger than the arithmetic at these sizes. Measured on this machine
for an LDP of the MPC with 2 active constraints (m = 8): this Gram version about
4 us; the same algorithm with numpy arrays (np.linalg.solve on the passive set,
E.T @ r for the dual) about 45 us. The passive-set least squares is a Cholesky
factorization of the passive block of E^T E, grown by one column per step (a
column numerically dependent on the passive ones is rejected, Lawson & Hanson's
guard) and rebuilt when columns leave.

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


def nnls_gram(gram: list, etf: list, fnorm: float, max_iter: int | None = None):
    """NNLS given gram = E^T E (m lists of m floats), etf = E^T f and fnorm = ||f||.

    Returns (x, passive, iterations, converged): x the solution as a list, passive the
    indices with x > 0 (in the order they entered).
    """
    m = len(etf)
    max_iter = 3 * m + 10 if max_iter is None else max_iter
    thresholds = [DUAL_TOL * fnorm * math.sqrt(gram[j][j]) for j in range(m)]
    x = [0.0] * m
    passive, chol = [], []
    w = list(etf)                          # dual vector E^T (f - E x)
    rejected = set()
    iterations = 0
    while True:
        t = _entering(w, thresholds, passive, rejected)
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
        while min(s) <= 0.0:               # step back to the boundary, drop zeroed columns
            if iterations >= max_iter:
                return x, passive, iterations, False
            _step_to_boundary(x, passive, s)
            chol, passive = _factor(gram, [j for j in passive if x[j] > 0.0])
            iterations += 1
            s = _solve(chol, etf, passive)
        x = [0.0] * m
        for j, value in zip(passive, s):
            x[j] = value
        w = [e - sum(row[i] * x[i] for i in passive) for e, row in zip(etf, gram)]
        rejected.clear()


def solve_subset(gram: list, rhs: list, indices: list):
    """Solves gram[indices, indices] s = rhs[indices] by Cholesky, skipping dependent indices.

    Returns (s, kept): the solution for the kept indices, in their order."""
    chol, kept = _factor(gram, indices)
    return _solve(chol, rhs, kept), kept


def _entering(w, thresholds, passive, rejected):
    """Index of the largest dual component above its threshold outside the passive set."""
    best, best_w = None, 0.0
    for j, (wj, thr) in enumerate(zip(w, thresholds)):
        if wj > thr and wj > best_w and j not in passive and j not in rejected:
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
    l = []
    for i, li in enumerate(chol):
        l.append((row[passive[i]] - sum(a * b for a, b in zip(li, l))) / li[i])
    d2 = row[t] - sum(a * a for a in l)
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


def _solve(chol, etf, passive):
    """Least squares on the passive columns: (L L^T) s = etf[passive]."""
    y = []
    for i, li in enumerate(chol):
        y.append((etf[passive[i]] - sum(a * b for a, b in zip(li, y))) / li[i])
    s = [0.0] * len(y)
    for i in range(len(y) - 1, -1, -1):
        s[i] = (y[i] - sum(chol[k][i] * s[k] for k in range(i + 1, len(y)))) / chol[i][i]
    return s
