"""FMU state save/restore (fmi2Get/SetFMUstate, fmi2(De)SerializeFMUstate) of both FMUs, alone and in the loop.

Each test runs 1 s, saves the state (and separately serializes it), records the next 1 s, restores, and
runs the same 1 s again: the outputs must be bit-identical (the wall-time output step_time_us aside), also
in a fresh instance that deserialized the bytes.
"""
import math

import numpy as np
import pytest

from orchestrator.cosim.instance import FmuInstance, FmuStepRefused
from orchestrator.cosim.master import System
from orchestrator.registry import CONTROLLER, PLANT
from orchestrator.studies.scenario import closed_loop_system

STEP = 0.01
WALL_TIME = "step_time_us"


def plant_inputs(t):
    """A torque that saturates joint 1 at times and keeps changing."""
    return {"tau[1]": 260.0 * math.sin(3.0 * t), "tau[2]": -60.0 * math.cos(5.0 * t)}


def controller_inputs(t):
    """A measured state that wanders, for the controller alone (its reference is the built-in sine)."""
    return {"q[1]": 0.3 * math.sin(2.0 * t), "qd[1]": 0.6 * math.cos(2.0 * t),
            "q[2]": -0.5 * math.sin(t), "qd[2]": -0.5 * math.cos(t)}


CASES = {PLANT.fmu: ({"q_start[1]": 0.4, "qd_start[2]": -1.0}, plant_inputs),
         CONTROLLER.fmu: ({"reference": "sine", "delay_compensation": True, "Nu": 3, "tail": "hold"},
                          controller_inputs)}


def started(path, parameters):
    fmu = FmuInstance(path, "under_test")
    for name, value in parameters.items():
        fmu.set(name, value)
    return fmu.initialize()


def outputs_over(fmu, inputs, start: float, steps: int = 100) -> np.ndarray:
    """The Real and Integer outputs (wall time aside) after each of `steps` steps from t = start."""
    names = [v.name for v in fmu.description.modelVariables
             if v.causality == "output" and v.type in ("Real", "Integer") and v.name != WALL_TIME]
    rows = []
    for k in range(steps):
        t = start + k * STEP
        for name, value in inputs(t).items():
            fmu.set(name, value)
        fmu.do_step(t, STEP)
        rows.append([fmu.get(name) for name in names])
    return np.array(rows, dtype=float)


@pytest.mark.parametrize("fmu_name", CASES)
def test_each_fmu_restores_its_whole_state_bit_identically(fmu_dir, fmu_name):
    parameters, inputs = CASES[fmu_name]
    with started(fmu_dir / fmu_name, parameters) as fmu:
        outputs_over(fmu, inputs, 0.0)
        state = fmu.get_state()
        serialized = fmu.serialize_state(state)
        first = outputs_over(fmu, inputs, 1.0)
        fmu.set_state(state)
        again = outputs_over(fmu, inputs, 1.0)
        fmu.free_state(state)
    np.testing.assert_array_equal(again, first)
    assert not np.array_equal(first[0], first[-1])  # the second second does move
    with started(fmu_dir / fmu_name, {}) as fresh:  # default parameters: the state brings its own
        restored = fresh.deserialize_state(serialized)
        fresh.set_state(restored)
        in_fresh = outputs_over(fresh, inputs, 1.0)
        fresh.free_state(restored)
    np.testing.assert_array_equal(in_fresh, first)


@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_closed_loop_restores_bit_identically_through_the_master(fmu_dir, master):
    description = closed_loop_system(fmu_dir, reference="sine", master=master)
    columns = None
    with System(description) as system:
        system.run(1.0)
        states = system.get_state()
        serialized = [comp.fmu.serialize_state(s) for comp, s in zip(system.components, states)]
        first = system.run(2.0, start_time=1.0)
        system.set_state(states)
        again = system.run(2.0, start_time=1.0)
        system.free_state(states)
        columns = [c for c in first.columns if not c.endswith(WALL_TIME)]
    assert again[columns].equals(first[columns])
    with System(description) as fresh:
        restored = [comp.fmu.deserialize_state(data) for comp, data in zip(fresh.components, serialized)]
        fresh.set_state(restored)
        in_fresh = fresh.run(2.0, start_time=1.0)
        fresh.free_state(restored)
    assert in_fresh[columns].equals(first[columns])


@pytest.mark.parametrize("data, reason", [
    (b"\x00\xffnot json", "not a state of this FMU"),
    (b'{"model": "FLMPCController", "format": 1}', "a state of 'FLMPCController'"),
    (b'[1, 2, 3]', "not a state"),
])
def test_a_state_that_cannot_be_restored_is_an_error_and_refuses_the_next_step(fmu_dir, data, reason):
    """pythonfmu 0.7 returns fmi2OK from these calls unless the slave raises, which loses the instance
    (fmi2Fatal): so the FMU logs fmi2Error and refuses every step (fmi2Discard) until a valid state is set."""
    with started(fmu_dir / PLANT.fmu, {"q_start[1]": 0.4}) as fmu:
        good = fmu.get_state()
        bad = fmu.deserialize_state(data)
        fmu.set_state(bad)
        assert any(status == "error" and "fmi2SetFMUstate failed" in message and reason in message
                   for _, status, message in fmu.log.messages), fmu.log.messages
        with pytest.raises(FmuStepRefused, match=reason):
            fmu.do_step(0.0, STEP)
        assert fmu.get("status") == -2
        fmu.set_state(good)  # a valid state lifts the refusal
        fmu.do_step(0.0, STEP)
        assert fmu.get("status") == 0 and fmu.get("q[1]") != 0.4
        for state in (good, bad):
            fmu.free_state(state)


def test_the_fmus_declare_the_state_capabilities(fmu_dir):
    for name in CASES:
        with FmuInstance(fmu_dir / name, "flags") as fmu:
            cosim = fmu.description.coSimulation
            assert cosim.canGetAndSetFMUstate and cosim.canSerializeFMUstate


# -- a restored state cannot poison the torque: every field checked, else refused and nothing changed ------------

NAN = math.nan
CORRUPTIONS = {  # (FMU, path into the state's JSON, value): each was accepted before the checks
    "NaN last torque": (CONTROLLER.fmu, ("state", "controller", "last_tau"), [NAN, NAN]),
    "last torque beyond the limits": (CONTROLLER.fmu, ("state", "controller", "last_tau"), [250.0, 0.0]),
    "NaN torque output": (CONTROLLER.fmu, ("state", "outputs", "tau[1]"), NAN),
    "1e308 torque output": (CONTROLLER.fmu, ("state", "outputs", "tau[2]"), 1e308),
    "a string for a Real output": (CONTROLLER.fmu, ("state", "outputs", "v[1]"), "1.0"),
    "NaN move output": (CONTROLLER.fmu, ("state", "outputs", "tau_mpc[1]"), NAN),
    "a Real for the Integer status": (CONTROLLER.fmu, ("state", "outputs", "status"), 0.5),
    "status beyond the codes": (CONTROLLER.fmu, ("state", "outputs", "status"), 7),
    "moves dropped with status 0": (CONTROLLER.fmu, ("state", "outputs", "n_dropped"), 1),
    "a fault reported with status 0": (CONTROLLER.fmu, ("state", "reported"), "non-finite state"),
    "a number for reported": (CONTROLLER.fmu, ("state", "reported"), 3),
    "next_sample negative": (CONTROLLER.fmu, ("state", "next_sample"), -4),
    "next_sample a float": (CONTROLLER.fmu, ("state", "next_sample"), 2.5),
    "last_step_refused a string": (CONTROLLER.fmu, ("last_step_refused",), "no"),
    "an infinite previous move": (CONTROLLER.fmu, ("state", "controller", "previous_moves"), [[1e400, 0], [0, 0]]),
    "an active set of strings": (CONTROLLER.fmu, ("state", "controller", "solver"), ["3"]),
    "an unknown field": (CONTROLLER.fmu, ("state", "extra"), 1),
    "a parameter out of its range": (CONTROLLER.fmu, ("parameters", "N2"), 0),
    "a parameter of the wrong type": (CONTROLLER.fmu, ("parameters", "lambda"), "1e-4"),
    "a string in the plant's x": (PLANT.fmu, ("state", "x"), ["0.4", 0.0, 0.0, 0.0]),
    "NaN in the plant's x": (PLANT.fmu, ("state", "x"), [NAN, 0.0, 0.0, 0.0]),
    "applied torque beyond the actuator": (PLANT.fmu, ("state", "tau_applied"), [1e308, 0.0]),
}


def corrupted(data: bytes, path, value) -> bytes:
    import json
    state = json.loads(data)
    inner = state
    for key in path[:-1]:
        inner = inner[key]
    inner[path[-1]] = value
    return json.dumps(state).encode()


@pytest.mark.parametrize("case", CORRUPTIONS)
def test_a_state_with_a_field_out_of_type_or_range_is_refused_and_changes_nothing(fmu_dir, case):
    fmu_name, path, value = CORRUPTIONS[case]
    parameters, inputs = CASES[fmu_name]
    with started(fmu_dir / fmu_name, parameters) as fmu:
        names = [v.name for v in fmu.description.modelVariables if v.causality == "output" and v.type == "Real"]
        outputs_over(fmu, inputs, 0.0, steps=10)
        good = fmu.get_state()
        bad = fmu.deserialize_state(corrupted(fmu.serialize_state(good), path, value))
        for name in ("q[1]", "tau[1]", "r[1]"):  # a NaN input beside the state (the NaN torque)
            if name in fmu.vars and fmu.vars[name].causality == "input":
                fmu.set(name, NAN)
        before = [fmu.get(name) for name in names]
        fmu.set_state(bad)
        assert any(status == "error" and "fmi2SetFMUstate failed, no state restored" in message
                   for _, status, message in fmu.log.messages), fmu.log.messages
        assert fmu.get("status") == -2
        np.testing.assert_array_equal([fmu.get(name) for name in names], before)  # nothing changed
        with pytest.raises(FmuStepRefused, match="fmi2SetFMUstate failed"):
            fmu.do_step(0.1, STEP)
        fmu.set_state(good)
        outputs_over(fmu, inputs, 0.1, steps=1)
        assert fmu.get("status") in (0, 1) and all(map(math.isfinite, (fmu.get(n) for n in names if "v_" not in n)))
        for state in (good, bad):
            fmu.free_state(state)


# -- a freed state passed back, a NULL state: never a crash of the host ---------------------------------------

RAW_CALLS = """
import sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
path, case = sys.argv[1:]
md = read_model_description(path)
fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                instanceName="raw")
fmu.instantiate(loggingOn=True)
fmu.setupExperiment(startTime=0.0)
fmu.enterInitializationMode()
fmu.exitInitializationMode()
fmu.doStep(0.0, 0.01)
state = fmu.getFMUstate()
if case == "freed":
    fmu.freeFMUstate(state)
    others = [fmu.getFMUstate() for _ in range(3)]  # new states, maybe where the freed one lay
    print("serialized:", bytes(fmu.serializeFMUstate(state)).decode())
try:
    fmu.setFMUstate(None if case == "null" else state)
    print("set: ok")
except Exception as error:
    print("set:", error)
try:
    fmu.doStep(0.01, 0.01)
    print("step: ok")
except Exception as error:
    print("step:", error)
fmu.terminate()
fmu.freeInstance()
print("done")
"""


@pytest.mark.parametrize("fmu_name", CASES)
def test_a_freed_state_set_again_is_refused_not_a_segfault(fmu_dir, fmu_name):
    """Was: SIGSEGV in 6 of 6 runs (pythonfmu frees the state object with Py_XDECREF; the next call read freed
    memory). In a subprocess through FMPy's raw calls: a crash fails the test, it does not end pytest."""
    import subprocess
    import sys
    run = subprocess.run([sys.executable, "-c", RAW_CALLS, str(fmu_dir / fmu_name), "freed"], capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, (run.returncode, run.stdout[-2000:], run.stderr[-2000:])
    assert "a state the host freed (fmi2FreeFMUstate) was passed" in run.stdout
    assert 'serialized: {"error": "fmi2SerializeFMUstate: a state the host freed' in run.stdout
    assert "step: fmi2DoStep failed with status 2 (discard)" in run.stdout and "done" in run.stdout


def test_a_null_state_is_fmi2fatal_from_pythonfmu_and_no_crash(fmu_dir):
    """pythonfmu's C++ SetFMUstate builds the call's arguments with Py_BuildValue("(O)", NULL), which fails
    before any Python runs: fmi2Fatal, which the slave cannot change. The host goes on: no crash, the
    instance still steps and is freed."""
    import subprocess
    import sys
    run = subprocess.run([sys.executable, "-c", RAW_CALLS, str(fmu_dir / PLANT.fmu), "null"], capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, (run.returncode, run.stdout[-2000:], run.stderr[-2000:])
    assert "set: fmi2SetFMUstate failed with status 4 (fatal)" in run.stdout
    assert "step: ok" in run.stdout and "done" in run.stdout
