"""Timing for the benchmarks: CPU-time samples of repeated calls, interleaved in rounds so that machine noise
hits a figure and its floor alike; their medians and p99."""
from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path

# Per-call and per-loop times are the thread's CPU time: on a shared machine, time spent descheduled
# (a 4 ms quantum under load) would otherwise make every p99. Everything timed runs in this thread.
CLOCK = time.thread_time
STOP_TIME = 10.0  # s: the paper scenario's runs


def stats(times_us: Sequence[float]) -> dict[str, float]:
    import numpy as np  # here and below: `twolink --help` and every other command stay free of it

    times = np.asarray(times_us, dtype=float)
    return {"median_us": float(np.median(times)), "p99_us": float(np.percentile(times, 99)), "samples": len(times)}


def sample(call: Callable[[], object], repeats: int, warmup: int = 20) -> list[float]:
    """CPU times of `repeats` calls of `call()`, us."""
    for _ in range(warmup):
        call()
    clock = CLOCK
    times: list[float] = []
    for _ in range(repeats):
        start = clock()
        call()
        times.append((clock() - start) * 1e6)
    return times


def interleaved(calls: dict[str, Callable[[], object]], repeats: int, rounds: int = 5) -> dict[str, list[float]]:
    """Every call sampled in turn, `rounds` times: {name: repeats CPU times, us}."""
    samples: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(rounds):
        for name, call in calls.items():
            samples[name] += sample(call, max(1, repeats // rounds))
    return samples


def report(samples: dict[str, list[float]], unit: str = "us") -> None:
    """A line per call: median and p99."""
    for name, times in samples.items():
        figures = stats(times)
        print(f"  {name:<28} median {figures['median_us']:9.1f} {unit}   p99 {figures['p99_us']:9.1f} {unit}"
              f"   ({figures['samples']} samples)")


def timed_cosim(fmu_dir: Path, controller: dict, stop_time: float) -> dict:
    """The paper scenario through both FMUs: CPU seconds of setup and of the loop (run), the FMU's step_time_us (wall)."""
    from orchestrator.cosim.master import System
    from orchestrator.studies.scenario import check_sampling, closed_loop_system

    system = closed_loop_system(fmu_dir, reference="square", controller=controller)
    check_sampling(system)
    start = CLOCK()
    with System(system) as running:
        setup = CLOCK() - start
        start = CLOCK()
        frame = running.run(stop_time)
        loop = CLOCK() - start
    return {"setup_s": setup, "loop_s": loop, "step_time_us": frame["controller.step_time_us"].to_numpy()[1:].tolist()}
