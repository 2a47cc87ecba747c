"""Co-simulation benchmark: the paper scenario (10 s simulated, 1000 exchanges, both FMUs).

Targets: with `ldp` >= 50x faster than real time on this machine; `cvxpy`
measured in the same run; the FMU co-simulation's time over the same closed loop
in-process (no FMI), aim <= 1.5. Runs are interleaved in rounds so machine noise
hits all alike; medians over the rounds are reported.
Run: .venv/bin/python benchmarks/bench_cosim.py [--rounds 5]
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from controller_fmu.core import ControllerSettings
from controller_fmu.reference import ReferenceGenerator
from orchestrator.build import build_fmus
from orchestrator.studies.inprocess import run_in_process
from orchestrator.studies.scenario import closed_loop_system, run_closed_loop

STOP_TIME = 10.0


def timed(run) -> float:
    start = time.perf_counter()
    run()
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    fmu_dir = Path(tempfile.mkdtemp(prefix="bench_fmus_"))
    build_fmus(fmu_dir)
    runs = {}
    for solver in ("ldp", "cvxpy"):
        description = closed_loop_system(fmu_dir, reference="square", controller={"solver": solver})
        runs[f"FMUs, {solver}"] = lambda d=description: run_closed_loop(d, STOP_TIME)
        settings = ControllerSettings(solver=solver)
        runs[f"in-process, {solver}"] = lambda s=settings: run_in_process(
            s, ReferenceGenerator.default("square"), STOP_TIME)
    seconds = {name: [] for name in runs}
    for _ in range(args.rounds):
        for name, run in runs.items():
            seconds[name].append(timed(run))
    print(f"paper scenario, {STOP_TIME:g} s simulated, 1000 exchanges, {args.rounds} rounds:")
    median = {name: float(np.median(s)) for name, s in seconds.items()}
    for name, s in seconds.items():
        print(f"  {name:<20} median {median[name]:7.3f} s   max {max(s):7.3f} s   "
              f"{STOP_TIME / median[name]:7.1f}x faster than real time")
    for solver in ("ldp", "cvxpy"):
        print(f"  ratio FMUs / in-process, {solver}: {median[f'FMUs, {solver}'] / median[f'in-process, {solver}']:.2f}")
    print(f"  ratio cvxpy / ldp through the FMUs: {median['FMUs, cvxpy'] / median['FMUs, ldp']:.1f}")
    factor = STOP_TIME / median["FMUs, ldp"]
    print(f"target >= 50x real time with ldp: {'met' if factor >= 50 else 'NOT met'} ({factor:.1f}x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
