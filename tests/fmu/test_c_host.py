"""The FMUs run from a C host (tests/fmu/c_host/fmi2_host.c), outside any Python process.

The host (compiled by the fixture host_binary in tests/conftest.py, driven by helpers.HostedFmu)
runs in an environment made only of orchestrator.host_env.host_environment(): nothing of this
test process (PYTHONPATH, the venv, the locale) is inherited, so a pass proves those settings
are sufficient. The FMU is extracted to a folder whose name has a space and a non-ASCII
character, as users' folders do.
"""
from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import scipy
from helpers import Bound, HostedFmu, missing_tool

from orchestrator.host_env import format_host_environment, host_environment
from orchestrator.registry import CONTROLLER, PLANT
from plant_fmu.plant import Plant, PlantSettings


STEP = 0.01
STATE = ["q[1]", "qd[1]", "q[2]", "qd[2]"]


@pytest.fixture()
def plant(fmu_dir, host_binary, tmp_path) -> HostedFmu:
    return HostedFmu(fmu_dir / PLANT.fmu, tmp_path / "extracted fmü", host_binary)


def test_host_environment_points_at_the_running_interpreter():
    env = host_environment()
    assert Path(env["LD_PRELOAD"]).is_file() and Path(env["LD_PRELOAD"]).name.startswith("libpython")
    assert (Path(env["PYTHONHOME"].split(":")[0]) / "lib").is_dir()
    assert str(Path(scipy.__file__).parent.parent) in env["PYTHONPATH"].split(":")


def test_formatted_environment_survives_a_shell(tmp_path):
    env = {"ODD": "it's a $HOME; `x` \\ \"q\"", **host_environment()}
    script = format_host_environment(env) + '\nprintf %s "$ODD"'
    shown = subprocess.run(["sh", "-c", script], capture_output=True, text=True, env={})
    assert shown.stdout == env["ODD"]


def test_plant_in_c_host_equals_in_process_plant(plant):
    x0, tau = (0.5, 0.0, -0.3, 0.0), (250.0, -30.0)  # tau[1] beyond its limit: saturated to 200
    settings = {"integrator": "rk4", "substeps": 2, "saturate": True}  # a String, an Integer, a Boolean
    result, rows = plant.run(100, STATE + ["tau_applied[1]"], {
        "q_start[1]": x0[0], "q_start[2]": x0[2], "tau[1]": tau[0], "tau[2]": tau[1], **settings})
    assert result.returncode == 0, result.stderr
    assert len(rows) == 101
    reference = Plant(settings=PlantSettings.from_state(x0, **settings))
    assert [rows[0][n] for n in STATE] == list(x0)
    for row in rows[1:]:
        expected = reference.step(*tau, STEP)
        assert [row[n] for n in STATE] == pytest.approx(expected, abs=1e-12, rel=0), f"t = {row['time']}"
        assert row["tau_applied[1]"] == 200.0


def test_nan_torque_is_discarded_not_a_crash(plant):
    result, rows = plant.run(5, STATE, {"q_start[1]": 0.5, "tau[1]": math.nan})
    assert result.returncode == 2, f"expected exit 2 (a refused step), got {result.returncode}: {result.stderr}"
    assert "fmi2DoStep at t = 0 s returned fmi2Discard" in result.stderr
    assert "tau[1] = nan is not finite" in result.stderr  # logged by the FMU through the callback
    assert [rows[0][n] for n in STATE] == [0.5, 0.0, 0.0, 0.0] and len(rows) == 1


@pytest.mark.parametrize("fmu, imported", [(PLANT.fmu, ()), (CONTROLLER.fmu, ("numpy",))])
def test_embedded_interpreter_imports_the_running_environment(fmu_dir, host_binary, tmp_path, fmu, imported):
    """The base interpreter may hold its own packages: check which copy the FMU imports (the plant needs
    none), and that neither imports scipy, whose objects crash a host that does not finalize the interpreter
    at exit."""
    hosted = HostedFmu(fmu_dir / fmu, tmp_path / "extracted", host_binary)
    result, _ = hosted.run(1, ["tau[1]" if fmu == CONTROLLER.fmu else "q[1]"], {}, extra_env={"PYTHONVERBOSE": "1"})
    assert result.returncode == 0, result.stderr[-2000:]
    for package in ("numpy", "scipy"):
        init = str(Path(__import__(package).__file__))
        found = f"matches {init}" in result.stderr or f"code object from '{init}'" in result.stderr
        assert found == (package in imported), f"{fmu}: {package} {'not ' * found}imported from {init}"


@pytest.mark.parametrize("fmu, options, runs", [
    (PLANT.fmu, {}, 10), (CONTROLLER.fmu, {}, 10),
    # scipy's uarray freed its functions twice in Py_FinalizeEx (was: 10 of 10 runs crashed with dop853, 7 of
    # 10 with cvxpy): twolink_shared.slave.pin_uarray_functions.
    (PLANT.fmu, {"integrator": "dop853"}, 4), (CONTROLLER.fmu, {"solver": "cvxpy"}, 4)])
def test_host_that_does_not_finalize_python_gets_every_result(fmu_dir, host_binary, tmp_path, fmu, options, runs):
    """A third-party host never calls finalizePythonInterpreter(): every run writes every row, the same as a
    host that does (which exits 0). Its exit status at the very end is pythonfmu's: see the valgrind test below."""
    hosted = HostedFmu(fmu_dir / fmu, tmp_path / "extracted", host_binary)
    output = ["tau[1]" if fmu == CONTROLLER.fmu else "q[1]"]
    finalized, rows = hosted.run(10, output, options)
    assert finalized.returncode == 0 and len(rows) == 11, finalized.stderr
    command = hosted.command(10, output, options, finalize=False)
    for _ in range(runs // 2):  # two at a time (2 cores)
        pair = [subprocess.Popen(command, env=host_environment(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 text=True) for _ in range(2)]
        for process in pair:
            stdout, stderr = process.communicate(timeout=60)
            assert stdout == finalized.stdout, stderr
            assert process.returncode in EXIT_AFTER_THE_RESULTS, (process.returncode, stderr[-500:])


EXIT_AFTER_THE_RESULTS = (0, -6, -11)  # exit, or pythonfmu's use after free at exit: SIGABRT, SIGSEGV
PYTHONFMU_AT_EXIT = "finalizePythonInterpreter"
LOADER_STRNCMP = "is_dst (dl-load.c"  # glibc's loader: valgrind's known false positive of its SSE2 strncmp


def memcheck_errors(stderr: str) -> list[str]:
    """valgrind's error reports, each as its text."""
    blocks = re.split(r"==\d+== \n", stderr)
    return [block for block in blocks if re.search(r"==\d+== (Invalid|Conditional|Use of|Mismatched|Source and)", block)]


@pytest.mark.parametrize("fmu", [PLANT.fmu, CONTROLLER.fmu])
def test_the_only_memory_error_of_a_host_that_does_not_finalize_is_pythonfmu_s(fmu_dir, host_binary, tmp_path,
                                                                               fmu):
    """pythonfmu 0.7's library destructor finalizePythonInterpreter() reads an object of its own (made by
    pythonfmu::createInstance) that a C++ static destructor freed just before, at exit. A do-nothing pythonfmu
    FMU does the same; whether the process then aborts depends on the heap's layout (the extraction path's
    length changed it from 0 to 100 % here). valgrind sees it every time: it is the only error there is,
    so the FMUs' own code (the slaves, the compiled steps) and the host have none."""
    if shutil.which("valgrind") is None:
        missing_tool("valgrind is not installed")
    hosted = HostedFmu(fmu_dir / fmu, tmp_path / "extracted", host_binary)
    command = hosted.command(10, ["tau[1]" if fmu == CONTROLLER.fmu else "q[1]"], {}, finalize=False)
    result = subprocess.run(["valgrind", "--num-callers=20", *command], env=host_environment(),
                            capture_output=True, text=True, timeout=600)
    errors = memcheck_errors(result.stderr)
    ours = [e for e in errors if PYTHONFMU_AT_EXIT not in e and LOADER_STRNCMP not in e]
    assert not ours, ours[0]
    at_exit = [e for e in errors if PYTHONFMU_AT_EXIT in e]
    assert at_exit and all("pythonfmu::createInstance" in e and "__run_exit_handlers" in e for e in at_exit)


def test_working_directory_does_not_choose_the_standard_library(plant, tmp_path):
    """pythonfmu's interpreter looks for its library from the working directory unless PYTHONHOME is set."""
    tool = tmp_path / "tool"
    stdlib = tool / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}"
    stdlib.mkdir(parents=True)
    (stdlib / "os.py").write_text("")  # the landmark of a Python installation
    (tool / "bin").mkdir()
    result, rows = plant.run(1, STATE, {"q_start[1]": 0.5}, cwd=tool / "bin")
    assert result.returncode == 0, result.stderr[-2000:]
    assert rows[-1]["q[1]"] != 0.5


def test_controller_in_c_host_equals_in_process_controller(fmu_dir, host_binary, tmp_path):
    if not (fmu_dir / CONTROLLER.fmu).exists():
        pytest.skip(f"{CONTROLLER.fmu} is not built yet (twolink build)")
    core = pytest.importorskip("controller_fmu.core", reason="controller_fmu.core is not available")
    controller = HostedFmu(fmu_dir / CONTROLLER.fmu, tmp_path / "controller", host_binary)
    x, reference = (0.3, -0.5, -0.2, 0.4), (1.0, -0.5)
    inputs = {"q[1]": x[0], "qd[1]": x[1], "q[2]": x[2], "qd[2]": x[3], "r[1]": reference[0], "r[2]": reference[1]}
    result, rows = controller.run(3, ["tau[1]", "tau[2]"], inputs)
    assert result.returncode == 0, result.stderr
    in_process = core.FlMpcController()
    bound = Bound(in_process)  # the FMU may run the compiled step, here the Python one: their round-off bound
    for row in rows[1:]:
        expected = in_process.step(x, reference).tau
        assert abs(row["tau[1]"]) <= 200 and abs(row["tau[2]"]) <= 100
        moves = bound.moves()
        for got, value in zip((row["tau[1]"], row["tau[2]"]), expected):
            assert abs(got - value) <= bound.of("tau", value, moves), f"t = {row['time']}"
