"""pythonfmu adapter of the FL-CMBPC controller: FMI 2.0 co-simulation FMU `FLMPCController`.

A thin layer over controller_fmu.core.FlMpcController. The module name is
unique to this FMU (pythonfmu imports the slave script by module name).
"""
from __future__ import annotations

import time

from pythonfmu import DefaultExperiment
from pythonfmu.enums import Fmi2Status

from controller_fmu.core import (MAX_SAMPLES, ControllerSettings, FlMpcController, Status, sample_instant,
                                 step_divides)
from controller_fmu.reference import ReferenceGenerator, ReferenceSettings
from plant_fmu import native
from twolink_shared.data import any_real, fields, integer, real, text
from twolink_shared.declarations import values
from twolink_shared.slave import DeclaredSlave
from twolink_shared.variable import Variable

# ControlOutput field -> the FMU outputs of joints 1 and 2
JOINT_OUTPUTS = tuple((name, f"{name}[1]", f"{name}[2]") for name in ("tau", "tau_mpc", "v", "v_lb", "v_ub"))


def _joint_variables(prefix, unit, caption):
    return [Variable(f"{prefix}[{i}]", 0.0, unit, caption.format(i=i)) for i in (1, 2)]


class FLMPCController(DeclaredSlave):
    author = "twolink-flmpc"
    description = (
        "FL-CMBPC controller of Son, Choi, Ryu, Kwon: feedback linearization (21) of the two-link arm and a "
        "constrained MPC (5)-(6) on the linearized model, torque limits mapped onto v by tech1 (13), tech2 (14) "
        "or the variable technique (15)-(16). Timing: the controller samples at Ts, inside fmi2DoStep(t, h) "
        "with h dividing Ts. A host's time t stands for the sample instant k Ts, k = round(t / Ts), when "
        "|t - k Ts| <= 0.01 h (a host's t += h round-off is well within): the sample reads q, qd (and r), "
        "evaluates the reference at k Ts, (k + 1) Ts, ..., never at t, and its outputs are the torque for "
        "[k Ts, (k + 1) Ts], held between samples. A step that strides over a sample instant (no step starts "
        "within 0.01 h of it) is refused: fmi2Discard, the time logged. With a master that steps the "
        "controller, passes tau on and then steps the plant (Gauss-Seidel) there is no delay; with a master "
        "that steps all FMUs and then exchanges (Jacobi) the plant applies the torque one step late: set "
        "delay_compensation. Reference preview: reference = input holds r[1], r[2] over the horizon; "
        "step/square/sine use the built-in generator with exact preview.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare_settings(ControllerSettings)
        self.declare_settings(ReferenceSettings)
        self.inputs = {}
        for name, unit, caption in (("q", "rad", "Measured angle of link {i}"),
                                 ("qd", "rad/s", "Measured angular velocity of link {i}"),
                                 ("r", "rad", "Reference for the angle of link {i} (reference = input)")):
            for var in _joint_variables(name, unit, caption):
                self.inputs[var.name] = var.start
                self.declare(var, "input", item="inputs")
        self.outputs = {}
        for name, unit, caption in (
                ("tau", "N.m", "Torque sent to joint {i}, always within the limits"),
                ("tau_mpc", "N.m", "Torque the MPC asked for at joint {i}, before the final saturation"),
                ("v", "rad/s2", "First move v of the linearized model, joint {i}"),
                ("v_lb", "rad/s2", "Lower bound in force on the first move, joint {i} (exact: the polytope's bounding box)"),
                ("v_ub", "rad/s2", "Upper bound in force on the first move, joint {i} (exact: the polytope's bounding box)"),
                ("r_used", "rad", "Reference r(k) the controller used at the last sample, joint {i}")):
            for var in _joint_variables(name, unit, caption):
                self._declare_output(var)
        self._declare_output(Variable("status", 0, None, "0 ok, 1 infeasible: constraints of the last move(s) "
                                      "dropped, 2 fallback: the QP failed, safe torque sent, 3 bad input "
                                      "(NaN or infinite state or reference): safe torque sent, 4 the step took "
                                      "longer than max_step_time_us: safe torque sent; -1 initialization failed "
                                      "(invalid parameters, see the log): every step refused; -2 fmi2SetFMUstate "
                                      "refused a state (see the log): every step refused until a valid state is set"),
                             getter=lambda: self.refusal_status() or self.outputs["status"])
        self._declare_output(Variable("n_dropped", 0, None, "Moves whose constraints were dropped to regain feasibility"))
        self._declare_output(Variable("step_time_us", 0.0, "us", "Wall time of this sample's reference preview, FL, mapping and QP"))
        self.controller = self.generator = None
        self.next_sample = 0
        self.reported = ""  # the fault last logged: a fault is logged once, and its end once

    def _declare_output(self, var: Variable, getter=None):
        self.outputs[var.name] = var.start
        self.declare(var, "output", getter=getter, item=None if getter else "outputs")

    def initialize(self):
        self.controller = FlMpcController(self.settings(ControllerSettings), native.library())
        reference = ReferenceSettings.from_parameters(self.parameters, self.parameters_given)
        self.parameters.update(values(reference))  # a built-in kind's values in force, as the host reads them
        self.generator = None if reference.kind == "input" else ReferenceGenerator(reference)
        self.next_sample = 0
        self.reported = ""

    def save_state(self) -> dict:
        return {"inputs": dict(self.inputs), "outputs": dict(self.outputs), "next_sample": self.next_sample,
                "reported": self.reported, "controller": self.controller.state()}

    def restore_state(self, state: dict):
        """Every field checked (_checked_outputs) before anything changes; inputs may be any number (fmi2SetReal
        may set them so: a non-finite one gives the safe torque)."""
        fields(state, "controller state", ("inputs", "outputs", "next_sample", "reported", "controller"))
        inputs = {name: any_real(value, name) for name, value in fields(state["inputs"], "inputs", self.inputs).items()}
        outputs = self._checked_outputs(fields(state["outputs"], "outputs", self.outputs))
        next_sample = integer(state["next_sample"], "next_sample", 0, MAX_SAMPLES)
        reported = text(state["reported"], "reported")
        if bool(reported) != (outputs["status"] >= Status.FALLBACK):
            raise ValueError(f"reported = {reported[:80]!r} with status {outputs['status']}: a fault is reported "
                             f"exactly when the status is {int(Status.FALLBACK)} or more")
        self.controller.restore(state["controller"])  # checks before it changes anything
        self.inputs, self.outputs, self.next_sample, self.reported = inputs, outputs, next_sample, reported

    def _checked_outputs(self, outputs: dict) -> dict:
        """The outputs a sample can give: tau within the limits, status and n_dropped consistent, the others finite
        (the bounds may be infinite: unconstrained; r_used any number: it echoes the reference input)."""
        s = self.controller.settings
        checked = {}
        for i in (1, 2):
            name = f"tau[{i}]"
            checked[name] = real(outputs[name], name, s.tau_min[i - 1], s.tau_max[i - 1])
            for name in (f"tau_mpc[{i}]", f"v[{i}]"):
                checked[name] = real(outputs[name], name)
            for name in (f"v_lb[{i}]", f"v_ub[{i}]"):
                checked[name] = real(outputs[name], name, finite=False)
            checked[f"r_used[{i}]"] = any_real(outputs[f"r_used[{i}]"], f"r_used[{i}]")
        status = checked["status"] = integer(outputs["status"], "status", min(Status), max(Status))
        n_dropped = checked["n_dropped"] = integer(outputs["n_dropped"], "n_dropped", 0, s.Nu - 1)
        if (n_dropped > 0) != (status == Status.RELAXED):
            raise ValueError(f"n_dropped = {n_dropped} with status {status}: moves are dropped exactly when the "
                             f"status is {int(Status.RELAXED)}")
        checked["step_time_us"] = real(outputs["step_time_us"], "step_time_us", 0.0)
        return checked

    def step(self, current_time: float, step_size: float) -> bool:
        Ts = self.controller.settings.Ts
        if not step_divides(step_size, Ts):
            raise ValueError(f"communication step {step_size:g} s does not divide the sampling time Ts = {Ts:g} s")
        k = sample_instant(current_time, step_size, Ts, self.next_sample)  # a sample (k Ts), else hold
        if k is not None:
            self._sample(k, Ts)
            self.next_sample = k + 1
        return True

    def _sample(self, k: int, Ts: float):
        i = self.inputs
        x = (i["q[1]"], i["qd[1]"], i["q[2]"], i["qd[2]"])
        start = time.perf_counter()
        if self.generator is None:
            r_now = (i["r[1]"], i["r[2]"])
            out = self.controller.step(x, r_now)
        else:
            out, r_now = self.controller.step_at(x, k, self.generator)
        elapsed = (time.perf_counter() - start) * 1e6
        o = self.outputs
        for field, first, second in JOINT_OUTPUTS:
            o[first], o[second] = getattr(out, field)
        o["r_used[1]"], o["r_used[2]"] = r_now
        o["status"], o["n_dropped"], o["step_time_us"] = int(out.status), int(out.n_dropped), elapsed
        self._report(k * Ts, out)

    def _report(self, t: float, out):
        """Log a fault (status >= 2) once when it starts or changes, and once when it ends."""
        reason = out.reason if out.status >= Status.FALLBACK else ""
        if reason == self.reported:
            return
        if reason:
            self.log(f"t = {t:g} s: safe torque sent (status {int(out.status)}): {reason}", Fmi2Status.warning)
        else:
            self.log(f"t = {t:g} s: recovered (status {int(out.status)}) after: {self.reported}", Fmi2Status.ok)
        self.reported = reason

