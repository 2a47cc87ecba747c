"""A sweep runner: one process that loads the FMUs and runs many points, one at a time.

`python -m orchestrator.studies.sweep.worker FMU_DIR` reads one JSON request a line on stdin (Point.request())
and answers each with one JSON line: the point's metrics, timings and `status` ("ok" or the one-line
reason it failed). Its first line is {"ready": seconds it took to start}. It exits at the end of stdin.

Why a process of its own: pythonfmu FMUs share one Python interpreter per process and must not be
rebuilt in a live process, an FMU can hang or crash its process (a C-level fault, a Python exception
turned fmi2Fatal), and a point must be stoppable at its time-out: its driver (orchestrator.studies.sweep.local.Runner,
in the `twolink sweep` process or in a Dask worker) kills a runner that overruns and starts another.

What is reused between points: the interpreter with the FMUs' modules imported, the FMUs' model
descriptions, and the loaded closed loop itself (with master `container`, FMPy's container FMU built once) (a first, one-step run at start-up loads it): its
instances are reset with fmi2Reset, which in pythonfmu builds a new slave object (no state leaks from one
point into the next: tests/studies/test_sweep.py compares with fresh instances), so a point costs no
extraction, library loading or instantiation. After a point that failed the loop is freed and the next
point loads a new one, extracted into TMPDIR, which the driver points at a tmpfs (/dev/shm) where there
is one.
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

from orchestrator.defaults import MASTER, REFERENCE, STEP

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


def reset(running, system):
    """The loaded `running` System back to the start with the parameters of `system` (same FMUs, wires, master).

    Master `container`: the container's fmi2Reset, which resets every component (ContainerSystem.reset). Else
    fmi2Reset: pythonfmu builds a new slave object in the instance (its __init__ runs again, every
    variable at its start value), so nothing of the previous point remains; the FMU files stay extracted
    and the libraries loaded. Then as a new instance: setup, initialization mode, parameters, initialize."""
    if system.master == "container":
        return running.reset(system)
    by_name = {component.name: component for component in system.components}
    for instance in running.components:
        fmu = instance.fmu
        for call, arguments in ((fmu.slave.reset, {}), (fmu.slave.setupExperiment, {"startTime": 0.0}),
                                (fmu.slave.enterInitializationMode, {})):
            fmu._call(call, **arguments)
        for name, value in by_name[instance.name].parameters.items():
            fmu.set(name, value)
    for instance in running.components:
        instance.fmu.initialize()
    return running


class PointRunner:
    """Runs points through the FMUs in FMU_DIR with the master of `twolink simulate`.

    The loaded closed loop of one master is kept from point to point and reset (`reset`) for the next;
    after a point that failed it is freed and the next point loads a new one."""

    def __init__(self, fmu_dir: Path):
        self.fmu_dir = Path(fmu_dir)
        self.loaded: dict = {}  # master -> a System, between points
        self.run({"controller": {}, "plant": {}, "master": MASTER, "stop_time": STEP})  # load the FMUs

    def _loop(self, system):
        """The closed loop of `system`, ready at t = 0: the loaded one reset, or a new one."""
        from orchestrator.studies.scenario import loaded

        running = self.loaded.pop(system.master, None)
        if running is not None:
            try:
                return reset(running, system)
            except BaseException:
                running.__exit__(None, None, None)
                raise
        return loaded(system)

    def close(self):
        for running in self.loaded.values():
            running.__exit__(None, None, None)
        self.loaded.clear()

    def run(self, request: dict) -> dict:
        from orchestrator.studies.scenario import check_sampling, loop_metrics

        start = time.perf_counter()
        try:
            system = self.system(request)
            check_sampling(system)
            running = self._loop(system)
            try:
                steps = time.perf_counter()
                table = running.run_table(request["stop_time"])
                steps = time.perf_counter() - steps
            except BaseException:
                running.__exit__(None, None, None)
                raise
            self.loaded[system.master] = running
            setup = time.perf_counter() - start - steps  # describe, reset or load, initialize
            metrics: dict = loop_metrics(system, table)
            status = table["controller.status"][1:]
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
        reference = controller.pop("reference", REFERENCE)
        return closed_loop_system(self.fmu_dir, reference=reference, master=request["master"],
                           controller=controller, plant=request["plant"])


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    started = time.perf_counter()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the driver stops runners; Ctrl-C goes to it
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # ... and a SIGTERM still cleans up
    protocol = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)  # whatever the FMUs or libraries print goes to stderr, not into the protocol
    runner = None
    try:
        runner = PointRunner(Path(argv[0]))
        protocol.write(json.dumps({"ready": time.perf_counter() - started}) + "\n")
        for line in sys.stdin:  # ends when the driver goes, however it went
            if line.strip():
                protocol.write(json.dumps(runner.run(json.loads(line))) + "\n")
    finally:
        if runner is not None:
            runner.close()
        scratch = os.environ.get("TMPDIR", "")
        if Path(scratch).name.startswith(SCRATCH_PREFIX):  # the folder the driver made for this runner
            shutil.rmtree(scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
