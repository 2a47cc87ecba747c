"""Plant step benchmark: one 10 ms communication step of the arm, in-process (no FMI).

The integrators side by side, as ratios to the default. No target here (retired: "median <= 30 us", a
time on one machine rather than a ratio; `twolink bench` holds the compiled / Python ratio).
Run: .venv/bin/python benchmarks/bench_plant.py
"""
import itertools
import math

import numpy as np

from orchestrator.bench.timing import interleaved, report, sample
from plant_fmu.plant import Plant, PlantSettings


def stepper(**settings):
    plant = Plant(settings=PlantSettings.from_state((0.5, 0.0, -0.3, 0.0), **settings))
    torques = itertools.cycle([(150.0 * math.sin(0.01 * k), -80.0 * math.cos(0.013 * k)) for k in range(1000)])
    return lambda: plant.step(*next(torques), 0.01)


def main():
    samples = interleaved({"rk8, 1 substep (default)": stepper(),
                           "rk4, 10 substeps": stepper(integrator="rk4", substeps=10)}, repeats=10000)
    samples["dop853, rtol 1e-10"] = sample(stepper(integrator="dop853"), repeats=300, warmup=5)
    print("plant step of 10 ms, in-process:")
    report(samples)
    default = np.median(samples["rk8, 1 substep (default)"])
    for name, times in samples.items():
        print(f"  ratio {name} / default: {np.median(times) / default:.2f}")


if __name__ == "__main__":
    main()
