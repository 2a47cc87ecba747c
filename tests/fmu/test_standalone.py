"""The standalone FMUs (`twolink build --standalone`, orchestrator/standalone): C only, the pythonfmu FMUs' twins.

One model description for both flavours (differences only where documented), the same parameter checks
and messages, the same numbers in closed loops, the same answers to bad input, and FMU states that resume
bit-identically and refuse what is not theirs.
"""
from __future__ import annotations

import ctypes
import math
import random
import re
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
from fmpy.fmi2 import fmi2Error, fmi2FMUstate, fmi2LastSuccessfulTime, fmi2OK, fmi2Terminated

import test_fmu_state
from helpers import expected_platforms, newcomer_path
from controller_fmu.core import ControllerSettings
from controller_fmu.reference import ReferenceSettings
from orchestrator import toolchain
from orchestrator.cosim.fmi3 import Fmu3Instance, open_instance
from orchestrator.cosim.instance import FmuInstance
from orchestrator.errors import FmuStepRefused
from orchestrator.registry import CONTROLLER, PLANT
from orchestrator.studies.compare import run_cases
from orchestrator.studies.scenario import closed_loop_system, run_closed_loop
from plant_fmu.model import ArmParameters
from plant_fmu.plant import PlantSettings
from twolink_shared import declarations

STEP = 0.01
# The documented differences of the standalone model description (docs/other_tools.md): what the C step offers.
DIFFERENCES = {"solver": {"description"}, "integrator": {"description"}, "Nu": {"description", "max"},
               "N2": {"description", "max"}}
ROOT_DIFFERENCES = {"guid", "generationTool", "generationDateAndTime", "description"}  # + the platforms


def description(fmu: Path) -> ElementTree.Element:
    with zipfile.ZipFile(fmu) as archive:
        return ElementTree.fromstring(archive.read("modelDescription.xml"))


def tree(element) -> tuple:
    """An element's tag, attributes and children, whitespace aside."""
    return element.tag, element.attrib, [tree(child) for child in element]


def scalar(element) -> dict:
    """A ScalarVariable's attributes and its type element's, as one dict."""
    return {**element.attrib, "type": element[0].tag, **{f"type.{k}": v for k, v in element[0].attrib.items()}}


# -- one model description -----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", [PLANT.fmu, CONTROLLER.fmu])
def test_the_model_descriptions_differ_only_where_documented(fmu_dir, standalone_dir, name):
    python, c = description(fmu_dir / name), description(standalone_dir / name)
    assert {k: v for k, v in python.attrib.items() if k not in ROOT_DIFFERENCES} == \
        {k: v for k, v in c.attrib.items() if k not in ROOT_DIFFERENCES}
    with zipfile.ZipFile(standalone_dir / name) as archive:
        platforms = [n.split("/")[1] for n in archive.namelist() if n.startswith("binaries/")]
    assert c.get("description") == f"{python.get('description')} Standalone build (C only, no Python): binaries " \
                                   f"for {', '.join(platforms)}; its C in sources/."
    assert [f.get("name") for f in c.find("CoSimulation/SourceFiles")][0] == "fmi2_glue.c"  # the one child
    python_cosim, c_cosim = dict(python.find("CoSimulation").attrib), dict(c.find("CoSimulation").attrib)
    assert (python_cosim.pop("needsExecutionTool"), c_cosim.pop("needsExecutionTool")) == ("true", "false")
    assert python_cosim == c_cosim
    for part in ("UnitDefinitions", "DefaultExperiment", "ModelStructure"):
        assert tree(python.find(part)) == tree(c.find(part)), part
    python_vars, c_vars = list(python.find("ModelVariables")), list(c.find("ModelVariables"))
    assert [v.get("name") for v in python_vars] == [v.get("name") for v in c_vars]
    for p, s in zip(python_vars, c_vars):
        a, b = scalar(p), scalar(s)
        differing = {k for k in a.keys() | b.keys() if a.get(k) != b.get(k)}
        allowed = {k if k == "description" else f"type.{k}" for k in DIFFERENCES.get(a["name"], ())}
        assert differing <= allowed, (a["name"], {k: (a.get(k), b.get(k)) for k in differing})
    if name == CONTROLLER.fmu:
        by_name = {v.get("name"): v for v in c_vars}
        assert by_name["solver"].get("description").endswith("(one of ldp)")
        assert by_name["Nu"][0].get("max") == "16"


def test_fmpy_and_the_probe_find_no_problem(standalone_dir):
    from orchestrator.cosim.files import validation_problems
    from orchestrator.cosim.probe import probe_problems

    for name in (PLANT.fmu, CONTROLLER.fmu):
        assert validation_problems(standalone_dir / name) + probe_problems(standalone_dir / name) == []


@pytest.mark.parametrize("fixture", ["standalone_dir", "standalone3_dir"])
def test_the_binaries_are_the_platforms_this_machine_builds(request, fixture):
    """Linux always; Windows only where mingw-w64 is installed (a test that expects it elsewhere fails a newcomer's
    `make test`, issue 26)."""
    version = 3 if fixture == "standalone3_dir" else 2
    for name in (PLANT.fmu, CONTROLLER.fmu):
        with zipfile.ZipFile(request.getfixturevalue(fixture) / name) as archive:
            assert {n.split("/")[1] for n in archive.namelist() if n.startswith("binaries/")} == \
                expected_platforms(version)


def test_without_mingw_the_build_says_in_one_line_that_win64_is_not_built(tmp_path, monkeypatch, compiler):
    """A newcomer's PATH (the optional tools hidden): linux64 is built and one note names what is missing."""
    from orchestrator.standalone.build import build_standalone_fmus

    (tmp_path / "path").mkdir()
    monkeypatch.setenv("PATH", newcomer_path(tmp_path / "path"))
    built, notes = build_standalone_fmus(tmp_path, 2)
    assert [path.name for path in built] == [PLANT.fmu, CONTROLLER.fmu]
    assert notes == [f"win64 not built: {toolchain.WINDOWS_COMPILER} not found "
                     "(Debian: apt-get install gcc-mingw-w64-x86-64)"]
    with zipfile.ZipFile(built[1]) as archive:
        assert {n.split("/")[1] for n in archive.namelist() if n.startswith("binaries/")} == {"linux64"}


def test_the_binaries_hold_no_python(standalone_dir):
    for name in (PLANT.fmu, CONTROLLER.fmu):
        with zipfile.ZipFile(standalone_dir / name) as archive:
            names = archive.namelist()
            assert not [n for n in names if n.endswith(".py")], names
            binary = archive.read(f"binaries/linux64/{name[:-4]}.so")
        assert b"libpython" not in binary and b"Py_Initialize" not in binary


# -- parameters ------------------------------------------------------------------------------------------------

CONTROLLER_CASES = [{"N2": 1}, {"Nu": 0}, {"Nu": 17}, {"Nu": 25}, {"lambda": -1.0}, {"lambda": math.nan},
                    {"Ts": 0.0}, {"technique": "tech3"}, {"tail": "it's"}, {"arm.lc1": 2.0},
                    {"tau_min[2]": 300.0}, {"backend": "osqp"}, {"solver": "cvxpy"},
                    {"lambda": 0.0, "N1": 19, "Nu": 3}, {"reference_period": -1e-05}, {"reference": "ramp"},
                    {"arm.lc2": 1e16}, {"arm.lc1": 1.0000000000000002}, {"arm.m2": -0.00123}]
PLANT_CASES = [{"lc2": 3.0}, {"m1": -1.0}, {"g": math.inf}, {"integrator": "dop853"}, {"substeps": 0},
               {"tau_max[1]": 0.0}]


def python_message(classes, values: dict) -> str:
    """What the pythonfmu FMU logs: the first ValueError of building the declared settings, the standalone's
    narrower declarations (solver, integrator, Nu) applied as the C applies them."""
    message = python_verdict(classes, values)
    if message is None:
        raise AssertionError(f"{values}: valid in Python")
    return message


def python_verdict(classes, values: dict) -> str | None:
    """python_message, or None if the values are valid."""
    from orchestrator.standalone.build import RESTRICTED, _restricted_declaration

    for cls in classes:
        names = {p.name for p in declarations.parameters(cls)}
        given = {k: v for k, v in values.items() if k in names}
        for p in declarations.parameters(cls):
            if p.name in RESTRICTED and p.name in given:
                try:
                    _restricted_declaration(p.name, p.declared).checked(p.name, given[p.name])
                except ValueError as error:
                    nested = {k: v for k, v in given.items() if k.startswith("arm.")}
                    if nested:  # the nested arm is built (and checked) first
                        declarations.build(cls, nested)
                    return f"initialization failed: {error}"
        try:
            declarations.build(cls, given)
        except ValueError as error:
            return f"initialization failed: {error}"
    return None


def initialization_error(fmu: Path, values: dict) -> str:
    instance = FmuInstance(fmu, "checked")
    try:
        for name, value in values.items():
            instance.set(name, value)
        with pytest.raises(FmuStepRefused) as refused:
            instance.initialize()
        errors = [m for _, status, m in instance.log.messages if status == "error"]
        assert len(errors) == 1 and errors[0] in str(refused.value)
        with pytest.raises(FmuStepRefused, match="initialization failed"):
            instance.do_step(0.0, STEP)
        return errors[0]
    finally:
        instance.close()


def initialization_outcome(fmu: Path, values: dict) -> str | None:
    """The error initialization logs, or None if it succeeds (and a step then runs)."""
    with FmuInstance(fmu, "checked") as instance:
        for name, value in values.items():
            instance.set(name, value)
        try:
            instance.initialize()
        except FmuStepRefused:
            errors = [m for _, status, m in instance.log.messages if status == "error"]
            assert len(errors) == 1
            return errors[0]
        instance.do_step(0.0, instance.get("Ts") if "Ts" in instance.vars else STEP)  # a step of Ts divides it
        return None


def at_and_past_the_bounds(classes) -> list[dict]:
    """Each declared bound of the standalone parameters (their narrowed declarations): the value at it and the
    nearest value past it, one parameter at a time."""
    from orchestrator.standalone.build import RESTRICTED, _restricted_declaration

    cases = []
    for cls in classes:
        for p in declarations.parameters(cls):
            declared = _restricted_declaration(p.name, p.declared) if p.name in RESTRICTED else p.declared
            if declared.kind not in (int, float):
                continue
            step = (lambda x, d: x + d) if declared.kind is int else (lambda x, d: math.nextafter(x, d * math.inf))
            bounds = [(declared.minimum, -1), (declared.maximum, 1)]
            for bound, outward in bounds:
                if bound is None:
                    continue
                bound = declared.kind(bound)
                inside = step(bound, -outward) if outward < 0 and declared.exclusive_minimum else bound
                cases += [{p.name: inside}, {p.name: step(inside, outward)}]
    return cases


# Checks that bite only when two parameters leave their equal defaults (l1 = l2, lc1 = lc2, tau_min = -tau_max):
# each length against its own link, each torque limit against its own joint's; and the horizons at their bounds.
CROSS_CONTROLLER = [{"arm.l1": 0.4}, {"arm.l2": 0.4}, {"arm.lc1": 0.9, "arm.l2": 0.6}, {"arm.lc2": 0.9, "arm.l1": 0.6},
                    {"tau_min[1]": 150.0}, {"tau_min[2]": 150.0}, {"tau_min[1]": 200.0}, {"tau_min[2]": 100.0},
                    {"tau_max[2]": -100.0}, {"N1": 20}, {"N1": 21}, {"N2": 16, "Nu": 16}, {"N2": 15, "Nu": 16},
                    {"lambda": 0.0, "N1": 19, "Nu": 2}, {"lambda": 0.0, "N1": 20, "Nu": 2}, {"lambda": 0.0},
                    {"lambda": 0.0, "N1": 6, "Nu": 16}]
CROSS_PLANT = [{"l1": 0.4}, {"l2": 0.4}, {"lc1": 0.9, "l2": 0.6}, {"lc2": 0.9, "l1": 0.6}, {"lc1": 1.0, "lc2": 1.0}]


@pytest.mark.parametrize("name, classes, cases", [
    (CONTROLLER.fmu, (ControllerSettings, ReferenceSettings), CROSS_CONTROLLER),
    (PLANT.fmu, (ArmParameters, PlantSettings), CROSS_PLANT)])
def test_parameters_at_and_just_past_each_bound_get_the_python_verdict(standalone_dir, name, classes, cases):
    """Valid values exactly at a declared bound initialize, the nearest past it fail with the Python message."""
    cases = at_and_past_the_bounds(classes) + cases
    verdicts = [(values, python_verdict(classes, values)) for values in cases]
    assert any(v is None for _, v in verdicts) and any(v is not None for _, v in verdicts)
    for values, expected in verdicts:
        assert initialization_outcome(standalone_dir / name, values) == expected, values


@pytest.mark.xfail(strict=True, reason="mpc_setup.c factors H^T H (its condition number squared: beyond 1e16 here), "
                   "Python takes the SVD of Gamma: a valid lambda = 0 with Nu = 16 fails initialization in C")
def test_lambda_zero_with_sixteen_moves_at_the_bound_initializes(standalone_dir):
    values = {"lambda": 0.0, "N1": 5, "Nu": 16}  # N2 - N1 + 1 = Nu: valid in Python
    assert python_verdict((ControllerSettings, ReferenceSettings), values) is None
    assert initialization_outcome(standalone_dir / CONTROLLER.fmu, values) is None


@pytest.mark.parametrize("values", CONTROLLER_CASES)
def test_invalid_controller_parameters_fail_initialization_with_the_python_message(standalone_dir, values):
    expected = python_message((ControllerSettings, ReferenceSettings), values)
    assert initialization_error(standalone_dir / CONTROLLER.fmu, values) == expected


@pytest.mark.parametrize("values", PLANT_CASES)
def test_invalid_plant_parameters_fail_initialization_with_the_python_message(standalone_dir, values):
    expected = python_message((ArmParameters, PlantSettings), values)
    assert initialization_error(standalone_dir / PLANT.fmu, values) == expected


# -- the same numbers --------------------------------------------------------------------------------------------


def test_closed_loops_equal_the_pythonfmu_ones(fmu_dir, standalone_dir):
    """Every technique x mapping x tail x reference of `compare`, Nu = 5 and the controller's link 2 20 % heavier
    than the plant's, 10 s: q within 1e-9 rad, tau within 1e-6 N.m; and one loop of the Jacobi master with the
    delay compensation."""
    controller = {"Nu": 5, "arm.m2": 6.0, "arm.I2": 0.5}
    for tail in ("zero", "hold"):
        python = run_cases(closed_loop_system(fmu_dir, controller=controller), tail, 10.0)
        c = run_cases(closed_loop_system(standalone_dir, controller=controller), tail, 10.0)
        for case, frame in python.items():
            for column, tolerance in (("plant.q[1]", 1e-9), ("plant.q[2]", 1e-9), ("controller.tau[1]", 1e-6),
                                      ("controller.tau[2]", 1e-6)):
                difference = np.max(np.abs(frame[column].to_numpy() - c[case][column].to_numpy()))
                assert difference <= tolerance, (tail, case, column, difference)
            assert (frame["controller.status"] == c[case]["controller.status"]).all(), (tail, case)
    jacobi = [run_closed_loop(closed_loop_system(fmus, reference="sine", master="jacobi", controller=controller), 10.0)
              for fmus in (fmu_dir, standalone_dir)]  # delay compensation on
    for column, tolerance in (("plant.q[1]", 1e-9), ("plant.q[2]", 1e-9), ("controller.tau[1]", 1e-6)):
        assert np.max(np.abs(jacobi[0][column].to_numpy() - jacobi[1][column].to_numpy())) <= tolerance, column


GEOMETRY = {"l1": 1.2, "lc1": 0.7, "l2": 0.8, "lc2": 0.3}  # lc1 != lc2, l1 != l2: a swapped length shows


@pytest.mark.parametrize("controller, plant", [
    ({f"arm.{k}": v for k, v in GEOMETRY.items()}, GEOMETRY),
    ({"tau_min[2]": -150.0, "tau_max[2]": 150.0}, {"tau_max[2]": 60.0})])  # joint 2 beyond the plant's actuator
def test_closed_loops_off_the_default_arm_equal_the_pythonfmu_ones(fmu_dir, standalone_dir, controller, plant):
    frames = [run_closed_loop(closed_loop_system(fmus, reference="square", controller=controller, plant=plant), 5.0)
              for fmus in (fmu_dir, standalone_dir)]
    for column, tolerance in (("plant.q[1]", 1e-9), ("plant.q[2]", 1e-9), ("plant.tau_applied[2]", 1e-6),
                              ("controller.tau[1]", 1e-6), ("controller.tau[2]", 1e-6)):
        assert np.max(np.abs(frames[0][column].to_numpy() - frames[1][column].to_numpy())) <= tolerance, column
    if "tau_max[2]" in plant:  # the plant saturates what the controller asks beyond its limit
        assert frames[1]["controller.tau[2]"].abs().max() > 60.0 == frames[1]["plant.tau_applied[2]"].abs().max()


# Steps of changing size (the plant prepares its integrator again at each change; the controller samples at k Ts).
CHANGING_STEPS = [STEP] * 10 + [0.005] * 10 + [0.02] * 5 + [0.1] * 3 + [0.0025] * 8 + [STEP] * 5


@pytest.mark.parametrize("name, parameters, inputs", [
    (PLANT.fmu, {"integrator": "rk4", "q_start[1]": 0.4}, lambda t: {"tau[1]": 80.0 * math.sin(4 * t), "tau[2]": 20.0}),
    (CONTROLLER.fmu, {"reference": "sine", "technique": "variable"},
     lambda t: {"q[1]": 0.3 * math.sin(2 * t), "qd[2]": -0.5 * math.cos(t)})])
def test_a_step_size_changed_mid_run_gives_the_pythonfmu_numbers(fmu_dir, standalone_dir, name, parameters, inputs):
    steps = [step for step in CHANGING_STEPS if name == PLANT.fmu or step <= STEP]  # the controller's divide Ts
    runs = []
    for folder in (fmu_dir, standalone_dir):
        with test_fmu_state.started(folder / name, parameters) as fmu:
            outputs = [v.name for v in fmu.description.modelVariables
                       if v.causality == "output" and v.type == "Real" and v.name != "step_time_us"]
            rows, t = [], 0.0
            for step in steps:
                for variable, value in inputs(t).items():
                    fmu.set(variable, value)
                fmu.do_step(t, step)
                t += step
                rows.append([fmu.get(n) for n in outputs])
            runs.append(np.array(rows))
    np.testing.assert_allclose(runs[1], runs[0], rtol=1e-12, atol=1e-12)


# Bad input, one step each: (parameters, [(inputs, step size)]), run through both flavours.
HOSTILE_CONTROLLER = (
    {"reference": "input", "max_step_time_us": 0.0, "delay_compensation": True, "technique": "tech1"},
    [({"q[1]": 0.1, "r[1]": 0.5}, STEP), ({"q[1]": math.nan}, STEP), ({"q[1]": math.nan}, STEP),
     ({"q[1]": 0.2}, STEP), ({"r[2]": math.inf}, STEP), ({"r[2]": 1.0, "qd[2]": 1e200}, STEP),
     ({"qd[2]": 0.0}, 0.003), ({"qd[2]": 0.5}, 0.005), ({}, STEP), ({}, 0.005), ({"q[2]": -1e9}, STEP),
     ({"q[2]": 0.0}, STEP)])  # 0.003: does not divide Ts; STEP after 0.005: strides over a sample instant
HOSTILE_PLANT = (
    {"q_start[1]": 0.3, "saturate": False, "integrator": "rk4", "substeps": 3},
    [({"tau[1]": 10.0}, STEP), ({"tau[1]": math.nan}, STEP), ({"tau[1]": 0.0, "tau[2]": -math.inf}, STEP),
     ({"tau[2]": 1e300}, STEP), ({"tau[2]": 0.0}, -STEP), ({}, math.nan), ({}, 0.2), ({}, 0.1),
     ({}, math.nextafter(0.1, 1.0)), ({}, STEP)])


def hostile_run(fmu: Path, parameters: dict, script) -> tuple[list, list]:
    """(the outputs after each step, the messages logged), each refused step's exception text included."""
    rows = []
    with FmuInstance(fmu, "hostile") as instance:
        for name, value in parameters.items():
            instance.set(name, value)
        instance.initialize()
        outputs = [v.name for v in instance.description.modelVariables
                   if v.causality == "output" and v.name != "step_time_us"]
        t = 0.0
        for inputs, step in script:
            for name, value in inputs.items():
                instance.set(name, value)
            try:
                instance.do_step(t, step)
                t += step
                refused = ""
            except FmuStepRefused as error:
                refused = str(error)
            rows.append(([instance.get(name) for name in outputs], refused))
        return rows, [(status, message) for _, status, message in instance.log.messages]


@pytest.mark.parametrize("name, case", [(CONTROLLER.fmu, HOSTILE_CONTROLLER), (PLANT.fmu, HOSTILE_PLANT)])
def test_bad_input_gets_the_pythonfmu_answers(fmu_dir, standalone_dir, name, case):
    python_rows, python_log = hostile_run(fmu_dir / name, *case)
    c_rows, c_log = hostile_run(standalone_dir / name, *case)
    assert c_log == python_log
    for k, ((python_out, python_refused), (c_out, c_refused)) in enumerate(zip(python_rows, c_rows)):
        assert c_refused == python_refused, k
        np.testing.assert_allclose(c_out, python_out, rtol=1e-12, atol=1e-9, err_msg=f"step {k}")


def test_the_time_budget_sends_the_safe_torque_and_logs_once(standalone_dir):
    with FmuInstance(standalone_dir / CONTROLLER.fmu, "budget") as instance:
        instance.set("reference", "sine")
        instance.set("max_step_time_us", 1e-3)
        instance.initialize()
        for k in range(5):
            instance.do_step(k * STEP, STEP)
            assert instance.get("status") == 4 and instance.get("v[1]") == 0.0
        warnings = [m for _, status, m in instance.log.messages if status == "warning"]
        assert warnings == ["t = 0 s: safe torque sent (status 4): the step took longer than max_step_time_us = 0.001"]


# -- configured copies (orchestrator/ssp/configured.py) ------------------------------------------------------


def configured_copy(fmu: Path, values: dict, out: Path, extra: dict | None = None) -> Path:
    """The SSP writer's configured copy of `fmu` as a file; `extra`: names added to its configuration file only."""
    from orchestrator.ssp.configured import write_configured_copy
    from twolink_shared.slave import CONFIGURATION_FILE

    holder = out.with_suffix(".holder.zip")
    with zipfile.ZipFile(holder, "w") as archive:
        write_configured_copy(fmu, values, archive, "copy.fmu")
    with zipfile.ZipFile(holder) as archive, zipfile.ZipFile(archive.open("copy.fmu")) as copy, \
            zipfile.ZipFile(out, "w") as target:
        for info in copy.infolist():
            data = copy.read(info)
            if info.filename == f"resources/{CONFIGURATION_FILE}" and extra:
                import json

                configuration = json.loads(data)
                configuration["parameters"].update(extra)
                data = json.dumps(configuration).encode()
            target.writestr(info, data)
    return out


CONFIGURED = {"Nu": 3, "technique": "tech1", "tail": "hold", "reference": "sine", "delay_compensation": True,
              "reference_amplitude[2]": 0.75}
STEADY = ({}, [({"q[1]": 0.1 * k, "qd[2]": -0.2 * k}, STEP) for k in range(20)])


def test_a_configured_copy_runs_as_the_pythonfmu_copy_and_as_the_values_set(fmu_dir, standalone_dir, tmp_path):
    python = hostile_run(configured_copy(fmu_dir / CONTROLLER.fmu, CONFIGURED, tmp_path / "p.fmu"), *STEADY)
    c = hostile_run(configured_copy(standalone_dir / CONTROLLER.fmu, CONFIGURED, tmp_path / "c.fmu"), *STEADY)
    given = hostile_run(standalone_dir / CONTROLLER.fmu, CONFIGURED, STEADY[1])
    assert c[1] == python[1] == given[1]
    for (python_out, _), (c_out, _), (given_out, _) in zip(python[0], c[0], given[0]):
        np.testing.assert_allclose(c_out, python_out, rtol=1e-12, atol=1e-9)
        assert c_out == given_out


def test_a_configured_unknown_parameter_fails_initialization_as_in_python(fmu_dir, standalone_dir, tmp_path):
    extra = {"zeta": 1.0, "bogus": "x"}
    messages = []
    for name, folder in (("p", fmu_dir), ("c", standalone_dir)):
        copy = configured_copy(folder / PLANT.fmu, {"q_start[1]": 0.2}, tmp_path / f"{name}.fmu", extra)
        messages.append(initialization_error(copy, {}))
    assert messages[0] == messages[1] == "initialization failed: twolink_configuration.json: bogus: no such parameter"


# -- FMU state ---------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("fmu_name", [PLANT.fmu, CONTROLLER.fmu])
def test_each_fmu_restores_its_whole_state_bit_identically(standalone_dir, fmu_name):
    test_fmu_state.test_each_fmu_restores_its_whole_state_bit_identically(standalone_dir, fmu_name)


@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_closed_loop_restores_bit_identically_through_the_master(standalone_dir, master):
    test_fmu_state.test_closed_loop_restores_bit_identically_through_the_master(standalone_dir, master)


def edited(data: bytes, offset: int) -> bytes:
    """data with its byte at offset changed (its checksum not recomputed)."""
    changed = bytearray(data)
    changed[offset] ^= 0x10
    return bytes(changed)


def corrupted_states(good: bytes, other_model: bytes) -> dict:
    """Bytes that are not a state of this FMU, and the reason each is refused for."""
    rng = random.Random(17)
    checksum = "the state's checksum does not match"
    return {"empty": (b"", "too few bytes"), "truncated": (good[:-1], "truncated or too many"),
            "one byte more": (good + b"\0", "truncated or too many"), "header only": (good[:64], "truncated"),
            "random bytes": (bytes(rng.randrange(256) for _ in range(len(good))), "not an FMU state of this project"),
            "a bit flipped": (edited(good, len(good) // 2), checksum),
            "the last payload byte": (edited(good, len(good) - 9), checksum),
            "the checksum's last byte": (edited(good, len(good) - 1), checksum),
            "another format": (edited(good, 8), "another format or size"),  # the header's format number
            "another size": (edited(good, 12), "another format or size"),  # the header's payload size
            "another GUID": (edited(good, 20), "its GUID differs"), "the other model's": (other_model, "GUID differs")}


def test_states_that_are_not_this_fmus_are_refused(standalone_dir):
    with FmuInstance(standalone_dir / PLANT.fmu, "plant") as plant, \
            FmuInstance(standalone_dir / CONTROLLER.fmu, "controller") as controller:
        for instance in (plant, controller):
            instance.initialize()
            instance.do_step(0.0, STEP)
        plant_state = plant.get_state()
        plant_bytes = plant.serialize_state(plant_state)
        state = controller.get_state()
        good = controller.serialize_state(state)
        for what, (data, reason) in corrupted_states(good, plant_bytes).items():
            with pytest.raises(FmuStepRefused, match=f"fmi2DeSerializeFMUstate: refused: .*{reason}"):
                controller.deserialize_state(data)
        restored = controller.deserialize_state(good)
        controller.set_state(restored)
        controller.do_step(STEP, STEP)
        for handle in (restored, state):
            controller.free_state(handle)
        plant.free_state(plant_state)


@pytest.mark.parametrize("name", [CONTROLLER.fmu, PLANT.fmu])
def test_after_a_refused_step_the_status_queries_fmi2_allows_are_answered(standalone_dir, name):
    """FMI 2.0 section 4.2.3: after fmi2Discard a host may ask fmi2LastSuccessfulTime (the end of the last step
    completed) and fmi2Terminated (false: the instance goes on); the refusal is logged as a Discard."""
    with FmuInstance(standalone_dir / name, "refusing") as instance:
        instance.initialize()
        slave = instance.slave
        assert slave.getRealStatus(fmi2LastSuccessfulTime) == 0.0  # the start time, before any step
        for k in range(3):
            instance.do_step(k * STEP, STEP)
        # the controller refuses a step that does not divide Ts, the plant a non-finite torque
        refused_step, bad_inputs = (0.003, {}) if name == CONTROLLER.fmu else (STEP, {"tau[1]": math.nan})
        for variable, value in bad_inputs.items():
            instance.set(variable, value)
        with pytest.raises(FmuStepRefused, match="step refused"):
            instance.do_step(3 * STEP, refused_step)
        assert instance.log.messages[-1][1] == "discard"
        assert slave.getRealStatus(fmi2LastSuccessfulTime) == 2 * STEP + STEP
        assert slave.getBooleanStatus(fmi2Terminated) == 0
        for variable in bad_inputs:
            instance.set(variable, 0.0)
        instance.do_step(3 * STEP, STEP)  # it goes on
        assert slave.getRealStatus(fmi2LastSuccessfulTime) == 3 * STEP + STEP


@pytest.mark.parametrize("directory", ["standalone_dir", "standalone3_dir"])
def test_a_buffer_one_byte_short_and_a_value_reference_past_the_last_are_errors(request, directory):
    with open_instance(request.getfixturevalue(directory) / CONTROLLER.fmu, "edges") as fmu:
        fmu.initialize()
        fmu.do_step(0.0, STEP)
        prefix = "fmi3" if isinstance(fmu, Fmu3Instance) else "fmi2"
        state = fmu.get_state()
        size = len(fmu.serialize_state(state))
        serialize = fmu.slave._functions[f"{prefix}SerializeFMU{'S' if prefix == 'fmi3' else 's'}tate"]
        buffer = (serialize.argtypes[2]._type_ * size)()
        assert serialize(fmu.slave.component, state, buffer, size - 1) == fmi2Error
        assert "the buffer is smaller than" in fmu.log.messages[-1][2] and bytes(buffer) == bytes(size)
        assert serialize(fmu.slave.component, state, buffer, size) == fmi2OK and bytes(buffer) != bytes(size)
        fmu.free_state(state)
        count = len(fmu.description.modelVariables)
        real = "Float64" if prefix == "fmi3" else "Real"
        for accessor in fmu.ACCESSORS["Real"]:
            with pytest.raises(FmuStepRefused):
                fmu._call(getattr(fmu.slave, accessor), [count], *([[1.0]] if accessor.startswith("set") else []))
            # (FMI 3.0 says "Real" here: fmi3_glue.c renames only the call's name in a message; the glue's to mend)
            assert re.search(f": no (Real|{real}) variable with valueReference {count}$", fmu.log.messages[-1][2])
        assert fmu.get("status") == 0


def test_a_restore_while_constraints_are_active_continues_bit_for_bit(standalone_dir, state_layouts):
    """The LDP's active set (the NNLS's warm start) and the previous moves of the variable technique come back
    with the state: a restore in the middle of a saturated stretch continues as the run did, also in a fresh
    instance."""
    parameters = {"reference": "square", "technique": "variable", "Nu": 4, "tail": "hold", "mapping": "exact"}
    layout = state_layouts[CONTROLLER.fmu]["fields"]

    def drive(fmu, start, steps):
        rows = []
        for k in range(start, start + steps):
            fmu.set("q[1]", 0.3 * math.sin(0.05 * k))
            fmu.set("qd[1]", 2.0 * math.cos(0.05 * k))
            fmu.do_step(k * STEP, STEP)
            rows.append([fmu.get(n) for n in ("tau[1]", "tau[2]", "v[1]", "v[2]", "v_lb[1]", "v_ub[2]")])
        return rows

    with test_fmu_state.started(standalone_dir / CONTROLLER.fmu, parameters) as fmu:
        drive(fmu, 0, 3)
        state = fmu.get_state()
        data = fmu.serialize_state(state)
        payload = data[test_fmu_state.HEADER:]
        n_active = int.from_bytes(payload[layout["n_active"][0]:layout["n_active"][0] + 4], sys.byteorder)
        assert n_active > 0  # constraints active at the saved instant
        first = drive(fmu, 3, 30)
        fmu.set_state(state)
        assert drive(fmu, 3, 30) == first
        fmu.free_state(state)
    with test_fmu_state.started(standalone_dir / CONTROLLER.fmu, {}) as fresh:
        restored = fresh.deserialize_state(data)
        fresh.set_state(restored)
        assert drive(fresh, 3, 30) == first
        fresh.free_state(restored)


def test_freed_null_and_foreign_states_are_errors_not_crashes(standalone_dir):
    with FmuInstance(standalone_dir / CONTROLLER.fmu, "one") as one, \
            FmuInstance(standalone_dir / CONTROLLER.fmu, "two") as two:
        for instance in (one, two):
            instance.initialize()
        set_state = one.slave._functions["fmi2SetFMUstate"]
        state = one.get_state()
        foreign = two.get_state()
        freed = fmi2FMUstate(state.value)
        one.free_state(state)
        assert set_state(one.slave.component, freed) == fmi2Error
        assert set_state(one.slave.component, fmi2FMUstate()) == fmi2Error
        assert set_state(one.slave.component, foreign) == fmi2Error
        size = ctypes.c_size_t()
        assert one.slave._functions["fmi2SerializedFMUstateSize"](one.slave.component, freed,
                                                                   ctypes.byref(size)) == fmi2Error
        assert one.slave._functions["fmi2FreeFMUstate"](one.slave.component, ctypes.byref(freed)) == fmi2Error
        one.do_step(0.0, STEP)  # still running
        messages = [m for _, status, m in one.log.messages if status == "error"]
        assert "fmi2SetFMUstate: not a live FMU state of this instance (freed, or another instance's)" in messages
        assert "fmi2SetFMUstate: the FMU state is NULL" in messages
        assert two.slave._functions["fmi2SetFMUstate"](two.slave.component, foreign) == fmi2OK
        two.free_state(foreign)


def test_ten_thousand_instances_do_not_grow_the_memory(standalone_dir):
    """Instantiate, initialize and free the controller 10,000 times in a fresh process: the resident size after
    the first 1,000 and after all differ by less than a few instances' worth."""
    script = f"""
import resource, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
fmu = {str(standalone_dir / CONTROLLER.fmu)!r}
md = read_model_description(fmu)
slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="many")
def rss():
    return int(open("/proc/self/statm").read().split()[1]) * resource.getpagesize()
for k in range(10000):
    if k == 1000:
        before = rss()
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.doStep(0.0, 0.01)
    slave.fmi2FreeInstance(slave.component)  # FMU2Slave.freeInstance also unloads the library
print(rss() - before)
"""
    if not Path("/proc/self/statm").exists():
        pytest.skip("no /proc: the resident size is read from /proc/self/statm")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert int(result.stdout) < 2 * 2**20
