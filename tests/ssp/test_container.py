"""The exported SSP through fmu-manipulation-toolbox's fmucontainer (which ignores the SSD's parameter bindings)
into one container FMU, run by the project's C host: the configured copies carry the scenario."""
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import HostedFmu

from orchestrator.ssp.fmpy_runner import run_ssp_fmpy
from orchestrator.ssp.writer import write_ssp
from orchestrator.studies.scenario import closed_loop_system

STEP, STEPS = 0.01, 100
FMUCONTAINER = Path(sys.executable).parent / "fmucontainer"


def container(ssp: Path) -> Path:
    """The container FMU fmucontainer builds from the archive, beside it."""
    if not FMUCONTAINER.exists():
        pytest.skip("fmucontainer is not installed (pip install fmu-manipulation-toolbox, the test extra)")
    built = subprocess.run([str(FMUCONTAINER), "-container", f"{ssp.name}:{STEP}", "-fmu-directory", str(ssp.parent)],
                           capture_output=True, text=True, timeout=300, cwd=ssp.parent)
    fmu = ssp.with_suffix(".fmu")
    assert built.returncode == 0 and fmu.is_file(), built.stdout[-2000:] + built.stderr[-2000:]
    return fmu


def test_container_of_the_exported_loop_runs_the_scenario_in_a_c_host(fmu_dir, host_binary, tmp_path):
    description = closed_loop_system(fmu_dir, reference="sine", master="jacobi")  # what export-ssp writes
    ssp = write_ssp(description, tmp_path / "loop.ssp")
    hosted = HostedFmu(container(ssp), tmp_path / "container", host_binary, STEP)
    # the container exposes the linked variables (as locals), named after the embedded FMU files
    names = {name.rpartition(".")[2]: name for name in hosted.variables if "." in name}
    columns = ["q[1]", "q[2]", "tau[1]"]
    result, rows = hosted.run(STEPS, [names[c] for c in columns], {})
    # Every row is written; the host then aborts in glibc's exit handlers (libgfortran of numpy's OpenBLAS
    # frees twice) because the container unloads the pythonfmu FMUs without their finalizePythonInterpreter():
    # the pitfall of non-finalizing hosts (README, docs/other_tools.md), not of the values.
    assert result.returncode in (0, -signal.SIGABRT), result.stderr[-2000:]
    assert "Container instance 'host' release" in result.stderr
    assert len(rows) == STEPS + 1
    ours = run_ssp_fmpy(ssp, STEPS * STEP, STEP)
    for column in columns[:2]:
        hosted_q = np.array([row[names[column]] for row in rows])  # both from t = 0
        assert np.allclose(hosted_q, ours[f"plant.{column}"], rtol=0, atol=1e-9), column
    assert max(abs(row[names["tau[1]"]]) for row in rows) == 200.0  # driven hard: the sine's parameters are in force

