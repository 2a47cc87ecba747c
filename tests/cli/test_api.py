"""The public API: thin over the command's modules, named like them, everything exported documented."""
import subprocess
import sys
import zipfile

import pandas as pd
import pytest

import controller_fmu
import orchestrator
import plant_fmu
from controller_fmu import ControllerSettings, ReferenceGenerator
from orchestrator import Result, SystemDescription, UserError, compare, export_ssp, simulate, simulate_in_process
from orchestrator.studies.inprocess import run_in_process
from orchestrator.studies.scenario import closed_loop_system, run_closed_loop
from plant_fmu import ArmParameters
from helpers import COMPARISON_FILES, previous_comparison

WALL_TIME = "controller.step_time_us"


@pytest.mark.parametrize("package", [orchestrator, controller_fmu, plant_fmu], ids=lambda p: p.__name__)
def test_every_exported_name_exists_and_has_a_docstring(package):
    for name in package.__all__:
        assert getattr(package, name).__doc__, name
    assert set(package.__all__) <= set(dir(package))


def test_the_command_imports_the_api_s_functions_only_when_it_runs_them():
    code = ("import sys, orchestrator.cli; print(sorted(m for m in sys.modules if m.startswith('orchestrator.api')))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.stdout.strip() == "['orchestrator.api']", run.stderr  # the package alone: its names load on first use


def test_simulate_is_the_command_s_closed_loop(fmu_dir):
    frame, metrics = simulate(fmu_dir, reference="sine", master="jacobi", stop_time=0.5,
                              controller={"lambda": 1e-3}, plant={"m2": 6.0})
    expected = run_closed_loop(closed_loop_system(fmu_dir, reference="sine", master="jacobi", controller={"lambda": 1e-3},
                                           plant={"m2": 6.0}), 0.5)
    pd.testing.assert_frame_equal(frame.drop(columns=WALL_TIME), expected.drop(columns=WALL_TIME))
    assert metrics["max_violation"] <= 1e-9 and set(metrics) >= {"iae_q1", "overshoot_q2"}
    assert all(type(value) is float for value in metrics.values()), metrics  # no numpy scalars


def test_simulate_runs_a_system_file_and_saves_what_pandas_reads(fmu_dir, tmp_path):
    path = tmp_path / "loop.json"
    path.write_text(closed_loop_system(fmu_dir).to_json())
    result = simulate(system=path, stop_time=0.2)
    assert isinstance(result, Result) and len(result.frame) == 21 and result.metrics
    again = pd.read_csv(result.save(tmp_path / "run.csv"))
    assert list(again.columns) == list(result.frame.columns)


def test_simulate_in_process_is_run_in_process():
    frame, metrics = simulate_in_process(reference="square", stop_time=0.5, controller={"technique": "tech1"},
                                         plant={"m2": 6.0})
    expected = run_in_process(ControllerSettings(technique="tech1"), ReferenceGenerator.default("square"), 0.5,
                                    arm=ArmParameters(m2=6.0))
    pd.testing.assert_frame_equal(frame, expected)
    assert metrics["max_violation"] <= 1e-9
    assert all(type(value) is float for value in metrics.values()), metrics


def test_bad_parameters_are_user_errors_naming_them(fmu_dir):
    with pytest.raises(UserError, match=r"^controller\.N2 = 1: must be >= N1 = 2"):
        simulate_in_process(controller={"N2": 1})
    with pytest.raises(UserError, match="no variable named .mass."):
        simulate(fmu_dir, plant={"mass": 1.0}, stop_time=0.1)


def test_compare_is_the_list_of_the_files_written_and_names_the_others(fmu_dir, tmp_path):
    out = previous_comparison(tmp_path / "results")
    written = compare(fmu_dir, out, stop_time=0.02)
    assert written == [out / name for name in COMPARISON_FILES] and written.written == list(written)
    assert written.removed == [out / "fig8_old.png"] and not (out / "fig8_old.png").exists()
    assert written.refused == ["../metrics.csv"] and written.foreign == [out / "fig_mine.png"]


def test_export_ssp_writes_the_loop(fmu_dir, tmp_path):
    path = export_ssp(tmp_path / "loop.ssp", fmu_dir, reference="sine")
    assert "SystemStructure.ssd" in zipfile.ZipFile(path).namelist()
    with pytest.raises(UserError, match="jacobi"):
        export_ssp(tmp_path / "gs.ssp", system=closed_loop_system(fmu_dir))
    assert isinstance(closed_loop_system(fmu_dir), SystemDescription)
