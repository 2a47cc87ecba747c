"""The FMI Compliance Checker (modelica-tools' FMUComplianceChecker, `fmuCheck`) on the four FMI 2.0 FMUs.

The checker is an optional tool, looked for on PATH (CI puts shared/tools there, where a build of it lies with
its recipe, fmuCheck.md; read-only in CI, so it runs in a temporary folder); the tests skip through
helpers.missing_tool without it. It reads the model description, loads the binary and simulates, printing
[ERROR], [WARNING] and [FATAL] lines. It cannot set parameters; `-i` drives Real inputs from a CSV file.
With no `-h` it steps (stop - start) / 500 = 0.02 s, which does not divide the controller's Ts = 0.01 s: the
controller refuses that step (fmi2Discard, logged as such), and the checker then asks
fmi2GetRealStatus(fmi2LastSuccessfulTime) and fmi2GetBooleanStatus(fmi2Terminated), which FMI 2.0 (section
4.2.3) allows after a Discard. The pythonfmu FMUs run with `twolink host-env`'s variables; the pythonfmu controller
then aborts at exit in most runs, after every row is written (pythonfmu's own bug: tests/fmu/test_c_host.py).
"""
from __future__ import annotations

import csv
import shutil
import subprocess
from pathlib import Path

import pytest
from helpers import missing_tool

from orchestrator.host_env import host_environment
from orchestrator.registry import CONTROLLER, PLANT

pytestmark = pytest.mark.tools

EXIT_AFTER_THE_RESULTS = (0, -6, -11)  # pythonfmu's use after free at exit: SIGABRT, SIGSEGV
STOP, STEP = 2.0, 0.01
INPUTS = {PLANT.fmu: ("tau", (50.0, -20.0)), CONTROLLER.fmu: ("r", (0.5, 1.0))}


@pytest.fixture(scope="module")
def checker() -> str:
    found = shutil.which("fmuCheck")
    if found is None:
        missing_tool("fmuCheck (the FMI Compliance Checker) is not on PATH (README, Optional tools)")
    return found


def check(checker: str, fmu: Path, folder: Path, *options: str, pythonfmu: bool):
    """The checker's run of `fmu` in `folder`: (exit status, its log lines, the output rows by column)."""
    folder.mkdir()
    result = subprocess.run([checker, *options, "-t", str(folder), "-o", str(folder / "out.csv"),
                             "-e", str(folder / "log.txt"), str(fmu)], cwd=folder, capture_output=True, text=True,
                            timeout=600, env=host_environment() if pythonfmu else {})
    log = (folder / "log.txt").read_text(errors="replace").splitlines()
    with open(folder / "out.csv", newline="") as out:
        rows = list(csv.DictReader(out))
    return result.returncode, log, rows


def problems(log: list[str], kinds=("[ERROR]", "[FATAL]")) -> list[str]:
    return [line for line in log if line.startswith(kinds)]


def input_file(folder: Path, name: str) -> Path:
    """A CSV driving the FMU's two inputs `name`[1], `name`[2] (the checker's format, values held over the run)."""
    prefix, (first, second) = INPUTS[name]
    path = folder / "inputs.csv"
    path.write_text(f'time,"{prefix}[1]","{prefix}[2]"\n0,{first},{second}\n{STOP},{first},{second}\n')
    return path


@pytest.mark.parametrize("inputs", [False, True], ids=["start values", "input file"])
@pytest.mark.parametrize("name", [PLANT.fmu, CONTROLLER.fmu])
@pytest.mark.parametrize("flavour", ["pythonfmu", "standalone"])
def test_no_error_at_the_model_s_step(checker, fmu_dir, standalone_dir, tmp_path, flavour, name, inputs):
    fmu = (fmu_dir if flavour == "pythonfmu" else standalone_dir) / name
    options = ["-h", str(STEP), "-s", str(STOP)]
    if inputs:
        options += ["-i", str(input_file(tmp_path, name))]
    status, log, rows = check(checker, fmu, tmp_path / "run", *options, pythonfmu=flavour == "pythonfmu")
    assert not problems(log), problems(log)
    assert len(rows) == round(STOP / STEP) + 1 and float(rows[-1]["time"]) == pytest.approx(STOP, abs=1e-9)
    assert status in (EXIT_AFTER_THE_RESULTS if flavour == "pythonfmu" else (0,)), log[-5:]
    prefix, values = INPUTS[name]
    last = rows[-1]
    if name == PLANT.fmu:  # the torque applied is the input's (0 without it), and the arm moved under it
        assert [float(last[f"tau_applied[{i}]"]) for i in (1, 2)] == (list(values) if inputs else [0.0, 0.0])
        assert (float(last["q[1]"]) != 0.0) == inputs
    else:  # the reference used is the input's, and the controller drives towards it
        assert [float(last[f"r_used[{i}]"]) for i in (1, 2)] == (list(values) if inputs else [0.0, 0.0])
        assert (abs(float(last["tau[2]"])) > 1.0) == inputs


def test_the_standalone_controller_refuses_the_checker_s_default_step_without_an_error(checker, standalone_dir,
                                                                                     tmp_path):
    """The checker's default step (0.02 s) does not divide Ts: the step is refused with fmi2Discard and logged with
    that status, and the status queries FMI 2.0 allows after a Discard are answered (0 [ERROR] lines; the
    checker ends its loop there with one [FATAL] line of its own)."""
    status, log, rows = check(checker, standalone_dir / CONTROLLER.fmu, tmp_path / "run", pythonfmu=False)
    assert not problems(log, ("[ERROR]",)), problems(log, ("[ERROR]",))
    assert problems(log) == ["[FATAL][FMUCHK] Simulation loop terminated at time 0 since FMU returned status: Discard"]
    refusal = [line for line in log if "step refused" in line]
    assert len(refusal) == 1 and "[logStatusDiscard][FMU status:Discard]" in refusal[0], refusal
    assert "communication step 0.02 s does not divide the sampling time Ts = 0.01 s" in refusal[0]
    assert all(float(row["tau[1]"]) == float(row["tau[2]"]) == 0.0 for row in rows)  # nothing computed past it


def test_the_standalone_plant_takes_the_checker_s_default_step(checker, standalone_dir, tmp_path):
    status, log, rows = check(checker, standalone_dir / PLANT.fmu, tmp_path / "run", pythonfmu=False)
    assert status == 0 and not problems(log), problems(log)
    assert float(rows[-1]["time"]) == pytest.approx(10.0, abs=1e-9)  # the DefaultExperiment's stop time
