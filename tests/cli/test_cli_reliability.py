"""The command line under bad input, broken FMUs, Ctrl-C and odd environments (docs/reliability.md lists each case).

Each failure: one line on stderr naming the file or value, exit 2 (130 for Ctrl-C), no traceback,
no result file half-written, no extraction folder left behind.
"""
import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pandas as pd
import pytest

from helpers import COMPARISON_FILES, previous_comparison

ROOT = Path(__file__).resolve().parents[2]


def run(*args, env=None, cwd=None, umask=None, timeout=600):
    """`twolink ARGS` in a subprocess, with extra environment variables and a umask."""
    return subprocess.run([sys.executable, "-m", "orchestrator.cli", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout, env={**os.environ, **(env or {})},
                          preexec_fn=(lambda: os.umask(umask)) if umask is not None else None)


def assert_one_line_error(result, text, status=2):
    assert result.returncode == status, (result.returncode, result.stderr)
    assert "Traceback" not in result.stderr and "Exception ignored" not in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert text in result.stderr, result.stderr


@pytest.fixture
def temp_dir(tmp_path):
    """A TMPDIR of the test's own: whatever is left in it afterwards leaked."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    return folder


# --- output locations, checked before anything runs (--fmu-dir /nonexistent would fail next) ---

@pytest.mark.parametrize("command, out, message", [
    ("simulate", "missing/x.csv", "folder {tmp}/missing does not exist"),
    ("simulate", "afolder", "output file {tmp}/afolder: is a folder"),
    ("simulate", "file.txt/x.csv", "{tmp}/file.txt is a file, not a folder"),
    ("simulate", "file.txt/deeper/x.csv", "{tmp}/file.txt is a file, not a folder"),
    ("export-ssp", "missing/x.ssp", "folder {tmp}/missing does not exist"),
    ("compare", "file.txt", "output folder {tmp}/file.txt: is a file, not a folder"),
    ("compare", "missing/results", "folder {tmp}/missing does not exist"),
])
def test_a_bad_output_location_is_one_line_before_the_run(tmp_path, command, out, message):
    (tmp_path / "afolder").mkdir()
    (tmp_path / "file.txt").write_text("x")
    result = run(command, "--fmu-dir", "/nonexistent", "--out", str(tmp_path / out))
    assert_one_line_error(result, message.format(tmp=tmp_path))


def test_simulate_checks_the_metrics_file_before_the_run(tmp_path):
    result = run("simulate", "--fmu-dir", "/nonexistent", "--out", str(tmp_path / "x.csv"),
                 "--metrics", str(tmp_path / "missing" / "m.json"))
    assert_one_line_error(result, "metrics file")
    assert not (tmp_path / "x.csv").exists()


def test_simulate_with_only_metrics_writes_the_metrics_and_no_csv(fmu_dir, tmp_path):
    result = run("simulate", "--fmu-dir", str(fmu_dir), "--stop-time", "0.1", "--metrics", "m.json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json"]
    assert json.loads((tmp_path / "m.json").read_text())["iae_q1"] > 0
    assert "closed_loop.csv" in run("simulate", "--help").stdout  # the default --out, for runs without --metrics


def test_simulate_plant_checks_its_output_before_the_run(tmp_path):
    result = run("simulate-plant", "--fmu", "/nonexistent.fmu", "--out", str(tmp_path / "no" / "x.csv"))
    assert_one_line_error(result, "does not exist")


@contextlib.contextmanager
def unwritable_folder(folder: Path):
    """`folder`, made so that this user cannot write in it while the block runs. Tests run as root here, which
    ignores permission bits: an immutable folder (chattr +i) refuses root too."""
    folder.mkdir()
    if os.geteuid() != 0:
        folder.chmod(0o555)
    elif shutil.which("chattr") is None or subprocess.run(["chattr", "+i", str(folder)]).returncode != 0:
        pytest.skip("root, and this file system does not support chattr +i: no folder refuses root")
    try:
        yield folder
    finally:
        if os.geteuid() == 0:
            subprocess.run(["chattr", "-i", str(folder)])
        folder.chmod(0o755)


def test_an_output_folder_without_write_permission(tmp_path):
    with unwritable_folder(tmp_path / "locked") as folder:
        for command, out in (("simulate", folder / "x.csv"), ("compare", folder)):
            result = run(command, "--fmu-dir", "/nonexistent", "--out", str(out))
            assert_one_line_error(result, f"cannot write in {folder}")


# --- non-finite numbers ---

@pytest.mark.parametrize("args, message", [
    (("simulate-plant", "--q-start", "nan", "0"), "--q-start: 'nan': must be a finite number"),
    (("simulate-plant", "--tau", "0", "inf"), "--tau: 'inf': must be a finite number"),
    (("simulate-plant", "--stop-time", "nan"), "--stop-time: 'nan': must be a finite number > 0"),
    (("simulate-plant", "--step=-inf"), "--step: '-inf': must be a finite number > 0"),
    (("simulate", "--stop-time", "inf"), "--stop-time: 'inf': must be a finite number > 0"),
    (("simulate", "--step", "nan"), "--step: 'nan': must be a finite number > 0"),
    (("simulate", "--Ts", "nan"), "Ts = nan: must be a finite number"),
    (("simulate", "--Ts", "0"), "Ts = 0.0: must be >= 0.0001 and <= 1"),
    (("simulate", "--lambda", "inf"), "lambda = inf"),
    (("simulate", "--param", "controller.lambda=nan"), "controller.lambda = nan: must be a finite number"),
    (("compare", "--stop-time=-inf"), "--stop-time: '-inf': must be a finite number > 0"),
    (("export-ssp", "--stop-time", "nan", "--out", "x.ssp"), "--stop-time: 'nan'"),
])
def test_non_finite_numbers_are_refused_in_one_line(fmu_dir, tmp_path, args, message):
    extra = ("--fmu-dir", str(fmu_dir)) if args[0] in ("simulate", "export-ssp") and "--param" in args else ()
    result = run(*args, *extra, cwd=tmp_path)
    assert_one_line_error(result, message)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args, message", [
    (("--rounds", "0"), "--rounds: '0': must be a whole number >= 1"),
    (("--json", "missing/bench.json"), "JSON file missing/bench.json: folder missing does not exist"),
])
def test_bench_refuses_bad_options_before_measuring(tmp_path, args, message):
    assert_one_line_error(run("bench", *args, cwd=tmp_path), message)
    assert list(tmp_path.iterdir()) == []


def test_a_twolink_native_that_names_no_library_is_one_line(tmp_path):
    (tmp_path / "lib.so").write_text("not a library")
    for value in ("missing.so", str(tmp_path / "lib.so")):
        result = run("parameters", env={"TWOLINK_NATIVE": value}, cwd=tmp_path)
        assert_one_line_error(result, f"TWOLINK_NATIVE = {value!r}: not a loadable twolink library")


# --- broken FMUs ---

def broken_copy(source: Path, target: Path, damage: str) -> Path:
    """A copy of the FMU `source` whose zip is valid but whose binary is corrupt, missing or not a library."""
    binary = "binaries/linux64/TwoLinkPlant.so"
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename == binary and damage == "missing":
                continue
            if info.filename == binary and damage == "not-a-library":
                data = b"\x7fELF but not really a shared library"
            info.compress_type = zipfile.ZIP_STORED
            zout.writestr(info, data)
    if damage == "bad-crc":
        content = bytearray(target.read_bytes())
        at = content.find(b"\x7fELF", content.find(binary.encode()))  # the binary's own data
        content[at + 200] ^= 0xFF
        target.write_bytes(bytes(content))
    return target


@pytest.mark.parametrize("damage, message", [
    ("bad-crc", "corrupt contents (Bad CRC-32 for file 'binaries/linux64/TwoLinkPlant.so')"),
    ("missing", "no binary for this platform (binaries/linux64/TwoLinkPlant.so is missing)"),
    ("not-a-library", "binaries/linux64/TwoLinkPlant.so is not a loadable library"),
])
def test_a_broken_fmu_is_one_line_leaves_no_folder_and_fails_validation(fmu_dir, tmp_path, temp_dir, damage, message):
    fmu = broken_copy(fmu_dir / "TwoLinkPlant.fmu", tmp_path / "TwoLinkPlant.fmu", damage)
    out = tmp_path / "x.csv"
    result = run("simulate-plant", "--fmu", str(fmu), "--stop-time", "0.1", "--out", str(out),
                 env={"TMPDIR": str(temp_dir)})
    assert_one_line_error(result, message)
    assert f"FMU file {fmu}" in result.stderr
    assert not out.exists() and list(temp_dir.iterdir()) == []
    result = run("validate", str(fmu), env={"TMPDIR": str(temp_dir)})
    assert result.returncode == 1 and "1 problem(s)" in result.stdout and message in result.stdout, result.stdout
    assert "Traceback" not in result.stderr and list(temp_dir.iterdir()) == []


def test_validate_loads_and_steps_a_good_fmu(fmu_dir):
    result = run("validate", str(fmu_dir / "TwoLinkPlant.fmu"), str(fmu_dir / "FLMPCController.fmu"))
    assert result.returncode == 0 and result.stdout.count("0 problem(s)") == 2, result.stdout + result.stderr


def test_validate_survives_an_fmu_that_crashes_its_host(fmu_dir, tmp_path):
    from orchestrator.cosim import probe as fmu_probe

    crash = tmp_path / "crash.py"  # stands in for the probe's child dying inside an FMI call
    crash.write_text("import os, signal\nos.kill(os.getpid(), signal.SIGSEGV)\n")
    real = fmu_probe.sys.executable
    try:
        fmu_probe.sys.executable = str(tmp_path / "python")
        (tmp_path / "python").write_text(f"#!/bin/sh\nexec {real} {crash}\n")
        (tmp_path / "python").chmod(0o755)
        assert fmu_probe.probe_problems(fmu_dir / "TwoLinkPlant.fmu") == [
            "instantiating and stepping it once crashed the process (SIGSEGV)"]
    finally:
        fmu_probe.sys.executable = real


# --- file modes ---

def test_result_files_keep_the_umask_and_an_existing_files_mode(fmu_dir, tmp_path):
    out = tmp_path / "plant.csv"
    args = ("simulate-plant", "--fmu", str(fmu_dir / "TwoLinkPlant.fmu"), "--stop-time", "0.1", "--out", str(out))
    assert run(*args, umask=0o027).returncode == 0
    assert out.stat().st_mode & 0o777 == 0o640
    out.chmod(0o604)
    assert run(*args, umask=0o077).returncode == 0
    assert out.stat().st_mode & 0o777 == 0o604


# --- compare's output set ---

def test_compare_replaces_its_previous_set_and_names_what_it_did(fmu_dir, tmp_path):
    out = previous_comparison(tmp_path / "results")
    result = run("compare", "--fmu-dir", str(fmu_dir), "--stop-time", "0.1", "--out", str(out), umask=0o022)
    assert result.returncode == 0, result.stderr
    assert [f"wrote {out / name}" for name in COMPARISON_FILES] == result.stdout.splitlines()[:6]
    assert f"removed {out / 'fig8_old.png'}" in result.stdout and not (out / "fig8_old.png").exists()
    assert f"left {out / 'fig_mine.png'} as it was" in result.stdout and (out / "fig_mine.png").exists()
    assert "left '../metrics.csv' alone: .twolink-files names it" in result.stderr
    assert (out / ".twolink-files").read_text().split() == COMPARISON_FILES
    assert sorted(p.name for p in out.iterdir()) == sorted(COMPARISON_FILES + [".twolink-files", "fig_mine.png"])
    assert all((out / name).stat().st_mode & 0o777 == 0o644 for name in COMPARISON_FILES)


# --- Ctrl-C ---

def interrupted(args, trigger, tmp_path, temp_dir):
    """Start `twolink ARGS`, wait until trigger(pid) is true, send SIGINT; the finished process."""
    process = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", *args], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, cwd=tmp_path,
                               env={**os.environ, "TMPDIR": str(temp_dir)})
    deadline = time.monotonic() + 300
    while not trigger(process.pid) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert process.poll() is None, "finished before the moment to interrupt it"
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=120)
    return process.returncode, stdout, stderr


def mapped_files(pid: int) -> set:
    """The files mapped into process `pid` (its shared libraries)."""
    try:
        maps = Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return set()
    return {line.split()[-1] for line in maps.splitlines() if len(line.split()) > 5}


def fmus_mapped(pid: int, count: int) -> bool:
    """True once `count` FMU binaries extracted by our master are loaded in process `pid`."""
    return len({name for name in mapped_files(pid) if "twolink-fmu-" in name}) >= count


def importing_numpy(pid: int) -> bool:
    """numpy's core library loaded, no FMU yet: the command's start-up imports (twolink's main has begun)."""
    files = mapped_files(pid)
    return any("_multiarray_umath" in name for name in files) and not any("twolink-fmu-" in name for name in files)


def mid_loop(pid, state={}):
    """Both FMUs loaded, then a second more (the run is far longer)."""
    if pid not in state and fmus_mapped(pid, 2):
        state[pid] = time.monotonic()
    return pid in state and time.monotonic() - state[pid] > 1.0


@pytest.mark.parametrize("moment, trigger, said", [
    ("at start-up", importing_numpy, "interrupted; nothing written"),
    ("while the FMUs load", lambda pid: fmus_mapped(pid, 1), "; nothing written"),
    ("mid-loop", mid_loop, "interrupted at t = "),
])
def test_ctrl_c_during_simulate_is_one_line_and_exit_130(fmu_dir, tmp_path, temp_dir, moment, trigger, said):
    out = tmp_path / "run.csv"
    status, stdout, stderr = interrupted(["simulate", "--fmu-dir", str(fmu_dir), "--stop-time", "1000",
                                          "--out", str(out)], trigger, tmp_path, temp_dir)
    assert_one_line_error(subprocess.CompletedProcess([], status, stdout, stderr), said, status=130)
    assert stderr.startswith("twolink") and "nothing written" in stderr and "Fatal" not in stderr
    assert list(tmp_path.iterdir()) == [temp_dir] and list(temp_dir.iterdir()) == []


def test_ctrl_c_during_compares_figures_writes_nothing(fmu_dir, tmp_path, temp_dir):
    out = tmp_path / "results"
    in_figures = lambda pid: any(out.glob(".twolink-staging.*/metrics.csv"))  # noqa: E731
    status, stdout, stderr = interrupted(["compare", "--fmu-dir", str(fmu_dir), "--stop-time", "0.2",
                                          "--out", str(out)], in_figures, tmp_path, temp_dir)
    assert_one_line_error(subprocess.CompletedProcess([], status, stdout, stderr), "interrupted", status=130)
    assert "nothing written" in stderr and stdout == ""
    assert not out.exists() and list(temp_dir.iterdir()) == []


def test_ctrl_c_during_a_compare_run_names_the_case(fmu_dir, tmp_path, temp_dir):
    out = tmp_path / "results"
    out.mkdir()
    (out / "metrics.csv").write_text("a previous run's\n")
    status, stdout, stderr = interrupted(["compare", "--fmu-dir", str(fmu_dir), "--stop-time", "1000",
                                          "--out", str(out)], mid_loop, tmp_path, temp_dir)
    assert_one_line_error(subprocess.CompletedProcess([], status, stdout, stderr),
                          "(square, unconstrained, tail zero); nothing written", status=130)
    assert sorted(p.name for p in out.iterdir()) == ["metrics.csv"]
    assert (out / "metrics.csv").read_text() == "a previous run's\n"


# --- environment ---

def test_simulate_with_a_non_ascii_tmpdir(fmu_dir, tmp_path):
    temp_dir = tmp_path / "tmp-ü é#"
    temp_dir.mkdir()
    out = tmp_path / "run.csv"
    result = run("simulate", "--fmu-dir", str(fmu_dir), "--stop-time", "0.2", "--out", str(out),
                 env={"TMPDIR": str(temp_dir)})
    assert result.returncode == 0, result.stderr
    assert len(pd.read_csv(out)) == 21 and list(temp_dir.iterdir()) == []


def test_identical_runs_give_identical_files_but_the_wall_time(fmu_dir, tmp_path):
    args = ("simulate", "--fmu-dir", str(fmu_dir), "--reference", "sine", "--stop-time", "0.5")
    frames = []
    for name in ("a.csv", "b.csv"):
        result = run(*args, "--out", str(tmp_path / name))
        assert result.returncode == 0 and result.stderr == ""  # no progress bar when stderr is no terminal
        frames.append(pd.read_csv(tmp_path / name))
    timing = "controller.step_time_us"
    assert (frames[0][timing] > 0).any()
    pd.testing.assert_frame_equal(frames[0].drop(columns=timing), frames[1].drop(columns=timing))
    for name in ("c.csv", "d.csv"):
        assert run(*args, "--no-timing", "--out", str(tmp_path / name)).returncode == 0
    assert (tmp_path / "c.csv").read_bytes() == (tmp_path / "d.csv").read_bytes()
    assert (pd.read_csv(tmp_path / "c.csv")[timing] == 0).all()


def swallowing(error=None):
    """A twolink command in which C code swallows the KeyboardInterrupt of a Ctrl-C (then raises `error`)."""
    def command(args):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)  # the handler runs here
        except KeyboardInterrupt:
            pass
        if error is not None:
            raise error
        return 0
    return command


@pytest.mark.parametrize("error", [None, ImportError("PyCapsule_Import could not import module \"datetime\"")])
def test_an_interrupt_that_c_code_swallowed_still_ends_the_command_with_130(monkeypatch, capsys, error):
    from orchestrator.cli import fmus, main

    monkeypatch.setattr(fmus, "cmd_parameters", swallowing(error))
    assert main(["parameters"]) == 130
    err = capsys.readouterr().err
    assert err.startswith("twolink parameters: interrupted; ") and err.count("\n") == 1
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # pytest's handler back


def test_an_interrupt_swallowed_before_the_fmus_ran_stops_the_run_at_its_first_check():
    from orchestrator.cosim import interrupts
    from orchestrator.errors import Interrupted

    with interrupts.installed():
        swallowing()(None)
        with pytest.raises(Interrupted):
            with interrupts.deferred():
                interrupts.check(0.0)


# --- round three: files the tool reads, build outputs, names, numbers (issue 29) ---

@pytest.mark.parametrize("command", ["simulate", "sweep"])
@pytest.mark.parametrize("kind, message", [
    ("device", "is a character device (a symlink to /dev/zero), not a"),
    ("fifo", "is a FIFO, not a"),
    ("17 MiB", "larger than 16 MiB, the most it may hold"),
])
def test_a_file_the_tool_reads_is_refused_as_what_it_is(fmu_dir, tmp_path, command, kind, message):
    path = tmp_path / "input"
    if kind == "device":
        path.symlink_to("/dev/zero")  # was: 1 GB/s until the OOM killer came
    elif kind == "fifo":
        os.mkfifo(path)  # was: the sweep blocked silently
    else:
        with open(path, "wb") as file:
            file.truncate(17 << 20)  # sparse: no disk taken
    args = (["simulate", "--system", str(path)] if command == "simulate"  # (a system file names its FMUs)
            else ["sweep", str(path), "--out", str(tmp_path / "out"), "--fmu-dir", str(fmu_dir)])
    result = run(*args, timeout=60)
    assert_one_line_error(result, message)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("standalone", [False, True], ids=["pythonfmu", "standalone"])
@pytest.mark.parametrize("kind", ["symlink", "fifo", "folder"])
def test_build_never_replaces_what_is_not_a_regular_file(tmp_path, standalone, kind):
    out = tmp_path / "fmus"
    out.mkdir()
    path = out / "TwoLinkPlant.fmu"
    if kind == "symlink":
        path.symlink_to(tmp_path / "victim.fmu")
    elif kind == "fifo":
        os.mkfifo(path)
    else:
        path.mkdir()  # was: pythonfmu printed `built D/X.fmu` and wrote D/X.fmu/X.fmu; the standalone a traceback
    result = run("build", *(["--standalone"] if standalone else []), "--out", str(out))
    names = {"symlink": "a symlink", "fifo": "a FIFO", "folder": "a folder"}
    assert_one_line_error(result, f"output file {path}: is {names[kind]}: not replacing it with an FMU")
    assert sorted(p.name for p in out.iterdir()) == ["TwoLinkPlant.fmu"] and not (tmp_path / "victim.fmu").exists()
    assert not path.is_dir() or list(path.iterdir()) == []


@pytest.mark.parametrize("standalone", [False, True], ids=["pythonfmu", "standalone"])
def test_build_refuses_a_cc_no_shell_would_take_and_a_folder_it_cannot_write_in(tmp_path, standalone):
    flavour = ["--standalone"] if standalone else []
    result = run("build", *flavour, "--out", str(tmp_path / "fmus"), env={"CC": "gcc -DBAD='"})
    assert_one_line_error(result, "CC = \"gcc -DBAD='\": not a command line (No closing quotation)")
    with unwritable_folder(tmp_path / "locked") as folder:
        assert_one_line_error(run("build", *flavour, "--out", str(folder)), f"output folder {folder}: cannot write in it")


NOT_UTF8 = os.fsdecode(b"r\xffsult")  # a name of bytes that are not UTF-8, as the command line passes it


@pytest.mark.parametrize("command", ["simulate", "simulate-plant", "run-ssp", "sweep"])
def test_an_output_name_that_is_not_utf8_is_written(fmu_dir, tmp_path, command):
    from orchestrator.ssp.writer import write_ssp
    from orchestrator.studies.scenario import closed_loop_system

    out = NOT_UTF8 + ("" if command == "sweep" else ".csv")
    args = {"simulate": ["simulate", "--fmu-dir", str(fmu_dir), "--stop-time", "0.05"],
            "simulate-plant": ["simulate-plant", "--fmu", str(fmu_dir / "TwoLinkPlant.fmu"), "--stop-time", "0.05"],
            "run-ssp": ["run-ssp", str(tmp_path / "loop.ssp"), "--stop-time", "0.05"],
            "sweep": ["sweep", str(ROOT / "examples" / "sweep-small.toml"), "--fmu-dir", str(fmu_dir)]}[command]
    if command == "run-ssp":
        write_ssp(closed_loop_system(fmu_dir, master="jacobi"), tmp_path / "loop.ssp")
    result = run(*args, "--out", out, cwd=tmp_path)  # was: UnicodeEncodeError (pyarrow's path) after the run
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr
    written = tmp_path / out / "results.csv" if command == "sweep" else tmp_path / out
    assert written.is_file() and "\\udcff" in result.stdout


def test_a_name_with_a_newline_is_escaped_and_the_error_stays_one_line(tmp_path):
    result = run("simulate", "--system", str(tmp_path / "a\nb.json"))
    assert_one_line_error(result, f"system file {tmp_path}/a\\nb.json: not found")
