"""The closed loop of the paper: its system description (for the master and for SSP) and its run through the FMUs
(the sampling check, then the master)."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from controller_fmu.core import step_divides
from controller_fmu.reference import ReferenceSettings
from orchestrator.cosim.description import JACOBI_MASTERS, Component, SystemDescription
from orchestrator.cosim.master import System, check_run_size
from orchestrator.defaults import MASTER, REFERENCE, STEP
from orchestrator.errors import UserError
from orchestrator.registry import CONTROLLER, PLANT, torque_limits
from orchestrator.studies.metrics import summary
from orchestrator.studies.models import checked
from twolink_shared.declarations import values

if TYPE_CHECKING:
    import pandas as pd

    from orchestrator.cosim.table import RunTable, Table

# Signals exchanged every communication step: the measured state to the controller, the torque to the plant.
CONNECTIONS = (
    ("plant.q[1]", "controller.q[1]"), ("plant.q[2]", "controller.q[2]"),
    ("plant.qd[1]", "controller.qd[1]"), ("plant.qd[2]", "controller.qd[2]"),
    ("controller.tau[1]", "plant.tau[1]"), ("controller.tau[2]", "plant.tau[2]"),
)


def loop_controller_parameters(reference: str = REFERENCE, master: str = MASTER,
                               delay_compensation: bool | None = None, controller: dict | None = None) -> dict:
    """The controller's parameters in the closed loop, by FMI name: its built-in reference at the documented
    default of its kind (controller_fmu/reference.py), delay compensation (None: on for the Jacobi masters,
    `jacobi` and `container`, which delay the torque one step), then `controller` (e.g. {"technique": "tech1"}) over them."""
    if delay_compensation is None:
        delay_compensation = master in JACOBI_MASTERS
    return {"delay_compensation": delay_compensation, **values(ReferenceSettings.default(reference)),
            **(controller or {})}


def closed_loop_system(fmu_dir: Path, reference: str = REFERENCE, master: str = MASTER,
                       step: float = STEP, delay_compensation: bool | None = None,
                       controller: dict | None = None, plant: dict | None = None) -> SystemDescription:
    """Controller (with its built-in reference generator, for exact preview) and plant, connected.

    The controller's parameters are `loop_controller_parameters`; `plant` holds the plant's by FMI name; both are
    checked against the models' declarations.
    """
    controller_parameters = loop_controller_parameters(reference, master, delay_compensation, controller)
    return checked(SystemDescription(
        components=(Component(CONTROLLER.instance, Path(fmu_dir) / CONTROLLER.fmu, CONTROLLER.name,
                              controller_parameters),
                    Component(PLANT.instance, Path(fmu_dir) / PLANT.fmu, PLANT.name, plant or {})),
        connections=CONNECTIONS, step=step, master=master, order=(CONTROLLER.instance, PLANT.instance)))


def is_closed_loop(system: SystemDescription) -> bool:
    """Whether `system` has the closed loop's instances (those the metrics read)."""
    return {CONTROLLER.instance, PLANT.instance} <= set(system.order or ())


def loop_metrics(system: SystemDescription, frame: Table) -> dict[str, float]:
    """The metrics (studies/metrics.py) of a run of `system` if it is the closed loop, against its controller's own
    torque limits; else {}."""
    if not is_closed_loop(system):
        return {}
    return summary(frame, *torque_limits(system.parameter_values(CONTROLLER.instance)))


def check_sampling(system: SystemDescription) -> None:
    """The communication step must divide the sampling time Ts of every controller in the system."""
    for component in system.components:
        if system.model(component.name).modelName == CONTROLLER.name:
            Ts = float(component.parameters.get("Ts", system.variable(component.name, "Ts").start))
            if not step_divides(system.step, Ts):
                raise UserError(f"communication step {system.step:g} s does not divide the sampling time "
                                f"Ts = {Ts:g} s of {component.name!r}")


def loaded(system: SystemDescription):
    """The system loaded and initialized, ready to run: in FMPy's container FMU for master `container`, else in the
    Python master."""
    if system.master == "container":
        from orchestrator.cosim.container import ContainerSystem

        return ContainerSystem(system)
    return System(system)


def run_closed_loop_table(system: SystemDescription, stop_time: float, progress: bool = False,
                          record_every: int = 1) -> RunTable:
    """The rows of a run of `system` (the closed loop or any other) to `stop_time`, after the sampling check."""
    check_sampling(system)
    check_run_size(system, stop_time, record_every)
    with loaded(system) as running:
        return running.run_table(stop_time, progress=progress, record_every=record_every)


def run_closed_loop(system: SystemDescription, stop_time: float, progress: bool = False,
                    record_every: int = 1) -> pd.DataFrame:
    """`run_closed_loop_table` as a pandas DataFrame."""
    return run_closed_loop_table(system, stop_time, progress, record_every).to_frame()
