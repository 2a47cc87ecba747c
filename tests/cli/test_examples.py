"""Every example script and the notebook in examples/ runs, with short stop times, so they never rot."""
import os
import subprocess
import sys
from pathlib import Path

import nbclient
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


def test_notebook_runs(fmu_dir, tmp_path, monkeypatch):
    for name, value in example_environment(fmu_dir).items():
        monkeypatch.setenv(name, value)
    notebook = nbformat.read(EXAMPLES / "paper_comparison.ipynb", as_version=4)
    nbclient.NotebookClient(notebook, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    errors = [output for cell in notebook.cells if cell.cell_type == "code" for output in cell.outputs
              if output.output_type == "error"]
    assert not errors
    tables = [output for cell in notebook.cells if cell.cell_type == "code" for output in cell.outputs
              if output.output_type == "execute_result"]
    assert len(tables) == 2 and "tech1" in tables[0]["data"]["text/plain"]
