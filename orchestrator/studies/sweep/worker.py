"""A sweep runner: one process that loads the FMUs and runs many points, one at a time.

`python -m orchestrator.studies.sweep.worker FMU_DIR` reads one JSON request a line on stdin (Point.request())
and answers each with one JSON line: the point's metrics, timings and `status` ("ok" or the one-line
reason it failed). Its first line is {"ready": seconds it took to start}. It exits at the end of stdin.

Why a process of its own: pythonfmu FMUs share one Python interpreter per process and must not be
rebuilt in a live process, an FMU can hang or crash its process (a C-level fault, a Python exception
turned fmi2Fatal), and a point must be stoppable at its time-out: the driver (orchestrator.studies.sweep.driver, in
the `twolink sweep` process or in a Dask worker) kills a runner that overruns and starts another.

What is reused between points: the interpreter with the FMUs' modules imported and the loaded FMU
libraries (a first, one-step run at start-up loads them). Every point gets fresh FMU instances (no state leaks from
one point into the next); the FMUs are extracted per instance into TMPDIR, which the driver points at
a tmpfs (/dev/shm) where there is one: there extraction and removal cost about 2 ms an FMU, on this
machine's disk 30-40 ms (rmdir).
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import sys
import time
from pathlib import Path

TIMING_COLUMNS = ("step_time_us_median", "step_time_us_p99", "setup_s", "wall_time_s", "worker")
METRIC_COLUMNS = ("iae_q1", "iae_q2", "max_abs_tau1", "max_abs_tau2", "max_abs_tau_mpc1", "max_abs_tau_mpc2",
                  "max_violation", "overshoot_q1", "overshoot_q2", "steps_infeasible", "steps_fallback",
                  "step_time_us_median", "step_time_us_p99", "setup_s", "wall_time_s", "worker", "status")
SCRATCH_PREFIX = "twolink-runner-"  # the runner's TMPDIR, removed when it ends
STATUS_LENGTH = 300  # a status is one line of at most this many characters


def one_line(text: str) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= STATUS_LENGTH else text[:STATUS_LENGTH - 3] + "..."


def failed_row(status: str, wall_time: float = float("nan")) -> dict:
    """The result columns of a point that failed with `status`."""
    row: dict[str, object] = {name: float("nan") for name in METRIC_COLUMNS}
    row.update(worker=f"{socket.gethostname()}:{os.getpid()}", wall_time_s=wall_time, status=one_line(status))
    return row


class PointRunner:
    """Runs points through the FMUs in FMU_DIR with the master of `twolink simulate`."""

    def __init__(self, fmu_dir: Path):
        self.fmu_dir = Path(fmu_dir)
        self.run({"controller": {}, "plant": {}, "master": "gauss-seidel", "stop_time": 0.01})  # load the FMUs

    def run(self, request: dict) -> dict:
        from orchestrator.cosim.master import System
        from orchestrator.studies.scenario import check_sampling, loop_metrics

        start = time.perf_counter()
        try:
            system = self.system(request)
            check_sampling(system)
            with System(system) as running:
                steps = time.perf_counter()
                frame = running.run(request["stop_time"])
                steps = time.perf_counter() - steps
            setup = time.perf_counter() - start - steps  # describe, extract, instantiate, initialize, free
            metrics: dict = loop_metrics(system, frame)
            status = frame["controller.status"].to_numpy()[1:]
            metrics.update(steps_infeasible=int((status == 1).sum()), steps_fallback=int((status == 2).sum()))
            row = {name: metrics.get(name) for name in METRIC_COLUMNS}
            row.update(setup_s=setup, wall_time_s=time.perf_counter() - start,
                       worker=f"{socket.gethostname()}:{os.getpid()}", status="ok")
            return row
        except Exception as error:  # any failure of one point is that point's status
            return failed_row(f"{type(error).__name__}: {error}", time.perf_counter() - start)

    def system(self, request: dict):
        """The closed loop of `request`: the scenario of `twolink simulate`, its parameters set."""
        from orchestrator.studies.scenario import closed_loop_system

        controller = dict(request["controller"])
        reference = controller.pop("reference", "square")
        return closed_loop_system(self.fmu_dir, reference=reference, master=request["master"],
                           controller=controller, plant=request["plant"])


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    started = time.perf_counter()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the driver stops runners; Ctrl-C goes to it
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # ... and a SIGTERM still cleans up
    protocol = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)  # whatever the FMUs or libraries print goes to stderr, not into the protocol
    try:
        runner = PointRunner(Path(argv[0]))
        protocol.write(json.dumps({"ready": time.perf_counter() - started}) + "\n")
        for line in sys.stdin:  # ends when the driver goes, however it went
            if line.strip():
                protocol.write(json.dumps(runner.run(json.loads(line))) + "\n")
    finally:
        scratch = os.environ.get("TMPDIR", "")
        if Path(scratch).name.startswith(SCRATCH_PREFIX):  # the folder the driver made for this runner
            shutil.rmtree(scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
