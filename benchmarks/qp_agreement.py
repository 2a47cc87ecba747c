"""Agreement of the QP solvers of eq. (6): every registered solver (controller_fmu.qp.QP_SOLVERS) vs DAQP.

Runs >= 10,000 QPs of the solvers' one contract, (v0, moves) (random and MPC-shaped:
active, degenerate and infeasible cases, and optionally problems recorded from
closed-loop runs), prints counts per category, the largest relative difference
||dv|| / max(1, ||v||) of each solver from the reference (the daqp package on the
one-sided rows S v >= h, built here independently of controller_fmu.qp), the
infeasibility agreement, and exits non-zero on any disagreement.

Run: .venv/bin/python benchmarks/qp_agreement.py [--count 10000] [--backend CLARABEL]
                                                [--recorded FILE.npz]
A recorded file (benchmarks/record_qps.py) has keys Gamma (p x n), v0 (K x n), M (K x n/2 x 2 x 2),
lower and upper (K x n/2 x 2), and moves (K,), the number of constrained moves of each problem.

The problem generators below are also used by bench_qp.py and tests/core/test_qp.py.
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import numpy as np

from controller_fmu.mappings import IDENTITY, MoveConstraints, admits
from controller_fmu.qp import DEFAULT_CVXPY_BACKEND, QP_SOLVERS, make_qp_solver

TS, N1, N2, NU = 0.01, 2, 20, 2
TAU_MAX = np.array([200.0, 100.0])
AGREEMENT_TOL = 1e-6
FEASIBILITY_TOL = 1e-7  # a solution may violate a bound by this much, relative to 1 + |bound|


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


def inertia(d: float) -> tuple:
    """beta(x): the arm's inertia matrix (18) at q1 - q2 = d, as a nested tuple."""
    h12 = 2.5 * np.cos(d)
    return (8.333, h12), (h12, 1.667)


def mpc_b(rng, p: int, n: int) -> np.ndarray:
    """b = [r - f; 0] of eq. (6) with a tracking error of 0.01 .. 2 rad, growing over the horizon."""
    error = rng.choice([-1.0, 1.0], 2) * 10 ** rng.uniform(-2, np.log10(2), 2)
    rows = (p - n) // 2
    ramp = np.linspace(rng.uniform(0.3, 1.0), 1.0, rows)[:, None]
    return np.concatenate([(ramp * error).ravel(), np.zeros(n)])


def mpc_v0(rng, Gamma) -> list:
    """The unconstrained minimum Gamma^+ b of an MPC-shaped b (mpc_b)."""
    return np.linalg.lstsq(Gamma, mpc_b(rng, *Gamma.shape), rcond=None)[0].tolist()


def torque_moves(rng, nu: int = NU) -> list:
    """The torque polytope at a random state: q1 - q2 uniform, |alpha| <= 150."""
    return torque_moves_at(rng.uniform(-np.pi, np.pi), rng.uniform(-150, 150, (nu, 2)))


def torque_moves_at(d: float, alphas) -> list:
    """tau_lb - alpha_j <= beta v_j <= tau_ub - alpha_j for every move j (rows of alphas)."""
    return [MoveConstraints(inertia(d), tuple(-TAU_MAX - alpha), tuple(TAU_MAX - alpha)) for alpha in alphas]


def box_moves(rng, nu: int = NU) -> list:
    """lo <= v_j <= hi for every move j."""
    lo = rng.uniform(-100, 50, (nu, 2))
    hi = lo + rng.uniform(1, 100, (nu, 2))
    return [MoveConstraints(IDENTITY, tuple(low), tuple(high)) for low, high in zip(lo, hi)]


def random_gamma(rng, n: int = 2 * NU) -> np.ndarray:
    """A random full-column-rank Gamma with column scales 10^-1.5 .. 10^1.5."""
    return rng.normal(size=(n + rng.integers(0, 10), n)) @ np.diag(10 ** rng.uniform(-1.5, 1.5, n))


def random_moves(rng, Gamma):
    """v0, and 1 .. n/2 moves with random M feasible at a random point (half the rows tight there on one side;
    equality rows are the degenerate case's)."""
    n = Gamma.shape[1]
    v_feasible = rng.normal(size=n)
    moves = []
    for j in range(rng.integers(1, n // 2 + 1)):
        M = rng.normal(size=(2, 2))
        at = M @ v_feasible[2 * j:2 * j + 2]
        slack = rng.uniform(0.01, 1, (2, 2))
        slack[rng.integers(2, size=2), [0, 1]] *= rng.random(2) < 0.5  # row i tight on one side, or neither
        moves.append(MoveConstraints(tuple(map(tuple, M)), tuple(at - slack[0]), tuple(at + slack[1])))
    return (v_feasible + 3 * rng.normal(size=n)).tolist(), moves


def mpc_moves(rng, Gamma):
    """v0 of an MPC-shaped b and the torque polytope or a box, the constraints of the last moves maybe dropped."""
    moves = box_moves(rng) if rng.random() < 0.3 else torque_moves(rng)
    return mpc_v0(rng, Gamma), moves[:rng.integers(1, len(moves) + 1)]


def _replace(rng, moves, M, lower, upper):
    """moves with a random one replaced by (M, lower, upper), each a function of the replaced move."""
    i = rng.integers(len(moves))
    move = moves[i]
    return moves[:i] + [MoveConstraints(M(move), lower(move), upper(move))] + moves[i + 1:]


def degenerate(rng, moves):
    """A move with a duplicated row, a parallel row (scaled, a tighter upper bound) or an equality row."""
    kind, k, cut = rng.integers(3), rng.uniform(0.1, 10), rng.uniform(0, 0.5)
    if kind == 0:
        return _replace(rng, moves, lambda m: (m.M[0], m.M[0]), lambda m: (m.lower[0],) * 2,
                        lambda m: (m.upper[0],) * 2)
    if kind == 1:
        return _replace(rng, moves, lambda m: (m.M[0], tuple(k * a for a in m.M[0])),
                        lambda m: (m.lower[0], k * m.lower[0]),
                        lambda m: (m.upper[0], k * (m.upper[0] - cut * (m.upper[0] - m.lower[0]))))
    return _replace(rng, moves, lambda m: m.M, lambda m: m.lower, lambda m: (m.lower[0], m.upper[1]))


def make_infeasible(rng, moves):
    """A move with an empty row (lower > upper) or two parallel rows with disjoint ranges."""
    gap, k = rng.uniform(0.1, 10), rng.uniform(0.1, 10)
    if rng.random() < 0.5:
        return _replace(rng, moves, lambda m: m.M, lambda m: (m.upper[0] + gap, m.lower[1]), lambda m: m.upper)
    return _replace(rng, moves, lambda m: (m.M[0], tuple(k * a for a in m.M[0])),
                    lambda m: (m.lower[0], k * (m.upper[0] + gap)), lambda m: (m.upper[0], k * (m.upper[0] + 2 * gap)))


def make_inactive(rng, moves, v0):
    """The moves widened so that the unconstrained minimum v0 satisfies every bound."""
    widened = []
    for j, (M, lower, upper) in enumerate(moves):
        at = np.array(M) @ v0[2 * j:2 * j + 2]
        widened.append(MoveConstraints(M, tuple(np.minimum(lower, at - rng.uniform(0, 1, 2))),
                                       tuple(np.maximum(upper, at + rng.uniform(0, 1, 2)))))
    return widened


CATEGORIES = ("random", "mpc", "mpc-inactive", "mpc-degenerate", "mpc-infeasible", "random-infeasible")


def problems(rng, count: int, per_gamma: int = 100, lambdas=(1e-6, 1e-4, 1e-2, 1e-1)):
    """Yields (category, Gamma, v0, moves), `per_gamma` problems in a row for each Gamma."""
    k = 0
    while k < count:
        mpc = (k // per_gamma) % 2 == 0
        Gamma = mpc_gamma(lambdas[(k // per_gamma // 2) % len(lambdas)]) if mpc else random_gamma(rng)
        for _ in range(min(per_gamma, count - k)):
            k += 1
            category = CATEGORIES[rng.integers(1, 5)] if mpc else CATEGORIES[5 * int(rng.random() < 0.1)]
            v0, moves = mpc_moves(rng, Gamma) if mpc else random_moves(rng, Gamma)
            if category == "mpc-inactive":
                moves = make_inactive(rng, moves, v0)
            elif category == "mpc-degenerate":
                moves = degenerate(rng, moves)
            elif category.endswith("infeasible"):
                moves = make_infeasible(rng, moves)
            yield category, Gamma, v0, moves


def recorded_problems(path: Path):
    """(category, Gamma, v0, moves) of the problems in a recorded .npz file."""
    data = np.load(path)
    Gamma = data["Gamma"]
    for v0, M, lower, upper, count in zip(data["v0"], data["M"], data["lower"], data["upper"], data["moves"]):
        moves = [MoveConstraints(tuple(map(tuple, Mj)), tuple(lo), tuple(hi))
                 for Mj, lo, hi in zip(M[:count].tolist(), lower[:count].tolist(), upper[:count].tolist())]
        yield f"recorded ({path.stem})", Gamma, v0.tolist(), moves


def reference_solve(Gamma, v0, moves):
    """(v, status) of eq. (6) by the daqp package: min 1/2 v' Gamma'Gamma v - (Gamma'Gamma v0)' v subject to
    the one-sided rows [M_j; -M_j] v_j >= [lower_j; -upper_j], built here."""
    import daqp
    n = Gamma.shape[1]
    S, h = np.zeros((4 * len(moves), n)), np.zeros(4 * len(moves))
    for j, (M, lower, upper) in enumerate(moves):
        S[4 * j:4 * j + 2, 2 * j:2 * j + 2], S[4 * j + 2:4 * j + 4, 2 * j:2 * j + 2] = M, -np.array(M)
        h[4 * j:4 * j + 2], h[4 * j + 2:4 * j + 4] = lower, -np.array(upper)
    hessian = Gamma.T @ Gamma
    v, _, exitflag, _ = daqp.solve(hessian, -hessian @ v0, S, np.full(len(h), 1e30), h)
    return v, {1: "optimal", -1: "infeasible"}.get(exitflag, "error")


def feasible(v, moves, tol: float = FEASIBILITY_TOL) -> bool:
    """Whether v satisfies every move's constraints to tol (1 + |bound|)."""
    return all(admits(move, v[2 * j:2 * j + 2], tol) for j, move in enumerate(moves))


def relative_difference(v, w) -> float:
    v, w = np.asarray(v), np.asarray(w)
    return float(np.linalg.norm(v - w) / max(1.0, np.linalg.norm(w)))


def solvers_for(Gamma, backend: str | None = None) -> dict:
    """Every registered solver for Gamma; the cvxpy one with this backend (None: its default)."""
    return {name: make_qp_solver(name, Gamma, backend if solver.has_backend else None)
            for name, solver in QP_SOLVERS.items()}


class Agreement:
    """Counts and worst differences of every registered solver from the reference over a stream of problems."""

    def __init__(self, backend: str):
        self.backend = backend
        self.counts = Counter()
        self.statuses = Counter()
        self.worst = dict.fromkeys(QP_SOLVERS, 0.0)
        self.failures = []
        self._solvers = {}

    def _solvers_for(self, Gamma):
        key = Gamma.tobytes()
        if key not in self._solvers:
            self._solvers = {key: solvers_for(Gamma, self.backend)}
        return self._solvers[key]

    def check(self, category, Gamma, v0, moves) -> None:
        results = {name: solver.solve(v0, moves) for name, solver in self._solvers_for(Gamma).items()}
        v_ref, status_ref = reference_solve(Gamma, v0, moves)
        statuses = tuple(result.status for result in results.values()) + (status_ref,)
        self.counts[category] += 1
        self.statuses[statuses] += 1
        if set(statuses) == {"optimal"}:
            differences = {name: relative_difference(result.v, v_ref) for name, result in results.items()}
            for name, difference in differences.items():
                self.worst[name] = max(self.worst[name], difference)
            infeasible = [name for name, result in results.items() if not feasible(result.v, moves)]
            if max(differences.values()) > AGREEMENT_TOL or infeasible:
                self.failures.append((category, differences, infeasible))
        elif len(set(statuses)) > 1 or category.endswith("infeasible") != (statuses[0] == "infeasible"):
            self.failures.append((category, statuses))

    def report(self) -> None:
        print(f"problems per category (cvxpy backend {self.backend}):")
        for category, count in sorted(self.counts.items()):
            print(f"  {category:<20} {count:6d}")
        print(f"statuses ({', '.join(QP_SOLVERS)}, reference):")
        for statuses, count in sorted(self.statuses.items()):
            print(f"  {'/'.join(statuses):<44} {count:6d}")
        for name, worst in self.worst.items():
            print(f"max relative difference {name} - reference: {worst:.2e}")
        print(f"disagreements (> {AGREEMENT_TOL:g}, infeasible solution or status): {len(self.failures)}")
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
