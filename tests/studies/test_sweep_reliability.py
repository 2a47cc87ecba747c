"""`twolink sweep` as a hostile user tries it: bounded work, a folder that is the SPEC's, one line per failure."""
from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest
from helpers import twolink

from orchestrator.cosim.resources import usable_cores
from orchestrator.errors import UserError
from orchestrator.studies.sweep import local
from orchestrator.studies.sweep import spec as spec_module
from orchestrator.studies.sweep.local import remove_stale_folders, runner_count
from orchestrator.studies.sweep.progress import Progress
from orchestrator.studies.sweep.spec import load_spec, spec_from_dict
from orchestrator.studies.sweep.store import LOCK, ResultTable, read_results

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "examples" / "sweep-small.toml"
LAMBDA = {"grid": {"controller.lambda": [1e-4, 1e-3]}}


def refused(data: dict, message: str, **limits):
    with pytest.raises(UserError) as error:
        spec_from_dict(data, Path("s.toml"), **limits)
    text = str(error.value)
    assert message in text and "\n" not in text, text


# --- the SPEC: bounded, every setting once -----------------------------------------------------

def test_huge_sweeps_are_counted_and_refused_before_any_point_is_made():
    start = time.perf_counter()
    refused({"random": {"samples": 10 ** 9, "seed": 1, "controller.lambda": {"uniform": [0, 1]}}},
            "1,000,000,000 points, more than 100,000: split the study, or allow it with --max-points 1000000000",
            max_points=100_000)
    axis = [1.0 + i for i in range(1000)]
    refused({"grid": {"controller.lambda": axis, "plant.m1": axis, "plant.m2": axis}}, "1,000,000,000 points",
            max_points=100_000)
    assert time.perf_counter() - start < 1.0  # counted, not enumerated (the 10^9 grid took minutes)
    assert len(spec_from_dict(LAMBDA, max_points=2).points) == 2


def test_a_sweep_allowed_more_points_than_the_memory_lists_is_refused_at_once():
    start = time.perf_counter()  # was: still listing after 60 s, silent (--max-points 99999999999)
    refused({"random": {"samples": 99_999_999_999, "seed": 1, "controller.lambda": {"uniform": [0, 1]}}},
            "99,999,999,999 points: listing them would take about 186 TiB, more than half the memory available",
            max_points=99_999_999_999)
    assert time.perf_counter() - start < 5


def test_listing_many_points_says_how_far_it_is(monkeypatch):
    monkeypatch.setattr(spec_module, "LISTING_SAID", 20)
    lines = []
    spec = spec_from_dict({"grid": {"controller.lambda": [1e-4 * (1 + i) for i in range(20)]}}, say=lines.append)
    assert len(spec.points) == 20
    assert lines[0] == "listing the SPEC's points: 2/20 (10 %)" and lines[-1] == "listing the SPEC's points: 20/20 (100 %)"
    assert len(lines) == 10


@pytest.mark.parametrize("data, message", [
    ({"random": {"samples": 2, "seed": 1, "controller.lambda": {"uniform": [float("-inf"), float("inf")]}}},
     "controller.lambda uniform = [-inf, inf]: must be [low, high], finite numbers"),
    ({"random": {"samples": 2, "seed": -1, "controller.lambda": {"uniform": [0, 1]}}}, "seed = -1: must be an integer >= 0"),
    ({"random": {"samples": 2, "seed": 1, "controller.N2": {"integers": [1.5, 3.5]}}}, "must be [low, high], integers"),
    ({"grid": {"controller.Nu": {}}}, "controller.Nu = {}: an empty table sets nothing"),
    ({"grid": {"controller.Nu": [2], "controller": {"Nu": [3]}}}, "controller.Nu: given twice"),
    ({"stop_time": 0.001}, "stop_time = 0.001: must be at least the communication step 0.01 s"),
    ({"stop_time": 1e300}, "stop_time = 1e+300: must be at least"),
    ({"timeout": 1e10}, "timeout = 10000000000.0: must be at least 0 and at most 86400 s"),
])
def test_spec_mistakes_that_were_silent_or_tracebacks_are_one_line(data, message):
    refused(data, message)


def test_a_spec_that_is_not_utf8_is_one_line(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_bytes(b'stop_time = 2.0 # \xff\n')
    with pytest.raises(UserError, match=r"s.toml: not UTF-8 text \(byte 18\)"):
        load_spec(spec)


# --- the folder: the SPEC's own, locked, never touched before it is known to be ours -------------

def test_a_folder_of_another_spec_is_refused_and_left_as_it_was(tmp_path):
    ResultTable(tmp_path, spec_from_dict(LAMBDA)).close()
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    other = spec_from_dict({"grid": {"controller.lambda": [1e-4, 1e-2]}})  # same columns, other points
    with pytest.raises(UserError, match="holds the results of another SPEC"):
        ResultTable(tmp_path, other)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    ResultTable(tmp_path, spec_from_dict(LAMBDA)).close()  # the same SPEC resumes


def test_an_unrelated_results_csv_keeps_its_last_line(tmp_path):
    spec = spec_from_dict(LAMBDA)
    foreign = "point," + ",".join(spec.columns) + "\nmine,1,2"  # matching columns, no trailing newline
    (tmp_path / "results.csv").write_text(foreign)
    with pytest.raises(UserError, match="holds the results of another SPEC"):
        ResultTable(tmp_path, spec)
    assert (tmp_path / "results.csv").read_text() == foreign


def test_a_second_sweep_into_the_folder_is_refused_while_the_first_runs(tmp_path):
    spec = spec_from_dict(LAMBDA)
    first = ResultTable(tmp_path, spec)
    try:
        with pytest.raises(UserError, match="another sweep is running into it"):
            ResultTable(tmp_path, spec)
    finally:
        first.close()
    ResultTable(tmp_path, spec).close()


@pytest.mark.parametrize("kind", ["symlink", "fifo"])
def test_a_lock_file_that_is_a_link_or_a_fifo_is_refused_and_nothing_made_outside(tmp_path, kind):
    out, lock = tmp_path / "out", tmp_path / "out" / LOCK
    out.mkdir()
    if kind == "symlink":
        lock.symlink_to(tmp_path / "elsewhere.lock")  # was: elsewhere.lock created (and locked) outside DIR
    else:
        os.mkfifo(lock)
    with pytest.raises(UserError, match=rf"{LOCK}: is (a symlink|not a regular file): remove it"):
        ResultTable(out, spec_from_dict(LAMBDA))
    assert not (tmp_path / "elsewhere.lock").exists() and sorted(p.name for p in out.iterdir()) == [LOCK]


def test_a_torn_last_line_of_our_table_is_cut_off(tmp_path):
    spec = spec_from_dict(LAMBDA)
    table = ResultTable(tmp_path, spec)
    table.add(spec.points[0], {"status": "ok"})
    table.close()
    whole = (tmp_path / "results.csv").read_bytes()
    with open(tmp_path / "results.csv", "ab") as f:
        f.write(b"abc,1")
    table = ResultTable(tmp_path, spec)
    table.close()
    assert table.done == {spec.points[0].key} and (tmp_path / "results.csv").read_bytes() == whole


@pytest.mark.parametrize("damage, message", [
    (lambda p: p.write_bytes(p.read_bytes() + b"\n"), "line 2: 0 fields where the header has"),
    (lambda p: p.write_bytes(p.read_bytes() + b"\xff\xfe,x\n"), "not UTF-8 text"),
    (lambda p: p.write_bytes(p.read_bytes() + b'"unclosed,1\n'), "unclosed quote"),
    (lambda p: (p.unlink(), p.mkdir()), "not a file"),
])
def test_a_damaged_results_csv_is_one_line(tmp_path, damage, message):
    spec = spec_from_dict(LAMBDA)
    ResultTable(tmp_path, spec).close()
    damage(tmp_path / "results.csv")
    for read in (lambda: ResultTable(tmp_path, spec), lambda: read_results(tmp_path)):
        with pytest.raises(UserError) as error:
            read()
        assert message in str(error.value) and "\n" not in str(error.value)


@contextlib.contextmanager
def small_tmpfs(folder: Path, size: str):
    folder.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
                                           capture_output=True).returncode != 0:
        pytest.skip("cannot mount a small tmpfs here (needs root): no full disk to try")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=True)


def test_a_full_disk_leaves_no_half_row(tmp_path):
    spec = spec_from_dict({"grid": {"controller.lambda": [1e-6 * (i + 1) for i in range(40)]}})
    with small_tmpfs(tmp_path / "disk", "12k") as disk:
        table = ResultTable(disk, spec)
        with pytest.raises(UserError, match="results.csv: cannot write a row .*make room and rerun"):
            for point in spec.points:  # rows of about 250 bytes: the disk fills at a row's middle
                table.add(point, {"status": "ok", "worker": "w" * 200})
        table.close()
        text = (disk / "results.csv").read_text()
        assert text.endswith("\n") and all(line.count(",") == text.count(",", 0, text.index("\n"))
                                           for line in text.splitlines())
        assert 1 < len(text.splitlines()) < 41


# --- workers, leftovers --------------------------------------------------------------------------

def test_workers_are_capped_by_cores_and_memory_in_one_line():
    said = []
    cores = len(os.sched_getaffinity(0))
    assert runner_count(1000, said.append) <= cores
    assert len(said) == 1 and said[0].startswith("--workers 1000: using ") and "cores" in said[0]
    assert runner_count(None, said.append) <= cores and len(said) == 1


def test_unknown_memory_caps_the_workers_by_cores_alone(monkeypatch):
    monkeypatch.setattr(local, "available_memory", lambda: None)
    said = []
    assert runner_count(1000, said.append) == usable_cores()
    assert len(said) == 1 and "memory unknown" in said[0]


MAKE_LOCKED_FOLDER = ("import sys, time; from orchestrator.studies.sweep import local; "
                      "print(local.locked_folder(local.PRIVATE_PREFIX, sys.argv[1])[0], flush=True); "
                      "time.sleep(float(sys.argv[2]))")


def locked_folder_of_a_process(base: Path, lives: float) -> tuple[Path, subprocess.Popen]:
    """A private sweep folder made by another process, which holds its lock for `lives` seconds."""
    process = subprocess.Popen([sys.executable, "-c", MAKE_LOCKED_FOLDER, str(base), str(lives)],
                               stdout=subprocess.PIPE, text=True)
    return Path(process.stdout.readline().strip()), process


def test_stale_fmu_copies_of_dead_sweeps_are_removed_live_ones_kept(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    dead, process = locked_folder_of_a_process(tmp_path, 0)
    process.wait()
    live, process = locked_folder_of_a_process(tmp_path, 60)  # e.g. in another PID namespace: the lock is what counts
    ours, lock = local.locked_folder(local.PRIVATE_PREFIX)
    unlocked = tmp_path / f"{local.PRIVATE_PREFIX}1-abc"  # an older version's (a PID in its name), or one being made
    unlocked.mkdir()
    try:
        remove_stale_folders()
        assert not dead.exists() and live.exists() and Path(ours).exists() and unlocked.exists()
    finally:
        process.kill()
        process.wait()
        os.close(lock)
    remove_stale_folders()
    assert not live.exists() and not Path(ours).exists() and unlocked.exists()


def test_a_folder_name_with_a_huge_number_breaks_no_sweep(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    planted = tmp_path / f"{local.PRIVATE_PREFIX}99999999999999999999-x"  # any local user can make it
    planted.mkdir()
    remove_stale_folders()  # was: OverflowError (Python int too large to convert to C long), every sweep
    assert planted.exists()


@pytest.mark.skipif(os.geteuid() != 0, reason="giving a folder to another user needs root")
def test_the_cleanup_leaves_other_users_folders_and_links_alone(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    theirs, process = locked_folder_of_a_process(tmp_path, 0)
    process.wait()  # dead, its lock free: only the owner differs
    for path in (theirs, theirs / local.FOLDER_LOCK):
        os.chown(path, 65534, 65534)
    (tmp_path / "elsewhere").mkdir()
    target, process = locked_folder_of_a_process(tmp_path / "elsewhere", 0)
    process.wait()
    link = tmp_path / f"{local.PRIVATE_PREFIX}link"
    link.symlink_to(target)
    remove_stale_folders()  # was: theirs removed (no owner check)
    assert theirs.exists() and link.is_symlink() and target.exists()


# --- progress --------------------------------------------------------------------------------------

def test_progress_without_a_terminal_is_a_line_every_tenth(capsys):
    progress = Progress(20, bar=False)
    for i in range(20):
        progress.update(ok=i != 3)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 10
    assert lines[0].startswith("sweep: 2/20 points (10 %), 0 failed, ") and "points/s, about" in lines[0]
    assert lines[-1].startswith("sweep: 20/20 points (100 %), 1 failed") and lines[-1].endswith("about 0 s left")


# --- the command: one line, nothing written ----------------------------------------------------------

def assert_one_line(result, message):
    assert result.returncode == 2, result.stderr
    assert message in result.stderr and result.stderr.count("\n") == 1, result.stderr


@pytest.mark.parametrize("address", ["foo", "tcp://", "tcp://host:notaport", "http://127.0.0.1:8786", "inproc://x",
                                     "tcp://127.0.0.1:0"])
def test_a_malformed_scheduler_address_is_one_line_and_writes_nothing(fmu_dir, tmp_path, address):
    result = twolink("sweep", str(SMALL), "--out", str(tmp_path / "out"), "--fmu-dir", str(fmu_dir),
                     "--scheduler", address)
    assert_one_line(result, f"--scheduler {address!r}: must be tcp://HOST:PORT")
    assert not (tmp_path / "out").exists()


def silent_server():
    """A port that accepts connections and never says a word (an HTTP server, a stuck process)."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    accepted = []
    threading.Thread(target=lambda: accepted.extend(server.accept() for _ in range(8)), daemon=True).start()
    return server


def test_a_connect_timeout_beyond_an_hour_is_one_line(fmu_dir, tmp_path):
    result = twolink("sweep", str(SMALL), "--out", str(tmp_path / "out"), "--fmu-dir", str(fmu_dir),
                     "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "1e308", timeout=60)
    assert_one_line(result, "--connect-timeout 1e+308: must be > 0 and at most 3600 s")  # was: OverflowError
    assert not (tmp_path / "out").exists()


def test_a_silent_or_refused_scheduler_is_one_line_within_the_connect_timeout(fmu_dir, tmp_path):
    server = silent_server()
    closed = socket.socket()
    closed.bind(("127.0.0.1", 0))  # bound, not listening: refused
    try:
        for sock, message in ((server, "no Dask scheduler answered within 1 s"),
                              (closed, "cannot connect (Connection refused)")):
            address = f"tcp://127.0.0.1:{sock.getsockname()[1]}"
            start = time.monotonic()
            result = twolink("sweep", str(SMALL), "--out", str(tmp_path / "out"), "--fmu-dir", str(fmu_dir),
                             "--scheduler", address, "--connect-timeout", "1", timeout=60)
            assert_one_line(result, f"--scheduler {address}: {message}")
            assert time.monotonic() - start < 15  # the process's start-up and 1 s, not 31 s or for ever
            assert not (tmp_path / "out").exists()
    finally:
        server.close()
        closed.close()


def test_sweep_out_that_cannot_be_a_folder_is_one_line(fmu_dir, tmp_path):
    (tmp_path / "file").write_text("mine")
    for out, message in ((tmp_path / "file", "is a file, not a folder"),
                         (tmp_path / "file" / "out", "is a file, not a folder")):
        result = twolink("sweep", str(SMALL), "--out", str(out), "--fmu-dir", str(fmu_dir))
        assert_one_line(result, f"sweep folder --out {out}: ")
        assert message in result.stderr
    assert (tmp_path / "file").read_text() == "mine"
    with small_tmpfs(tmp_path / "ro", "4k") as disk:
        subprocess.run(["mount", "-o", "remount,ro", str(disk)], check=True)
        result = twolink("sweep", str(SMALL), "--out", str(disk / "out"), "--fmu-dir", str(fmu_dir))
        assert_one_line(result, f"sweep folder --out {disk / 'out'}: cannot write in {disk} (Read-only file system)")


def test_plot_sweep_on_bad_columns_or_a_foreign_table_is_one_line(tmp_path):
    spec = spec_from_dict(LAMBDA)
    table = ResultTable(tmp_path, spec)
    for point in spec.points:
        table.add(point, {"status": "ok", "iae_q1": 1.0, "iae_q2": 1.0})
    table.close()
    common = ("plot-sweep", str(tmp_path), "--x", "controller.lambda", "--y", "master")
    assert_one_line(twolink(*common, "--metric", "status"), "--metric 'status': not a metric of the results")
    assert_one_line(twolink(*common, "--metric", "iae", "--where", "controller.lambda=abc"),
                    "--where controller.lambda=abc: controller.lambda is a number")
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "results.csv").write_text("a,b\n1,2\n")
    assert_one_line(twolink("plot-sweep", str(foreign), "--x", "a", "--y", "b", "--metric", "iae"),
                    "not a sweep's result table (no column 'point')")


@pytest.mark.parametrize("given, expected", [(None, "1"), ("3", "3")])
def test_a_runner_has_one_blas_thread_unless_the_user_chose(fmu_dir, monkeypatch, given, expected):
    """OpenBLAS's pool spins at numpy's import (0.1 s of CPU a runner, taken from the other runners)."""
    if given is None:
        monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    else:
        monkeypatch.setenv("OPENBLAS_NUM_THREADS", given)
    runner = local.Runner(fmu_dir)
    runner.launch()
    try:
        environ = [b""]
        for _ in range(500):  # the kernel shows a process's environment a moment after its exec
            environ = Path(f"/proc/{runner.process.pid}/environ").read_bytes().split(b"\0")
            if environ != [b""]:
                break
            time.sleep(0.01)
        assert f"OPENBLAS_NUM_THREADS={expected}".encode() in environ
    finally:
        runner.stop()
