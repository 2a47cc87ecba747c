"""Speed of the standalone FMUs (orchestrator/standalone): figures for `twolink bench`, each against a floor
measured in the same run, interleaved in rounds.

- the paper scenario (10 s, Gauss-Seidel) through the standalone FMUs with the project's master, per step, and
  the floor: two do-nothing C FMUs with the same variables and the same FMI glue (floor_model.c) exchanged by the
  bare FMPy loop of suite.floor_loop;
- `simulate` end to end with its result file (the API `twolink simulate` runs: the FMUs loaded, the loop, the CSV
  written), its marginal cost per step between a 20 s and a 200 s run, against the same floor;
- the same loop under libcosim through an SSP, as its real-time factor (wall clock);
- the standalone controller's own step time (its step_time_us output, the sample's FL, mapping and QP in C, wall
  clock) over every step of the loop's rounds: median, p99 and the worst, what a real-time target budgets for.
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

from orchestrator.bench.floors import floor_loop
from orchestrator.bench.timing import CLOCK, STOP_TIME, stats, timed_cosim

STEP = 0.01
END_TO_END_TIMES = (20.0, 200.0)  # s


def _simulate_end_to_end(fmu_dir: Path, out: Path) -> float:
    """CPU seconds a step of `simulate` with its CSV costs at the margin: (200 s run - 20 s run) / their
    difference in steps, so that loading the FMUs once is not spread over the steps (as suite.bench_end_to_end)."""
    from orchestrator.cosim.outputs import write_results
    from orchestrator.studies.scenario import closed_loop_system, run_closed_loop_table

    seconds = []
    for stop_time in END_TO_END_TIMES:  # what api.simulate(fmu_dir, stop_time=..., out=out) does
        start = CLOCK()
        write_results(run_closed_loop_table(closed_loop_system(fmu_dir), stop_time), out)
        seconds.append(CLOCK() - start)
    return (seconds[1] - seconds[0]) / ((END_TO_END_TIMES[1] - END_TO_END_TIMES[0]) / STEP)


def _libcosim_wall(fmu_dir: Path, scratch: Path) -> float:
    from orchestrator.ssp.libcosim_runner import run_ssp_libcosim
    from orchestrator.ssp.writer import write_ssp
    from orchestrator.studies.scenario import closed_loop_system

    archive = write_ssp(closed_loop_system(fmu_dir, reference="square", master="jacobi"), scratch / "loop.ssp")
    start = time.perf_counter()
    run_ssp_libcosim(archive, STOP_TIME, STEP)
    return time.perf_counter() - start


def bench_standalone(fmu_dir: Path, rounds: int = 5, scratch: Path | None = None) -> dict:
    """The figures (module docstring) of the standalone FMUs in `fmu_dir` as a dict: per-step medians in us,
    their ratios to the floor, libcosim's real-time factor; each with its rounds."""
    import numpy as np

    from orchestrator.standalone.build import build_floor_fmus

    with tempfile.TemporaryDirectory(prefix="twolink_bench_standalone_") as own:
        scratch = Path(scratch or own)
        scratch.mkdir(parents=True, exist_ok=True)
        floor_dir = build_floor_fmus(scratch / "floor")
        steps = int(round(STOP_TIME / STEP))
        rounds_us: dict = {"loop": [], "simulate": [], "floor": []}
        walls, controller_steps = [], []
        for k in range(rounds):
            timed = timed_cosim(fmu_dir, {}, STOP_TIME)
            rounds_us["loop"].append(timed["loop_s"] / steps * 1e6)
            controller_steps += timed["step_time_us"]
            rounds_us["simulate"].append(_simulate_end_to_end(fmu_dir, scratch / f"run{k}.csv") * 1e6)
            rounds_us["floor"].append(floor_loop(floor_dir, steps) / steps * 1e6)
            walls.append(_libcosim_wall(fmu_dir, scratch))
    figures = {name: {"per_step_us": float(np.median(v)), "rounds": v} for name, v in rounds_us.items()}
    for name in ("loop", "simulate"):
        figures[f"ratio_{name}_floor"] = figures[name]["per_step_us"] / figures["floor"]["per_step_us"]
    figures["libcosim"] = {"real_time_factor": STOP_TIME / float(np.median(walls)),
                           "wall": stats([wall * 1e6 for wall in walls])}
    figures["controller_step"] = {**stats(controller_steps), "max_us": float(np.max(controller_steps))}
    return figures
