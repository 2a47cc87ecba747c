"""Every example script and the notebook in examples/ runs, with short stop times, so they never rot."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

EXAMPLES = Path(__file__).parents[2] / "examples"
SCRIPTS = sorted(EXAMPLES.glob("*.py"))
STOP_TIME = "1.5"  # s: a square edge and most of a sine period


def example_environment(fmu_dir) -> dict:
    return {**os.environ, "TWOLINK_FMU_DIR": str(fmu_dir), "TWOLINK_STOP_TIME": STOP_TIME, "MPLBACKEND": "Agg"}


def test_there_are_examples():
    assert len(SCRIPTS) >= 4 and (EXAMPLES / "paper_comparison.ipynb").exists()


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda path: path.stem)
def test_example_script_runs(script, fmu_dir, tmp_path):
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=example_environment(fmu_dir),
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip()


def test_plot_result_reads_a_file_of_the_command(fmu_dir, tmp_path):
    from helpers import twolink

    assert twolink("simulate", "--fmu-dir", str(fmu_dir), "--stop-time", STOP_TIME, "--out",
                   str(tmp_path / "run.csv")).returncode == 0
    done = subprocess.run([sys.executable, str(EXAMPLES / "plot_result.py"), "run.csv"], cwd=tmp_path,
                          env=example_environment(fmu_dir), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "fig6_like.png").stat().st_size > 10_000


def test_notebook_runs_with_the_documented_command(fmu_dir, tmp_path):
    """`jupyter execute examples/paper_comparison.ipynb` (the notebook's own words) in a copy of the layout: it
    runs in examples/, uses the repository's fmus/ and leaves no examples/fmus/ behind."""
    examples, fmus = tmp_path / "examples", tmp_path / "fmus"
    examples.mkdir()
    shutil.copytree(fmu_dir, fmus)
    shutil.copy(EXAMPLES / "paper_comparison.ipynb", examples)
    environment = {name: value for name, value in example_environment(fmu_dir).items() if name != "TWOLINK_FMU_DIR"}
    done = subprocess.run([str(Path(sys.executable).parent / "jupyter"), "execute", "--inplace",
                           "examples/paper_comparison.ipynb"], cwd=tmp_path, env=environment,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert sorted(path.name for path in examples.iterdir()) == ["paper_comparison.ipynb"]
    assert sorted(path.name for path in fmus.iterdir()) == sorted(path.name for path in fmu_dir.iterdir())
    notebook = nbformat.read(examples / "paper_comparison.ipynb", as_version=4)
    errors = [output for cell in notebook.cells if cell.cell_type == "code" for output in cell.outputs
              if output.output_type == "error"]
    assert not errors
    tables = [output for cell in notebook.cells if cell.cell_type == "code" for output in cell.outputs
              if output.output_type == "execute_result"]
    assert len(tables) == 2 and "tech1" in tables[0]["data"]["text/plain"]


@pytest.mark.parametrize("flavour", ["fmu_dir", "standalone_dir"])
def test_the_plain_fmpy_loop_equals_twolink_simulate(request, flavour, tmp_path):
    """examples/fmpy_closed_loop.py, a user's own FMPy loop, gives the master's rows (Gauss-Seidel, square)."""
    import pandas as pd

    from orchestrator.api import simulate

    fmus = request.getfixturevalue(flavour)
    done = subprocess.run([sys.executable, str(EXAMPLES / "fmpy_closed_loop.py"), STOP_TIME, "loop.csv"],
                          cwd=tmp_path, env=example_environment(fmus), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    ours, master = pd.read_csv(tmp_path / "loop.csv"), simulate(fmus, stop_time=float(STOP_TIME)).frame
    assert len(ours) == len(master)
    for column in ours.columns[1:]:
        tolerance = 1e-6 if ".tau" in column else 1e-9
        assert abs(ours[column] - master[column]).max() <= tolerance, column
