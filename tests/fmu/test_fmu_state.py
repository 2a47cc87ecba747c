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
        assert fmu.get("status") == 1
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
