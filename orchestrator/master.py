"""The co-simulation master: FMUs, parameters and connections as data, stepped through FMPy.

A system description is a plain dict (JSON-able):

    {"step": 0.01,
     "master": "gauss-seidel" | "jacobi",
     "components": {"controller": {"fmu": "fmus/FLMPCController.fmu",
                                   "model": "FLMPCController",
                                   "parameters": {"N2": 20, ...}},
                    "plant": {...}},
     "order": ["controller", "plant"],
     "connections": [["plant.q[1]", "controller.q[1]"], ...]}

Orderings, per communication step [t, t + step]:
- gauss-seidel: the components step in `order`; each reads its inputs just
  before it steps, so the plant gets the torque the controller computed from
  x(t) in the same step: no delay.
- jacobi: every component reads the values all outputs had at t, then all
  step: what libcosim and FMPy's SSP runner do. The plant gets the torque of
  the previous step: one step of delay.
"""
from __future__ import annotations

import contextlib
import math

import numpy as np
import pandas as pd

from orchestrator.errors import UserError
from orchestrator.fmu_instance import FmuInstance

MASTERS = ("gauss-seidel", "jacobi")


def communication_steps(stop_time: float, step: float) -> int:
    """How many steps of `step` make `stop_time`, which must be a positive multiple of it."""
    steps = int(round(stop_time / step))
    if steps < 1 or abs(steps * step - stop_time) > 1e-9 * max(1.0, stop_time):
        raise UserError(f"stop time {stop_time!r}: must be a positive multiple of the step {step}")
    return steps


def split_name(qualified: str) -> tuple[str, str]:
    """'plant.q[1]' -> ('plant', 'q[1]')."""
    component, _, variable = qualified.partition(".")
    if not variable:
        raise UserError(f"connection end {qualified!r}: must be 'component.variable'")
    return component, variable


class Component:
    """An FMU instance with vectorized access to its outputs and connected inputs."""

    def __init__(self, name: str, spec: dict, exit_stack: contextlib.ExitStack):
        self.name = name
        self.fmu = exit_stack.enter_context(FmuInstance(spec["fmu"], name, spec.get("model")))
        for variable, value in spec.get("parameters", {}).items():
            self.fmu.set(variable, value)
        outputs = [v for v in self.fmu.description.modelVariables if v.causality == "output"]
        by_type = {kind: [v for v in outputs if v.type == kind] for kind in ("Real", "Integer")}
        self._output_blocks = [self.fmu.block([v.valueReference for v in variables], kind)
                               for kind, variables in by_type.items() if variables]
        self.columns = [f"{name}.{v.name}" for variables in by_type.values() for v in variables]
        self.input_refs: list[int] = []
        self.input_sources: list[int] = []  # indices into the system's value vector
        self._input_block = None

    def read_outputs(self) -> list:
        values = []
        for block in self._output_blocks:
            values += block.get()
        return values

    def write_inputs(self, values):
        if self.input_refs:
            if self._input_block is None:
                self._input_block = self.fmu.block(self.input_refs)
            self._input_block.set([values[i] for i in self.input_sources])


class System:
    """A loaded, connected system, ready to run; use as a context manager."""

    def __init__(self, description: dict):
        self.step = float(description.get("step", 0.01))
        if not (math.isfinite(self.step) and self.step > 0):
            raise UserError(f"system step = {description.get('step')!r}: must be a number > 0")
        self.master = description.get("master", "gauss-seidel")
        if self.master not in MASTERS:
            raise UserError(f"master {self.master!r}: must be one of {', '.join(MASTERS)}")
        self._stack = contextlib.ExitStack()
        try:
            specs = description["components"]
            order = description.get("order", list(specs))
            self.components = [Component(name, specs[name], self._stack) for name in order]
            self.columns = [c for comp in self.components for c in comp.columns]
            self._connect(description.get("connections", []))
            for comp in self.components:
                comp.fmu.initialize()
        except BaseException:
            self._stack.close()
            raise

    def _connect(self, connections):
        index = {column: i for i, column in enumerate(self.columns)}
        by_name = {c.name: c for c in self.components}
        for source, target in connections:
            if source not in index:
                component, variable = split_name(source)
                if component not in by_name:
                    raise UserError(f"connection {source} -> {target}: no component named {component!r}")
                by_name[component].fmu.variable(variable)  # names a missing variable
                raise UserError(f"connection {source} -> {target}: {source} is not a Real or Integer output")
            component, variable = split_name(target)
            if component not in by_name:
                raise UserError(f"connection {source} -> {target}: no component named {component!r}")
            v = by_name[component].fmu.variable(variable)
            if v.causality != "input":
                raise UserError(f"connection {source} -> {target}: {target} is not an input")
            by_name[component].input_refs.append(v.valueReference)
            by_name[component].input_sources.append(index[source])

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._stack.close()

    def run(self, stop_time: float, progress: bool = False) -> pd.DataFrame:
        """Every output of every component at each communication point, time first."""
        steps = communication_steps(stop_time, self.step)
        rows = np.empty((steps + 1, len(self.columns) + 1))
        values = self._read_all()
        rows[0] = [0.0] + values
        ticks = range(steps)
        if progress:
            from tqdm import tqdm
            ticks = tqdm(ticks, desc="co-simulation", unit="step", leave=False)
        for k in ticks:
            t = k * self.step
            values = self._gauss_seidel(t, values) if self.master == "gauss-seidel" else self._jacobi(t, values)
            rows[k + 1] = [(k + 1) * self.step] + values
        return pd.DataFrame(rows, columns=["time"] + self.columns)

    def _read_all(self) -> list:
        return [v for comp in self.components for v in comp.read_outputs()]

    def _jacobi(self, t, values):
        for comp in self.components:
            comp.write_inputs(values)
        for comp in self.components:
            comp.fmu.do_step(t, self.step)
        return self._read_all()

    def _gauss_seidel(self, t, values):
        values = list(values)
        offset = 0
        for comp in self.components:
            comp.write_inputs(values)
            comp.fmu.do_step(t, self.step)
            fresh = comp.read_outputs()
            values[offset:offset + len(fresh)] = fresh
            offset += len(fresh)
        return values
