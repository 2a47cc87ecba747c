"""SIGTERM and SIGHUP end every command as Ctrl-C does: one line, exit 128 + the signal, nothing left behind.

Nothing left: no extraction folder in TMPDIR (twolink-fmu-*), no hidden temporary file beside the output,
no staging folder in a compare's --out, no bench scratch folder. The signal goes to a real `twolink`
process once it is where the test wants it (FMUs mapped, a staging file, a line on stderr).
"""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest


def mapped(pid: int, part: str) -> int:
    """How many distinct files whose path holds `part` process `pid` has mapped."""
    try:
        maps = Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return 0
    return len({line.split()[-1] for line in maps.splitlines() if len(line.split()) > 5 and part in line})


def started(pid: int, tmp_path: Path) -> bool:
    """numpy loaded: the command's start-up imports, inside twolink's main (its handlers installed)."""
    return mapped(pid, "_multiarray_umath") > 0


def fmus_loaded(count: int):
    return lambda pid, tmp_path: mapped(pid, "twolink-fmu-") >= count


def compare_staging(pid: int, tmp_path: Path) -> bool:
    return any((tmp_path / "results").glob(".twolink-staging.*"))


def signalled(args, trigger, signum, tmp_path: Path, temp_dir: Path, line_first: bool = False):
    """Start `twolink ARGS` in tmp_path, wait for trigger(pid, tmp_path) (or, with line_first, a first line on
    stderr), send `signum`; (exit status, stdout, stderr)."""
    process = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", *args], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, cwd=tmp_path,
                               env={**os.environ, "TMPDIR": str(temp_dir)})
    first = ""
    if line_first:
        first = process.stderr.readline()
    deadline = time.monotonic() + 300
    while (not line_first and not trigger(process.pid, tmp_path) and process.poll() is None
           and time.monotonic() < deadline):
        time.sleep(0.01)
    assert process.poll() is None, "finished before the moment to signal it"
    process.send_signal(signum)
    stdout, stderr = process.communicate(timeout=120)
    return process.returncode, stdout, first + stderr


@pytest.fixture
def temp_dir(tmp_path):
    folder = tmp_path / "tmp"
    folder.mkdir()
    return folder


def assert_one_line(status, stderr, signum, said):
    assert status == 128 + signum, (status, stderr)
    lines = stderr.strip().splitlines()
    assert "Traceback" not in stderr and "Fatal" not in stderr, stderr
    name = signal.Signals(signum).name
    assert lines[-1].startswith("twolink") and f"interrupted by {name}" in lines[-1] and said in lines[-1], stderr


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
@pytest.mark.parametrize("moment, trigger", [("at start-up", started), ("mid-run", fmus_loaded(2))])
def test_simulate(fmu_dir, tmp_path, temp_dir, signum, moment, trigger):
    status, stdout, stderr = signalled(["simulate", "--fmu-dir", str(fmu_dir), "--stop-time", "1000",
                                        "--out", "run.csv"], trigger, signum, tmp_path, temp_dir)
    assert_one_line(status, stderr, signum, "nothing written")
    assert len(stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == [temp_dir] and list(temp_dir.iterdir()) == []


def test_simulate_plant(fmu_dir, tmp_path, temp_dir):
    status, stdout, stderr = signalled(["simulate-plant", "--fmu", str(fmu_dir / "TwoLinkPlant.fmu"),
                                        "--stop-time", "100000", "--out", "plant.csv"], fmus_loaded(1),
                                       signal.SIGTERM, tmp_path, temp_dir)
    assert_one_line(status, stderr, signal.SIGTERM, "nothing written")
    assert list(tmp_path.iterdir()) == [temp_dir] and list(temp_dir.iterdir()) == []


def test_compare(fmu_dir, tmp_path, temp_dir):
    status, stdout, stderr = signalled(["compare", "--fmu-dir", str(fmu_dir), "--stop-time", "1000",
                                        "--out", "results"], compare_staging, signal.SIGTERM, tmp_path, temp_dir)
    assert_one_line(status, stderr, signal.SIGTERM, "nothing written")
    assert list(tmp_path.iterdir()) == [temp_dir] and list(temp_dir.iterdir()) == []


def test_export_ssp(fmu_dir, tmp_path, temp_dir):
    status, stdout, stderr = signalled(["export-ssp", "--fmu-dir", str(fmu_dir), "--out", "loop.ssp"], started,
                                       signal.SIGHUP, tmp_path, temp_dir)
    assert_one_line(status, stderr, signal.SIGHUP, "nothing written")
    assert list(tmp_path.iterdir()) == [temp_dir] and list(temp_dir.iterdir()) == []


def test_run_ssp_with_pythonfmu_fmus(fmu_dir, tmp_path, temp_dir):
    from orchestrator.ssp.writer import write_ssp
    from orchestrator.studies.scenario import closed_loop_system

    archive = write_ssp(closed_loop_system(fmu_dir, master="jacobi"), tmp_path / "loop.ssp")
    both_loaded = lambda pid, tmp_path: mapped(pid, str(temp_dir)) >= 2  # noqa: E731 (FMPy's runner's folders too)
    status, stdout, stderr = signalled(["run-ssp", str(archive), "--stop-time", "1000", "--out", "run.csv"],
                                       both_loaded, signal.SIGTERM, tmp_path, temp_dir)
    assert_one_line(status, stderr, signal.SIGTERM, "nothing written")  # was: exit 2, "fmi2GetReal ... (fatal)"
    assert sorted(tmp_path.iterdir()) == sorted([temp_dir, archive]) and list(temp_dir.iterdir()) == []


def test_bench(tmp_path, temp_dir):
    status, stdout, stderr = signalled(["bench", "--quick", "--rounds", "1"], None, signal.SIGTERM, tmp_path,
                                       temp_dir, line_first=True)
    assert stderr.startswith("building the FMUs")
    assert_one_line(status, stderr, signal.SIGTERM, "nothing written")
    assert list(tmp_path.iterdir()) == [temp_dir] and list(temp_dir.iterdir()) == []


def test_sweep_keeps_its_own_handler(fmu_dir, tmp_path, temp_dir):
    spec = Path(__file__).parents[2] / "examples" / "sweep-small.toml"
    first_point = lambda pid, tmp_path: (tmp_path / "out" / "results.csv").is_file()  # noqa: E731
    status, stdout, stderr = signalled(["sweep", str(spec), "--out", "out", "--fmu-dir", str(fmu_dir),
                                        "--workers", "1"], first_point, signal.SIGTERM, tmp_path, temp_dir)
    assert status == 130 and "Traceback" not in stderr, stderr
    assert stderr.strip().splitlines()[-1].startswith("twolink sweep: interrupted; the finished points are in")
