"""The closed loop as one FMU (orchestrator/cosim/container.py, `twolink export-fmu`): FMPy's container FMU holding
the standalone (or pythonfmu) FMUs, run by FMPy's simulate_fmu, by the C host with an empty environment and by the
`container` master, against the `jacobi` master (the container steps Jacobi-fashion: every component from the same
inputs, then the exchange).

The container calls the same FMUs with the same inputs in the same order as the jacobi master, so the runs agree to
the last bit; the tolerance asked is the issue's, 1e-12 rad (and the same relative on the other columns).
"""
from __future__ import annotations

import csv
import io
import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from helpers import missing_tool, twolink

from orchestrator.api import export_fmu, simulate
from orchestrator.cosim.container import ContainerSystem
from orchestrator.cosim.master import System
from orchestrator.errors import UserError
from orchestrator.studies.scenario import closed_loop_system

ROOT = Path(__file__).parents[2]
TOLERANCE = 1e-12  # rad (and relative on the other columns): the bar; the runs agree to the bit
ANGLES = ["plant.q[1]", "plant.q[2]"]


def jacobi_rows(fmu_dir: Path, reference: str, stop_time: float = 10.0, record_every: int = 1, plant=None):
    with System(closed_loop_system(fmu_dir, reference=reference, master="jacobi", plant=plant)) as running:
        return running.run_table(stop_time, record_every=record_every)


def assert_equal_runs(table, expected, columns):
    for name in columns:
        scale = max(1.0, float(np.max(np.abs(expected[name]))))
        assert np.max(np.abs(np.asarray(table[name]) - expected[name])) <= TOLERANCE * scale, name


@pytest.fixture(scope="module")
def exported(standalone_dir, tmp_path_factory):
    """The loop of each reference exported with the standalone FMUs inside, 10 s by default."""
    folder = tmp_path_factory.mktemp("exported")
    return {reference: export_fmu(folder / f"{reference}.fmu", standalone_dir, reference=reference, stop_time=10.0)
            for reference in ("square", "sine")}


@pytest.mark.parametrize("reference", ["square", "sine"])
def test_fmpy_runs_the_exported_loop_as_the_jacobi_master_does(standalone_dir, exported, reference):
    result = simulate_fmu(str(exported[reference]), output_interval=0.01, output=ANGLES + ["controller.tau[1]"])
    expected = jacobi_rows(standalone_dir, reference)
    assert len(result) == len(expected["time"]) == 1001
    assert_equal_runs(result, expected, ANGLES + ["controller.tau[1]"])


def test_its_parameters_are_the_components_under_their_names(standalone_dir, exported):
    parameters = {v.name: v for v in read_model_description(str(exported["sine"])).modelVariables
                  if v.causality == "parameter"}
    assert parameters["controller.reference"].start == "sine" and parameters["controller.delay_compensation"].start
    assert float(parameters["plant.m2"].start) == 5.0 and "controller.lambda" in parameters
    result = simulate_fmu(str(exported["sine"]), output_interval=0.01, stop_time=2.0, output=ANGLES,
                          start_values={"plant.m2": 6.0})
    assert_equal_runs(result, jacobi_rows(standalone_dir, "sine", 2.0, plant={"m2": 6.0}), ANGLES)


@pytest.mark.parametrize("reference", ["square", "sine"])
def test_the_c_host_runs_it_with_an_empty_environment(standalone_dir, exported, host_binary, tmp_path, reference):
    path = exported[reference]
    with zipfile.ZipFile(path) as archive:
        archive.extractall(tmp_path / "loop")
    description = read_model_description(str(path))
    refs = {v.name: v.valueReference for v in description.modelVariables}
    command = [str(host_binary), "-m", "container_fmu", "-g", description.guid, "-s", "0.01", "-n", "1000",
               "-o", ",".join(str(refs[name]) for name in ANGLES), str(tmp_path / "loop")]
    run = subprocess.run(command, env={}, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    rows = np.array([[float(v) for v in row] for row in list(csv.reader(io.StringIO(run.stdout)))[1:]])
    expected = jacobi_rows(standalone_dir, reference)
    assert rows.shape == (1001, 3)
    assert_equal_runs({name: rows[:, i + 1] for i, name in enumerate(ANGLES)}, expected, ANGLES)


def fmu_check() -> str:
    """The FMI Compliance Checker: on PATH, else the shared tools' folder beside the work trees."""
    found = shutil.which("fmuCheck") or next((str(p) for p in [ROOT.parent / "shared" / "tools" / "fmuCheck"]
                                              if os.access(p, os.X_OK)), None)
    if found is None:
        missing_tool("no fmuCheck (the FMI Compliance Checker) on PATH or in ../shared/tools")
    return found


def test_the_compliance_checker_finds_no_problem(exported, tmp_path):
    run = subprocess.run([fmu_check(), "-h", "0.01", "-s", "10", "-o", str(tmp_path / "out.csv"),
                          str(exported["square"])], capture_output=True, text=True, timeout=300)
    report = run.stdout + run.stderr
    assert "Simulation finished successfully at time 10" in report, report[-2000:]
    assert "0 warning(s) and error(s)" in report and "\t0 Error(s)" in report, report[-2000:]


@pytest.mark.parametrize("reference, record_every", [("square", 1), ("sine", 1), ("square", 10), ("sine", 7)])
def test_the_container_master_equals_the_jacobi_master(standalone_dir, reference, record_every):
    with ContainerSystem(closed_loop_system(standalone_dir, reference=reference, master="container")) as running:
        table = running.run_table(10.0, record_every=record_every)
    expected = jacobi_rows(standalone_dir, reference, record_every=record_every)
    assert table.columns == expected.columns
    assert_equal_runs(table, expected, [c for c in expected.columns if not c.endswith("step_time_us")])


def test_a_reset_container_runs_the_next_systems_values(standalone_dir):
    first = closed_loop_system(standalone_dir, reference="sine", master="container", controller={"lambda": 1e-3})
    second = closed_loop_system(standalone_dir, reference="square", master="container", plant={"m2": 6.0})
    with ContainerSystem(first) as running:
        running.run_table(2.0)
        table = running.reset(second).run_table(2.0)
    assert_equal_runs(table, jacobi_rows(standalone_dir, "square", 2.0, plant={"m2": 6.0}), ANGLES)


def test_pythonfmu_fmus_run_inside_it_too(fmu_dir):
    rows = simulate(fmu_dir, reference="sine", master="container", stop_time=1.0, timing=False).rows
    assert_equal_runs(rows, jacobi_rows(fmu_dir, "sine", 1.0), ANGLES + ["controller.tau[1]"])


def test_a_gauss_seidel_system_is_refused_in_one_line(standalone_dir, tmp_path):
    with pytest.raises(UserError, match="master 'gauss-seidel': FMPy's container FMU steps every component"):
        export_fmu(tmp_path / "loop.fmu", standalone_dir, master="gauss-seidel")
    assert not list(tmp_path.iterdir())


def test_the_command_writes_it(standalone_dir, tmp_path):
    run = twolink("export-fmu", "--fmu-dir", str(standalone_dir), "--reference", "sine", "--param",
                  "controller.lambda=1e-3", "--out", str(tmp_path / "loop.fmu"))
    assert run.returncode == 0 and run.stdout.strip() == f"wrote {tmp_path / 'loop.fmu'}", run.stderr
    starts = {v.name: v.start for v in read_model_description(str(tmp_path / "loop.fmu")).modelVariables}
    assert float(starts["controller.lambda"]) == 1e-3 and starts["controller.reference"] == "sine"


def test_the_bench_s_c_floor_runs_the_same_loop(standalone_dir, tmp_path, compiler):
    from orchestrator.bench.container import STEP, compile_loop_host, loop_host_arguments

    command = [str(compile_loop_host(tmp_path)), "100", repr(STEP), *loop_host_arguments(standalone_dir, tmp_path)]
    run = subprocess.run(command, env={}, capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    rows = np.array([[float(v) for v in row] for row in csv.reader(run.stdout.splitlines())])
    with ContainerSystem(closed_loop_system(standalone_dir, reference="square", master="container")) as running:
        table = running.run_table(1.0)
    assert rows.shape == table.array.shape
    kept = [str(i) for i, name in enumerate(table.columns) if not name.endswith("step_time_us")]
    assert_equal_runs({i: rows[:, int(i)] for i in kept}, {i: table.array[:, int(i)] for i in kept}, kept)


def test_two_fmus_of_one_file_name_are_refused_in_one_line(standalone_dir, fmu_dir, tmp_path):
    from orchestrator.cosim.description import Component, SystemDescription

    system = closed_loop_system(standalone_dir, master="container")
    other = Component("plant2", fmu_dir / "TwoLinkPlant.fmu", "TwoLinkPlant")  # another build, the same file name
    system = SystemDescription((*system.components, other), system.connections, master="container")
    with pytest.raises(UserError, match="FMPy's container FMU keeps each FMU in a folder named after its file"):
        export_fmu(tmp_path / "loop.fmu", system=system)
    assert not (tmp_path / "loop.fmu").exists()
