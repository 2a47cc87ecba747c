"""What a user rarely means in a system, said once per run (issue 31): each a one-line warning, an error with strict.

- the plant's torque limits or arm differ from the controller's model of them (a mismatch may be wanted:
  a robustness study; it is said, with both values, not refused);
- an input that no connection and no value sets (it keeps its start value all run);
- a Gauss-Seidel order that steps a controller after a component it drives: that component gets the controller's
  output one step late.
"""
from __future__ import annotations

import sys
import warnings

from orchestrator.cosim.description import SystemDescription
from orchestrator.errors import SystemWarning, UserError
from orchestrator.registry import CONTROLLER, PLANT, declared_parameters
from plant_fmu.model import ArmParameters
from twolink_shared.declarations import parameters

STRICT_HINT = "an error with strict, --strict"


def value_of(system: SystemDescription, component: str, name: str):
    """The value `component` runs with for `name`: the one given, else the FMU's start value (parsed)."""
    given = system.component(component).parameters
    if name in given:
        return given[name]
    variable = system.variable(component, name)
    declared = declared_parameters(system.model(component).modelName).get(name)
    return declared.parse(variable.start) if declared is not None else variable.start


def _instances(system: SystemDescription, model: str) -> list[str]:
    return [c.name for c in system.components if system.model(c.name).modelName == model]


def _number(value) -> str:
    return f"{float(value):g}"


def torque_limit_mismatches(system: SystemDescription, controller: str, plant: str) -> list[str]:
    """The joints whose plant limit |tau| <= tau_max[i] is not the controller's [tau_min[i], tau_max[i]]."""
    found = []
    for i in (1, 2):
        plant_max = value_of(system, plant, f"tau_max[{i}]")
        low, high = value_of(system, controller, f"tau_min[{i}]"), value_of(system, controller, f"tau_max[{i}]")
        if (low, high) != (-plant_max, plant_max):
            found.append(f"{plant}.tau_max[{i}] = {_number(plant_max)} N.m, but {controller} plans with "
                         f"tau_min[{i}], tau_max[{i}] = {_number(low)}, {_number(high)} N.m (set "
                         f"{controller}.tau_min[{i}] and {controller}.tau_max[{i}] too, unless it is meant)")
    return found


def arm_mismatch(system: SystemDescription, controller: str, plant: str) -> list[str]:
    """One line naming every arm parameter whose plant value differs from the controller's model (arm.NAME)."""
    differing = []
    for p in parameters(ArmParameters):
        in_plant, in_model = value_of(system, plant, p.name), value_of(system, controller, f"arm.{p.name}")
        if in_plant != in_model:
            differing.append(f"{p.name} {_number(in_plant)} (plant) vs {_number(in_model)} ({controller}.arm.{p.name})"
                             f"{' ' + p.unit if p.unit else ''}")
    if not differing:
        return []
    return [f"model mismatch: {plant}'s arm is not {controller}'s model of it: {'; '.join(differing)} "
            "(meant for a robustness study? then ignore this)"]


def unset_inputs(system: SystemDescription) -> list[str]:
    """Inputs no connection and no value set (the controller's r[i] only count with reference = input)."""
    connected = {(wire.target, wire.input.name) for wire in system.wires}
    found = []
    for component in system.components:
        model = system.model(component.name)
        for variable in model.modelVariables:
            if variable.causality != "input" or (component.name, variable.name) in connected \
                    or variable.name in component.parameters:
                continue
            if model.modelName == CONTROLLER.name and variable.name.startswith("r[") \
                    and value_of(system, component.name, "reference") != "input":
                continue  # the built-in reference generator: r[i] is not read
            found.append(f"{component.name}.{variable.name}: no connection and no value set it (it keeps its start "
                         f"value {variable.start} all run)")
    return found


def delayed_outputs(system: SystemDescription) -> list[str]:
    """Gauss-Seidel: a controller's output wired to a component that steps before it arrives one step late."""
    if system.master != "gauss-seidel":
        return []  # Jacobi delays every wire by one step, by definition (delay compensation is for that)
    position = {name: k for k, name in enumerate(system.order or ())}
    controllers = set(_instances(system, CONTROLLER.name))
    late = [wire for wire in system.wires
            if wire.source in controllers and position[wire.target] < position[wire.source]]
    if not late:
        return []
    names = ", ".join(f"{w.target}.{w.input.name}" for w in late)
    first = sorted({w.source for w in late} | {w.target for w in late}, key=lambda n: n not in controllers)
    return [f"order {list(system.order or ())}: {names} get {late[0].source}'s output one step late under "
            f"gauss-seidel (step it first: \"order\": {first!r}, unless the delay is meant)"]


def system_warnings(system: SystemDescription) -> list[str]:
    """Every warning of the module docstring for `system`, in order."""
    found = unset_inputs(system) + delayed_outputs(system)
    controllers, plants = _instances(system, CONTROLLER.name), _instances(system, PLANT.name)
    if len(controllers) == 1 and len(plants) == 1:
        found = torque_limit_mismatches(system, controllers[0], plants[0]) \
            + arm_mismatch(system, controllers[0], plants[0]) + found
    return found


def warn_about(system: SystemDescription, strict: bool = False) -> list[str]:
    """`system_warnings`, each issued once as a SystemWarning; with `strict` the first is a UserError instead."""
    found = system_warnings(system)
    if strict and found:
        raise UserError(f"{found[0]} ({STRICT_HINT})")
    for message in found:
        warnings.warn(message, SystemWarning, stacklevel=_first_caller_outside())
    return found


def _first_caller_outside() -> int:
    """The stack level, for warnings.warn in warn_about, of the first frame outside the orchestrator: the user's
    call of simulate, compare, ... however many of the API's and the studies' frames are between."""
    frame, level = sys._getframe(2), 2  # 1: warn_about
    while frame.f_back is not None and frame.f_globals.get("__name__", "").startswith("orchestrator."):
        frame, level = frame.f_back, level + 1
    return level
