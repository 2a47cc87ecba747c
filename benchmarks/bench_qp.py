"""QP solve times of eq. (6) on MPC-shaped problems: ldp vs daqp vs cvxpy (each backend), side by side.

Problems of the MPC (N1=2, N2=20, Nu=2, lambda=1e-4, exact torque polytope, 8 rows):
"free" where the unconstrained minimum is feasible, "active" (random, so the ldp
warm start from the previous active set rarely helps) where constraints bind, and
"active, drifting", a slowly varying closed-loop-like sequence. Prints medians and
p99 (interleaved), the ratios ldp / daqp and cvxpy / ldp.
No targets here (retired: "ldp median <= 20 us active, <= 5 us free", times on one machine rather than
ratios, set for the Python LDP before the compiled step took its place in the FMU; `twolink bench` holds
the targets, ratios to floors measured in the same run).
Run: .venv/bin/python benchmarks/bench_qp.py [--repeats 5000] [--cvxpy-repeats 300]
"""
from __future__ import annotations

import argparse
import itertools
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from qp_agreement import make_inactive, mpc_gamma, mpc_v0, torque_moves, torque_moves_at  # noqa: E402
from orchestrator.bench.timing import interleaved, report  # noqa: E402

from controller_fmu.qp import cvxpy_backends, make_qp_solver  # noqa: E402


def problem_sets(Gamma, count: int = 200, seed: int = 0) -> dict:
    """{"free": [...], "active": [...], "active, drifting": [...]} lists of (v0, moves)."""
    rng = np.random.default_rng(seed)
    ldp = make_qp_solver("ldp", Gamma)
    free, active = [], []
    while len(free) < count or len(active) < count:
        v0, moves = mpc_v0(rng, Gamma), torque_moves(rng)
        if ldp.solve(v0, moves).iterations and len(active) < count:
            active.append((v0, moves))
        elif len(free) < count:
            free.append((v0, make_inactive(rng, moves, v0)))
    return {"free": free, "active": active, "active, drifting": drifting(Gamma, count)}


def drifting(Gamma, count: int) -> list:
    """A closed-loop-like sequence: tracking error, q1 - q2 and alpha change a little from step to step,
    so the active set mostly repeats (what the ldp warm start is for)."""
    p, n = Gamma.shape
    v0_map = np.linalg.pinv(Gamma)
    problems = []
    for k in range(count):
        error = np.array([1.5 * np.cos(0.02 * k), -0.8 * np.sin(0.03 * k)])
        v0 = v0_map @ np.concatenate([np.tile(error, (p - n) // 2), np.zeros(n)])
        alphas = np.array([[120 * np.sin(0.01 * k), -60 * np.cos(0.01 * k)]] * 2)
        problems.append((v0.tolist(), torque_moves_at(0.5 + 0.01 * k, alphas)))
    return problems


def caller(solver, problems):
    cycle = itertools.cycle(problems)
    return lambda: solver.solve(*next(cycle))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5000)
    parser.add_argument("--cvxpy-repeats", type=int, default=300)
    args = parser.parse_args(argv)
    Gamma = mpc_gamma(1e-4)
    sets = problem_sets(Gamma)
    ldp, daqp = make_qp_solver("ldp", Gamma), make_qp_solver("daqp", Gamma)
    cvxpy_solvers = {backend: make_qp_solver("cvxpy", Gamma, backend) for backend in cvxpy_backends()}
    medians = {}
    for kind, problems in sets.items():
        ldp_times = interleaved({f"ldp, {kind}": caller(ldp, problems), f"daqp, {kind}": caller(daqp, problems)},
                                args.repeats)
        cvxpy_times = interleaved({f"cvxpy {backend}, {kind}": caller(solver, problems)
                                   for backend, solver in cvxpy_solvers.items()}, args.cvxpy_repeats)
        print(f"{kind} problems ({len(problems)} of them, cycled):")
        report({**ldp_times, **cvxpy_times})
        medians[kind] = np.median(ldp_times[f"ldp, {kind}"])
        for name, statistic in (("median", np.median), ("p99", lambda t: np.percentile(t, 99))):
            print(f"  ratio ldp / daqp ({name}): "
                  f"{statistic(ldp_times[f'ldp, {kind}']) / statistic(ldp_times[f'daqp, {kind}']):.2f}")
        for name, times in cvxpy_times.items():
            print(f"  ratio {name} / ldp: {np.median(times) / medians[kind]:.0f}")

if __name__ == "__main__":
    main()
