"""A small Modelica-like declaration vocabulary, free of FMI.

A model declares each variable once (name, start, unit, description); the FMU
adapters register these declarations with a causality (plant_fmu/fmi_base.py).
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Variable:
    """One declared variable: its FMI name, start value, unit and description."""

    name: str
    start: float | int | bool | str
    unit: str | None
    description: str
