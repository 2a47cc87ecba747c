"""The co-simulation master: a SystemDescription (orchestrator.cosim.description) stepped through FMPy.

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
import sys

import numpy as np
import pandas as pd

from orchestrator.cosim import interrupts
from orchestrator.cosim.description import CONNECTED_TYPES, MASTERS, Component, SystemDescription  # noqa: F401 (MASTERS, the orderings, for the CLI)
from orchestrator.cosim.instance import FmuInstance
from orchestrator.errors import UserError


def communication_steps(stop_time: float, step: float) -> int:
    """How many steps of `step` make `stop_time`, which must be a positive multiple of it."""
    steps = int(round(stop_time / step))
    if steps < 1 or abs(steps * step - stop_time) > 1e-9 * max(1.0, stop_time):
        raise UserError(f"stop time {stop_time!r}: must be a positive multiple of the step {step}")
    return steps


class Instance:
    """A component's FMU instance, its parameters set, with vectorized access to its outputs and connected inputs."""

    def __init__(self, component: Component, model, exit_stack: contextlib.ExitStack):
        self.name = component.name
        self.fmu = exit_stack.enter_context(FmuInstance(component.fmu, component.name, model))
        for variable, value in component.parameters.items():
            self.fmu.set(variable, value)
        outputs = [v for v in model.modelVariables if v.causality == "output"]
        by_type = {kind: [v for v in outputs if v.type == kind] for kind in CONNECTED_TYPES}
        self._output_blocks = [self.fmu.block([v.valueReference for v in variables], kind)
                               for kind, variables in by_type.items() if variables]
        self._refs = [v.valueReference for variables in by_type.values() for v in variables]  # of the columns
        self.columns = [f"{self.name}.{v.name}" for variables in by_type.values() for v in variables]
        self._types = [v.type for variables in by_type.values() for v in variables]  # of the columns
        self._connected_blocks: list = []
        self.connected: list[int] = []  # positions in `columns` of the outputs wired to an input
        self.input_refs: list[int] = []
        self.input_sources: list[int] = []  # indices into the system's value vector
        self._input_block = None

    def read_outputs(self) -> list:
        values = []
        for block in self._output_blocks:
            values += block.get()
        return values

    def connect_outputs(self, positions):
        """Read only the outputs at these positions of `columns` in read_connected (set once, by System)."""
        self.connected = sorted(set(positions))
        self._connected_blocks = []
        for kind in CONNECTED_TYPES:
            refs = [self._refs[i] for i in self.connected if self._types[i] == kind]
            if refs:
                self._connected_blocks.append(self.fmu.block(refs, kind))
        self.connected = [i for kind in CONNECTED_TYPES for i in self.connected if self._types[i] == kind]

    def read_connected(self) -> list:
        """The outputs at `connected`, in that order."""
        values = []
        for block in self._connected_blocks:
            values += block.get()
        return values

    def write_inputs(self, values):
        if self.input_refs:
            if self._input_block is None:
                self._input_block = self.fmu.block(self.input_refs)
            self._input_block.set([values[i] for i in self.input_sources])


class System:
    """A validated system, loaded and connected, ready to run; use as a context manager.

    From loading to closing, Ctrl-C is deferred (orchestrator.cosim.interrupts): never raised inside an
    FMI call, it ends the run between two steps as `Interrupted`, the FMUs freed as on any error.

    Parameters
    ----------
    system : SystemDescription
        The components, connections, step and master to run.

    Raises
    ------
    orchestrator.errors.UserError
        An FMU fails to load or to initialize (its log says why).

    Examples
    --------
    >>> from orchestrator import System
    >>> from orchestrator.studies.scenario import closed_loop_system
    >>> with System(closed_loop_system("fmus", reference="sine")) as running:  # doctest: +SKIP
    ...     frame = running.run(1.0)       # 0 to 1 s
    ...     saved = running.get_state()
    ...     later = running.run(2.0, start_time=1.0)
    """

    def __init__(self, system: SystemDescription):
        self.step, self.master = system.step, system.master
        self._stack = contextlib.ExitStack()
        try:
            self._stack.enter_context(interrupts.deferred())  # entered first, left last
            by_name = {c.name: c for c in system.components}
            self.components = []
            for name in system.order or ():  # a tuple once described
                self.components.append(Instance(by_name[name], system.model(name), self._stack))
                interrupts.check()
            self.columns = [c for comp in self.components for c in comp.columns]
            self._connect(system.wires)
            for comp in self.components:
                comp.fmu.initialize()
            interrupts.check()
        except BaseException:
            self._stack.__exit__(*sys.exc_info())
            raise

    def _connect(self, wires):
        index = {column: i for i, column in enumerate(self.columns)}
        by_name = {c.name: c for c in self.components}
        for wire in wires:
            by_name[wire.target].input_refs.append(wire.input.valueReference)
            by_name[wire.target].input_sources.append(index[f"{wire.source}.{wire.output.name}"])
        sources = {wire.source: [] for wire in wires}
        for wire in wires:
            sources[wire.source].append(by_name[wire.source].columns.index(f"{wire.source}.{wire.output.name}"))
        for comp in self.components:
            comp.connect_outputs(sources.get(comp.name, []))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return self._stack.__exit__(*exc)

    def run(self, stop_time: float, progress: bool = False, start_time: float = 0.0,
            record_every: int = 1) -> pd.DataFrame:
        """Every output of every component at each communication point from start_time (where the system
        stands: 0, or where a previous run or a restored state left it) to stop_time, time first.

        record_every: a row every that many steps (and at stop_time); between rows only the outputs
        wired to an input are read."""
        if not (isinstance(record_every, int) and record_every >= 1):
            raise UserError(f"record every {record_every!r} steps: must be a whole number >= 1")
        steps = communication_steps(stop_time - start_time, self.step)
        rows = np.empty((1 + -(-steps // record_every), len(self.columns) + 1))  # start, then every N (and the end)
        row = 1
        values = self._read_all()
        rows[0] = [start_time] + values
        # A progress bar only on a terminal: elsewhere (logs, CI, pipes) its carriage-return frames are noise.
        show = progress and sys.stderr.isatty()
        with contextlib.ExitStack() as bar_stack:
            ticks = range(steps)
            if show:
                from tqdm import tqdm
                ticks = bar_stack.enter_context(tqdm(ticks, desc="co-simulation", unit="step", leave=False))
            for k in ticks:
                t = start_time + k * self.step
                interrupts.check(t)
                record = (k + 1) % record_every == 0 or k + 1 == steps
                if self.master == "gauss-seidel":
                    values = self._gauss_seidel(t, values, record)
                else:
                    values = self._jacobi(t, values, record)
                if record:
                    rows[row] = [start_time + (k + 1) * self.step] + values
                    row += 1
        return pd.DataFrame(rows, columns=["time"] + self.columns)

    def get_state(self) -> list:
        """The FMU state of every component (fmi2GetFMUstate), for set_state; free them with free_state."""
        return [comp.fmu.get_state() for comp in self.components]

    def set_state(self, states: list):
        """Every component back to a get_state() of this system (or deserialized for it)."""
        for comp, state in zip(self.components, states):
            comp.fmu.set_state(state)

    def free_state(self, states: list):
        """Release the FMU states of a get_state()."""
        for comp, state in zip(self.components, states):
            comp.fmu.free_state(state)

    def _read_all(self) -> list:
        return [v for comp in self.components for v in comp.read_outputs()]

    def _jacobi(self, t, values, record=True):
        for comp in self.components:
            comp.write_inputs(values)
        for comp in self.components:
            comp.fmu.do_step(t, self.step)
        if record:
            return self._read_all()
        values = list(values)
        offset = 0
        for comp in self.components:
            self._update_connected(comp, values, offset)
            offset += len(comp.columns)
        return values

    def _gauss_seidel(self, t, values, record=True):
        values = list(values)
        offset = 0
        for comp in self.components:
            comp.write_inputs(values)
            comp.fmu.do_step(t, self.step)
            if record:
                fresh = comp.read_outputs()
                values[offset:offset + len(fresh)] = fresh
            else:
                self._update_connected(comp, values, offset)
            offset += len(comp.columns)
        return values

    @staticmethod
    def _update_connected(comp, values, offset):
        for position, value in zip(comp.connected, comp.read_connected()):
            values[offset + position] = value
