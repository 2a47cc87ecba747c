"""`twolink simulate` and `twolink sweep` (its parent and its runners) run without importing pandas: half a
second of start-up per process (issue 20). A stand-in pandas on PYTHONPATH ends any process that imports it,
with the import's stack, so that an import pyarrow would swallow (it tries pandas, quietly) fails too."""
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from helpers import twolink

ROOT = Path(__file__).resolve().parents[2]

STAND_IN = '''import os, sys, traceback
sys.stderr.write("pandas imported:\\n" + "".join(traceback.format_stack()))
sys.stderr.flush()
os._exit(97)
'''


@pytest.fixture
def no_pandas(tmp_path):
    """The environment of a process in which importing pandas ends it with exit status 97."""
    (tmp_path / "stand_in" / "pandas").mkdir(parents=True)
    (tmp_path / "stand_in" / "pandas" / "__init__.py").write_text(STAND_IN)
    paths = [str(tmp_path / "stand_in"), os.environ.get("PYTHONPATH", "")]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in paths if p)}


def test_the_stand_in_ends_a_process_that_imports_pandas(no_pandas, tmp_path):
    done = subprocess.run([sys.executable, "-c", "import pyarrow; pyarrow.array([1.0])"], capture_output=True,
                          text=True, env=no_pandas, cwd=tmp_path)
    assert done.returncode == 97 and "pandas imported" in done.stderr  # pyarrow.array looks for pandas


@pytest.mark.parametrize("suffix", ["csv", "parquet"])
def test_simulate_writes_its_file_without_pandas(fmu_dir, no_pandas, tmp_path, suffix):
    out = tmp_path / f"r.{suffix}"
    done = twolink("simulate", "--fmu-dir", str(fmu_dir), "--stop-time", "0.5", "--out", str(out),
                   "--metrics", str(tmp_path / "m.json"), env=no_pandas, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    frame = pd.read_csv(out) if suffix == "csv" else pd.read_parquet(out)
    assert len(frame) == 51 and frame.columns[0] == "time" and (tmp_path / "m.json").is_file()


def test_a_sweep_and_its_runners_run_without_pandas(fmu_dir, no_pandas, tmp_path):
    done = twolink("sweep", str(ROOT / "examples" / "sweep-small.toml"), "--out", str(tmp_path / "s"),
                   "--fmu-dir", str(fmu_dir), "--workers", "2", env=no_pandas, cwd=tmp_path)
    assert done.returncode == 0, done.stderr + (tmp_path / "s" / "runners.log").read_text()
    table = pd.read_csv(tmp_path / "s" / "results.csv", dtype={"point": str, "status": str, "worker": str})
    assert len(table) == 8 and (table["status"] == "ok").all()
    parquet = pd.read_parquet(tmp_path / "s" / "results.parquet")
    pd.testing.assert_frame_equal(parquet, table, check_dtype=False)
