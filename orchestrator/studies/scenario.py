"""The closed loop of the paper: its system description (for the master and for SSP) and its run through the FMUs
(the sampling check, then the master)."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from controller_fmu.core import step_divides
from controller_fmu.reference import ReferenceSettings
from orchestrator.build import CONTROLLER_FMU, PLANT_FMU
from orchestrator.cosim.description import Component, SystemDescription
from orchestrator.cosim.master import System, check_run_size
from orchestrator.errors import UserError
from twolink_shared.declarations import values

CONTROLLER_MODEL = "FLMPCController"
# Signals exchanged every communication step: the measured state to the controller, the torque to the plant.
CONNECTIONS = (
    ("plant.q[1]", "controller.q[1]"), ("plant.q[2]", "controller.q[2]"),
    ("plant.qd[1]", "controller.qd[1]"), ("plant.qd[2]", "controller.qd[2]"),
    ("controller.tau[1]", "plant.tau[1]"), ("controller.tau[2]", "plant.tau[2]"),
)


def closed_loop_system(fmu_dir: Path, reference: str = "square", master: str = "gauss-seidel",
                step: float = 0.01, delay_compensation: bool | None = None,
                controller: dict | None = None, plant: dict | None = None) -> SystemDescription:
    """Controller (with its built-in reference generator, for exact preview) and plant, connected.

    The reference is the documented default of its kind (controller_fmu/reference.py).
    `controller` and `plant` hold parameter values by FMI name (e.g. {"technique": "tech1"}).
    Delay compensation defaults to on for the Jacobi master, which delays the torque one step.
    """
    if delay_compensation is None:
        delay_compensation = master == "jacobi"
    controller_parameters = {"delay_compensation": delay_compensation,
                             **values(ReferenceSettings.default(reference))}
    controller_parameters.update(controller or {})
    return SystemDescription(
        components=(Component("controller", Path(fmu_dir) / CONTROLLER_FMU, CONTROLLER_MODEL, controller_parameters),
                    Component("plant", Path(fmu_dir) / PLANT_FMU, "TwoLinkPlant", plant or {})),
        connections=CONNECTIONS, step=step, master=master, order=("controller", "plant"))


def check_sampling(system: SystemDescription):
    """The communication step must divide the sampling time Ts of every controller in the system."""
    for component in system.components:
        if system.model(component.name).modelName == CONTROLLER_MODEL:
            Ts = float(component.parameters.get("Ts", system.variable(component.name, "Ts").start))
            if not step_divides(system.step, Ts):
                raise UserError(f"communication step {system.step:g} s does not divide the sampling time "
                                f"Ts = {Ts:g} s of {component.name!r}")


def run_closed_loop(system: SystemDescription, stop_time: float, progress: bool = False,
                    record_every: int = 1) -> pd.DataFrame:
    check_sampling(system)
    check_run_size(system, stop_time, record_every)
    with System(system) as running:
        return running.run(stop_time, progress=progress, record_every=record_every)
