"""The closed loop in plain FMPy, no project code: what a user writes first (fmpy.simulate_fmu runs one FMU).

    python examples/fmpy_closed_loop.py [STOP_TIME] [OUT.csv]   # s, default 10 (or $TWOLINK_STOP_TIME)

Both FMUs (pythonfmu or standalone FMI 2.0, from $TWOLINK_FMU_DIR, default the repository's fmus/) stepped
Gauss-Seidel every 10 ms: the controller samples the plant's state and steps, its torque is handed to the plant,
the plant steps. Time is k * h, not a sum of steps. The rows equal `twolink simulate`'s (tests/cli/test_examples.py).
"""
import csv
import os
import shutil
import sys
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

STEP = 0.01  # s, the controller's Ts
stop_time = float(sys.argv[1] if len(sys.argv) > 1 else os.environ.get("TWOLINK_STOP_TIME", 10.0))
out = Path(sys.argv[2] if len(sys.argv) > 2 else "fmpy_closed_loop.csv")
fmu_dir = Path(os.environ.get("TWOLINK_FMU_DIR", Path(__file__).resolve().parents[1] / "fmus"))


extracted: list[str] = []  # the FMUs' folders, removed at the end


def instantiated(path: Path, name: str):
    """(slave, value references by name) of an FMU, instantiated and set up at t = 0."""
    description = read_model_description(str(path))
    extracted.append(extract(str(path)))
    slave = FMU2Slave(guid=description.guid, unzipDirectory=extracted[-1], instanceName=name,
                      modelIdentifier=description.coSimulation.modelIdentifier)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    return slave, {v.name: v.valueReference for v in description.modelVariables}


controller, c = instantiated(fmu_dir / "FLMPCController.fmu", "controller")
plant, p = instantiated(fmu_dir / "TwoLinkPlant.fmu", "plant")
controller.setString([c["reference"]], ["square"])  # the built-in square reference, exact preview
for slave in (controller, plant):
    slave.enterInitializationMode()
    slave.exitInitializationMode()

STATE = ["q[1]", "q[2]", "qd[1]", "qd[2]"]
TORQUE = ["tau[1]", "tau[2]"]
rows = []
for k in range(round(stop_time / STEP) + 1):
    state = plant.getReal([p[name] for name in STATE])
    rows.append([k * STEP, *state, *controller.getReal([c[name] for name in TORQUE])])
    if k * STEP >= stop_time - STEP / 2:
        break
    controller.setReal([c[name] for name in STATE], state)
    controller.doStep(k * STEP, STEP)
    plant.setReal([p[name] for name in TORQUE], controller.getReal([c[name] for name in TORQUE]))
    plant.doStep(k * STEP, STEP)

for slave in (controller, plant):
    slave.terminate()
    slave.freeInstance()
for folder in extracted:
    shutil.rmtree(folder, ignore_errors=True)
with out.open("w", newline="") as file:
    csv.writer(file).writerows([["time", *(f"plant.{n}" for n in STATE), *(f"controller.{n}" for n in TORQUE)],
                                *rows])
print(f"wrote {out}: {len(rows)} rows; at t = {rows[-1][0]:g} s q = ({rows[-1][1]:.4f}, {rows[-1][2]:.4f}) rad",
      flush=True)
# Every file is written and closed. With pythonfmu FMUs, pythonfmu 0.7's exit-time destructor can abort the process
# ("corrupted double-linked list", docs/reliability.md): end without running the exit handlers.
os._exit(0)
