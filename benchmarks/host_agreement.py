"""How far other hosts' closed loops are from the project's master, on the square and the sine (the README's and
docs/other_tools.md's figures): max |q difference| (rad) and max |tau difference| (N.m) over the run.

- SSP (Jacobi): FMPy's plain `fmpy.ssp.simulate_ssp` on the exported archive, `twolink run-ssp`'s FMPy and
  libcosim runners, each against `twolink simulate --master jacobi`;
- the project's C host's closed loop (tests/fmu/c_host/fmi2_host.c, Gauss-Seidel, time as t += h) against the
  Gauss-Seidel master.

For the pythonfmu FMUs (built into a temporary folder) and the standalone FMI 2.0 ones.
Run: .venv/bin/python benchmarks/host_agreement.py [--stop-time 10]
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
from orchestrator.studies.scenario import closed_loop_system

STEP = 0.01
Q, TAU = ["plant.q[1]", "plant.q[2]"], ["controller.tau[1]", "controller.tau[2]"]
HOST = Path(__file__).resolve().parents[1] / "tests" / "fmu" / "c_host" / "fmi2_host.c"


def master(description, stop_time):
    with System(description) as system:
        return system.run(stop_time)


def differences(other: dict, reference) -> tuple[float, float]:
    """(max |dq|, max |dtau|) of the columns of `other` (arrays, rows from t = h on) against `reference`'s."""
    rows = reference.iloc[1:]
    dq = max(float(np.abs(np.asarray(other[c])[:len(rows)] - rows[c].to_numpy()).max()) for c in Q)
    dtau = max(float(np.abs(np.asarray(other[c])[:len(rows)] - rows[c].to_numpy()).max()) for c in TAU)
    return dq, dtau


def ssp_hosts(fmu_dir: Path, reference: str, stop_time: float, folder: Path):
    from fmpy.ssp.simulation import simulate_ssp

    description = closed_loop_system(fmu_dir, reference=reference, master="jacobi")
    path = write_ssp(description, folder / f"{reference}.ssp", stop_time=stop_time)
    expected = master(description, stop_time)
    plain = simulate_ssp(str(path), stop_time=stop_time, step_size=STEP)
    yield "FMPy simulate_ssp (plain)", differences({c: plain[c] for c in Q + TAU}, expected)
    for name, runner in (("run-ssp FMPy", run_ssp_fmpy), ("run-ssp libcosim", run_ssp_libcosim)):
        frame = runner(path, stop_time, STEP)
        yield name, differences({c: frame[c].to_numpy() for c in Q + TAU}, expected)


def c_host_loop(fmu_dir: Path, reference: str, stop_time: float, folder: Path, host: Path, env: dict):
    description = closed_loop_system(fmu_dir, reference=reference, master="gauss-seidel")
    fmus = {}
    for name in (CONTROLLER.fmu, PLANT.fmu):
        with zipfile.ZipFile(fmu_dir / name) as archive:
            archive.extractall(folder / name)
        model = read_model_description(str(fmu_dir / name))
        fmus[name] = (folder / name, model, {v.name: v for v in model.modelVariables})
    (c_dir, c_model, c_vars), (p_dir, p_model, p_vars) = fmus[CONTROLLER.fmu], fmus[PLANT.fmu]

    def assignment(name, value):
        var = c_vars[name]
        text = repr(float(value)) if var.type == "Real" else value if var.type == "String" else str(int(value))
        return f"{var.type[0].lower()}:{var.valueReference}={text}"

    command = [str(host), "-m", c_model.coSimulation.modelIdentifier, "-g", c_model.guid, "-s", repr(STEP),
               "-n", str(round(stop_time / STEP)), "-t", "sum",
               "-o", ",".join(str(c_vars[c.split(".")[1]].valueReference) for c in TAU),
               "-L", str(p_dir), "-M", p_model.coSimulation.modelIdentifier, "-G", p_model.guid,
               "-O", ",".join(str(p_vars[c.split(".")[1]].valueReference) for c in Q),
               "-c", ",".join(f"{c_vars[f'tau[{i}]'].valueReference}:{p_vars[f'tau[{i}]'].valueReference}"
                              for i in (1, 2)),
               "-C", ",".join(f"{p_vars[n].valueReference}:{c_vars[n].valueReference}"
                              for n in ("q[1]", "q[2]", "qd[1]", "qd[2]")),
               str(c_dir), *(assignment(n, v) for n, v in description.components[0].parameters.items())]
    result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600)
    rows = np.array(list(csv.reader(io.StringIO(result.stdout)))[2:], dtype=float)
    return "C host, t += h (Gauss-Seidel)", differences({c: rows[:, 1 + k] for k, c in enumerate(TAU + Q)},
                                                        master(description, stop_time))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=10.0)
    stop_time = parser.parse_args().stop_time
    with tempfile.TemporaryDirectory() as temporary:
        folder = Path(temporary)
        host = folder / "fmi2_host"
        subprocess.run([shutil.which("cc") or "gcc", "-std=c99", "-I", str(Path(fmpy.__file__).parent / "c-code"),
                        "-o", str(host), str(HOST), "-ldl"], check=True)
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
