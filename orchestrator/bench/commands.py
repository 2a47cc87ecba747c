"""The commands `twolink bench` runs as a user runs them, each in a fresh process: `twolink simulate` and a local
`twolink sweep`, timed by their CPU (or wall) time (orchestrator.bench.suite and orchestrator.bench.container)."""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

SWEEP_SPEC = """stop_time = {stop_time}
timeout = 300
master = "{master}"
[grid]
"controller.lambda" = {lambdas}
"controller.technique" = ["tech1", "variable"]
reference = [{{kind = "square"}}, {{kind = "sine"}}]
"""


def child_cpu(command: list, cwd: Path) -> tuple[float, float]:
    """Wall and CPU seconds (user + system) of `command` run to its end in a new process."""
    import resource

    before, start = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    subprocess.run(command, capture_output=True, check=True, cwd=cwd)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (time.perf_counter() - start,
            after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)


def simulate_command(ctx, stop_time: float, out: Path, fmu_dir: Path | None = None) -> list:
    """`twolink simulate` of `stop_time` s into `out` through the FMUs of fmu_dir (default: the bench context's)."""
    return [sys.executable, "-m", "orchestrator.cli", "simulate", "--fmu-dir", str(fmu_dir or ctx.fmu_dir),
            "--stop-time", f"{stop_time:g}", "--out", str(out)]


SPIN = "import sys\nx = 0\nfor i in range(int(sys.argv[1])): x += i\n"  # pure CPU, no I/O, no imports


def cpu_scaling(iterations: int = 5_000_000) -> dict:
    """What this machine gives two processes against one at this moment: the wall time of one process spinning
    `iterations` times, then of two at once, as throughput 2 / 1 (2.0 on two free cores; shared cores, other jobs
    give less). The ceiling of a 2-worker sweep's scaling, measured beside it; with the 1-minute load average."""
    import os

    command = [sys.executable, "-c", SPIN, str(iterations)]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    start = time.perf_counter()
    subprocess.run(command, check=True)
    one = time.perf_counter() - start
    start = time.perf_counter()
    for process in [subprocess.Popen(command) for _ in range(2)]:
        process.wait()
    two = time.perf_counter() - start
    return {"one_s": one, "two_s": two, "ratio_2_1": 2 * one / two, "load_average": load}


def sweep_throughput(fmu_dir: Path, scratch: Path, workers: int, points: int = 24, stop_time: float = 4.0,
                     master: str = "gauss-seidel") -> dict:
    """One `twolink sweep` of `points` closed loops (`stop_time` s each, `master`) with `workers` local runners, run as a
    user runs it: points/s over the whole command (runner start-up included); the start-up, from the
    command's start to its first point running (the first row's arrival less that point's wall time);
    the median per-point set-up and loop (wall time less set-up), and their ratio."""
    import shutil

    import numpy as np
    import pandas as pd

    import os

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    spec = scratch / f"sweep-{workers}.toml"
    lambdas = [float(v) for v in np.geomspace(1e-6, 1e-2, points // 4)]
    spec.write_text(SWEEP_SPEC.format(stop_time=stop_time, lambdas=lambdas, master=master))
    out = scratch / f"sweep-{workers}"
    shutil.rmtree(out, ignore_errors=True)  # a fresh folder: a previous round's would be resumed
    results, first_row_at = out / "results.csv", None
    start = time.perf_counter()
    process = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "sweep", str(spec), "--out", str(out),
                                "--fmu-dir", str(fmu_dir), "--workers", str(workers)],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    while process.poll() is None:
        if first_row_at is None and results.exists() and results.read_bytes().count(b"\n") >= 2:
            first_row_at = time.perf_counter() - start
        time.sleep(0.01)
    total = time.perf_counter() - start
    if process.returncode != 0:
        raise RuntimeError(f"sweep benchmark: twolink sweep failed: {process.communicate()[1].strip()}")
    frame = pd.read_csv(results)  # in the order the points finished
    if not (frame["status"] == "ok").all():
        raise RuntimeError(f"sweep benchmark: points failed: {sorted(set(frame['status']))}")
    loop = frame["wall_time_s"] - frame["setup_s"]
    return {"points": len(frame), "stop_time_s": stop_time, "load_average": load, "wall_s": total,
            "points_per_s": len(frame) / total,
            "startup_s": (first_row_at or total) - float(frame["wall_time_s"].iloc[0]),
            "setup_median_ms": float(frame["setup_s"].median() * 1e3),
            "loop_median_ms": float(loop.median() * 1e3),
            "setup_share": float(frame["setup_s"].median() / loop.median()),
            "point_wall_median_ms": float(frame["wall_time_s"].median() * 1e3)}
