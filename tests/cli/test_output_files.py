"""What the commands' output paths do to what is already there: a FIFO is written through, a symlink's
target written and the link kept, a full disk one line with no file left (tests/cosim/test_outputs.py
tests the helper every output path goes through)."""
import os
import stat
import subprocess
import threading
import zipfile
from pathlib import Path

import pandas as pd
import pytest

from helpers import twolink


def reading(path: Path) -> tuple[threading.Thread, list]:
    received = []
    reader = threading.Thread(target=lambda: received.append(path.read_bytes()), daemon=True)
    reader.start()
    return reader, received


def test_simulate_writes_through_fifos_for_its_results_and_metrics(fmu_dir, tmp_path):
    out, metrics = tmp_path / "out.csv", tmp_path / "m.json"
    os.mkfifo(out)
    os.mkfifo(metrics)
    readers = [reading(out), reading(metrics)]
    result = twolink("simulate", "--fmu-dir", str(fmu_dir), "--stop-time", "0.2", "--out", str(out),
                     "--metrics", str(metrics), cwd=tmp_path, timeout=300)
    for reader, _ in readers:
        reader.join(timeout=60)
    assert result.returncode == 0, result.stderr
    assert stat.S_ISFIFO(os.stat(out).st_mode) and stat.S_ISFIFO(os.stat(metrics).st_mode)
    (csv,), (json,) = readers[0][1], readers[1][1]
    assert csv.startswith(b'"time","controller.tau[1]"') and csv.count(b"\n") == 22 and b'"iae_q1"' in json
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json", "out.csv"]


def test_simulate_into_a_symlink_writes_its_target(fmu_dir, tmp_path):
    (tmp_path / "runs").mkdir()
    link = tmp_path / "latest.csv"
    link.symlink_to("runs/today.csv")
    result = twolink("simulate", "--fmu-dir", str(fmu_dir), "--stop-time", "0.1", "--out", str(link), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert link.is_symlink() and os.readlink(link) == "runs/today.csv"
    assert len(pd.read_csv(tmp_path / "runs" / "today.csv")) == 11


def test_export_ssp_streams_into_a_fifo(fmu_dir, tmp_path):
    fifo = tmp_path / "loop.ssp"
    os.mkfifo(fifo)
    reader, received = reading(fifo)
    result = twolink("export-ssp", "--fmu-dir", str(fmu_dir), "--out", str(fifo), cwd=tmp_path)
    reader.join(timeout=60)
    assert result.returncode == 0, result.stderr
    (tmp_path / "copy.ssp").write_bytes(received[0])
    assert "SystemStructure.ssd" in zipfile.ZipFile(tmp_path / "copy.ssp").namelist()
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_simulate_on_a_full_disk_is_one_line_and_leaves_no_file(fmu_dir, tmp_path):
    disk = tmp_path / "small"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(disk)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    try:
        result = twolink("simulate", "--fmu-dir", str(fmu_dir), "--stop-time", "2", "--out", str(disk / "r.csv"),
                         cwd=tmp_path)
        assert result.returncode == 2, result.stderr
        assert result.stderr == (f"twolink simulate: error: output file {disk}/r.csv: cannot write it "
                                 "(No space left on device)\n")
        assert list(disk.iterdir()) == []
    finally:
        subprocess.run(["umount", str(disk)], check=True)
