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
import math
import sys
from typing import TYPE_CHECKING, Any

import numpy as np

from orchestrator.cosim import interrupts
from orchestrator.cosim.description import CONNECTED_TYPES, Component, SystemDescription
from orchestrator.cosim.fmi3 import open_instance
from orchestrator.cosim.resources import available_memory
from orchestrator.cosim.table import RunTable
from orchestrator.errors import UserError

if TYPE_CHECKING:
    import pandas as pd


def communication_steps(stop_time: float, step: float) -> int:
    """How many steps of `step` make `stop_time`, which must be a positive multiple of it."""
    ratio = stop_time / step
    if not math.isfinite(ratio):
        raise UserError(f"stop time {stop_time!r}: {ratio} steps of {step!r}")
    steps = int(round(ratio))
    if steps < 1 or abs(steps * step - stop_time) > 1e-9 * max(1.0, stop_time):
        raise UserError(f"stop time {stop_time!r}: must be a positive multiple of the step {step}")
    return steps


def recorded_rows(steps: int, record_every: int) -> int:
    """The rows of a run of `steps` steps: the start, then every `record_every` steps and the end."""
    if not (isinstance(record_every, int) and record_every >= 1):
        raise UserError(f"record every {record_every!r} steps: must be a whole number >= 1")
    return 1 + -(-steps // record_every)


def check_result_size(rows: int, columns: int, stop_time: float, value_size: int = 8,
                      remedy: str = "record fewer rows (record_every, --record-every N) or run shorter"):
    """A one-line UserError, ending in `remedy`, if a result of `rows` x `columns` values of `value_size` bytes
    (8: a float in an array) would take more than half the memory available (the frame and the file's writer
    need it about twice)."""
    size, available = rows * columns * value_size, available_memory()
    if available is not None and size > available // 2:
        count = f"{rows:,}" if rows < 1e15 else f"{rows:.3g}"
        raise UserError(f"stop time {stop_time:g} s: the result would hold {count} rows x {columns} columns "
                        f"({size / 2**30:.3g} GiB), more than half the memory available ({available / 2**30:.3g} "
                        f"GiB): {remedy}")


def result_columns(system: SystemDescription) -> int:
    """The columns of a run's frame: time, then every Real and Integer output of every component."""
    return 1 + sum(1 for name in system.order or () for v in system.model(name).modelVariables
                   if v.causality == "output" and v.type in CONNECTED_TYPES)


def check_run_size(system: SystemDescription, stop_time: float, record_every: int = 1, start_time: float = 0.0):
    """Before any FMU is loaded: a one-line UserError if the run's result would not fit in memory."""
    steps = communication_steps(stop_time - start_time, system.step)
    check_result_size(recorded_rows(steps, record_every), result_columns(system), stop_time)


class Instance:
    """A component's FMU instance, its parameters set. Once bound to its part of the system's value vector
    (`outputs`, a numpy view), it reads its outputs into it (Reals straight from the FMU, Integers converted),
    all of them or only the connected ones, and sends its connected inputs from the vector."""

    def __init__(self, component: Component, model, exit_stack: contextlib.ExitStack):
        self.name = component.name
        self.fmu = exit_stack.enter_context(open_instance(component.fmu, component.name, model))
        for variable, value in component.parameters.items():
            self.fmu.set(variable, value)
        outputs = [v for v in model.modelVariables if v.causality == "output"]
        self._variables = [v for kind in CONNECTED_TYPES for v in outputs if v.type == kind]  # of the columns
        self.columns = [f"{self.name}.{v.name}" for v in self._variables]
        self.outputs = np.empty(0)
        self._all: list = []  # (block, positions in `outputs`: None if the block reads into them directly)
        self._connected: list = []
        self._inputs: list = []  # (block, indices into the system's value vector; None: the block is a view of it)

    def _blocks(self, positions: list[int], direct: bool) -> list:
        """A block per type of the outputs at `positions` of `columns`; a Real block of consecutive
        positions reads straight into `outputs` if `direct`."""
        blocks: list[tuple[Any, np.ndarray | None]] = []
        for kind in CONNECTED_TYPES:
            chosen = [i for i in positions if self._variables[i].type == kind]
            if not chosen:
                continue
            refs = [self._variables[i].valueReference for i in chosen]
            if direct and kind == "Real" and chosen == list(range(chosen[0], chosen[-1] + 1)):
                blocks.append((self.fmu.block(refs, kind, into=self.outputs[chosen[0]:chosen[-1] + 1]), None))
            else:
                blocks.append((self.fmu.block(refs, kind), np.array(chosen, dtype=np.intp)))
        return blocks

    def bind(self, values: np.ndarray, outputs: slice, connected: list[int], inputs: list[tuple]):
        """Read into `values[outputs]` (this component's part of the system's vector, one element per column);
        `connected`: the positions in `columns` of the outputs wired to an input; `inputs`: (input variable,
        index of its source in `values`) of every wire into this component."""
        self.outputs = values[outputs]
        self._all = self._blocks(list(range(len(self.columns))), direct=True)
        self._connected = self._blocks(sorted(set(connected)), direct=False)
        self._inputs = []
        for kind in CONNECTED_TYPES:
            wired = sorted(((variable, source) for variable, source in inputs if variable.type == kind),
                           key=lambda wire: wire[1])
            if not wired:
                continue
            refs, sources = [v.valueReference for v, _ in wired], [source for _, source in wired]
            if kind == "Real" and sources == list(range(sources[0], sources[-1] + 1)):
                # Sources side by side in the vector: the block sends straight from it, nothing copied.
                self._inputs.append((self.fmu.block(refs, kind, into=values[sources[0]:sources[-1] + 1]), None))
            else:
                self._inputs.append((self.fmu.block(refs, kind), np.array(sources, dtype=np.intp)))

    def read_outputs(self):
        self._read(self._all)

    def read_connected(self):
        """Only the outputs wired to an input."""
        self._read(self._connected)

    def _read(self, blocks):
        for block, positions in blocks:
            block.fetch()
            if positions is not None:
                self.outputs[positions] = block.array

    def write_inputs(self, values: np.ndarray):
        for block, sources in self._inputs:
            if sources is not None:
                block.array[:] = values[sources]
            block.send()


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
        """The value vector (one element per column, each component's outputs a view of it) and the wires."""
        index = {column: i for i, column in enumerate(self.columns)}
        self._row = np.zeros(1 + len(self.columns))  # a result row: time, then the value vector (a view)
        self.values = self._row[1:]
        offset = 0
        for comp in self.components:
            connected = [comp.columns.index(f"{w.source}.{w.output.name}") for w in wires if w.source == comp.name]
            inputs = [(w.input, index[f"{w.source}.{w.output.name}"]) for w in wires if w.target == comp.name]
            comp.bind(self.values, slice(offset, offset + len(comp.columns)), connected, inputs)
            offset += len(comp.columns)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return self._stack.__exit__(*exc)

    def run(self, stop_time: float, progress: bool = False, start_time: float = 0.0,
            record_every: int = 1) -> pd.DataFrame:
        """`run_table` as a pandas DataFrame."""
        return self.run_table(stop_time, progress, start_time, record_every).to_frame()

    def run_table(self, stop_time: float, progress: bool = False, start_time: float = 0.0,
                  record_every: int = 1) -> RunTable:
        """Every output of every component at each communication point from start_time (where the system
        stands: 0, or where a previous run or a restored state left it) to stop_time, time first.

        record_every: a row every that many steps (and at stop_time); between rows only the outputs
        wired to an input are read."""
        steps = communication_steps(stop_time - start_time, self.step)
        shape = (recorded_rows(steps, record_every), len(self.columns) + 1)
        check_result_size(*shape, stop_time)
        rows = np.empty(shape)
        row = 1
        self._read_all()
        self._row[0] = start_time
        rows[0] = self._row
        step = self._gauss_seidel if self.master == "gauss-seidel" else self._jacobi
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
                step(t, record)
                if record:
                    self._row[0] = start_time + (k + 1) * self.step
                    rows[row] = self._row
                    row += 1
        return RunTable(rows, ["time"] + self.columns)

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

    def _read_all(self):
        for comp in self.components:
            comp.read_outputs()

    def _jacobi(self, t, record=True):
        """Every component's inputs from the values at t, then every component steps, then the outputs are read."""
        for comp in self.components:
            comp.write_inputs(self.values)
        for comp in self.components:
            comp.fmu.do_step(t, self.step)
        for comp in self.components:
            comp.read_outputs() if record else comp.read_connected()

    def _gauss_seidel(self, t, record=True):
        """Each component in turn: its inputs from the freshest values, its step, its outputs read."""
        for comp in self.components:
            comp.write_inputs(self.values)
            comp.fmu.do_step(t, self.step)
            comp.read_outputs() if record else comp.read_connected()
