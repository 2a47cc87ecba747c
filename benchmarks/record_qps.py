"""Records the QPs (eq. 6) the controller forms in closed-loop runs, for benchmarks/qp_agreement.py.

Closed loops of the plant model and the default (ldp) controller on the default
square and sine, for several techniques and mappings, recording every QP as the
solvers' contract has it, (v0, moves) (controller_fmu.qp); one file per prediction
tail, since Gamma depends on it. The file format: benchmarks/qp_agreement.py.
Run:  .venv/bin/python benchmarks/record_qps.py --out DIR
then: .venv/bin/python benchmarks/qp_agreement.py --recorded DIR/qps_tail-zero.npz --recorded DIR/qps_tail-hold.npz
"""
import argparse
import sys
from pathlib import Path

import numpy as np

from controller_fmu.core import TAILS, ControllerSettings, FlMpcController
from controller_fmu.prediction import prediction_matrices
from controller_fmu.reference import ReferenceGenerator
from plant_fmu.plant import Plant

CASES = (("variable", "exact"), ("variable", "decoupled"), ("tech1", "exact"), ("tech1", "box"), ("tech2", "box"))


class RecordingSolver:
    """Stands in for the controller's QP solver: records every (v0, moves), then solves as the solver does."""

    def __init__(self, solver, log: list):
        self.solver, self.log = solver, log

    def solve(self, v0, moves):
        self.log.append((list(v0), list(moves)))
        return self.solver.solve(v0, moves)


def record(settings: ControllerSettings, reference: ReferenceGenerator, stop_time: float, log: list):
    controller = FlMpcController(settings)
    controller._solver = RecordingSolver(controller._solver, log)
    plant = Plant()
    for k in range(int(round(stop_time / settings.Ts))):
        out = controller.step(plant.x, reference.sample_preview(k, settings.N2, settings.Ts))
        plant.step(*out.tau, settings.Ts)


def gamma(s: ControllerSettings) -> np.ndarray:
    """Gamma = [H; sqrt(lambda) I] of eq. (6), as the controller builds it."""
    H = prediction_matrices(s.Ts, s.N1, s.N2, s.Nu, s.tail)[1]
    return np.vstack([H, np.sqrt(s.lambda_) * np.eye(2 * s.Nu)])


def save(path: Path, Gamma, log):
    """The recorded (v0, moves) as an .npz file (format: benchmarks/qp_agreement.py); unused moves are zeros."""
    K, n = len(log), Gamma.shape[1]
    M, lower, upper = np.zeros((K, n // 2, 2, 2)), np.zeros((K, n // 2, 2)), np.zeros((K, n // 2, 2))
    for i, (_, moves) in enumerate(log):
        for j, move in enumerate(moves):
            M[i, j], lower[i, j], upper[i, j] = move
    np.savez(path, Gamma=Gamma, v0=np.array([v0 for v0, _ in log]), M=M, lower=lower, upper=upper,
             moves=np.array([len(moves) for _, moves in log]))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--stop-time", type=float, default=5.0)
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for tail in TAILS:
        log = []
        for kind in ("square", "sine"):
            for technique, mapping in CASES:
                settings = ControllerSettings(technique=technique, mapping=mapping, tail=tail)
                record(settings, ReferenceGenerator.default(kind), args.stop_time, log)
        path = args.out / f"qps_tail-{tail}.npz"
        save(path, gamma(settings), log)
        print(f"wrote {path}: {len(log)} QPs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
