"""The project's FMU models and their declared settings: parameter values checked before a run.

A component whose model is one of these has its parameters checked against the declaration
(declarations) before any FMU is loaded: unknown names, values of the wrong type or out of
range, and cross-setting rules (N2 >= N1, tau_min < tau_max, ...) are one-line UserErrors
naming "component.parameter". Components of other models are checked by their FMU's
modelDescription only.
"""
from __future__ import annotations

import functools

from controller_fmu.core import ControllerSettings
from controller_fmu.reference import ReferenceSettings
from orchestrator.errors import UserError
from plant_fmu.model import ArmParameters
from plant_fmu.plant import PlantSettings
from twolink_shared.declarations import Parameter, build, parameters

# modelName -> the declared settings its FMU's parameters derive from (the slaves register the same).
MODELS = {"TwoLinkPlant": (ArmParameters, PlantSettings),
          "FLMPCController": (ControllerSettings, ReferenceSettings)}


@functools.cache  # the declarations are fixed: derived once per model
def declared_parameters(model: str) -> dict[str, Parameter]:
    """The FMI parameters of one of MODELS, by name (do not modify the dict)."""
    return {p.name: p for cls in MODELS[model] for p in parameters(cls)}


def checked_settings(component: str, model: str, given: dict) -> tuple:
    """The settings objects of `model` (one per class of MODELS[model]) with the values `given` by FMI name.

    A value may be text (from a command line), parsed by its declaration. Raises UserError naming
    "component.parameter".
    """
    declared = declared_parameters(model)
    values = {}
    for name, value in given.items():
        if name not in declared:
            raise UserError(f"{component}.{name}: {model} has no parameter {name!r} ('twolink parameters' lists them)")
        parameter = declared[name]
        try:
            values[name] = parameter.parse(value) if isinstance(value, str) and parameter.kind is not str \
                else parameter.declared.checked(name, value)
        except ValueError as error:
            raise UserError(f"{component}.{error}") from None
    names = {cls: {p.name for p in parameters(cls)} for cls in MODELS[model]}  # once, not per value
    try:
        return tuple(build(cls, {n: v for n, v in values.items() if n in names[cls]}) for cls in MODELS[model])
    except ValueError as error:
        raise UserError(f"{component}.{error}") from None


def torque_limits(controller_parameters: dict) -> tuple[tuple, tuple]:
    """(tau_min, tau_max) of a controller run with these parameters (its declared defaults for the others)."""
    settings = checked_settings("controller", "FLMPCController", controller_parameters)[0]
    return settings.tau_min, settings.tau_max
