"""Running a system of controllers and plants through the FMUs: the sampling check, then the master."""
from __future__ import annotations

import pandas as pd

from controller_fmu.core import step_divides
from orchestrator.errors import UserError
from orchestrator.master import System
from orchestrator.scenario import CONTROLLER_MODEL
from orchestrator.system import SystemDescription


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
    with System(system) as running:
        return running.run(stop_time, progress=progress, record_every=record_every)
