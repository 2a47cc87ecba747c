"""The standalone FMUs in hosts other than the project's master: FMPy's SSP runner and libcosim through an SSP,
the project's C hosts (tests/fmu/c_host) with an empty environment and under valgrind's memcheck over a hostile
script, and the win64 binaries in a Windows host under wine.

valgrind, mingw-w64 (x86_64-w64-mingw32-gcc) and wine are optional here: a test skips with one line without
them (CI installs them: Debian packages valgrind, gcc-mingw-w64-x86-64, wine64).
"""
from __future__ import annotations

import csv
import io
import math
import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from helpers import missing_tool

from controller_fmu.core import TECHNIQUES
from controller_fmu.mappings import MAPPINGS
from orchestrator.registry import CONTROLLER, PLANT
from orchestrator.cosim.master import System
from orchestrator.ssp.fmpy_runner import run_ssp_fmpy
from orchestrator.ssp.libcosim_runner import run_ssp_libcosim
from orchestrator.ssp.writer import write_ssp
from orchestrator.studies.scenario import closed_loop_system

from test_fmu_state import HEADER

C_HOST = Path(__file__).parent / "c_host"
HEADERS = Path(fmpy.__file__).parent / "c-code"
STEP = 0.01


def compiled(compiler: str | None, source: str, target: Path, libraries=(), flags=()) -> Path:
    if compiler is None:
        pytest.skip(f"no C compiler for {source}")
    build = subprocess.run([compiler, "-std=c99", "-Wall", "-Wextra", "-Werror", *flags, f"-I{HEADERS}", "-o",
                            str(target), str(C_HOST / source), *libraries], capture_output=True, text=True)
    assert build.returncode == 0, f"compiling {source} failed:\n{build.stderr}"
    return target


class Extracted:
    """A standalone FMU unzipped, its variables' value references by name."""

    def __init__(self, fmu: Path, folder: Path):
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(folder)
        self.folder = folder
        self.description = read_model_description(str(fmu))
        self.identifier = self.description.coSimulation.modelIdentifier
        self.vars = {v.name: v for v in self.description.modelVariables}

    def assignment(self, name: str, value) -> str:
        var = self.vars[name]
        text = repr(float(value)) if var.type == "Real" else str(int(value)) if var.type != "String" else value
        return f"{var.type[0].lower()}:{var.valueReference}={text}"

    def host_command(self, host: Path, steps: int, outputs: list[str], values: dict) -> list[str]:
        """tests/fmu/c_host/fmi2_host.c's command line."""
        return [str(host), "-m", self.identifier, "-g", self.description.guid, "-s", repr(STEP), "-n", str(steps),
                "-o", ",".join(str(self.vars[n].valueReference) for n in outputs), str(self.folder),
                *(self.assignment(name, value) for name, value in values.items())]


def rows_of(stdout: str) -> np.ndarray:
    return np.array([[float(v) for v in row] for row in list(csv.reader(io.StringIO(stdout)))[1:]])


@pytest.fixture(scope="module")
def host(tmp_path_factory) -> Path:
    return compiled(shutil.which("cc") or shutil.which("gcc"), "fmi2_host.c",
                    tmp_path_factory.mktemp("host") / "fmi2_host", ["-ldl"])


CONTROLLER_RUN = (["tau[1]", "tau[2]", "tau_mpc[1]", "v[1]", "v_ub[2]", "r_used[2]"],
                  {"reference": "sine", "Nu": 4, "tail": "hold", "q[1]": 0.2, "qd[2]": -1.5})


@pytest.mark.parametrize("name, outputs, values", [
    (PLANT.fmu, ["q[1]", "qd[2]", "energy"], {"q_start[1]": 0.5, "tau[1]": 250.0, "integrator": "rk4"}),
    (CONTROLLER.fmu, *CONTROLLER_RUN)])
def test_the_c_host_runs_them_with_an_empty_environment(standalone_dir, host, tmp_path, name, outputs, values):
    fmu = Extracted(standalone_dir / name, tmp_path / "extracted fmü")
    result = subprocess.run(fmu.host_command(host, 100, outputs, values), env={}, capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    rows = rows_of(result.stdout)
    assert rows.shape == (101, len(outputs) + 1) and np.isfinite(rows).all()
    assert not np.array_equal(rows[1, 1:], rows[-1, 1:])


def hostile_script(fmu: Extracted, technique: str, mapping: str, forged=()) -> list[str]:
    """Invalid parameters; then every kind of bad input and state the standalone FMUs must survive (`forged`:
    commands that forge states, run after a state was serialized into slot 0)."""
    a = fmu.assignment
    if fmu.identifier == "TwoLinkPlant":
        bad, setting = [a("lc1", 2.0)], [a("q_start[1]", 0.3), a("saturate", 0), a("substeps", 2)]
        inputs = [[a("tau[1]", math.nan)], [a("tau[1]", 0.0), a("tau[2]", 1e300)], [a("tau[2]", 5.0)]]
    else:
        bad, setting = [a("Nu", 17)], [a("technique", technique), a("mapping", mapping), a("Nu", 3),
                                       a("tail", "hold"), a("delay_compensation", 1), a("reference", "input")]
        inputs = [[a("q[1]", math.nan)], [a("q[1]", 0.1), a("r[2]", math.inf)], [a("r[2]", 1.0), a("qd[1]", 1e200)],
                  [a("qd[1]", 0.0), a("q[2]", -1e9)], [a("q[2]", 0.3)]]
    script = ["badguid", "new", *bad, "init", "step:0.01", "delete", "new", *setting, "init", "step:0.01", "get:0"]
    for step_inputs in inputs:
        script += [*step_inputs, "step:0.01", "step:0.003", "step:-1", "step:nan"]
    script += ["get:1", "ser:1", "des:2", "set:2", "free:1", "setfreed:1", "setnull", "set:0", "step:0.01",
               "ser:0", "flip:70", "des:3", "ser:0", "cut:63", "des:3", "noise", "des:3", "short:0", *forged,
               "step:0.01", "free:2", "reset",
               *([a("substeps", 2)] if fmu.identifier == "TwoLinkPlant" else [a("Nu", 16)]),  # every move's bounds
               "init", "step:0.01", "delete"]
    return script


@pytest.fixture(scope="module")
def memcheck(tmp_path_factory) -> list[str]:
    """valgrind's memcheck (errors and leaks: exit 99) running tests/fmu/c_host/fmi2_script.c; skipped without it."""
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        missing_tool("valgrind is not installed (Debian: apt-get install valgrind)")
    script_host = compiled(shutil.which("cc") or shutil.which("gcc"), "fmi2_script.c",
                           tmp_path_factory.mktemp("script") / "fmi2_script", ["-ldl"])
    return [valgrind, "--tool=memcheck", "-q", "--error-exitcode=99", "--leak-check=full", str(script_host)]


def forged_states(layout: dict) -> list[str]:
    """Script commands that forge the state serialized last (its checksum recomputed), set each and expect the
    refusal: the top byte of each int and the last byte of each double of the state block, the last byte."""
    commands = []
    for offset, kind, size in layout["fields"].values():
        width = {"d": 8, "i": 4, "u": 1, "s": 1}[kind]
        if kind in "di":
            commands += ["ser:0", f"poke:{HEADER + offset + width - 1}:127", "des:4", "set:4", "free:4"]
    return commands + ["ser:0", f"poke:{HEADER + layout['size'] - 1}:1", "des:4", "set:4", "free:4"]


def hostile_script_run(runner: list[str], fmu: Extracted, layout: dict, env=None) -> subprocess.CompletedProcess:
    """The hostile script, forged states included, for every technique x mapping (the controller) in turn, in
    one run of the script host `runner` (`env`: added to the environment); its statuses checked."""
    cases = [(t, m) for t in TECHNIQUES for m in MAPPINGS] if fmu.identifier == "FLMPCController" else [(None, None)]
    script = [command for technique, mapping in cases
              for command in hostile_script(fmu, technique, mapping, forged_states(layout))]
    result = subprocess.run([*runner, str(fmu.folder), fmu.identifier, fmu.description.guid, *script],
                            capture_output=True, text=True, timeout=900, env={**os.environ, **(env or {})})
    assert result.returncode == 0, result.stderr[-3000:]
    lines = result.stdout.splitlines()
    assert len(lines) == len(script)
    for k in range(len(cases)):  # each case's statuses, as the script's last session of it
        statuses = dict(line.rsplit(" ", 1) for line in lines[k * len(script) // len(cases):
                                                               (k + 1) * len(script) // len(cases)])
        assert statuses["badguid"] == "NULL" and statuses["init"] == "0"  # the last init: valid parameters
        assert statuses["setfreed:1"] == statuses["setnull"] == "3" and statuses["set:2"] == "0"
        assert statuses["des:3"] == "3" and statuses["step:-1"] == statuses["step:nan"] == "2"
        assert statuses["step:0.003"] == ("0" if fmu.identifier == "TwoLinkPlant" else "2")  # does not divide Ts
        assert statuses["set:4"] == "3" and statuses["short:0"] == "3"  # a forged state; a buffer one byte short
    assert "step refused" in result.stderr and "initialization failed" in result.stderr
    assert "fmi2SetFMUstate failed, no state restored" in result.stderr
    return result


@pytest.mark.parametrize("name", [CONTROLLER.fmu, PLANT.fmu])
def test_valgrind_finds_no_error_or_leak_over_a_hostile_run(standalone_dir, tmp_path, memcheck, state_layouts, name):
    """One valgrind run per FMU: the hostile script for every technique x mapping (the controller) in turn."""
    hostile_script_run(memcheck, Extracted(standalone_dir / name, tmp_path / "extracted"), state_layouts[name])


SANITIZERS = ("-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-g")
SANITIZER_ENV = {"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0:exitcode=98",
                 "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1:exitcode=97"}


@pytest.fixture(scope="module")
def sanitized(tmp_path_factory) -> tuple[Path, list[str]]:
    """The standalone FMUs (FMI 2.0, linux64) and the script host built with ASan and UBSan: (their folder, the
    host's command); skipped where the compiler cannot build or run a sanitized program."""
    from orchestrator.standalone.build import MODELS, build_model

    out = tmp_path_factory.mktemp("sanitized")
    compiler = shutil.which("cc") or shutil.which("gcc")
    probe = out / "probe.c"
    probe.write_text("int main(void) { return 0; }\n")
    if compiler is None or subprocess.run([compiler, *SANITIZERS, "-o", str(out / "probe"), str(probe)],
                                          capture_output=True).returncode != 0 \
            or subprocess.run([str(out / "probe")], capture_output=True).returncode != 0:
        missing_tool(f"{compiler} cannot build or run a program with {SANITIZERS[0]}")
    for model in MODELS:
        build_model(model, out, [], windows=False, extra_flags=SANITIZERS)
    host = compiled(compiler, "fmi2_script.c", out / "fmi2_script", ["-ldl"], SANITIZERS)
    return out, [str(host)]


def sanitizer_clean(result: subprocess.CompletedProcess) -> None:
    for finding in ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:"):
        assert finding not in result.stderr, result.stderr[-3000:]


@pytest.mark.parametrize("name", [CONTROLLER.fmu, PLANT.fmu])
def test_asan_and_ubsan_find_nothing_over_a_hostile_run(sanitized, tmp_path, state_layouts, name):
    folder, host = sanitized
    fmu = Extracted(folder / name, tmp_path / "extracted")
    sanitizer_clean(hostile_script_run(host, fmu, state_layouts[name], SANITIZER_ENV))


def test_the_win64_controller_under_wine_equals_the_linux64_one(standalone_dir, host, tmp_path):
    mingw, wine = shutil.which("x86_64-w64-mingw32-gcc"), shutil.which("wine64") or shutil.which("wine")
    if mingw is None or wine is None:
        missing_tool("mingw-w64 or wine is not installed (Debian: gcc-mingw-w64-x86-64, wine64)")
    windows_host = compiled(mingw, "fmi2_host.c", tmp_path / "fmi2_host.exe")
    fmu = Extracted(standalone_dir / CONTROLLER.fmu, tmp_path / "controller")
    assert (fmu.folder / "binaries" / "win64" / "FLMPCController.dll").is_file()
    outputs, values = CONTROLLER_RUN
    linux = subprocess.run(fmu.host_command(host, 200, outputs, values), capture_output=True, text=True, timeout=60)
    windows = subprocess.run([wine, *fmu.host_command(windows_host, 200, outputs, values)], capture_output=True,
                             text=True, timeout=300, env={"WINEDEBUG": "-all", "HOME": str(Path.home()),
                                                          "PATH": "/usr/bin:/bin"})
    assert linux.returncode == 0 and windows.returncode == 0, windows.stderr[-2000:]
    np.testing.assert_allclose(rows_of(windows.stdout), rows_of(linux.stdout), rtol=0, atol=1e-9)


@pytest.mark.parametrize("runner", [run_ssp_fmpy, run_ssp_libcosim])
def test_an_ssp_of_them_runs_like_the_jacobi_master(standalone_dir, tmp_path, runner):
    description = closed_loop_system(standalone_dir, reference="sine", master="jacobi")  # what export-ssp writes
    frame = runner(write_ssp(description, tmp_path / "loop.ssp"), 1.0, STEP)
    with System(description) as system:
        reference = system.run(1.0)  # rows at t = 0, step, ..: the result files' convention, the runners' too
    assert np.array_equal(frame["time"], reference["time"])
    q = [c for c in reference.columns if ".q[" in c]
    assert float((frame[q] - reference[q]).abs().to_numpy().max()) <= 1e-9
    assert frame["controller.tau[1]"].abs().max() == 200.0  # driven hard, not at rest


# (resources/twolink_configuration.json, the resource URI, badguid's and init's statuses); PAD: spaces up to
# the largest file read, 64 kB, so that a read past its end leaves the buffer (ASan sees it)
CONFIGURATIONS = [
    ('{"configured_from": "GUID", "parameters": {"q_start[1]": 0.25, "integrator": "rk4", "saturate": false,'
     ' "substeps": 3}}', "file://DIR/resources", "0", "0"),
    ('{"configured_from": "GUID", "parameters": {"substeps": 2.5}}', "file://DIR/resources", "0", "3"),
    ('{"configured_from": "GUID", "parameters": {"b\\u00e9gus": 1, "integrator": "r\\"k\\\\4"}}',
     "file://DIR/resources", "0", "3"),
    ('{"configured_from": "GUID", "parameters": {"m1": ', "file://DIR/resources", "0", "3"),
    ('{"configured_from": "GUID", "parameters": {"integrator": "rk4\\u1', "file://DIR/resources", "0", "3"),
    ('{"configured_from": "GUID", "parameters": {"integrator": "\\u12"}}', "file://DIR/resources", "0", "3"),
    ('{PAD"configured_from": "GUID", "parameters": {"integrator": "rk4\\u1', "file://DIR/resources", "0", "3"),
    ('[1, 2]', "file://DIR/resources", "NULL", "3"),
    ('{"configured_from": "OTHER", "parameters": {}}', "file://DIR/resources", "NULL", "0"),  # another FMU's
    ('{"configured_from": "GUID", "parameters": {}}', "file://localhost/DIR/resources", "0", "0"),
    ('{"configured_from": "GUID", "parameters": {}}', "file:DIR/resource%73", "0", "0"),  # %73: s
    ('{"configured_from": "GUID", "parameters": {}}', "file://DIR/resources%A", "NULL", "0"),  # no such folder
    ('{"configured_from": "GUID", "parameters": {}}', "file://DIR/resources%", "NULL", "0")]


@pytest.mark.parametrize("runner", ["memcheck", "sanitized"])
@pytest.mark.parametrize("configuration, uri, badguid, init", CONFIGURATIONS)
def test_a_configuration_is_read_within_bounds(standalone_dir, standalone3_dir, tmp_path, request, runner,
                                               configuration, uri, badguid, init):
    """A configured copy's resources/twolink_configuration.json, well formed or not, at a resource URI of any
    form: read within bounds (valgrind, ASan + UBSan), its GUID accepted only through configured_from naming
    this FMU, a bad file an initialization error."""
    folder, host = (standalone_dir, request.getfixturevalue("memcheck")) if runner == "memcheck" \
        else request.getfixturevalue("sanitized")
    fmu = Extracted(folder / PLANT.fmu, tmp_path / "extracted")
    (fmu.folder / "resources").mkdir(exist_ok=True)
    other = read_model_description(str(standalone3_dir / CONTROLLER.fmu)).guid
    text = configuration.replace("GUID", fmu.description.guid).replace("OTHER", other)
    text = text.replace("PAD", " " * (65536 - len(text) + len("PAD")))
    (fmu.folder / "resources" / "twolink_configuration.json").write_text(text)
    script = [f"uri:{uri.replace('DIR', str(fmu.folder))}", "badguid", "delete", "new", "init", "step:0.01", "delete"]
    result = subprocess.run([*host, str(fmu.folder), fmu.identifier, fmu.description.guid, *script],
                            capture_output=True, text=True, timeout=300, env={**os.environ, **SANITIZER_ENV})
    assert result.returncode == 0, result.stderr[-3000:]
    sanitizer_clean(result)
    statuses = dict(line.rsplit(" ", 1) for line in result.stdout.splitlines())
    assert (statuses["badguid"], statuses["init"]) == (badguid, init), result.stderr
