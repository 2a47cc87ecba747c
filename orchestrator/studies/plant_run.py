"""The plant FMU alone, through the master: so a user can see it move."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from orchestrator.cosim.description import Component, SystemDescription
from orchestrator.cosim.master import System
from orchestrator.registry import PLANT
from orchestrator.studies.models import checked


def simulate_plant(fmu: Path, stop_time: float, step: float, q_start, tau, integrator: str) -> pd.DataFrame:
    """Free (or constant-torque) motion of the arm; columns 'time', 'plant.<output>'."""
    parameters = {"q_start[1]": q_start[0], "q_start[2]": q_start[1],
                  "tau[1]": tau[0], "tau[2]": tau[1], "integrator": integrator}
    with System(checked(SystemDescription((Component(PLANT.instance, fmu, PLANT.name, parameters),), step=step))) as system:
        return system.run(stop_time)
