"""pythonfmu adapter of the plant: FMI 2.0 co-simulation FMU `TwoLinkPlant`.

A thin layer over plant_fmu.plant.Plant. The module name is unique to this FMU
(pythonfmu imports the slave script by module name, one interpreter per process).
"""
from __future__ import annotations

import math

from pythonfmu import DefaultExperiment

from twolink_shared.data import any_reals, fields, real, reals
from twolink_shared.slave import DeclaredSlave
from twolink_shared.variable import Variable
from plant_fmu import native
from plant_fmu.model import ArmParameters
from plant_fmu.plant import MAX_STEP, Plant, PlantSettings

STATE = (  # (position, velocity) per joint, x = [q1, q1dot, q2, q2dot]
    ("q[{i}]", "rad", "Absolute angle of link {i} (0 upright, pi hanging)"),
    ("qd[{i}]", "rad/s", "Angular velocity of link {i}"),
)


class TwoLinkPlant(DeclaredSlave):
    author = "twolink-flmpc"
    description = ("Two-link arm of Son, Choi, Ryu, Kwon, eq. (17)-(18), Table 1: "
                   "H(q) qdd + C(q, qd) qd + g(q) = tau, absolute angles, q = 0 upright. "
                   "The torque input is held over each communication step (zero-order hold).")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.tau = [0.0, 0.0]
        self.plant = None
        self.declare_settings(ArmParameters)
        self.declare_settings(PlantSettings)
        for i in (1, 2):
            self.declare(Variable(f"tau[{i}]", 0.0, "N.m", f"Torque commanded at joint {i}"), "input",
                         getter=lambda k=i - 1: self.tau[k], setter=lambda v, k=i - 1: self.tau.__setitem__(k, v))
        for i in (1, 2):
            for k, (name, unit, text) in enumerate(STATE):
                self.declare(Variable(name.format(i=i), 0.0, unit, text.format(i=i)), "output",
                             getter=lambda n=2 * (i - 1) + k: self._state()[n])
        for i in (1, 2):
            self.declare(Variable(f"tau_applied[{i}]", 0.0, "N.m", f"Torque the actuator of joint {i} applied over the last step"),
                         "output", getter=lambda k=i - 1: self.plant.tau_applied[k] if self.plant else 0.0)
        self.declare(Variable("energy", 0.0, "J", "Total mechanical energy (potential zero with both links horizontal)"),
                     "output", getter=lambda: self.plant.energy if self.plant else float("nan"))
        self.declare(Variable("status", 0, None, "0 ok, 1 the last step was refused (non-finite torque, a diverged "
                              "state: see the log), state kept; -1 initialization failed (invalid parameters, "
                              "see the log): every step refused; -2 fmi2SetFMUstate refused a state (see the "
                              "log): every step refused until a valid state is set"), "output",
                     getter=lambda: self.refusal_status() or int(self.last_step_refused))

    def _state(self):
        if self.plant is not None:
            return self.plant.x
        p = self.parameters
        return p["q_start[1]"], p["qd_start[1]"], p["q_start[2]"], p["qd_start[2]"]

    def initialize(self):
        self.plant = Plant(self.settings(ArmParameters), self.settings(PlantSettings), native.library())

    def step(self, current_time: float, step_size: float) -> bool:
        if step_size > MAX_STEP:
            raise ValueError(f"communication step size {step_size!r} must be <= {MAX_STEP:g} s")
        self.plant.step(self.tau[0], self.tau[1], step_size)
        return True

    def save_state(self) -> dict:
        return {"x": list(self.plant.x), "tau_applied": list(self.plant.tau_applied), "tau": list(self.tau)}

    def restore_state(self, state: dict):
        """A finite x; the torque applied within the actuators' limits when they saturate; the torque input
        any number (fmi2SetReal may set it so: the step refuses a non-finite one)."""
        fields(state, "plant state", ("x", "tau_applied", "tau"))
        x = reals(state["x"], "x", 4)
        tau = any_reals(state["tau"], "tau", 2)
        limits = self.plant.tau_max if self.plant.saturate else (math.inf, math.inf)
        applied = tuple(real(value, f"tau_applied[{i}]", -limit, limit) for i, (value, limit) in
                        enumerate(zip(reals(state["tau_applied"], "tau_applied", 2), limits), start=1))
        self.plant.x, self.plant.tau_applied, self.tau = x, applied, list(tau)
