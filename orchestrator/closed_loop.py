"""Running the closed loop through the FMUs: the sampling check, then the master."""
from __future__ import annotations

import pandas as pd

from controller_fmu.core import step_divides
from orchestrator.errors import UserError
from orchestrator.fmu_files import checked_fmu
from orchestrator.master import System


def sampling_time(description: dict) -> float:
    """The controller's Ts: its parameter in the description, else the FMU's start value."""
    spec = description["components"]["controller"]
    if "Ts" in spec.get("parameters", {}):
        return float(spec["parameters"]["Ts"])
    model = checked_fmu(spec["fmu"], spec.get("model"))
    return float(next(v.start for v in model.modelVariables if v.name == "Ts"))


def check_sampling(description: dict):
    """The communication step must divide the controller's sampling time Ts."""
    step, Ts = float(description["step"]), sampling_time(description)
    if not step_divides(step, Ts):
        raise UserError(f"communication step {step:g} s does not divide the controller's sampling time Ts = {Ts:g} s")


def run_closed_loop(description: dict, stop_time: float, progress: bool = False) -> pd.DataFrame:
    check_sampling(description)
    with System(description) as system:
        return system.run(stop_time, progress=progress)
