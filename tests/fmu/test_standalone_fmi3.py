"""The standalone FMUs as FMI 3.0 co-simulation FMUs (`twolink build --standalone --fmi-version 3`): the FMI 2.0
twins' variables under the same names, FMPy's validation, the FMI 3.0 calls themselves (fmi3DoStep's flags, the
logger, states), the project's FMI 3.0 C host with an empty environment and the x86_64-windows binary under wine.
"""
from __future__ import annotations

import ctypes
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave, fmi3Discard, fmi3Error, fmi3FMUState, fmi3OK
from fmpy.validation import validate_fmu

import test_standalone
from controller_fmu.core import ControllerSettings
from controller_fmu.reference import ReferenceSettings
from helpers import expected_platforms, missing_tool
from orchestrator import registry, toolchain
from orchestrator.cosim.instance import FmuInstance
from plant_fmu.model import ArmParameters
from plant_fmu.plant import PlantSettings
from test_standalone import corrupted_states, description
from test_standalone_hosts import CONTROLLER_RUN, Extracted, compiled, rows_of

STEP = 0.01
FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}


@pytest.mark.parametrize("name", [registry.PLANT.fmu, registry.CONTROLLER.fmu])
def test_fmpy_validates_them_with_no_problem(standalone3_dir, name):
    assert validate_fmu(str(standalone3_dir / name)) == []
    assert description(standalone3_dir / name).get("fmiVersion") == "3.0"


@pytest.mark.parametrize("name", [registry.PLANT.fmu, registry.CONTROLLER.fmu])
def test_the_variables_are_the_fmi2_twins_under_the_same_names(standalone_dir, standalone3_dir, name):
    """Name, value reference, causality, variability, initial, start, unit, min, max and description (its calls
    named for FMI 3.0) of every variable; the same unit definitions; and FMI 3.0's independent time."""
    fmi2, fmi3 = description(standalone_dir / name), description(standalone3_dir / name)
    twins = {v.get("name"): v for v in fmi3.find("ModelVariables")}
    assert twins.pop("time").get("causality") == "independent"
    scalars = list(fmi2.find("ModelVariables"))
    assert list(twins) == [v.get("name") for v in scalars]
    for scalar in scalars:
        twin, typed = twins[scalar.get("name")], scalar[0]
        expected = {**scalar.attrib, **typed.attrib, "description": scalar.get("description").replace("fmi2", "fmi3")}
        start = twin.find("Start")
        assert twin.tag == FMI3_TYPES[typed.tag]
        assert {**twin.attrib, **({"start": start.get("value")} if start is not None else {})} == expected
    assert ([(u.get("name"), u[0].attrib) for u in fmi3.find("UnitDefinitions")]
            == [(u.get("name"), u[0].attrib) for u in fmi2.find("UnitDefinitions")])
    outputs = {int(v.get("valueReference")) for v in scalars if v.get("causality") == "output"}
    assert {int(o.get("valueReference")) for o in fmi3.find("ModelStructure").iter("Output")} == outputs
    with zipfile.ZipFile(standalone3_dir / name) as archive:
        binaries = {n.split("/")[1] for n in archive.namelist() if n.startswith("binaries/")}
    assert binaries == expected_platforms(3)


class Slave:
    """An FMI 3.0 FMU through FMPy's FMU3Slave, its log kept as (status, message)."""

    def __init__(self, fmu: Path, name: str = "fmi3"):
        self.description = read_model_description(str(fmu))
        self.vars = {v.name: v for v in self.description.modelVariables}
        self.log: list[tuple[int, str]] = []
        self.slave = FMU3Slave(guid=self.description.guid, unzipDirectory=extract(str(fmu)), instanceName=name,
                               modelIdentifier=self.description.coSimulation.modelIdentifier)
        self.slave.instantiate(logMessage=lambda env, status, category, message: self.log.append(
            (status, message.decode())))
        self.slave.enterInitializationMode()

    def set(self, name: str, value):
        v = self.vars[name]
        setter = {"Float64": self.slave.setFloat64, "Int32": self.slave.setInt32, "Boolean": self.slave.setBoolean,
                  "String": self.slave.setString}[v.type]
        setter([v.valueReference], [value])

    def outputs(self) -> list[float]:
        refs = [v.valueReference for v in self.vars.values() if v.causality == "output" and v.type == "Float64"
                and v.name != "step_time_us"]
        return self.slave.getFloat64(refs)

    def raw(self, name: str):
        return self.slave._functions[name]

    def step(self, t: float, h: float):
        """fmi3DoStep: (status, eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime)."""
        flags = [ctypes.c_bool(True) for _ in range(3)]
        last = ctypes.c_double(-1.0)
        status = self.raw("fmi3DoStep")(self.slave.component, t, h, True, *map(ctypes.byref, flags),
                                        ctypes.byref(last))
        return (status, *(f.value for f in flags), last.value)

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()


CONTROLLER = {"reference": "sine", "Nu": 4, "tail": "hold", "q[1]": 0.2, "qd[2]": -1.5}


def test_do_step_sets_its_flags_honestly_and_logs_through_the_fmi3_logger(standalone3_dir):
    controller = Slave(standalone3_dir / registry.CONTROLLER.fmu)
    assert controller.step(0.0, STEP)[0] == fmi3Error  # before initialization: cannot go on
    controller.slave.exitInitializationMode()
    assert controller.step(0.0, STEP) == (fmi3OK, False, False, False, STEP)
    before = controller.outputs()
    status, event, terminate, early, last = controller.step(STEP, 0.003)  # does not divide Ts: refused, kept
    assert (status, event, terminate, early, last) == (fmi3Discard, False, False, False, STEP)
    assert controller.outputs() == before  # fmi3GetFloat64 after the refusal: the outputs of the last step
    messages = [m for _, m in controller.log]
    assert "fmi3DoStep: refused: not allowed now, the instance is in initialization mode" in messages
    refusals = [(status, m) for status, m in controller.log if m.startswith("t = 0.01 s: step refused")]
    assert len(refusals) == 1 and refusals[0][0] == fmi3Discard and "0.003" in refusals[0][1]  # logged as returned
    controller.close()
    controller = Slave(standalone3_dir / registry.CONTROLLER.fmu)
    controller.set("N2", 1)
    assert controller.raw("fmi3ExitInitializationMode")(controller.slave.component) == fmi3Error
    assert controller.log == [(fmi3Error, "initialization failed: N2 = 1: must be >= N1 = 2")]
    assert controller.step(0.0, STEP)[0] == fmi3Error  # its flags are meaningless then (FMI 3.0: an Error)
    assert controller.log[-1] == (fmi3Error, "fmi3DoStep: refused: not allowed now, the instance is in error (its "
                                             "initialization failed)")
    controller.slave.freeInstance()


@pytest.mark.parametrize("name, classes, cases", [
    (registry.CONTROLLER.fmu, (ControllerSettings, ReferenceSettings), test_standalone.CONTROLLER_CASES),
    (registry.PLANT.fmu, (ArmParameters, PlantSettings), test_standalone.PLANT_CASES)])
def test_invalid_parameters_fail_initialization_with_the_python_message(standalone3_dir, name, classes, cases):
    """test_standalone's cases through fmi3ExitInitializationMode: fmi3Error and the same one line logged."""
    for values in cases:
        slave = Slave(standalone3_dir / name)
        for variable, value in values.items():
            slave.set(variable, value)
        assert slave.raw("fmi3ExitInitializationMode")(slave.slave.component) == fmi3Error, values
        assert slave.log == [(fmi3Error, test_standalone.python_message(classes, values))], values
        slave.slave.fmi3FreeInstance(slave.slave.component)


def test_scalars_only_and_no_model_exchange(standalone3_dir):
    controller = Slave(standalone3_dir / registry.CONTROLLER.fmu)
    refs = (ctypes.c_uint * 1)(controller.vars["q[1]"].valueReference)
    values = (ctypes.c_double * 2)()
    assert controller.raw("fmi3GetFloat64")(controller.slave.component, refs, 1, values, 2) == fmi3Error
    assert controller.raw("fmi3GetFloat32")(controller.slave.component, refs, 1, (ctypes.c_float * 1)(), 1) == fmi3Error
    assert controller.log[-2][1] == "fmi3GetFloat64: nValues = 2 for 1 value references: every variable is a scalar"
    controller.slave.fmi3FreeInstance(controller.slave.component)  # freeInstance would unload the library
    logged = []
    callback = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)(
        lambda env, status, category, message: logged.append(message.decode()))
    instantiate = controller.raw("fmi3InstantiateModelExchange")
    instantiate.argtypes = instantiate.argtypes[:-1] + [type(callback)]
    assert not instantiate(b"me", controller.description.guid.encode(), b"", False, True, None, callback)
    assert logged == ["fmi3InstantiateModelExchange: FLMPCController is a co-simulation FMU only"]


def run_steps(slave: Slave, start: float, steps: int) -> list:
    rows = []
    for k in range(steps):
        assert slave.step(start + k * STEP, STEP)[0] == fmi3OK
        rows.append(slave.outputs())
    return rows


@pytest.mark.parametrize("name, values", [(registry.CONTROLLER.fmu, CONTROLLER), (registry.PLANT.fmu, {"tau[1]": 150.0})])
def test_states_resume_bit_identically_and_hostile_ones_are_refused(standalone_dir, standalone3_dir, name, values):
    """fmi3GetFMUState / fmi3SetFMUState and a serialized copy resume bit for bit; freed, NULL, another
    instance's, truncated, random bytes and the FMI 2.0 twin's serialized state are refused, and the instance
    goes on."""
    one, two = Slave(standalone3_dir / name, "one"), Slave(standalone3_dir / name, "two")
    for slave in (one, two):
        for variable, value in values.items():
            slave.set(variable, value)
        slave.slave.exitInitializationMode()
    run_steps(one, 0.0, 30)
    state = one.slave.getFMUState()
    data = one.slave.serializeFMUState(state)
    first = run_steps(one, 30 * STEP, 40)
    one.slave.setFMUState(state)
    assert run_steps(one, 30 * STEP, 40) == first
    restored = one.slave.deserializeFMUState(data)
    one.slave.setFMUState(restored)
    assert run_steps(one, 30 * STEP, 40) == first
    twin = fmi2_serialized_state(standalone_dir / name)  # another instantiation token
    deserialize = one.raw("fmi3DeserializeFMUState")
    for what, (bytes_, reason) in corrupted_states(data, twin).items():
        handle = fmi3FMUState()
        buffer = (ctypes.c_uint8 * max(len(bytes_), 1)).from_buffer_copy(bytes_ or b"\0")
        assert deserialize(one.slave.component, buffer, len(bytes_), ctypes.byref(handle)) == fmi3Error, what
        assert one.log[-1][1].startswith("fmi3DeserializeFMUState: refused: ") and reason in one.log[-1][1], what
    set_state = one.raw("fmi3SetFMUState")
    foreign, freed = two.slave.getFMUState(), fmi3FMUState(restored.value)
    one.slave.freeFMUState(restored)
    for handle in (freed, fmi3FMUState(), foreign):
        assert set_state(one.slave.component, handle) == fmi3Error
    assert one.log[-3][1] == ("fmi3SetFMUState: not a live FMU state of this instance (freed, or another "
                              "instance's)")
    assert one.log[-2][1] == "fmi3SetFMUState: the FMU state is NULL"
    assert run_steps(one, 70 * STEP, 1)  # still running
    for slave, handle in ((one, state), (two, foreign)):
        slave.slave.freeFMUState(handle)
        slave.close()


def fmi2_serialized_state(fmu: Path) -> bytes:
    """A serialized state of the FMI 2.0 twin after one step."""
    with FmuInstance(fmu, "twin") as instance:
        instance.initialize()
        instance.do_step(0.0, STEP)
        state = instance.get_state()
        serialized = instance.serialize_state(state)
        instance.free_state(state)
    return serialized


# -- other hosts -------------------------------------------------------------------------------------------------


def fmi3_command(fmu: Extracted, twin: Extracted, host: Path, steps: int, outputs: list[str], values: dict) -> list:
    """tests/fmu/c_host/fmi3_host.c's command line: fmi2_host.c's, written from the FMI 2.0 twin's description (the
    same value references), with the FMI 3.0 FMU's folder and instantiation token."""
    command = twin.host_command(host, steps, outputs, values)
    command[command.index(twin.description.guid)] = fmu.description.guid
    command[command.index(str(twin.folder))] = str(fmu.folder)
    return command


@pytest.fixture(scope="module")
def host3(tmp_path_factory) -> Path:
    return compiled(shutil.which("cc") or shutil.which("gcc"), "fmi3_host.c",
                    tmp_path_factory.mktemp("host3") / "fmi3_host", ["-ldl"])


@pytest.mark.parametrize("name, outputs, values", [
    (registry.PLANT.fmu, ["q[1]", "qd[2]", "energy"], {"q_start[1]": 0.5, "tau[1]": 250.0, "integrator": "rk4"}),
    (registry.CONTROLLER.fmu, *CONTROLLER_RUN)])
def test_the_fmi3_c_host_runs_them_with_an_empty_environment(standalone_dir, standalone3_dir, host3, tmp_path,
                                                             name, outputs, values):
    """env -i, 100 steps; the same rows as the FMI 2.0 twin in the FMI 2.0 host (bit for bit: the same C)."""
    fmu, twin = Extracted(standalone3_dir / name, tmp_path / "extracted fmü"), Extracted(standalone_dir / name,
                                                                                       tmp_path / "fmi2")
    result = subprocess.run(fmi3_command(fmu, twin, host3, 100, outputs, values), env={}, capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    rows = rows_of(result.stdout)
    assert rows.shape == (101, len(outputs) + 1) and np.isfinite(rows).all()
    assert not np.array_equal(rows[1, 1:], rows[-1, 1:])
    fmi2_host = compiled(shutil.which("cc") or shutil.which("gcc"), "fmi2_host.c", tmp_path / "fmi2_host", ["-ldl"])
    reference = subprocess.run(twin.host_command(fmi2_host, 100, outputs, values), capture_output=True, text=True,
                               timeout=60)
    assert np.array_equal(rows_of(reference.stdout), rows)


def test_the_fmi3_win64_controller_under_wine_equals_the_linux_one(standalone_dir, standalone3_dir, host3, tmp_path):
    mingw, wine = shutil.which("x86_64-w64-mingw32-gcc"), shutil.which("wine64") or shutil.which("wine")
    if mingw is None or wine is None:
        missing_tool("mingw-w64 or wine is not installed (Debian: gcc-mingw-w64-x86-64, wine64)")
    windows_host = compiled(mingw, "fmi3_host.c", tmp_path / "fmi3_host.exe")
    fmu = Extracted(standalone3_dir / registry.CONTROLLER.fmu, tmp_path / "controller")
    twin = Extracted(standalone_dir / registry.CONTROLLER.fmu, tmp_path / "fmi2")
    assert (fmu.folder / "binaries" / "x86_64-windows" / "FLMPCController.dll").is_file()
    outputs, values = CONTROLLER_RUN
    linux = subprocess.run(fmi3_command(fmu, twin, host3, 200, outputs, values), capture_output=True, text=True, timeout=60)
    windows = subprocess.run([wine, *fmi3_command(fmu, twin, windows_host, 200, outputs, values)], capture_output=True,
                             text=True, timeout=300, env={"WINEDEBUG": "-all", "HOME": str(Path.home()),
                                                          "PATH": "/usr/bin:/bin"})
    assert linux.returncode == 0 and windows.returncode == 0, windows.stderr[-2000:]
    np.testing.assert_allclose(rows_of(windows.stdout), rows_of(linux.stdout), rtol=0, atol=1e-9)


def test_valgrind_finds_no_error_or_leak_in_the_fmi3_glue(standalone_dir, standalone3_dir, host3, tmp_path):
    """The FMI 3.0 host's run of the controller under memcheck (the FMI 2.0 glue beneath has its hostile run in
    test_standalone_hosts.py)."""
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        missing_tool("valgrind is not installed (Debian: apt-get install valgrind)")
    fmu = Extracted(standalone3_dir / registry.CONTROLLER.fmu, tmp_path / "controller")
    twin = Extracted(standalone_dir / registry.CONTROLLER.fmu, tmp_path / "fmi2")
    result = subprocess.run([valgrind, "--tool=memcheck", "-q", "--error-exitcode=99", "--leak-check=full",
                             *fmi3_command(fmu, twin, host3, 20, *CONTROLLER_RUN)], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
