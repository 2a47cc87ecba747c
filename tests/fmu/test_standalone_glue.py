"""The standalone FMUs' FMI glue (native/fmi2_glue.c, native/fmi3_glue.c over native/instance.c): one precondition
at the top of every exported function (a NULL instance, a call out of order, a NULL array refused with Error, each
refusal logged with the call's name), and setters that change nothing when they refuse."""
from __future__ import annotations

import ctypes
import subprocess
import zipfile
from pathlib import Path

import pytest
from fmpy.fmi2 import fmi2Error, fmi2OK
from fmpy.fmi3 import fmi3Error, fmi3OK

from orchestrator.cosim.instance import FmuInstance
from orchestrator.registry import CONTROLLER, PLANT
from test_standalone_fmi3 import Slave

NO_INSTANCE = {"fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2Instantiate", "fmi3GetVersion",
               "fmi3InstantiateCoSimulation", "fmi3InstantiateModelExchange", "fmi3InstantiateScheduledExecution"}


def library(fmu: Path, platform: str, tmp_path: Path) -> Path:
    with zipfile.ZipFile(fmu) as archive:
        name = f"binaries/{platform}/{fmu.stem}.so"
        archive.extract(name, tmp_path)
    return tmp_path / name


def exported(path: Path) -> list[str]:
    """The FMI functions the library exports (nm -D)."""
    listing = subprocess.run(["nm", "-D", "--defined-only", str(path)], capture_output=True, text=True, check=True)
    return sorted(line.split()[-1] for line in listing.stdout.splitlines() if line.split()[-1].startswith("fmi"))


@pytest.mark.parametrize("version, platform", [(2, "linux64"), (3, "x86_64-linux")])
def test_every_function_refuses_a_null_instance(standalone_dir, standalone3_dir, tmp_path, version, platform):
    """Each exported function that takes an instance, called with NULL (and NULL / zero arguments): Error, no
    crash (a NULL instance has no logger to tell)."""
    fmu = (standalone_dir if version == 2 else standalone3_dir) / CONTROLLER.fmu
    path = library(fmu, platform, tmp_path)
    lib = ctypes.CDLL(str(path))
    names = [name for name in exported(path) if name not in NO_INSTANCE]
    assert len(names) > (20 if version == 2 else 60)
    for name in names:
        function = getattr(lib, name)
        function.restype = ctypes.c_int
        status = function(*[None] * 10)
        if name not in ("fmi2FreeInstance", "fmi3FreeInstance"):
            assert status == (fmi2Error if version == 2 else fmi3Error), name


def errors(instance: FmuInstance) -> list[str]:
    return [m for _, status, m in instance.log.messages if status == "error"]


def test_fmi2_calls_out_of_order_are_refused_and_logged(standalone_dir):
    with FmuInstance(standalone_dir / PLANT.fmu, "plant") as plant:  # in initialization mode
        call = {name: plant.slave._functions[name] for name in (
            "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
            "fmi2CancelStep", "fmi2Reset")}
        component = plant.slave.component
        assert call["fmi2Terminate"](component) == fmi2Error  # before initialization ended
        assert call["fmi2SetupExperiment"](component, 0, 0.0, 0.0, 0, 0.0) == fmi2Error  # after entering
        assert call["fmi2EnterInitializationMode"](component) == fmi2Error  # twice
        plant.initialize()
        assert call["fmi2ExitInitializationMode"](component) == fmi2Error  # twice
        assert call["fmi2CancelStep"](component) == fmi2Error
        assert call["fmi2Terminate"](component) == fmi2OK
        assert call["fmi2Terminate"](component) == fmi2Error  # twice
        assert call["fmi2Reset"](component) == fmi2OK
        assert call["fmi2ExitInitializationMode"](component) == fmi2Error  # before entering
        assert errors(plant) == [
            "fmi2Terminate: refused: not allowed now, the instance is in initialization mode",
            "fmi2SetupExperiment: refused: not allowed now, the instance is in initialization mode",
            "fmi2EnterInitializationMode: refused: not allowed now, the instance is in initialization mode",
            "fmi2ExitInitializationMode: refused: not allowed now, the instance is initialized (step mode)",
            "fmi2CancelStep: refused: the step is never asynchronous, there is none to cancel",
            "fmi2Terminate: refused: not allowed now, the instance is terminated",
            "fmi2ExitInitializationMode: refused: not allowed now, the instance is instantiated, not initialized"]


def test_fmi3_calls_out_of_order_are_refused_and_logged(standalone3_dir):
    plant = Slave(standalone3_dir / PLANT.fmu)  # in initialization mode
    component = plant.slave.component
    enter, exit_, terminate = (plant.raw(name) for name in ("fmi3EnterInitializationMode",
                                                            "fmi3ExitInitializationMode", "fmi3Terminate"))
    assert terminate(component) == fmi3Error  # before initialization ended
    assert enter(component, False, 0.0, 0.0, False, 0.0) == fmi3Error  # twice
    assert exit_(component) == fmi3OK
    assert exit_(component) == fmi3Error  # twice
    assert terminate(component) == fmi3OK
    assert terminate(component) == fmi3Error
    assert [m for status, m in plant.log if status == fmi3Error] == [
        "fmi3Terminate: refused: not allowed now, the instance is in initialization mode",
        "fmi3EnterInitializationMode: refused: not allowed now, the instance is in initialization mode",
        "fmi3ExitInitializationMode: refused: not allowed now, the instance is initialized (step mode)",
        "fmi3Terminate: refused: not allowed now, the instance is terminated"]
    plant.slave.freeInstance()


def test_a_null_array_is_refused_and_logged(standalone_dir):
    with FmuInstance(standalone_dir / PLANT.fmu, "plant") as plant:
        get_real = plant.slave._functions["fmi2GetReal"]
        assert get_real(plant.slave.component, None, 1, (ctypes.c_double * 1)()) == fmi2Error
        assert get_real(plant.slave.component, None, 0, None) == fmi2OK  # nothing asked: nothing needed
        assert errors(plant) == ["fmi2GetReal: refused: argument vr is NULL"]


def test_a_refused_fmi2_setter_changes_nothing(standalone_dir):
    """fmi2SetReal with a good value reference before a bad one, fmi2SetString with a good value before one too
    long: Error, and the good one is not applied."""
    with FmuInstance(standalone_dir / PLANT.fmu, "plant") as plant:
        tau = plant.vars["tau[1]"].valueReference
        plant.slave.setReal([tau], [1.5])
        refs = (ctypes.c_uint * 2)(tau, 10_000)
        assert plant.slave._functions["fmi2SetReal"](plant.slave.component, refs, 2,
                                                     (ctypes.c_double * 2)(99.0, 1.0)) == fmi2Error
        assert plant.slave.getReal([tau]) == [1.5]
        integrator = plant.vars["integrator"].valueReference
        refs = (ctypes.c_uint * 2)(integrator, integrator)
        strings = (ctypes.c_char_p * 2)(b"rk4", b"x" * 300)
        assert plant.slave._functions["fmi2SetString"](plant.slave.component, refs, 2, strings) == fmi2Error
        assert plant.slave.getString([integrator]) == [b"rk8"]


def test_a_refused_fmi3_setter_changes_nothing(standalone3_dir):
    plant = Slave(standalone3_dir / PLANT.fmu)
    tau = plant.vars["tau[1]"].valueReference
    plant.set("tau[1]", 1.5)
    refs = (ctypes.c_uint32 * 2)(tau, 10_000)
    assert plant.raw("fmi3SetFloat64")(plant.slave.component, refs, 2, (ctypes.c_double * 2)(99.0, 1.0), 2) \
        == fmi3Error
    assert plant.slave.getFloat64([tau]) == [1.5]
    assert plant.log[-1] == (fmi3Error, "fmi3SetFloat64: no Float64 variable with valueReference 10000")
    plant.slave.freeInstance()
