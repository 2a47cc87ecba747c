"""A system as one FMU: FMPy's container FMU (`fmpy.container_fmu`) holding the components' FMUs, and a master that
runs it (`--master container`).

The container is an FMI 2.0 co-simulation FMU whose binary (FMPy's, Linux, Windows; written in Rust) reads
`resources/container.json`: the components (FMI 2.0 or 3.0 FMUs, extracted under `resources/`), the connections, and
the container's variables, each mapped onto a component's. Its variables here:
- `time`, value reference 0 (what FMPy's container reserves it for);
- every Real and Integer output of every component, as `component.output` (the master's result columns, in their
  order): `plant.q[1]`, `controller.tau[1]`, ...;
- every parameter of every component, and every input no connection sets, as `component.name`
  (`controller.lambda`, `plant.m2`, `controller.r[1]`); their start values are the system's values (the FMU's own
  where the system gives none), and the container sets the system's values at instantiation and at every fmi2Reset.

How it steps (FMPy 0.3.32's container, read in its source, `native/container-fmu/container-fmu/src/lib.rs`): every
component steps from the same inputs, then every connection is copied from output to input: **Jacobi**, the
`jacobi` master's ordering, which is why a container runs only Jacobi systems (`master` "jacobi" or "container").
Its doStep of N fixed steps (the system's step, `fixedStepSize`) runs N of them, so a master records a row every N
steps with one call. tests/cosim/test_container_fmu.py checks its rows against the `jacobi` master's.

Why FMI 2.0 for the container itself (FMPy's container speaks both): FMPy 0.3.32's FMI 3.0 modelDescription writer
puts a String parameter's start value in an attribute, which FMI 3.0's schema refuses (FMPy's own reader then rejects
the FMU); FMI 2.0 also lets the FMI Compliance Checker (which reads FMI 1.0 and 2.0 only) check it.
"""
from __future__ import annotations

import contextlib
import ctypes
import hashlib
import json
import shutil
import sys
import tempfile
import uuid
import zipfile
from dataclasses import replace
from pathlib import Path

import attrs
import numpy as np

from orchestrator.cosim import interrupts
from orchestrator.cosim.description import CONNECTED_TYPES, JACOBI_MASTERS, SystemDescription, start_text
from orchestrator.cosim.instance import FmuInstance, extraction_folder
from orchestrator.cosim.master import check_result_size, communication_steps, recorded_rows
from orchestrator.cosim.table import RunTable
from orchestrator.errors import UserError

MODEL_IDENTIFIER = "container_fmu"  # the name of FMPy's container binary
# FMPy's container binaries (fmpy/container_fmu/binaries/<platform tuple>) and their FMI 2.0 folders.
BINARIES = (("x86_64-linux", "linux64", "container_fmu.so"), ("x86_64-windows", "win64", "container_fmu.dll"))
CONTAINER_TYPES = {"Real": "Float64", "Integer": "Int32"}  # FMI 2.0 type -> the container's (FMI 3.0) names


def _fmu_start(variable) -> str | None:
    """The FMU's own start value of `variable` as a literal (FMPy keeps it as the XML's text)."""
    start = variable.start
    if start is None:
        return None
    if variable.type == "Boolean":
        return "true" if str(start).lower() in ("true", "1") else "false"
    return str(start)


class ContainerVariable:
    """One variable of the container: its FMI 2.0 declaration and the component variable it maps onto."""

    def __init__(self, component: str, variable, start: str | None, given: bool):
        self.name = f"{component}.{variable.name}"
        self.component, self.variable = component, variable
        self.start, self.given = start, given  # given: the system sets it (the container sets it at instantiation)

    def model_variable(self, value_reference: int, with_start: bool):
        from fmpy.model_description import ModelVariable

        v = self.variable
        output = v.causality == "output"
        return ModelVariable(name=self.name, valueReference=value_reference, type=v.type, causality=v.causality,
                             variability=v.variability, description=v.description, unit=v.unit,
                             initial="calculated" if output else None,
                             start=self.start if with_start and not output else None)


def container_variables(system: SystemDescription) -> list[ContainerVariable]:
    """The container's variables after `time`: the outputs (the master's columns, in order), then the parameters and
    the unconnected inputs of each component."""
    wired = {(wire.target, wire.input.name) for wire in system.wires}
    outputs, settable = [], []
    for name in system.order or ():
        model = system.model(name)
        given = system.component(name).parameters
        for kind in CONNECTED_TYPES:
            outputs += [ContainerVariable(name, v, None, False) for v in model.modelVariables
                        if v.causality == "output" and v.type == kind]
        for v in model.modelVariables:
            if v.causality == "parameter" or (v.causality == "input" and (name, v.name) not in wired):
                start = start_text(v.type, given[v.name]) if v.name in given else _fmu_start(v)
                settable.append(ContainerVariable(name, v, start, v.name in given))
    return outputs + settable


def _as_container_type(variable):
    """An FMI 2.0 component variable as the container's configuration names its type (Float64, Int32)."""
    return attrs.evolve(variable, type=CONTAINER_TYPES.get(variable.type, variable.type))


def _configuration(system: SystemDescription, variables: list[ContainerVariable], token: str,
                   stop_time: float | None = None):
    """FMPy's container Configuration of the system: its components, connections and variable mappings."""
    from fmpy.container_fmu import Configuration
    from fmpy.container_fmu.config import Component as ContainerComponent
    from fmpy.container_fmu.config import Connection
    from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription, ModelVariable

    components = {c.name: ContainerComponent(name=c.name, filename=Path(c.fmu), modelDescription=system.model(c.name))
                  for c in system.components}
    connections = [Connection(startElement=components[w.source], startConnectors=[_as_container_type(w.output)],
                              endElement=components[w.target], endConnectors=[w.input]) for w in system.wires]
    time = ModelVariable(name="time", valueReference=0, type="Real", causality="independent", variability="continuous")
    description = ModelDescription(
        fmiVersion="2.0", modelName="Container", instantiationToken=token,
        description=f"{' + '.join(system.order or ())} (FMPy's container FMU, Jacobi, step {system.step!r} s)",
        generationTool="twolink export-fmu (fmpy.container_fmu)",
        coSimulation=CoSimulation(modelIdentifier=MODEL_IDENTIFIER, canHandleVariableCommunicationStepSize=True,
                                  fixedInternalStepSize=system.step),
        defaultExperiment=DefaultExperiment(startTime="0.0", stepSize=repr(system.step),
                                            stopTime=None if stop_time is None else repr(float(stop_time))))
    units = {unit.name: unit for c in system.components for unit in system.model(c.name).unitDefinitions}
    description.unitDefinitions = list(units.values())  # the components' units, which their variables name
    description.modelVariables = [time] + [v.model_variable(i, with_start=True) for i, v in enumerate(variables, 1)]
    description.outputs = [_unknown(mv) for mv in description.modelVariables if mv.causality == "output"]
    description.initialUnknowns = list(description.outputs)
    # The mappings' keys carry a start value only where the system gives one: those the container sets.
    mappings = {v.model_variable(i, with_start=v.given): [(components[v.component], v.variable)]
                for i, v in enumerate(variables, 1)}
    return Configuration(parallelDoStep=False, modelDescription=description,
                         components=list(components.values()), connections=connections, variableMappings=mappings)


def _unknown(variable):
    from fmpy.model_description import Unknown

    return Unknown(variable=variable)


def check_container_system(system: SystemDescription) -> None:
    """A container steps Jacobi-fashion: a one-line UserError for a Gauss-Seidel system."""
    if system.master not in JACOBI_MASTERS:
        raise UserError(f"master {system.master!r}: FMPy's container FMU steps every component from the same "
                        f"inputs (Jacobi); use master {' or '.join(map(repr, JACOBI_MASTERS))}")


def _token(system: SystemDescription, variables: list[ContainerVariable]) -> str:
    """The container's GUID, from what it holds: the same system gives the same GUID."""
    content = json.dumps([[c.name, system.model(c.name).guid] for c in system.components]
                         + [[v.name, v.start, v.given] for v in variables] + [system.step, list(system.connections)])
    return str(uuid.UUID(hashlib.sha256(content.encode()).hexdigest()[:32]))


def write_container_folder(system: SystemDescription, folder: Path, parameters: bool = True,
                           stop_time: float | None = None) -> Path:
    """The container FMU of `system`, extracted, in the empty `folder` (modelDescription.xml, binaries/, resources/).

    parameters: False leaves the system's parameter values out (every component at its FMU's defaults), for a
    master that sets a run's values itself after each fmi2Reset. stop_time: the DefaultExperiment's (None: none)."""
    from fmpy.container_fmu import write_configuration
    from fmpy.model_description import write_model_description

    check_container_system(system)
    if not parameters:
        system = replace(system, components=tuple(replace(c, parameters={}) for c in system.components))
    stems: dict[str, Path] = {}
    for component in system.components:  # FMPy's container names a component's folder by its FMU's file name
        path = Path(component.fmu).resolve()
        if stems.setdefault(path.stem, path) != path:
            raise UserError(f"FMU files {stems[path.stem]} and {path}: FMPy's container FMU keeps each FMU in a folder "
                            "named after its file: give them different names")
    variables = container_variables(system)
    configuration = _configuration(system, variables, _token(system, variables), stop_time)
    for component in system.components:
        with zipfile.ZipFile(component.fmu) as archive:  # components of one FMU file share its folder
            archive.extractall(folder / "resources" / Path(component.fmu).stem)
    write_model_description(configuration.modelDescription, folder / "modelDescription.xml")
    write_configuration(configuration, folder / "resources" / "container.json")
    import fmpy.container_fmu

    binaries = Path(fmpy.container_fmu.__file__).parent / "binaries"
    for platform_tuple, platform, library in BINARIES:
        (folder / "binaries" / platform).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(binaries / platform_tuple / library, folder / "binaries" / platform / library)
    return folder


def write_container_fmu(system: SystemDescription, out: Path, parameters: bool = True,
                        stop_time: float | None = None, compress: bool = True) -> Path:
    """The container FMU of `system` (write_container_folder) as the file `out`, written to a temporary file and
    renamed; compress: False stores its files as they are (a master's own copy: about 1 s less to write)."""
    out = Path(out)
    with tempfile.TemporaryDirectory(prefix="twolink-container-") as scratch:
        folder = write_container_folder(system, Path(scratch) / "fmu", parameters, stop_time)
        partial = out.with_name(f".{out.name}.partial")
        try:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED) as archive:
                for path in sorted(folder.rglob("*")):
                    archive.write(path, path.relative_to(folder).as_posix())
            partial.replace(out)
        except BaseException:
            partial.unlink(missing_ok=True)
            raise
    return out


class ContainerInstance(FmuInstance):
    """The container, instantiated with logging off: FMPy's container then passes loggingOn on to the components
    and logs every FMI call they get through the host's logger (a Python callback a call). Errors still come."""

    LOGGING = False


class ContainerSystem:
    """A system run inside FMPy's container FMU: the master sets the parameters, calls doStep (one call per recorded
    row: `record_every` steps in one) and reads the recorded outputs; use as a context manager.

    The container is built from `system` (its FMUs, wires, step) without parameter values, loaded, given the
    system's values and initialized; `reset(system)` brings it back to t = 0 with another system's values (the same
    FMUs and wires), as a sweep runner does between points. Runs equal the `jacobi` master's (module docstring).
    """

    def __init__(self, system: SystemDescription):
        self.step, self.master = system.step, system.master
        self._stack = contextlib.ExitStack()
        try:
            self._stack.enter_context(interrupts.deferred())
            folder = extraction_folder()
            self._stack.callback(shutil.rmtree, folder, ignore_errors=True)
            path = write_container_fmu(system, folder / "container.fmu", parameters=False, compress=False)
            self.fmu = self._stack.enter_context(ContainerInstance(path, "container"))
            outputs = [v for v in self.fmu.description.modelVariables if v.causality == "output"]
            self.columns = [v.name for v in outputs]
            # A row is read in one call per type, straight into that type's table (the block's cursor moved row by
            # row); the run's table takes each type's columns at their places among the outputs (the master's order).
            by_type = [[v for v in outputs if v.type == kind] for kind in CONNECTED_TYPES]
            self._blocks = [(self.fmu.block([v.valueReference for v in chosen], kind),
                             np.array([1 + outputs.index(v) for v in chosen], dtype=np.intp))
                            for kind, chosen in zip(CONNECTED_TYPES, by_type) if chosen]
            self._set_parameters(system)
            self.fmu.initialize()
        except BaseException:
            self._stack.__exit__(*sys.exc_info())
            raise

    def _set_parameters(self, system: SystemDescription):
        for component in system.components:
            for name, value in component.parameters.items():
                self.fmu.set(f"{component.name}.{name}", value)

    def reset(self, system: SystemDescription) -> "ContainerSystem":
        """Back to t = 0 with the parameter values of `system` (fmi2Reset: every component reset, then initialized)."""
        for call, arguments in ((self.fmu.slave.reset, {}), (self.fmu.slave.setupExperiment, {"startTime": 0.0}),
                                (self.fmu.slave.enterInitializationMode, {})):
            self.fmu._call(call, **arguments)
        self._set_parameters(system)
        self.fmu.initialize()
        return self

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return self._stack.__exit__(*exc)

    def run_table(self, stop_time: float, progress: bool = False, start_time: float = 0.0,
                  record_every: int = 1) -> RunTable:
        """As System.run_table (orchestrator.cosim.master): the rows from start_time to stop_time, a row every
        `record_every` steps (one doStep of that many steps) and at stop_time. Only from where the container stands.

        A row costs one doStep and one read per type, each an untyped call into that type's table at the row's
        address: no Python object per value (README, Speed)."""
        steps = communication_steps(stop_time - start_time, self.step)
        count = recorded_rows(steps, record_every)
        check_result_size(count, len(self.columns) + 1, stop_time)
        done = np.minimum(np.arange(count) * record_every, steps)  # steps done at each row
        times = start_time + done * self.step
        tables = [np.empty((count, block.size), dtype=block.array.dtype) for block, _ in self._blocks]
        reads = [(block.cursor, block.fetch, (table.ctypes.data + np.arange(count) * table.strides[0]).tolist())
                 for (block, _), table in zip(self._blocks, tables)]
        try:
            self._read_row(reads, 0)
            do_step, read_row = self.fmu.do_step, self._read_row
            starts, sizes = times[:-1].tolist(), (np.diff(done) * self.step).tolist()
            with contextlib.ExitStack() as bar_stack:
                ticks = range(1, count)
                if progress and sys.stderr.isatty():
                    from tqdm import tqdm
                    ticks = bar_stack.enter_context(tqdm(ticks, desc="co-simulation", unit="row", leave=False))
                for row in ticks:
                    t = starts[row - 1]
                    interrupts.check(t)
                    do_step(t, sizes[row - 1])
                    read_row(reads, row)
        finally:
            for block, _ in self._blocks:  # back to their own buffers: the tables may go
                block.cursor.value = ctypes.addressof(block.values)
        rows = np.empty((count, len(self.columns) + 1))
        rows[:, 0] = times
        for (_, positions), table in zip(self._blocks, tables):
            rows[:, positions] = table
        return RunTable(rows, ["time"] + self.columns)

    @staticmethod
    def _read_row(reads, row: int):
        """Every type's outputs into its table's row `row` (reads: each block's cursor, fetch and row addresses)."""
        for cursor, fetch, addresses in reads:
            cursor.value = addresses[row]
            fetch()
