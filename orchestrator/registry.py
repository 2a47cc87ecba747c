"""The project's FMU models, one record each: model name, FMU file, declared settings, slave and bundled packages.

The build (the slave script and the packages it bundles), the closed loop (instance names, FMU files),
the sweep spec, the API and the command line all read MODELS.

A component whose model is one of these has its parameters checked against the declaration
(declarations) before any FMU is loaded: unknown names, values of the wrong type or out of
range, and cross-setting rules (N2 >= N1, tau_min < tau_max, ...) are one-line UserErrors
naming "component.parameter". Components of other models are checked by their FMU's
modelDescription only.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

from controller_fmu.core import ControllerSettings
from controller_fmu.reference import ReferenceSettings
from orchestrator.errors import UserError, did_you_mean
from plant_fmu.model import ArmParameters
from plant_fmu.plant import PlantSettings
from twolink_shared.declarations import Parameter, build, parameters



@dataclass(frozen=True)
class Model:
    """One of the project's FMU models."""

    name: str                   # the FMU's modelName (the slave's class name)
    fmu: str                    # its file name, as `twolink build` writes it
    instance: str               # its instance name in the closed loop (studies/scenario.py)
    settings: tuple[type, ...]  # the declared settings its parameters derive from (the slave registers the same)
    slave: str                  # the pythonfmu slave script, relative to the repository
    packages: tuple[str, ...]   # the packages bundled into the FMU's resources


PLANT = Model("TwoLinkPlant", "TwoLinkPlant.fmu", "plant", (ArmParameters, PlantSettings),
              "plant_fmu/twolink_plant_slave.py", ("plant_fmu", "twolink_shared"))
# The controller's FL uses the arm's equations: it bundles plant_fmu too.
CONTROLLER = Model("FLMPCController", "FLMPCController.fmu", "controller", (ControllerSettings, ReferenceSettings),
                   "controller_fmu/flmpc_controller_slave.py", ("controller_fmu", "plant_fmu", "twolink_shared"))
MODELS = {model.name: model for model in (PLANT, CONTROLLER)}  # by modelName


@functools.cache  # the declarations are fixed: derived once per model
def declared_parameters(model: str) -> dict[str, Parameter]:
    """The FMI parameters of one of MODELS, by name (do not modify the dict)."""
    return {p.name: p for cls in MODELS[model].settings for p in parameters(cls)}


def checked_settings(component: str, model: str, given: dict) -> tuple:
    """The settings objects of `model` (one per class of MODELS[model].settings) with the values `given` by FMI name.

    A value may be text (from a command line), parsed by its declaration. Raises UserError naming
    "component.parameter".
    """
    declared = declared_parameters(model)
    values = {}
    for name, value in given.items():
        if name not in declared:
            raise UserError(f"{component}.{name}: {model} has no parameter {name!r}{did_you_mean(name, declared)} "
                            "('twolink parameters' lists them)")
        parameter = declared[name]
        try:
            values[name] = parameter.parse(value) if isinstance(value, str) and parameter.kind is not str \
                else parameter.declared.checked(name, value)
        except ValueError as error:
            raise UserError(f"{component}.{error}") from None
    classes = MODELS[model].settings
    names = {cls: {p.name for p in parameters(cls)} for cls in classes}  # once, not per value
    try:
        return tuple(build(cls, {n: v for n, v in values.items() if n in names[cls]}) for cls in classes)
    except ValueError as error:
        raise UserError(f"{component}.{error}") from None


def torque_limits(controller_parameters: dict) -> tuple[tuple, tuple]:
    """(tau_min, tau_max) of a controller run with these parameters (its declared defaults for the others)."""
    settings = checked_settings(CONTROLLER.instance, CONTROLLER.name, controller_parameters)[0]
    return settings.tau_min, settings.tau_max
