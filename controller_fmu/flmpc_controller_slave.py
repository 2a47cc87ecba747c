"""pythonfmu adapter of the FL-CMBPC controller: FMI 2.0 co-simulation FMU `FLMPCController`.

A thin layer over controller_fmu.core.FlMpcController. The module name is
unique to this FMU (pythonfmu imports the slave script by module name).
"""
from __future__ import annotations

import math
import time

from pythonfmu import DefaultExperiment
from pythonfmu.enums import Fmi2Status

from controller_fmu.core import (MAPPINGS, TAILS, TECHNIQUES, ControllerSettings, FlMpcController, Status,
                                 step_divides)
from controller_fmu.qp import QP_SOLVERS
from controller_fmu.reference import REFERENCE_KINDS, ReferenceGenerator
from fmu_support.variable import Variable, dataclass_variables
from fmu_support.slave import DeclaredSlave
from plant_fmu.model import ArmParameters

DEFAULTS = ControllerSettings()
ARM = dataclass_variables(ArmParameters, "arm.", lambda text: f"Controller's arm model: {text}")
REFERENCE_DEFAULTS = ReferenceGenerator.default("square")
REFERENCE_SOURCES = ("input",) + REFERENCE_KINDS

# FMI name -> (settings field, declaration) of the controller's scalar settings.
SETTINGS = {
    "Ts": ("Ts", Variable("Ts", DEFAULTS.Ts, "s", "Sampling time; the communication step must divide it")),
    "N1": ("N1", Variable("N1", DEFAULTS.N1, None, "Lower cost horizon N1 of eq. (5) (>= 1)")),
    "N2": ("N2", Variable("N2", DEFAULTS.N2, None, "Upper cost horizon N2 of eq. (5) (>= N1)")),
    "Nu": ("Nu", Variable("Nu", DEFAULTS.Nu, None, "Control horizon Nu of eq. (5) (1..N2)")),
    "lambda": ("lam", Variable("lambda", DEFAULTS.lam, None, "Weight lambda of the moves in the cost (5) (>= 0)")),
    "technique": ("technique", Variable("technique", DEFAULTS.technique, None,
                                        f"Constraint technique: {', '.join(TECHNIQUES)}")),
    "mapping": ("mapping", Variable("mapping", DEFAULTS.mapping, None,
                                    "Mapping of the torque box onto v: box (eq. 10), decoupled (eq. 12), "
                                    "exact (the polytope tau_min - alpha <= beta v <= tau_max - alpha)")),
    "solver": ("solver", Variable("solver", DEFAULTS.solver, None,
                                  f"QP solver: {', '.join(QP_SOLVERS)} (ldp: the paper's SVD + LDP/NNLS)")),
    "backend": ("backend", Variable("backend", DEFAULTS.backend or "", None,
                                    "cvxpy backend solver; empty: the project's default")),
    "tail": ("tail", Variable("tail", DEFAULTS.tail, None,
                              "Prediction after the Nu moves: zero (v = 0, H as printed) or hold (last move held)")),
    "delay_compensation": ("delay_compensation", Variable(
        "delay_compensation", DEFAULTS.delay_compensation, None,
        "Control the state predicted one step ahead from the torque already sent: for masters "
        "that step all FMUs before exchanging values (Jacobi), where the torque arrives one step late")),
}
REFERENCE = (
    Variable("reference", "input", None,
             f"Reference source: input (r[1], r[2] held over the horizon) or a built-in generator "
             f"({', '.join(REFERENCE_KINDS)}) that gives the MPC exact preview"),
    Variable("reference_period", REFERENCE_DEFAULTS.period, "s", "Period of the square and sine references"),
)


# ControlOutput field -> the FMU outputs of joints 1 and 2
JOINT_OUTPUTS = tuple((name, f"{name}[1]", f"{name}[2]") for name in ("tau", "tau_mpc", "v", "v_lb", "v_ub"))


def _joint_variables(prefix, values, unit, text):
    return [Variable(f"{prefix}[{i}]", float(values[i - 1]), unit, text.format(i=i)) for i in (1, 2)]


class FLMPCController(DeclaredSlave):
    author = "twolink-flmpc"
    description = (
        "FL-CMBPC controller of Son, Choi, Ryu, Kwon: feedback linearization (21) of the two-link arm and a "
        "constrained MPC (5)-(6) on the linearized model, torque limits mapped onto v by tech1 (13), tech2 (14) "
        "or the variable technique (15)-(16). Timing: the controller samples at Ts; at each sample instant "
        "t = k Ts it reads q, qd (and r) inside fmi2DoStep(t, h) and its outputs are the torque for [t, t + Ts], "
        "held between samples. With a master that steps the controller, passes tau on and then steps the plant "
        "(Gauss-Seidel) there is no delay; with a master that steps all FMUs and then exchanges (Jacobi) the "
        "plant applies the torque one step late: set delay_compensation. Reference preview: reference = input "
        "holds r[1], r[2] over the horizon; step/square/sine use the built-in generator with exact preview.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        arm = list(ARM)
        limits = (_joint_variables("tau_min", DEFAULTS.tau_min, "N.m", "Lower torque limit of joint {i}")
                  + _joint_variables("tau_max", DEFAULTS.tau_max, "N.m", "Upper torque limit of joint {i}"))
        reference = (_joint_variables("reference_amplitude", REFERENCE_DEFAULTS.amplitude, "rad",
                                      "Amplitude of the built-in reference of joint {i}")
                     + _joint_variables("reference_offset", REFERENCE_DEFAULTS.offset, "rad",
                                        "Offset of the built-in reference of joint {i}"))
        for var in [s for _, s in SETTINGS.values()] + arm + limits + list(REFERENCE) + reference:
            self.declare_parameter(var)
        self.inputs = {}
        for name, unit, text in (("q", "rad", "Measured angle of link {i}"),
                                 ("qd", "rad/s", "Measured angular velocity of link {i}"),
                                 ("r", "rad", "Reference for the angle of link {i} (reference = input)")):
            for var in _joint_variables(name, (0.0, 0.0), unit, text):
                self.inputs[var.name] = var.start
                self.declare(var, "input", getter=lambda n=var.name: self.inputs[n],
                             setter=lambda v, n=var.name: self.inputs.__setitem__(n, v))
        self.outputs = {}
        for name, unit, text in (
                ("tau", "N.m", "Torque sent to joint {i}, always within the limits"),
                ("tau_mpc", "N.m", "Torque the MPC asked for at joint {i}, before the final saturation"),
                ("v", "rad/s2", "First move v of the linearized model, joint {i}"),
                ("v_lb", "rad/s2", "Lower bound in force on the first move, joint {i} (exact: the polytope's bounding box)"),
                ("v_ub", "rad/s2", "Upper bound in force on the first move, joint {i} (exact: the polytope's bounding box)"),
                ("r_used", "rad", "Reference r(k) the controller used at the last sample, joint {i}")):
            for var in _joint_variables(name, (0.0, 0.0), unit, text):
                self._declare_output(var)
        self._declare_output(Variable("status", 0, None, "0 ok, 1 infeasible: constraints of the last move(s) "
                                      "dropped, 2 fallback: the QP failed, safe torque sent, 3 bad input "
                                      "(NaN or infinite state or reference): safe torque sent"))
        self._declare_output(Variable("n_dropped", 0, None, "Moves whose constraints were dropped to regain feasibility"))
        self._declare_output(Variable("step_time_us", 0.0, "us", "Wall time of this sample's FL, mapping and QP"))
        self.controller = self.generator = None
        self.next_sample = 0

    def _declare_output(self, var: Variable):
        self.outputs[var.name] = var.start
        self.declare(var, "output", getter=lambda: self.outputs[var.name])

    def initialize(self):
        p = self.parameters
        arm = ArmParameters(**{a.name[len("arm."):]: p[a.name] for a in ARM})
        settings = {field: p[name] for name, (field, _) in SETTINGS.items()}
        settings["backend"] = settings["backend"] or None
        self.controller = FlMpcController(ControllerSettings(
            arm=arm, tau_min=(p["tau_min[1]"], p["tau_min[2]"]), tau_max=(p["tau_max[1]"], p["tau_max[2]"]),
            **settings))
        if p["reference"] not in REFERENCE_SOURCES:
            raise ValueError(f"reference {p['reference']!r}: must be one of {', '.join(REFERENCE_SOURCES)}")
        self.generator = None if p["reference"] == "input" else ReferenceGenerator(
            kind=p["reference"], amplitude=(p["reference_amplitude[1]"], p["reference_amplitude[2]"]),
            period=p["reference_period"], offset=(p["reference_offset[1]"], p["reference_offset[2]"]))
        self.next_sample = 0

    def step(self, current_time: float, step_size: float) -> bool:
        Ts = self.controller.settings.Ts
        if not step_divides(step_size, Ts):
            raise ValueError(f"communication step {step_size:g} s does not divide the sampling time Ts = {Ts:g} s")
        if current_time >= self.next_sample * Ts - 1e-9 * Ts:  # a sample instant: compute, else hold
            self._sample(current_time, Ts)
            self.next_sample = math.floor(current_time / Ts + 1e-9) + 1
        return True

    def _sample(self, t: float, Ts: float):
        i = self.inputs
        x = (i["q[1]"], i["qd[1]"], i["q[2]"], i["qd[2]"])
        if self.generator is None:
            r_now = (i["r[1]"], i["r[2]"])
            reference = r_now
        else:
            r_now = self.generator.value(t)
            reference = self.generator.preview(t, self.controller.settings.N2, Ts)
        start = time.perf_counter()
        out = self.controller.step(x, reference)
        elapsed = (time.perf_counter() - start) * 1e6
        o = self.outputs
        for field, first, second in JOINT_OUTPUTS:
            o[first], o[second] = getattr(out, field)
        o["r_used[1]"], o["r_used[2]"] = r_now
        o["status"], o["n_dropped"], o["step_time_us"] = int(out.status), int(out.n_dropped), elapsed
        if out.status == Status.BAD_INPUT:
            self.log(f"t = {t:g} s: non-finite state or reference, safe torque sent", Fmi2Status.warning)

