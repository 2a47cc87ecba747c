"""The project's models in a system: what the generic master leaves to the studies and the API (issue 30).

The master (orchestrator/cosim/) knows an FMU by its modelDescription alone. For the project's FMUs (the registry's
MODELS) the studies and the API also check each value against its declaration (range, choices, cross-setting
rules such as N2 >= N1) and parse a value given as text (``--param plant.m2=7.5``) by it.
"""
from __future__ import annotations

from typing import Any, Mapping

from orchestrator.cosim.description import SystemDescription
from orchestrator.errors import UserError
from orchestrator.registry import MODELS, checked_settings, declared_parameters


def checked(system: SystemDescription) -> SystemDescription:
    """`system`, once each component of a project model had its parameter values checked against the model's
    declarations; a UserError names ``component.parameter``."""
    for component in system.components:
        model = system.model(component.name).modelName
        if model in MODELS:
            checked_settings(component.name, model, system.parameter_values(component.name))
    return system


def parsed_value(system: SystemDescription, component: str, name: str, text: str):
    """The value of `text` for variable `name` of `component`: by its declaration for a project model's parameter,
    else by its FMI type."""
    model = system.model(system.component(component).name).modelName
    if model in MODELS and system.variable(component, name).causality == "parameter":
        try:
            return declared_parameters(model)[name].parse(text)
        except ValueError as error:
            raise UserError(f"{component}.{error}") from None
    return system.parse_value(component, name, text)


def with_assignments(system: SystemDescription, assignments: Mapping[str, Any]) -> SystemDescription:
    """`system` with the values of {"INSTANCE.NAME": value} set (as ``--param`` sets them: a text value of a
    variable that is no String is parsed, by its declaration for a project model), checked; `system` itself
    when there are none."""
    if not assignments:
        return system
    changes: dict[str, dict] = {}
    for qualified, value in assignments.items():
        instance, _, name = str(qualified).partition(".")
        if not name:
            raise UserError(f"param {qualified!r}: must be INSTANCE.NAME, e.g. controller.lambda or plant.m2")
        if isinstance(value, str) and system.variable(system.component(instance).name, name).type != "String":
            value = parsed_value(system, instance, name, value)
        changes.setdefault(instance, {})[name] = value
    return checked(system.with_parameters(changes))
