"""An SSP archive (orchestrator.ssp.writer) run in FMPy's SSP runner, with the help it needs: FMPy 0.3.32 ignores the
SSD's parameter bindings and step size (both passed in here), sets a Boolean to `value != 0.0` and a String not at
all (typed values, strings set by hand). Archives of orchestrator.ssp.writer also run right in FMPy's plain
`simulate_ssp` (their configured FMU copies: orchestrator.ssp.configured); this runner gives the same numbers and
reads archives of other writers too."""
from __future__ import annotations

import contextlib
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd

from orchestrator.cosim import interrupts
from orchestrator.cosim.instance import extraction_folder, logging_callbacks
from orchestrator.cosim.log import FmuLog
from orchestrator.cosim.master import communication_steps
from orchestrator.errors import FmuStepRefused, UserError
from orchestrator.ssp.writer import output_connectors


def run_ssp_fmpy(path: Path, stop_time: float, step: float) -> pd.DataFrame:
    """The archive run in FMPy's SSP runner: "time" and every output connector at t = 0, step, .., stop_time (the
    result files' convention, orchestrator.cosim.outputs: the row at t = 0 holds the outputs after initialization).

    FMPy 0.3.32 starts every connector at 0.0, so in the first step a connected input
    sees 0.0 where libcosim and our master pass the output's value at t = 0.
    """
    from fmpy.ssp import simulation
    from fmpy.ssp.ssd import find_components

    steps = communication_steps(stop_time, step)
    outputs = output_connectors(path)
    components = find_components(_fmpy_ssd(path).system)
    parameters = _fmpy_parameter_set(components)
    initial: dict[str, float] = {}
    with _fmpy_patched(simulation, path, initial), interrupts.deferred():
        # it steps while t < stop_time with t summed up: half a step short gives exactly `steps` steps
        result = simulation.simulate_ssp(str(path), stop_time=(steps - 0.5) * step, step_size=step,
                                         parameter_set=parameters)
    # its rows are stamped with the time a step started, not the time of the values; it records no row at t = 0
    frame = pd.DataFrame({column: np.concatenate([[initial[column]], result[column]]) for column, *_ in outputs})
    frame.insert(0, "time", step * np.arange(0, steps + 1))
    return frame


@contextmanager
def _fmpy_patched(simulation, path: Path, initial: dict):
    """FMPy 0.3.32's SSP runner made safe to run, and `initial` filled with each output connector's value after
    initialization ("component.connector"; FMPy's rows start after the first step): it raises on String
    variables (here it sets String parameters); it unpacks the archive and each FMU into folders of the temporary folder that it never
    removes when a call fails (here: all under one folder, removed on every way out); it raises a bare
    Exception when an FMU does not instantiate (here: a one-line error naming the component); it
    steps on through an interrupt (here: taken between two steps, as our master does, so that a SIGTERM
    never lands inside a pythonfmu slave)."""
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import fmi2Fatal

    original = simulation.set_value, simulation.instantiate_fmu, simulation.do_step, simulation.FMU2Slave
    instances, log = [], FmuLog()
    logged = logging_callbacks(log)

    def logged_slave(**kwargs):
        """FMPy's slave, its messages kept in `log` (FMPy's runner gives it no logger)."""
        slave = original[3](**kwargs)
        plain = slave.instantiate

        def instantiate(visible=False, callbacks=None, loggingOn=False):
            plain(visible, logged, True)  # pythonfmu sends nothing when logging is off
            instances.append(slave)

        slave.instantiate = instantiate
        return slave

    def failed(what: str, error: Exception) -> FmuStepRefused:
        if getattr(error, "status", None) == fmi2Fatal:
            instances.clear()  # FMI 2.0: no call after fmi2Fatal, fmi2FreeInstance included
        reason = log.last_problem() or f"FMPy: {str(error).splitlines()[0]}"
        return FmuStepRefused(f"SSP {path}: {what}: {reason}")

    def set_value(component, name, value):
        variable = component.variables[name]
        if variable.type == "String":
            component.fmu.setString([variable.valueReference], [value])
        else:
            original[0](component, name, value)

    def instantiate_fmu(component, *args, **kwargs):
        try:
            original[1](component, *args, **kwargs)
        except Exception as error:  # FMPy raises a bare Exception when fmi2Instantiate returns NULL
            raise failed(f"component {component.name!r} ({component.source})", error) from None
        for connector in component.connectors:
            if connector.kind == "output":
                initial[f"{component.name}.{connector.name}"] = simulation.get_value(component, connector.name)

    def do_step(component, time, step_size):
        interrupts.check(time)
        try:
            original[2](component, time, step_size)
        except FMICallException as error:
            raise failed(f"component {component.name!r} at t = {time:g} s", error) from None

    scratch = extraction_folder()
    simulation.set_value, simulation.instantiate_fmu, simulation.do_step = set_value, instantiate_fmu, do_step
    simulation.FMU2Slave = logged_slave
    saved_tempdir, tempfile.tempdir = tempfile.tempdir, str(scratch)  # FMPy's extract() calls mkdtemp()
    try:
        yield
    except BaseException:
        for fmu in instances:  # those FMPy did not free; the extracted files go with the folder
            with contextlib.suppress(Exception):
                fmu.freeInstance()
        raise
    finally:
        tempfile.tempdir = saved_tempdir
        simulation.set_value, simulation.instantiate_fmu, simulation.do_step, simulation.FMU2Slave = original
        shutil.rmtree(scratch, ignore_errors=True)


def _fmpy_ssd(path: Path):
    from fmpy.ssp.ssd import read_ssd

    try:
        return read_ssd(str(path))  # validates against the SSP 1.0 schema
    except Exception as error:
        raise UserError(f"SSP {path}: FMPy cannot read it ({str(error).splitlines()[0]})") from None


def _fmpy_parameter_set(components):
    """FMPy's runner ignores the SSD's parameter bindings; it applies one set of "component.variable"
    values, matched by name prefix, and sets a Boolean to `value != 0.0`: give it typed values."""
    from fmpy.ssp.ssd import Parameter, ParameterSet

    names = [c.name for c in components]
    for name in names:
        clash = [other for other in names if other != name and other.startswith(name)]
        if clash:
            raise UserError(f"component names {name!r} and {clash[0]!r}: FMPy's SSP runner would mix up "
                            f"their parameters (it matches them by name prefix); rename one")
    parameters = ParameterSet(name="default")
    for component in components:
        for binding in component.parameterBindings:
            for values in binding.parameterValues:
                for p in values.parameters:
                    parameters.parameters.append(Parameter(name=f"{component.name}.{p.name}", type=p.type,
                                                           value=_python_value(p.type, p.value)))
    return parameters


def _python_value(kind: str, text: str):
    if kind == "Real":
        return float(text)
    if kind == "Integer":
        return int(text)
    if kind == "Boolean":
        return text in ("true", "1")
    return text
