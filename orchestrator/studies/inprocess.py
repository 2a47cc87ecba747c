"""The closed loop in plain Python: the plant model and the controller core, no FMU.

Row k of the result is the state at t = k Ts and the controller output
computed from it. With delay_steps = 0 that torque acts over [t, t + Ts];
with delay_steps = 1 the plant applies the previous row's torque (zero at
t = 0), as under a Jacobi master. plant.tau_applied is the torque the
actuators apply over [t, t + Ts] (after their own saturation).

The columns are named as the FMUs' outputs are in a co-simulation (`controller.r_used[i]`
is the reference the controller used); `reference.r[i]`, the old name of that column, still
reads it, with a DeprecationWarning.
"""
from __future__ import annotations

import ctypes
import warnings

import numpy as np
import pandas as pd

from controller_fmu.core import ControllerSettings, FlMpcController
from controller_fmu.reference import ReferenceGenerator
from plant_fmu.model import ArmParameters
from plant_fmu.plant import Plant, PlantSettings

COLUMNS = ("time", "plant.q[1]", "plant.qd[1]", "plant.q[2]", "plant.qd[2]",
           "plant.tau_applied[1]", "plant.tau_applied[2]", "controller.tau[1]", "controller.tau[2]",
           "controller.tau_mpc[1]", "controller.tau_mpc[2]", "controller.v[1]", "controller.v[2]",
           "controller.status", "controller.n_dropped", "controller.r_used[1]", "controller.r_used[2]")
RENAMED = {"reference.r[1]": "controller.r_used[1]", "reference.r[2]": "controller.r_used[2]"}  # old: new


class InProcessFrame(pd.DataFrame):
    """The result's DataFrame, where a column's old name (RENAMED) still reads it, with a DeprecationWarning."""

    @property
    def _constructor(self):
        return InProcessFrame

    def __getitem__(self, key):
        if isinstance(key, str) and key in RENAMED and key not in self.columns:
            warnings.warn(f"column {key!r} is now {RENAMED[key]!r}", DeprecationWarning, stacklevel=2)
            key = RENAMED[key]
        return super().__getitem__(key)


def run_in_process(settings: ControllerSettings, reference: ReferenceGenerator, stop_time: float,
                   plant: PlantSettings = PlantSettings(), arm: ArmParameters = ArmParameters(),
                   delay_steps: int = 0, preview: bool = True, native: ctypes.CDLL | None = None) -> pd.DataFrame:
    """Rows at t = 0, Ts, ..., stop_time; preview=False hands the controller r(t) held instead of r(t+Ts..t+N2 Ts).

    `plant` and `arm` are the plant's settings and physics (the controller's model is settings.arm); `native` the
    compiled library both run their steps with (None: the Python steps).
    """
    if delay_steps not in (0, 1):
        raise ValueError(f"delay_steps {delay_steps!r}: must be 0 or 1")
    Ts = settings.Ts
    controller = FlMpcController(settings, native)
    plant_model = Plant(arm, plant, native)
    steps = int(round(stop_time / Ts))
    rows = np.empty((steps + 1, len(COLUMNS)))
    late_tau = (0.0, 0.0)
    for k in range(steps + 1):
        t = k * Ts
        x = plant_model.x
        if preview:  # as the controller FMU samples: r(t) and the preview from one evaluation
            out, r_now = controller.step_at(x, k, reference)
        else:
            r_now = reference.value(t)
            out = controller.step(x, r_now)
        applied_tau, late_tau = (late_tau, out.tau) if delay_steps else (out.tau, out.tau)
        rows[k] = (t, *x, *plant_model.actuate(*applied_tau), *out.tau, *out.tau_mpc, *out.v,
                   out.status, out.n_dropped, *r_now)
        if k < steps:
            plant_model.step(*applied_tau, Ts)
    frame = InProcessFrame(rows, columns=COLUMNS)
    return frame.astype({"controller.status": int, "controller.n_dropped": int})
