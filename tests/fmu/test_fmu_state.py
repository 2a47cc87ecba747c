"""FMU state save/restore (fmi2Get/SetFMUstate, fmi2(De)SerializeFMUstate) of both FMUs, alone and in the loop.

Each test runs 1 s, saves the state (and separately serializes it), records the next 1 s, restores, and
runs the same 1 s again: the outputs must be bit-identical (the wall-time output step_time_us aside), also
in a fresh instance that deserialized the bytes.
"""
import functools
import math
import os
import re
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from orchestrator.cosim.instance import FmuInstance
from orchestrator.errors import FmuStepRefused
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
         CONTROLLER.fmu: ({"reference": "sine", "delay_compensation": True, "Nu": 3, "tail": "hold",
                           "technique": "variable"},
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
# The same forgeries on the pythonfmu FMUs (an edited JSON state) and on the standalone ones, FMI 2.0 and 3.0 (an
# edited field of the C state block, its checksum recomputed: tests/fmu/c_host/state_layout.c says where each
# field lies). Each is refused for its own reason, the instance keeps what it had, and whatever follows, the
# torque output is finite and within the limits.

NAN, INF = math.nan, math.inf
FLAVOURS = {"pythonfmu": "fmu_dir", "standalone FMI 2.0": "standalone_dir", "standalone FMI 3.0": "standalone3_dir"}


class Forgery(NamedTuple):
    fmu: str
    reason: str  # a regular expression of what the refusal names
    json: tuple = ()  # the pythonfmu state's JSON path and the value put there (none: not expressible in JSON)
    c: tuple = ()  # the standalone state's (field or variable, element, value)... (none: no such field in C)


def controller(reason, json=(), c=()):
    return Forgery(CONTROLLER.fmu, reason, json, c)


def plant(reason, json=(), c=()):
    return Forgery(PLANT.fmu, reason, json, c)


FORGERIES = {  # each was accepted before the checks (the pythonfmu ones before issue 23, the C ones before 29)
    "NaN last torque": controller(r"last_tau\[1\] = nan: must be a finite number",
                                  (("state", "controller", "last_tau"), [NAN, NAN]), (("last_tau", 0, NAN),)),
    "last torque beyond the limits": controller(r"last_tau\[1\] = 250.0: must be within \[-200, 200\]",
                                                (("state", "controller", "last_tau"), [250.0, 0.0]),
                                                (("last_tau", 0, 250.0),)),
    "NaN torque output": controller(r"tau\[1\] = nan: must be a finite number",
                                    (("state", "outputs", "tau[1]"), NAN), (("tau[1]", 0, NAN),)),
    "1e308 torque output": controller(r"tau\[2\] = 1e\+308: must be within \[-100, 100\]",
                                      (("state", "outputs", "tau[2]"), 1e308), (("tau[2]", 0, 1e308),)),
    "NaN move output": controller(r"tau_mpc\[1\] = nan: must be a finite number",
                                  (("state", "outputs", "tau_mpc[1]"), NAN), (("tau_mpc[1]", 0, NAN),)),
    "NaN bound output": controller(r"v_ub\[2\] = nan: must be within \[-inf, inf\]",
                                   (("state", "outputs", "v_ub[2]"), NAN), (("v_ub[2]", 0, NAN),)),
    "a negative step time": controller(r"step_time_us = -1.0: must be within",
                                       (("state", "outputs", "step_time_us"), -1.0), (("step_time_us", 0, -1.0),)),
    "a string for a Real output": controller(r"v\[1\] = '1.0': must be a number",
                                             (("state", "outputs", "v[1]"), "1.0")),
    "a Real for the Integer status": controller(r"status = 0.5: must be an integer",
                                                (("state", "outputs", "status"), 0.5)),
    "status beyond the codes": controller(r"status = 7: must be within \[0, 4\]",
                                          (("state", "outputs", "status"), 7), (("status", 0, 7),)),
    "moves dropped with status 0": controller(r"n_dropped = 1 with status 0: moves are dropped exactly",
                                              (("state", "outputs", "n_dropped"), 1), (("n_dropped", 0, 1),)),
    "more moves dropped than Nu - 1": controller(r"n_dropped = 3: must be within \[0, 2\]",
                                                 (("state", "outputs", "n_dropped"), 3), (("n_dropped", 0, 3),)),
    "a fault reported with status 0": controller(r"reported = 'non-finite state' with status 0: a fault is reported",
                                                 (("state", "reported"), "non-finite state"),
                                                 (("reported", 0, b"non-finite state\0"),)),
    "reported without its end": controller(r"reported: must be a string of at most 255",
                                           c=(("reported", 0, b"x" * 256),)),
    "a number for reported": controller(r"reported = '3': must be a string", (("state", "reported"), 3)),
    "next_sample negative": controller(r"next_sample = -4(\.0)?: must be within \[0, 9007199254740992\]",
                                       (("state", "next_sample"), -4), (("next_sample", 0, -4.0),)),
    "next_sample a fraction": controller(r"next_sample = 2.5: must be an integer", (("state", "next_sample"), 2.5),
                                         (("next_sample", 0, 2.5),)),
    "next_sample NaN": controller(r"next_sample = nan: must be an integer", (("state", "next_sample"), NAN),
                                  (("next_sample", 0, NAN),)),
    "next_sample 1e308": controller(r"next_sample = 1e\+308: must be (an integer|within)",
                                    (("state", "next_sample"), 1e308), (("next_sample", 0, 1e308),)),
    "last_step_refused a string": controller(r"last_step_refused = 'no': must be true or false",
                                             (("last_step_refused",), "no")),
    "an infinite previous move": controller(r"previous_moves\[1\]\[1\] = inf: must be a finite number",
                                            (("state", "controller", "previous_moves"), [[INF, 0], [0, 0], [0, 0]]),
                                            (("previous_moves", 0, INF),)),
    "a previous move beyond Nu": controller(r"previous_moves(\[4\]\[1\] = 1.0: must be within \[0, 0\]"
                                            r"|: must be Nu = 3)",
                                            (("state", "controller", "previous_moves"), [[0, 0]] * 4),
                                            (("previous_moves", 6, 1.0),)),
    "an active set row out of range": controller(r"active set row = 12: must be within \[0, 11\]",
                                                 (("state", "controller", "solver"), [12]),
                                                 (("n_active", 0, 1), ("active", 0, 12))),
    "an active set row twice": controller(r"must be distinct rows of S", (("state", "controller", "solver"), [1, 1]),
                                          (("n_active", 0, 2), ("active", 0, 1), ("active", 1, 1))),
    "an active set larger than S": controller(r"the active set's size = 13: must be within \[0, 12\]",
                                              c=(("n_active", 0, 13),)),
    "an active set of strings": controller(r"active set row = '3': must be an integer",
                                           (("state", "controller", "solver"), ["3"])),
    "an unknown field": controller(r"fields extra missing or unknown", (("state", "extra"), 1)),
    "a parameter out of its range": controller(r"N2 = 0: must be", (("parameters", "N2"), 0), (("N2", 0, 0),)),
    "a parameter of the wrong type": controller(r"lambda = '1e-4'", (("parameters", "lambda"), "1e-4")),
    "a Boolean neither true nor false": controller(r"delay_compensation = 2", (("parameters", "delay_compensation"), 2),
                                                   (("delay_compensation", 0, 2),)),
    "a String without its end": controller(r"technique: must be a string of at most 255 bytes",
                                           c=(("technique", 0, b"v" * 256),)),
    "a given flag neither 0 nor 1": controller(r"its given flag = 2: must be 0 or 1", c=(("given", 0, 2),)),
    "a state of an uninitialized instance": controller(r"initialized = 0: the state is not of an initialized",
                                                       c=(("initialized", 0, 0),)),
    "the controller's last payload byte": controller(r"initialized = 16777217: the state is not",
                                                     c=(("payload", -1, 1),)),
    "a string in the plant's x": plant(r"x\[1\] = '0.4': must be a number", (("state", "x"), ["0.4", 0.0, 0.0, 0.0])),
    "NaN in the plant's x": plant(r"x\[1\] = nan: must be a finite number", (("state", "x"), [NAN, 0.0, 0.0, 0.0]),
                                  (("x", 0, NAN),)),
    "an infinite speed in the plant's x": plant(r"x\[4\] = -inf: must be a finite number",
                                                (("state", "x"), [0.0, 0.0, 0.0, -INF]), (("x", 3, -INF),)),
    "applied torque beyond the actuator": plant(r"tau_applied\[2\] = 1e\+308: must be within \[-100, 100\]",
                                                (("state", "tau_applied"), [0.0, 1e308]),
                                                (("tau_applied", 1, 1e308),)),
    "the plant's arm lengths": plant(r"lc2 = 2.0: must be <= l2 = 1.0", (("parameters", "lc2"), 2.0),
                                     (("lc2", 0, 2.0),)),
    "last_step_refused neither true nor false": plant(r"last_step_refused = 2: must be true or false",
                                                      (("last_step_refused",), 2), (("last_step_refused", 0, 2),)),
    "the plant's last payload byte": plant(r"last_step_refused = 1677721[67]: must be true or false",
                                           c=(("payload", -1, 1),)),
}

HEADER = 64  # fmi2_glue.c's state_header: magic, format, payload size, GUID; then the payload and an FNV-1a sum


def fnv1a(data: bytes) -> bytes:
    value = 1469598103934665603
    for byte in data:
        value = ((value ^ byte) * 1099511628211) % 2 ** 64
    return value.to_bytes(8, sys.byteorder)


def forged_c_state(data: bytes, layout: dict, edits) -> bytes:
    """The serialized standalone state with each (field or variable, element, value) edited, its checksum
    recomputed: the bytes of a host that forges a state."""
    import struct
    payload = bytearray(data[HEADER:-8])
    assert len(payload) == layout["size"]
    for name, element, value in edits:
        if name == "payload":
            payload[element] = value
            continue
        offset, kind, size = layout["fields"].get(name) or layout["variables"][name]
        width = {"d": 8, "i": 4, "u": 1, "b": 4, "s": 1}[kind]
        packed = value if kind == "s" else struct.pack({"d": "d", "i": "i", "b": "i", "u": "B"}[kind], value)
        assert (element + 1) * width <= size and len(packed) <= size
        payload[offset + element * width:offset + element * width + len(packed)] = packed
    body = data[:HEADER] + bytes(payload)
    return body + fnv1a(body)


def forged_json_state(data: bytes, path, value) -> bytes:
    import json
    state = json.loads(data)
    inner = state
    for key in path[:-1]:
        inner = inner[key]
    inner[path[-1]] = value
    return json.dumps(state).encode()


def open_started(path, parameters):
    from orchestrator.cosim.fmi3 import open_instance
    fmu = open_instance(path, "under_test")
    for name, value in parameters.items():
        fmu.set(name, value)
    return fmu.initialize()


def forged(flavour: str, fmu, good, forgery: Forgery, request) -> bytes:
    """The forgery's bytes for this flavour."""
    data = fmu.serialize_state(good)
    if flavour == "pythonfmu":
        return forged_json_state(data, *forgery.json)
    return forged_c_state(data, request.getfixturevalue("state_layouts")[forgery.fmu], forgery.c)


def torque_is_safe(fmu) -> bool:
    """The invariant: the torque output finite and within the limits (the controller), the state finite (the plant)."""
    if "tau_max[1]" not in fmu.vars or "tau[1]" not in fmu.vars or fmu.vars["tau[1]"].causality != "output":
        return all(math.isfinite(fmu.get(name)) for name in ("q[1]", "qd[1]", "q[2]", "qd[2]"))
    return all(math.isfinite(fmu.get(f"tau[{i}]")) and fmu.get(f"tau_min[{i}]") <= fmu.get(f"tau[{i}]")
               <= fmu.get(f"tau_max[{i}]") for i in (1, 2))


@pytest.mark.parametrize("flavour, case", [(flavour, case) for flavour in FLAVOURS
                                           for case, forgery in FORGERIES.items()
                                           if (forgery.json if flavour == "pythonfmu" else forgery.c)])
def test_a_state_with_a_field_out_of_type_or_range_is_refused_and_changes_nothing(request, flavour, case):
    forgery = FORGERIES[case]
    parameters, inputs = CASES[forgery.fmu]
    with open_started(request.getfixturevalue(FLAVOURS[flavour]) / forgery.fmu, parameters) as fmu:
        names = [v.name for v in fmu.description.modelVariables if v.causality == "output" and v.type == "Real"]
        outputs_over(fmu, inputs, 0.0, steps=10)
        good = fmu.get_state()
        bad = fmu.deserialize_state(forged(flavour, fmu, good, forgery, request))
        for name in ("q[1]", "tau[1]", "r[1]"):  # a NaN input beside the state (the NaN torque)
            if name in fmu.vars and fmu.vars[name].causality == "input":
                fmu.set(name, NAN)
        before = [fmu.get(name) for name in names]
        first = len(fmu.log.messages)
        if flavour == "pythonfmu":  # pythonfmu returns fmi2OK (raising would lose the instance): the steps refuse
            fmu.set_state(bad)
        else:
            with pytest.raises(FmuStepRefused):
                fmu.set_state(bad)
        errors = [m for _, status, m in fmu.log.messages[first:] if status == "error"]
        assert len(errors) == 1 and re.search(r"SetFMU[sS]tate failed, no state restored: .*" + forgery.reason,
                                              errors[0]), errors
        np.testing.assert_array_equal([fmu.get(name) for name in names], before)  # nothing changed
        if flavour == "pythonfmu":
            assert fmu.get("status") == -2
            with pytest.raises(FmuStepRefused, match="fmi2SetFMUstate failed"):
                fmu.do_step(0.1, STEP)
        else:  # the standalone instance goes on from where it was
            outputs_over(fmu, inputs, 0.1, steps=1)
        assert torque_is_safe(fmu)
        fmu.set_state(good)
        outputs_over(fmu, inputs, 0.1, steps=1)
        assert fmu.get("status") in (0, 1) and torque_is_safe(fmu)
        assert all(map(math.isfinite, (fmu.get(n) for n in names if "v_" not in n)))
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


# -- the standalone controller: any sequence of FMI calls and forged states, the torque finite and within limits --

STANDALONE_SETUPS = ({"technique": "variable", "mapping": "exact", "Nu": 3, "tail": "hold"},
                     {"technique": "tech1", "mapping": "box", "Nu": 2, "delay_compensation": True})
HOSTILE_NUMBERS = {"d": (NAN, INF, -INF, 1e308, -1e308, 2.0 ** 70, 250.0, -4.0, 0.5),
                   "i": (-1, 2 ** 31 - 1, 7, 13, 3, 1), "b": (-1, 2, 7), "u": (2, 255)}


@functools.lru_cache(maxsize=None)
def standalone_controller(folder: Path, setup: int):
    """An initialized standalone controller and its start state, kept for the process (one per FMU and setup)."""
    fmu = open_started(folder / CONTROLLER.fmu, STANDALONE_SETUPS[setup])
    return fmu, fmu.get_state()


def forgery_of(layout: dict, field: int, element: int, choice: int, data: bytes) -> bytes:
    """data (a serialized state) with one field of the layout (in name order) given a hostile value."""
    named = {**layout["fields"], **layout["variables"]}
    name = sorted(named)[field % len(named)]
    _, kind, size = named[name]
    if kind == "s":
        return forged_c_state(data, layout, [(name, 0, b"x" * size)])
    values = HOSTILE_NUMBERS[kind]
    width = {"d": 8, "i": 4, "b": 4, "u": 1}[kind]
    return forged_c_state(data, layout, [(name, element % (size // width), values[choice % len(values)])])


forge_action = st.one_of(
    st.tuples(st.just("input"), st.sampled_from(["q[1]", "qd[1]", "q[2]", "qd[2]", "r[1]", "r[2]"]),
              st.one_of(st.floats(-1e3, 1e3), st.sampled_from([NAN, INF, -INF, 1e150, -1e300]))),
    st.tuples(st.just("step"), st.integers(1, 3)), st.tuples(st.just("get")), st.tuples(st.just("bytes")),
    st.tuples(st.just("set"), st.integers(0, 10)),
    st.tuples(st.just("forge"), st.integers(0, 10), st.integers(0, 500), st.integers(0, 40), st.integers(0, 10)),
    st.tuples(st.just("garbage"), st.binary(max_size=40)))


@pytest.mark.parametrize("folder", ["standalone_dir", "standalone3_dir"])
@pytest.mark.parametrize("setup", range(len(STANDALONE_SETUPS)))
def test_the_standalone_torque_is_finite_and_within_the_limits_after_any_sequence(request, state_layouts, folder,
                                                                                   setup):
    """FMI calls, inputs, steps, states saved, serialized, forged (a field of the C state block given a hostile
    value, the checksum recomputed) and random bytes, in any order: after each the torque output is finite and
    within the limits in force (a state brings its parameters: a forged tau_max within its range is taken), and
    a state the FMU saved is always accepted back."""
    fmu, start = standalone_controller(request.getfixturevalue(folder), setup)
    layout = state_layouts[CONTROLLER.fmu]

    @settings(max_examples=int(os.environ.get("STATE_EXAMPLES", 150)), deadline=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(actions=st.lists(forge_action, min_size=1, max_size=25))
    def sequence(actions):
        fmu.set_state(start)
        saved, t, handles = [(start, 0.0)], 0.0, []
        try:
            for kind, *args in actions:
                if kind == "input":
                    fmu.set(args[0], args[1])
                elif kind == "step":
                    for _ in range(args[0]):
                        fmu.do_step(t, STEP)
                        t += STEP
                elif kind == "get":
                    handles.append(fmu.get_state())
                    saved.append((handles[-1], t))
                elif kind == "bytes":
                    handles.append(fmu.deserialize_state(fmu.serialize_state(saved[-1][0])))
                    saved.append((handles[-1], saved[-1][1]))
                elif kind == "set":
                    state, t = saved[args[0] % len(saved)]
                    fmu.set_state(state)  # its own states are always accepted (a refusal raises)
                else:
                    data = fmu.serialize_state(saved[args[0] % len(saved)][0]) if kind == "forge" else None
                    try:
                        bad = fmu.deserialize_state(forgery_of(layout, *args[1:], data) if data else args[0])
                        handles.append(bad)
                        fmu.set_state(bad)
                    except FmuStepRefused:
                        pass  # refused: the instance goes on from where it was
                assert torque_is_safe(fmu), (kind, args)  # the limits in force: a state brings its parameters
                assert fmu.get("status") in range(0, 5)
        finally:
            for handle in handles:
                fmu.free_state(handle)

    sequence()
