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


# The command's options that are no keyword of its API function, and why: files only the command writes, and the
# options argparse spells as negations. Every other option must be a keyword of the same name.
COMMAND_FUNCTIONS = {"build": "build_fmus", "validate": "validate", "parameters": "parameters",
                     "host-env": "host_environment", "simulate-plant": "simulate_plant", "simulate": "simulate",
                     "compare": "compare", "export-ssp": "export_ssp", "run-ssp": "run_ssp", "export-fmu": "export_fmu",
                     "sweep": "sweep", "plot-sweep": "plot_sweep", "bench": "benchmark"}
KEYWORD_OF = {"python_steps": "compiled", "no_sources": "sources", "no_timing": "timing"}  # negations
OUT_DIR = {"build", "compare", "sweep"}  # --out is the folder: out_dir


def test_every_option_of_every_command_is_a_keyword_of_its_api_function():
    import argparse
    import inspect

    from orchestrator import api
    from orchestrator.cli.main import build_parser

    commands = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)).choices
    assert set(commands) == set(COMMAND_FUNCTIONS)
    missing = []
    for command, parser in commands.items():
        keywords = inspect.signature(getattr(api, COMMAND_FUNCTIONS[command])).parameters
        for action in parser._actions:
            if not action.option_strings or action.dest == "help":
                continue
            keyword = KEYWORD_OF.get(action.dest, "out_dir" if action.dest == "out" and command in OUT_DIR
                                     else action.dest)
            if keyword not in keywords:
                missing.append(f"twolink {command} {action.option_strings[0]}: no keyword {keyword}")
    assert missing == []


def test_the_controller_s_options_are_keywords_named_as_the_options(fmu_dir):
    frame, _ = simulate(fmu_dir, stop_time=0.2, technique="tech1", lambda_=1e-3, N2=12, timing=False)
    same, _ = simulate(fmu_dir, stop_time=0.2, controller={"technique": "tech1", "lambda": 1e-3, "N2": 12},
                       timing=False)
    pd.testing.assert_frame_equal(frame, same)
    with pytest.raises(TypeError, match=r"unexpected keyword argument 'lamda'.*did you mean lambda_"):
        simulate(fmu_dir, lamda=1e-3)
    with pytest.raises(UserError, match=r"controller 'technique' given twice"):
        simulate(fmu_dir, technique="tech1", controller={"technique": "tech2"})


def test_param_takes_values_and_text_as_the_option_does(fmu_dir):
    frame, _ = simulate(fmu_dir, stop_time=0.2, param={"plant.m2": "6.5", "controller.arm.m2": 6.5}, timing=False)
    same, _ = simulate(fmu_dir, stop_time=0.2, plant={"m2": 6.5}, controller={"arm.m2": 6.5}, timing=False)
    pd.testing.assert_frame_equal(frame, same)
    with pytest.raises(UserError, match=r"^plant\.m2 = 'heavy'|^plant\.m2"):
        simulate(fmu_dir, stop_time=0.2, param={"plant.m2": "heavy"})


def test_validate_parameters_and_run_ssp_are_the_commands(fmu_dir, tmp_path):
    from orchestrator.api import parameters, run_ssp, validate

    found = validate(*sorted(fmu_dir.glob("*.fmu")), tmp_path)
    assert [problems for path, problems in found.items() if path != tmp_path] == [[], []] and found[tmp_path]
    declared = parameters()
    assert set(declared) == {"TwoLinkPlant", "FLMPCController"} and declared["TwoLinkPlant"]["m2"].default == 5.0
    with pytest.raises(UserError, match="model 'TwoLinkPlnt'.*did you mean TwoLinkPlant"):
        parameters("TwoLinkPlnt")
    archive = export_ssp(tmp_path / "loop.ssp", fmu_dir, stop_time=0.2)
    run = run_ssp(archive, out=tmp_path / "run.csv")
    assert (run.step, run.stop_time) == (0.01, 0.2) and len(run.frame) == 21
    assert pd.read_csv(tmp_path / "run.csv").shape == run.frame.shape
