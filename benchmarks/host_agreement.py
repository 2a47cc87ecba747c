"""How far other hosts' closed loops are from the project's master, on the square and the sine (the README's and
docs/other_tools.md's figures): max |q difference| (rad) and max |tau difference| (N.m) over the run.

- SSP (Jacobi): FMPy's plain `fmpy.ssp.simulate_ssp` on the exported archive, `twolink run-ssp`'s FMPy and
  libcosim runners, each against `twolink simulate --master jacobi`;
- the project's C host's closed loop (tests/fmu/c_host/fmi2_host.c -L, Gauss-Seidel, time as t += h) against the
  Gauss-Seidel master.

For the pythonfmu FMUs (built into a temporary folder) and the standalone FMI 2.0 ones.
Run: .venv/bin/python benchmarks/host_agreement.py [--stop-time 10]

The C host's closed loop (extract, command line, rows) is also what tests/fmu/test_host_time.py runs.
"""
from __future__ import annotations

import argparse
import csv
import io
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

import fmpy
import numpy as np
from fmpy import read_model_description

from orchestrator.build import build_fmus
from orchestrator.cosim.master import System
from orchestrator.host_env import host_environment
from orchestrator.registry import CONTROLLER, PLANT
from orchestrator.ssp.fmpy_runner import run_ssp_fmpy
from orchestrator.ssp.libcosim_runner import run_ssp_libcosim
from orchestrator.ssp.writer import write_ssp
from orchestrator.studies.scenario import CONNECTIONS, closed_loop_system

STEP = 0.01
C_HOST = Path(__file__).resolve().parents[1] / "tests" / "fmu" / "c_host"
HEADERS = Path(fmpy.__file__).parent / "c-code"
CONTROLLER_OUTPUTS, PLANT_OUTPUTS = ["tau[1]", "tau[2]"], ["q[1]", "q[2]", "qd[1]", "qd[2]"]
# A master's frame's columns in the order of the C host's rows: time, the controller's outputs, the plant's.
LOOP_COLUMNS = ["time", *(f"controller.{n}" for n in CONTROLLER_OUTPUTS), *(f"plant.{n}" for n in PLANT_OUTPUTS)]
TYPE_CODES = {"Real": "r", "Float64": "r", "Integer": "i", "Int32": "i", "Boolean": "b", "String": "s"}


def compile_host(compiler: str, version: int, binary: Path) -> Path:
    """tests/fmu/c_host/fmi<version>_host.c compiled (cc, or mingw-w64 for a .exe) against FMPy's FMI headers."""
    libraries = [] if binary.suffix == ".exe" else ["-ldl"]
    build = subprocess.run([compiler, "-std=c99", "-Wall", "-Wextra", "-Werror", f"-I{HEADERS}", "-o", str(binary),
                            str(C_HOST / f"fmi{version}_host.c"), *libraries], capture_output=True, text=True)
    if build.returncode != 0:
        raise RuntimeError(f"compiling fmi{version}_host.c failed:\n{build.stderr}")
    return binary


class Extracted:
    """An FMU unzipped for the C host: its identifier, token and value references by name (FMI 2.0 or 3.0)."""

    def __init__(self, fmu: Path, folder: Path):
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(folder)
        self.folder, description = folder, read_model_description(str(fmu))
        self.identifier, self.token = description.coSimulation.modelIdentifier, description.guid
        self.variables = {v.name: v for v in description.modelVariables}

    def vr(self, name: str) -> int:
        return self.variables[name].valueReference

    def assignment(self, name: str, value) -> str:
        """The host's T:VR=VALUE of a start value."""
        code = TYPE_CODES[self.variables[name].type]
        text = repr(float(value)) if code == "r" else value if code == "s" else str(int(value))
        return f"{code}:{self.vr(name)}={text}"


def loop_command(host: list[str], controller: Extracted, plant: Extracted, system, time_mode: str,
                 stop_time: float) -> list[str]:
    """The host's closed loop of `system` (closed_loop_system's) to stop_time: the controller first, its parameters
    set; `host` is the command's start (the binary, or wine and the binary); time_mode: product, sum or jitter."""
    to_plant = [(c.split(".", 1)[1], p.split(".", 1)[1]) for c, p in CONNECTIONS if c.startswith("controller.")]
    to_controller = [(p.split(".", 1)[1], c.split(".", 1)[1]) for p, c in CONNECTIONS if p.startswith("plant.")]
    return [*host, "-m", controller.identifier, "-g", controller.token, "-s", repr(system.step),
            "-n", str(round(stop_time / system.step)), "-t", time_mode,
            "-o", ",".join(str(controller.vr(n)) for n in CONTROLLER_OUTPUTS),
            "-L", str(plant.folder), "-M", plant.identifier, "-G", plant.token,
            "-O", ",".join(str(plant.vr(n)) for n in PLANT_OUTPUTS),
            "-c", ",".join(f"{controller.vr(a)}:{plant.vr(b)}" for a, b in to_plant),
            "-C", ",".join(f"{plant.vr(a)}:{controller.vr(b)}" for a, b in to_controller),
            *(["-J"] if system.master == "jacobi" else []), str(controller.folder),
            *(controller.assignment(name, value) for name, value in system.components[0].parameters.items())]


def host_run(command: list[str], env: dict) -> tuple[subprocess.CompletedProcess, np.ndarray]:
    """The host's run and its rows (LOOP_COLUMNS' order), every line it wrote."""
    result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600)
    return result, np.array(list(csv.reader(io.StringIO(result.stdout)))[1:], dtype=float)


def master_rows(system, stop_time: float) -> np.ndarray:
    """`twolink simulate`'s run of `system`, LOOP_COLUMNS."""
    with System(system) as running:
        return running.run(stop_time)[LOOP_COLUMNS].to_numpy()


def differences(other: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """(max |dq|, max |dtau|) of rows in LOOP_COLUMNS' order, other's from the reference's first row on."""
    rows = reference[len(reference) - len(other):]
    return float(np.abs(other[:, 3:5] - rows[:, 3:5]).max()), float(np.abs(other[:, 1:3] - rows[:, 1:3]).max())


def ssp_hosts(fmu_dir: Path, reference: str, stop_time: float, folder: Path):
    from fmpy.ssp.simulation import simulate_ssp

    description = closed_loop_system(fmu_dir, reference=reference, master="jacobi")
    path = write_ssp(description, folder / f"{reference}.ssp", stop_time=stop_time)
    expected = master_rows(description, stop_time)
    steps = len(expected) - 1
    plain = simulate_ssp(str(path), stop_time=stop_time, step_size=STEP)[:steps]  # it steps while its sum < stop
    yield "FMPy simulate_ssp (plain)", differences(np.column_stack([plain[c] if c != "time" else plain["time"]
                                                                    for c in LOOP_COLUMNS]), expected)
    for name, runner in (("run-ssp FMPy", run_ssp_fmpy), ("run-ssp libcosim", run_ssp_libcosim)):
        yield name, differences(runner(path, stop_time, STEP)[LOOP_COLUMNS].to_numpy(), expected)


def c_host_loop(fmu_dir: Path, reference: str, stop_time: float, folder: Path, host: Path, env: dict):
    system = closed_loop_system(fmu_dir, reference=reference, master="gauss-seidel")
    controller = Extracted(fmu_dir / CONTROLLER.fmu, folder / "controller")
    plant = Extracted(fmu_dir / PLANT.fmu, folder / "plant")
    _, rows = host_run(loop_command([str(host)], controller, plant, system, "sum", stop_time), env)
    return "C host, t += h (Gauss-Seidel)", differences(rows, master_rows(system, stop_time))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=10.0)
    stop_time = parser.parse_args().stop_time
    with tempfile.TemporaryDirectory() as temporary:
        folder = Path(temporary)
        host = compile_host(shutil.which("cc") or "gcc", 2, folder / "fmi2_host")
        for flavour, standalone in (("pythonfmu", False), ("standalone", True)):
            fmu_dir = folder / flavour
            build_fmus(fmu_dir, standalone=standalone)
            env = {} if standalone else host_environment()
            for reference in ("square", "sine"):
                work = folder / f"{flavour}-{reference}"
                work.mkdir()
                results = [*ssp_hosts(fmu_dir, reference, stop_time, work),
                           c_host_loop(fmu_dir, reference, stop_time, work, host, env)]
                for name, (dq, dtau) in results:
                    print(f"{flavour:10s} {reference:6s} {name:30s} max |dq| {dq:8.2g} rad  max |dtau| {dtau:8.2g} N.m")


if __name__ == "__main__":
    main()
