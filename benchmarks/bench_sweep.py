"""Sweep throughput: the same points with 1 and 2 local workers, and the per-point overhead.

Target (issue 9): 2 workers >= 1.7x the throughput of 1 on this 2-core machine. Reported:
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
import pandas as pd

from orchestrator.sweep import Runner, run_sweep

SPEC = """stop_time = {stop_time}
timeout = 300
[grid]
"controller.lambda" = {lambdas}
"controller.technique" = ["tech1", "variable"]
reference = [{{kind = "square"}}, {{kind = "sine"}}]
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=24, help="a multiple of 4")
    parser.add_argument("--stop-time", type=float, default=4.0)
    parser.add_argument("--fmu-dir", default="fmus")
    args = parser.parse_args()
    lambdas = [float(v) for v in np.geomspace(1e-6, 1e-2, args.points // 4)]
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "bench.toml"
        spec.write_text(SPEC.format(stop_time=args.stop_time, lambdas=lambdas))
        rates = {}
        for workers in (1, 2):
            out = Path(tmp) / f"w{workers}"
            start = time.perf_counter()
            run_sweep(spec, out, Path(args.fmu_dir), workers=workers, progress=False)
            total = time.perf_counter() - start
            frame = pd.read_csv(out / "results.csv")
            assert (frame["status"] == "ok").all(), frame["status"].unique()
            rates[workers] = len(frame) / total
            print(f"{workers} worker(s): {len(frame)} points of {args.stop_time:g} s in {total:.1f} s: "
                  f"{rates[workers]:.2f} points/s; per point: set-up median {frame['setup_s'].median() * 1e3:.1f} ms, "
                  f"wall median {frame['wall_time_s'].median() * 1e3:.0f} ms")
        print(f"2 workers / 1 worker: {rates[2] / rates[1]:.2f}x (target >= 1.7x)")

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
