"""The variables an FMU adapter registers: name, start value, unit, description, range.

Parameters come from the models' declarations (twolink_shared.declarations); inputs
and outputs are declared by the adapters themselves.
"""
from __future__ import annotations

from dataclasses import dataclass

from twolink_shared.declarations import parameters


@dataclass(frozen=True)
class Variable:
    """One variable: its FMI name, start value, unit, description and (numbers) declared range."""

    name: str
    start: float | int | bool | str
    unit: str | None
    description: str
    minimum: float | None = None
    maximum: float | None = None


def declared_variables(cls) -> tuple[Variable, ...]:
    """The FMI parameters of a declared settings dataclass (see declarations), in declaration order.

    A range the FMI attributes cannot say (a choice among strings, an open bound) goes into the description.
    """
    result = []
    for p in parameters(cls):
        allowed = p.declared.range_text()
        description = f"{p.description} ({allowed})" if allowed else p.description
        result.append(Variable(p.name, p.default, p.unit, description, p.declared.minimum, p.declared.maximum))
    return tuple(result)
