"""Plant step benchmark: one 10 ms communication step of the arm, in-process (no FMI).

Target: median <= 30 us with the default integrator on this 2-core machine.
Run: .venv/bin/python benchmarks/bench_plant.py
"""
import itertools
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from timing import interleaved, report, sample  # noqa: E402

from plant_fmu.plant import Plant, PlantSettings  # noqa: E402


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
    print(f"target median <= 30 us: {'met' if default <= 30 else 'NOT met'} ({default:.1f} us)")


if __name__ == "__main__":
    main()
