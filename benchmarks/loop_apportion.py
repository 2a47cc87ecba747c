"""Where the co-simulation loop's time goes: its parts stubbed out one by one, each against the floor.

In one process: first the master's own cost, the floor FMUs through it against the bare FMPy loop of `twolink
bench` (the same eight calls a step); then the paper scenario's loop through the FMUs of --fmu-dir and the pythonfmu floor (two
do-nothing FMUs with the same interface, orchestrator.bench.floors) through the same master, alternating
2 s segments (CPU time), the median ratio over --rounds. Then, cumulatively (the FMUs run in this
interpreter, so their classes can be patched): the plant's step, the controller's sample, the slaves'
do_step, their getters and setters replaced by no-ops. The differences between the lines are the parts'
costs in floor units. Not a test: the patched loops compute nothing meaningful.
Run: .venv/bin/python benchmarks/loop_apportion.py [--fmu-dir fmus] [--rounds 30]
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from orchestrator.bench.floors import build_floor_fmus, floor_loop
from orchestrator.cosim.description import Component, SystemDescription
from orchestrator.cosim.master import System
from orchestrator.registry import CONTROLLER, PLANT
from orchestrator.studies.scenario import CONNECTIONS, closed_loop_system

SEGMENT = 2.0  # s of simulated time per sample


def floor_system(floor_dir: Path) -> SystemDescription:
    return SystemDescription(
        components=tuple(Component(model.instance, floor_dir / model.fmu, model.name, {}) for model in (CONTROLLER, PLANT)),
        connections=CONNECTIONS, step=0.01, master="gauss-seidel", order=(CONTROLLER.instance, PLANT.instance))


class Alternating:
    """The loop and the floor, loaded once, run segment after segment; `ratio()` the median of loop / floor."""

    def __init__(self, loop: System, floor: System, rounds: int):
        self.loop, self.floor, self.rounds, self.t = loop, floor, rounds, 0.0

    def master_overhead(self, floor_dir: Path) -> float:
        """The master on the floor FMUs / the bare FMPy loop of `twolink bench` on them (the same calls)."""
        ratios = []
        steps = int(round(SEGMENT / 0.01))
        for _ in range(self.rounds):
            start = time.thread_time()
            self.floor.run_table(self.t + SEGMENT, start_time=self.t)
            self.t += SEGMENT
            ratios.append((time.thread_time() - start) / floor_loop(floor_dir, steps))
        return float(np.median(ratios))

    def ratio(self) -> float:
        ratios = []
        for _ in range(self.rounds):
            seconds = []
            for system in (self.floor, self.loop):
                start = time.thread_time()
                system.run_table(self.t + SEGMENT, start_time=self.t)
                seconds.append(time.thread_time() - start)
            self.t += SEGMENT
            ratios.append(seconds[1] / seconds[0])
        return float(np.median(ratios))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu-dir", default="fmus")
    parser.add_argument("--rounds", type=int, default=30)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        floor_dir = build_floor_fmus(Path(args.fmu_dir), Path(scratch))
        with System(closed_loop_system(Path(args.fmu_dir), reference="square")) as loop, \
                System(floor_system(floor_dir)) as floor:
            from plant_fmu.plant import Plant
            from twolink_shared.slave import DeclaredSlave

            controller = sys.modules["flmpc_controller_slave"].FLMPCController
            runs = Alternating(loop, floor, args.rounds)
            stubs = [("the loop", None),
                     ("  the plant's step a no-op", lambda: setattr(Plant, "step", lambda self, t1, t2, dt: self.x)),
                     ("  and the controller's sample", lambda: setattr(controller, "_sample", lambda self, t, Ts: None)),
                     ("  and the slaves' do_step", lambda: setattr(DeclaredSlave, "do_step", lambda self, t, h: True)),
                     ("  and their getters and setters", lambda: [
                         setattr(DeclaredSlave, "get_real", lambda self, vrs: [0.0] * len(vrs)),
                         setattr(DeclaredSlave, "get_integer", lambda self, vrs: [0] * len(vrs)),
                         setattr(DeclaredSlave, "set_real", lambda self, vrs, values: None)])]
            print(f"the master on the floor FMUs / the bare FMPy loop on them: {runs.master_overhead(floor_dir):.2f}")
            print(f"loop / pythonfmu floor through the same master, median of {args.rounds} alternating "
                  f"{SEGMENT:g} s segments:")
            for what, stub in stubs:
                if stub:
                    stub()
                print(f"{what:<36} {runs.ratio():.2f}")


if __name__ == "__main__":
    main()
