"""Agreement of the QP solvers of eq. (6): ldp vs cvxpy vs the `daqp` package.

Runs >= 10,000 QPs (random and MPC-shaped: active, degenerate and infeasible
cases, and optionally problems recorded from closed-loop runs), prints counts per
category, the largest relative difference ||dv|| / max(1, ||v||) and the
infeasibility agreement, and exits non-zero on any disagreement.

Run: /tmp/venv/bin/python benchmarks/qp_agreement.py [--count 10000] [--backend CLARABEL]
                                                    [--recorded FILE.npz]
A recorded file has keys Gamma (p x n), b (K x p), S (K x m_max x n), h (K x m_max)
and m (K,), the number of valid rows of each problem.

The problem generators below are also used by bench_qp.py and tests/test_qp.py.
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import numpy as np

from controller_fmu.qp import DEFAULT_CVXPY_BACKEND, make_qp_solver

TS, N1, N2, NU = 0.01, 2, 20, 2
TAU_MAX = np.array([200.0, 100.0])
AGREEMENT_TOL = 1e-6


def mpc_gamma(lam: float, ts: float = TS, n1: int = N1, n2: int = N2, nu: int = NU) -> np.ndarray:
    """Gamma = [H; sqrt(lambda) I] of eq. (6) for the discretized double integrators (22)."""
    eye, zero = np.eye(2), np.zeros((2, 2))
    ad = np.block([[eye, ts * eye], [zero, eye]])
    bd = np.vstack([ts ** 2 / 2 * eye, ts * eye])
    c = np.hstack([eye, zero])
    H = np.zeros((2 * (n2 - n1 + 1), 2 * nu))
    for row, j in enumerate(range(n1, n2 + 1)):
        for col, i in enumerate(range(1, nu + 1)):
            if j >= i:
                H[2 * row:2 * row + 2, 2 * col:2 * col + 2] = c @ np.linalg.matrix_power(ad, j - i) @ bd
    return np.vstack([H, np.sqrt(lam) * np.eye(2 * nu)])


def inertia(d: float) -> np.ndarray:
    """beta(x): the arm's inertia matrix (18) at q1 - q2 = d."""
    h12 = 2.5 * np.cos(d)
    return np.array([[8.333, h12], [h12, 1.667]])


def mpc_b(rng, p: int, n: int) -> np.ndarray:
    """b = [r - f; 0] of eq. (6) with a tracking error of 0.01 .. 2 rad, growing over the horizon."""
    error = rng.choice([-1.0, 1.0], 2) * 10 ** rng.uniform(-2, np.log10(2), 2)
    rows = (p - n) // 2
    ramp = np.linspace(rng.uniform(0.3, 1.0), 1.0, rows)[:, None]
    return np.concatenate([(ramp * error).ravel(), np.zeros(n)])


def torque_rows(rng, nu: int = NU):
    """The torque polytope at a random state: q1 - q2 uniform, |alpha| <= 150."""
    return torque_rows_at(rng.uniform(-np.pi, np.pi), rng.uniform(-150, 150, (nu, 2)))


def torque_rows_at(d: float, alphas: np.ndarray):
    """tau_lb - alpha_j <= beta v_j <= tau_ub - alpha_j for every move j (rows of alphas), as S v >= h."""
    nu = len(alphas)
    S, h = np.zeros((4 * nu, 2 * nu)), np.zeros(4 * nu)
    beta = inertia(d)
    for j, alpha in enumerate(alphas):
        S[4 * j:4 * j + 2, 2 * j:2 * j + 2] = beta
        S[4 * j + 2:4 * j + 4, 2 * j:2 * j + 2] = -beta
        h[4 * j:4 * j + 2] = -TAU_MAX - alpha
        h[4 * j + 2:4 * j + 4] = alpha - TAU_MAX
    return S, h


def box_rows(rng, nu: int = NU):
    """lo <= v <= hi as rows +-I."""
    n = 2 * nu
    lo = rng.uniform(-100, 50, n)
    hi = lo + rng.uniform(1, 100, n)
    return np.vstack([np.eye(n), -np.eye(n)]), np.concatenate([lo, -hi])


def random_gamma(rng, n: int = 4) -> np.ndarray:
    """A random full-column-rank Gamma with column scales 10^-1.5 .. 10^1.5."""
    return rng.normal(size=(n + rng.integers(0, 10), n)) @ np.diag(10 ** rng.uniform(-1.5, 1.5, n))


def random_rows(rng, Gamma, max_rows: int):
    """b, and S, h feasible at a random point (half the rows tight there), for a random Gamma."""
    p, n = Gamma.shape
    m = rng.integers(1, max_rows + 1)
    S = rng.normal(size=(m, n))
    v_feasible = rng.normal(size=n)
    h = S @ v_feasible - rng.uniform(0, 1, m) * (rng.random(m) < 0.5)
    b = Gamma @ (v_feasible + 3 * rng.normal(size=n)) + rng.normal(size=p)
    return b, S, h


def mpc_rows(rng, Gamma):
    """b = [r - f; 0] and the torque polytope or a box, the rows of the last moves maybe dropped."""
    p, n = Gamma.shape
    S, h = box_rows(rng) if rng.random() < 0.3 else torque_rows(rng)
    m = rng.integers(1, len(h) + 1)
    return mpc_b(rng, p, n), S[:m], h[:m]


def degenerate(rng, S, h):
    """Adds a duplicated row, a parallel row (scaled, another offset) or an equality-like pair."""
    kind = rng.integers(3)
    i = rng.integers(len(h))
    if kind == 0:
        return np.vstack([S, S[i]]), np.append(h, h[i])
    if kind == 1:
        scale = rng.uniform(0.1, 10)
        return np.vstack([S, scale * S[i]]), np.append(h, scale * h[i] - rng.uniform(0, 1) * abs(h[i]))
    return np.vstack([S, -S[i]]), np.append(h, -h[i])


def make_infeasible(rng, S, h):
    """Adds two rows that contradict each other: s v >= gap and -s v >= 0."""
    s = rng.normal(size=S.shape[1]) * 10 ** rng.uniform(-1, 2)
    return np.vstack([S, s, -s]), np.append(h, [rng.uniform(0.1, 10), 0.0])


def make_inactive(rng, S, h, v0):
    """Moves h so that the unconstrained minimum v0 satisfies every row."""
    return S, np.minimum(h, S @ v0 - rng.uniform(0, 1, len(h)))


MAX_CONSTRAINTS = 4 * NU + 2      # the controller's rows, plus two for the degenerate and infeasible cases
CATEGORIES = ("random", "mpc", "mpc-inactive", "mpc-degenerate", "mpc-infeasible", "random-infeasible")


def problems(rng, count: int, per_gamma: int = 100, lambdas=(1e-6, 1e-4, 1e-2, 1e-1)):
    """Yields (category, Gamma, b, S, h), `per_gamma` problems in a row for each Gamma."""
    k = 0
    while k < count:
        mpc = (k // per_gamma) % 2 == 0
        Gamma = mpc_gamma(lambdas[(k // per_gamma // 2) % len(lambdas)]) if mpc else random_gamma(rng)
        v0_map = np.linalg.pinv(Gamma)
        for _ in range(min(per_gamma, count - k)):
            k += 1
            category = CATEGORIES[rng.integers(1, 5)] if mpc else CATEGORIES[5 * int(rng.random() < 0.1)]
            b, S, h = mpc_rows(rng, Gamma) if mpc else random_rows(rng, Gamma, 4 * NU)
            if category == "mpc-inactive":
                S, h = make_inactive(rng, S, h, v0_map @ b)
            elif category == "mpc-degenerate":
                S, h = degenerate(rng, S, h)
            elif category.endswith("infeasible"):
                S, h = make_infeasible(rng, S, h)
            yield category, Gamma, b, S, h


def recorded_problems(path: Path):
    """(category, Gamma, b, S, h) of the problems in a recorded .npz file."""
    data = np.load(path)
    Gamma = data["Gamma"]
    for b, S, h, m in zip(data["b"], data["S"], data["h"], data["m"]):
        yield f"recorded ({path.stem})", Gamma, b, S[:m], h[:m]


def reference_solve(Gamma, b, S, h):
    """(v, status) of eq. (6) by the daqp package: min 1/2 v' Gamma'Gamma v - (Gamma'b)' v, S v >= h."""
    import daqp
    v, _, exitflag, _ = daqp.solve(Gamma.T @ Gamma, -Gamma.T @ b, S, np.full(len(h), 1e30), h)
    return v, {1: "optimal", -1: "infeasible"}.get(exitflag, "error")


def relative_difference(v, w) -> float:
    return float(np.linalg.norm(v - w) / max(1.0, np.linalg.norm(w)))


class Agreement:
    """Counts and worst differences of ldp, cvxpy and daqp over a stream of problems."""

    def __init__(self, backend: str):
        self.backend = backend
        self.counts = Counter()
        self.statuses = Counter()
        self.worst = {"ldp-daqp": 0.0, "cvxpy-daqp": 0.0, "ldp-cvxpy": 0.0}
        self.failures = []
        self._solvers = {}

    def _solvers_for(self, Gamma):
        key = Gamma.tobytes()
        if key not in self._solvers:
            self._solvers = {key: (make_qp_solver("ldp", Gamma, MAX_CONSTRAINTS),
                                   make_qp_solver("cvxpy", Gamma, MAX_CONSTRAINTS, self.backend))}
        return self._solvers[key]

    def check(self, category, Gamma, b, S, h) -> None:
        ldp, cvx = self._solvers_for(Gamma)
        results = {"ldp": ldp.solve(b, S, h), "cvxpy": cvx.solve(b, S, h)}
        v_ref, status_ref = reference_solve(Gamma, b, S, h)
        statuses = (results["ldp"].status, results["cvxpy"].status, status_ref)
        self.counts[category] += 1
        self.statuses[statuses] += 1
        if statuses == ("optimal",) * 3:
            pairs = {"ldp-daqp": (results["ldp"].v, v_ref), "cvxpy-daqp": (results["cvxpy"].v, v_ref),
                     "ldp-cvxpy": (results["ldp"].v, results["cvxpy"].v)}
            differences = {name: relative_difference(*pair) for name, pair in pairs.items()}
            for name, difference in differences.items():
                self.worst[name] = max(self.worst[name], difference)
            if max(differences.values()) > AGREEMENT_TOL:
                self.failures.append((category, differences))
        elif len(set(statuses)) > 1 or category.endswith("infeasible") != (statuses[0] == "infeasible"):
            self.failures.append((category, statuses))

    def report(self) -> None:
        print(f"problems per category (cvxpy backend {self.backend}):")
        for category, count in sorted(self.counts.items()):
            print(f"  {category:<20} {count:6d}")
        print("statuses (ldp, cvxpy, daqp):")
        for statuses, count in sorted(self.statuses.items()):
            print(f"  {'/'.join(statuses):<32} {count:6d}")
        infeasible = {"both": 0, "only ldp": 0, "only cvxpy": 0}
        for (ldp, cvx, _), count in self.statuses.items():
            key = {(True, True): "both", (True, False): "only ldp", (False, True): "only cvxpy"}.get(
                (ldp == "infeasible", cvx == "infeasible"))
            if key:
                infeasible[key] += count
        print("infeasible (ldp, cvxpy): " + ", ".join(f"{key} {count}" for key, count in infeasible.items()))
        for name, worst in self.worst.items():
            print(f"max relative difference {name}: {worst:.2e}")
        print(f"disagreements (> {AGREEMENT_TOL:g} or status): {len(self.failures)}")
        for failure in self.failures[:10]:
            print("  ", failure)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=10000)
    parser.add_argument("--backend", default=DEFAULT_CVXPY_BACKEND)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--recorded", type=Path, action="append", default=[],
                        help="a file of problems recorded from closed loops (benchmarks/record_qps.py); repeatable")
    args = parser.parse_args(argv)
    agreement = Agreement(args.backend)
    streams = [problems(np.random.default_rng(args.seed), args.count)]
    streams += [recorded_problems(path) for path in args.recorded]
    for stream in streams:
        for problem in stream:
            agreement.check(*problem)
    agreement.report()
    return 1 if agreement.failures else 0


if __name__ == "__main__":
    sys.exit(main())
