"""Timing helpers for the benchmarks: medians and p99 of repeated calls, measured side by side."""
from __future__ import annotations

import time

import numpy as np


def sample(call, repeats: int, warmup: int = 50) -> np.ndarray:
    """Wall times of `repeats` calls of `call()`, in microseconds."""
    for _ in range(warmup):
        call()
    times = np.empty(repeats)
    clock = time.perf_counter
    for i in range(repeats):
        start = clock()
        call()
        times[i] = clock() - start
    return times * 1e6


def interleaved(calls: dict, repeats: int, rounds: int = 5) -> dict:
    """Samples every call in turn, `rounds` times, so that machine noise hits them alike."""
    samples = {name: [] for name in calls}
    for _ in range(rounds):
        for name, call in calls.items():
            samples[name].append(sample(call, repeats // rounds))
    return {name: np.concatenate(parts) for name, parts in samples.items()}


def report(samples: dict, unit: str = "us") -> None:
    for name, times in samples.items():
        print(f"  {name:<28} median {np.median(times):9.1f} {unit}   p99 {np.percentile(times, 99):9.1f} {unit}"
              f"   ({len(times)} samples)")
