"""What several test files share (fixtures are in conftest.py)."""
import csv
import math
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
from fmpy import read_model_description

from orchestrator import toolchain
from orchestrator.host_env import host_environment

TYPE_CODES = {"Real": "r", "Integer": "i", "Boolean": "b", "String": "s"}  # the C host's T:VR=VALUE
EPS = float(np.finfo(float).eps)


def missing_tool(reason: str):
    """Skip the calling test for want of an optional tool (valgrind, mingw-w64, wine); a failure where CI, which
    installs them, sets TWOLINK_REQUIRE_TOOLS=1, so that a broken install cannot pass as a skip."""
    import pytest

    if os.environ.get("TWOLINK_REQUIRE_TOOLS") == "1":
        pytest.fail(f"{reason}, and TWOLINK_REQUIRE_TOOLS=1 requires it")
    pytest.skip(reason)


# Platform folders of the standalone FMUs by FMI version: what every machine with a C compiler builds, then what
# each cross compiler adds where it is on PATH (orchestrator/toolchain.py names them; FMI 2.0 has no aarch64 name).
PLATFORMS = {2: ("linux64", {toolchain.WINDOWS_COMPILER: "win64"}),
             3: ("x86_64-linux", {toolchain.WINDOWS_COMPILER: "x86_64-windows",
                                  toolchain.AARCH64_COMPILER: "aarch64-linux"})}


def newcomer_path(folder: Path) -> str:
    """This machine's PATH less the optional tools, as links in `folder` (tools/without_optional_tools.py)."""
    import importlib.util

    script = Path(__file__).resolve().parents[1] / "tools" / "without_optional_tools.py"
    spec = importlib.util.spec_from_file_location("without_optional_tools", script)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.path_without_optional_tools(folder)


def expected_platforms(fmi_version: int) -> set[str]:
    """The binaries/ folders a standalone build carries on this machine: Linux always, the others where their cross
    compiler is on PATH. A test that asserts more asserts what only some machines produce (issue 26)."""
    import shutil

    native, crossed = PLATFORMS[fmi_version]
    return {native} | {platform for compiler, platform in crossed.items() if shutil.which(compiler)}


COMPARISON_FILES = ["metrics.csv", "fig6_square.png", "fig7_sine.png",
                    "metrics_tail-hold.csv", "fig6_square_tail-hold.png", "fig7_sine_tail-hold.png"]


def previous_comparison(out: Path) -> Path:
    """`out` created as a comparison folder others touched: its manifest lists metrics.csv, an earlier version's
    fig8_old.png and a line no comparison writes (../metrics.csv); the user's fig_mine.png beside them."""
    out.mkdir()
    (out / "fig8_old.png").write_text("a figure an earlier version wrote")
    (out / ".twolink-files").write_text("metrics.csv\nfig8_old.png\n../metrics.csv\n")
    (out / "fig_mine.png").write_text("the user's")
    return out


def twolink(*args, cwd=None, timeout=600, env=None):
    """The `twolink` command in a subprocess (a fresh interpreter, as a user runs it); `env`: its environment
    (default: this process's)."""
    return subprocess.run([sys.executable, "-m", "orchestrator.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout, env=env)


def rewritten_fmus(fmu_dir: Path, out: Path, entry) -> Path:
    """Copies of fmu_dir's FMUs in out, each archive entry's bytes as entry(fmu name, entry name, bytes) says
    (None: left out)."""
    out.mkdir()
    for fmu in sorted(fmu_dir.glob("*.fmu")):
        with zipfile.ZipFile(fmu) as original, zipfile.ZipFile(out / fmu.name, "w") as copy:
            for item in original.infolist():
                data = entry(fmu.name, item.filename, original.read(item))
                if data is not None:
                    copy.writestr(item, data)
    return out


def simulated_csv(fmu_dir: Path, out: Path, stop_time: float):
    """`twolink simulate` of the FMUs in fmu_dir, without timing columns: its result file as a DataFrame."""
    import pandas as pd

    run = twolink("simulate", "--fmu-dir", str(fmu_dir), "--stop-time", str(stop_time), "--no-timing",
                  "--out", str(out))
    assert run.returncode == 0, run.stderr
    return pd.read_csv(out)


class HostedFmu:
    """An FMU extracted to a folder, driven by the C host by variable name."""

    def __init__(self, fmu: Path, folder: Path, host: Path, step: float = 0.01):
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(folder)
        self.folder, self.host, self.step = folder, host, step
        self.description = read_model_description(str(fmu))
        self.variables = {v.name: v for v in self.description.modelVariables}

    def _assignment(self, name: str, value) -> str:
        var = self.variables[name]
        if var.type == "Boolean":
            value = int(value)
        elif var.type == "Real":
            value = repr(float(value))  # round-trips exactly through strtod, nan included
        return f"{TYPE_CODES[var.type]}:{var.valueReference}={value}"

    def command(self, steps: int, outputs: list[str], start_values: dict, finalize: bool = True) -> list[str]:
        command = [str(self.host)] + ([] if finalize else ["-F"]) + ["-m", self.description.coSimulation.modelIdentifier,
                   "-g", self.description.guid, "-s", repr(self.step), "-n", str(steps),
                   "-o", ",".join(str(self.variables[n].valueReference) for n in outputs), str(self.folder)]
        return command + [self._assignment(name, value) for name, value in start_values.items()]

    def run(self, steps: int, outputs: list[str], start_values: dict, extra_env=None, cwd=None):
        """Runs the host; returns (CompletedProcess, rows: one {name: value} per line of CSV)."""
        env = host_environment() | (extra_env or {})
        result = subprocess.run(self.command(steps, outputs, start_values), env=env, cwd=cwd, capture_output=True,
                                text=True, timeout=60)
        lines = result.stdout.splitlines()
        rows = [dict(zip(["time"] + outputs, map(float, row))) for row in csv.reader(lines[1:])]
        return result, rows


class Bound:
    """The bound on the difference of the compiled and the Python controller step (its derivation:
    tests/core/test_controller_native.py's docstring), for the Python controller `python` right after its step:
    2 n eps cond(Gamma) (s + |v - v0|) on the moves, ||beta|| times that on the torques."""

    def __init__(self, python):
        self.python = python
        c, s = python.settings.arm.coefficients(), python.settings
        self.condition = math.sqrt(np.linalg.cond(python._solver.metric))  # W = (Gamma^T Gamma)^-1
        self.beta_norm = max(c.H11, c.H22) + abs(c.H12)
        self.terms = max(python._minimum_gain.shape[1], 4 * s.Nu)

    def moves(self) -> float:
        """The bound on |v_python - v_compiled| of the step just made."""
        gain, reference_and_state = self.python._minimum_gain, self.python._reference_and_state
        v0 = gain @ reference_and_state
        v = np.ravel(self.python.state()["previous_moves"])
        scale = np.max(np.abs(gain) @ np.abs(reference_and_state)) + np.max(np.abs(v - v0))
        return 2 * self.terms * EPS * self.condition * scale

    def of(self, field: str, value: float, moves: float) -> float:
        """The bound on one output (FIELDS) of value `value`, given the moves' bound."""
        if field.startswith("tau"):
            return self.beta_norm * moves + 4 * EPS * abs(value)
        return moves + 4 * EPS * abs(value)
