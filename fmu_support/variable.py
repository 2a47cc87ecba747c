"""A small Modelica-like declaration vocabulary, free of FMI.

A model declares each variable once (name, start, unit, description); the FMU
adapters register these declarations with a causality (fmu_support/slave.py).
"""
from __future__ import annotations

from dataclasses import dataclass, fields


@dataclass(frozen=True)
class Variable:
    """One declared variable: its FMI name, start value, unit and description."""

    name: str
    start: float | int | bool | str
    unit: str | None
    description: str


def dataclass_variables(cls, prefix: str = "", describe=lambda text: text) -> tuple[Variable, ...]:
    """The Variables of a dataclass whose fields carry "unit" and "description" metadata (e.g. ArmParameters)."""
    return tuple(Variable(prefix + f.name, f.default, f.metadata["unit"], describe(f.metadata["description"]))
                 for f in fields(cls))
