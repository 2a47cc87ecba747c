"""Sweep throughput: the same points with 1 and 2 local workers, and the per-point overhead.

Target (issue 20): 2 workers >= 1.8x the throughput of 1 on this 2-core machine. Reported:
- throughput, points/s, over the whole run (runner start-up included) and in steady state (from
  the first finished point to the last);
- runner start-up (interpreter, imports, first FMU load), s;
- per-point set-up inside a runner (FMU extraction into TMPDIR, instantiation, parameters,
  initialization; `setup_s` of the results), with TMPDIR on tmpfs (what the sweep uses) and on disk;
- the rest of a point (the 1000 co-simulation steps and the metrics).
Run: .venv/bin/python benchmarks/bench_sweep.py [--points 24] [--stop-time 4] (needs fmus/, 'twolink build')
"""
import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from orchestrator.bench.suite import sweep_throughput
from orchestrator.studies.sweep.local import Runner


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=24, help="a multiple of 4")
    parser.add_argument("--stop-time", type=float, default=4.0)
    parser.add_argument("--fmu-dir", default="fmus")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        rates = {}
        for workers in (1, 2):
            run = sweep_throughput(Path(args.fmu_dir), Path(tmp), workers, args.points, args.stop_time)
            rates[workers] = run["points_per_s"]
            print(f"{workers} worker(s): {run['points']} points of {args.stop_time:g} s in {run['wall_s']:.1f} s: "
                  f"{rates[workers]:.2f} points/s; per point: set-up median {run['setup_median_ms']:.1f} ms, "
                  f"wall median {run['point_wall_median_ms']:.0f} ms")
        print(f"2 workers / 1 worker: {rates[2] / rates[1]:.2f}x (target >= 1.8x)")

        request = {"controller": {}, "plant": {}, "master": "gauss-seidel", "stop_time": 0.01}
        for label, base in (("tmpfs /dev/shm", "/dev/shm"), ("disk", tmp)):
            if not os.path.isdir(base):
                continue
            runner = Runner(Path(args.fmu_dir), scratch_base=base)
            try:
                start = time.perf_counter()
                runner.run(request, 300)
                startup = time.perf_counter() - start
                setups = [runner.run(request, 300)["setup_s"] for _ in range(20)]
            finally:
                runner.stop()
            print(f"TMPDIR on {label}: runner start-up {startup:.2f} s; per-point set-up median "
                  f"{np.median(setups) * 1e3:.1f} ms (p90 {np.percentile(setups, 90) * 1e3:.1f} ms)")


if __name__ == "__main__":
    main()
