"""`twolink sweep`: the SPEC and its errors, resumption, failing points, local and Dask runs alike."""
from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from helpers import twolink

from orchestrator.errors import UserError
from orchestrator.studies.sweep.spec import load_spec, spec_from_dict
from orchestrator.studies.sweep.worker import TIMING_COLUMNS

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "examples" / "sweep-small.toml"


def write_spec(tmp_path, text: str) -> Path:
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return path


# --- the SPEC ---------------------------------------------------------------------------------

def test_shipped_specs_parse():
    small, claim = load_spec(SMALL), load_spec(ROOT / "examples" / "paper-claim.toml")
    assert len(small.points) == 8
    assert len(claim.points) == 4 * 2 * 4 * 3 * 3 * 4 * 3
    assert len({p.key for p in claim.points}) == len(claim.points)


def test_grid_random_and_mismatch():
    spec = spec_from_dict({
        "stop_time": 2, "master": ["gauss-seidel", "jacobi"],
        "grid": {"controller": {"Nu": [2, 3], "arm.m2": 6.0},
                 "plant.m2": {"scale": [0.5, 2.0], "also": ["I2"]},
                 "reference": [{"kind": "sine", "amplitude": [0.1, 0.2]}]},
        "random": {"samples": 3, "seed": 7, "controller.lambda": {"log_uniform": [1e-6, 1e-2]}}})
    assert len(spec.points) == 2 * 2 * 2 * 3
    point = spec.points[0]
    assert point.plant == {"m2": 0.5 * 6.0, "I2": 0.5 * 0.417}  # against the controller's model, not the plant's
    assert point.controller["reference"] == "sine" and point.controller["reference_period"] == 1.1
    assert point.settings["plant.m2.scale"] == 0.5 and point.settings["reference"] == "sine 0.1/0.2"
    assert point.stop_time == 2.0 and {p.master for p in spec.points} == {"gauss-seidel", "jacobi"}
    lambdas = [p.controller["lambda"] for p in spec.points[:3]]
    assert len(set(lambdas)) == 3 and all(1e-6 <= v <= 1e-2 for v in lambdas)
    again = spec_from_dict({"random": {"samples": 3, "seed": 7, "controller.lambda": {"log_uniform": [1e-6, 1e-2]}}})
    assert [p.controller["lambda"] for p in again.points] == lambdas  # the seed makes the draws reproducible


@pytest.mark.parametrize("data, message", [
    ({"grid": {"controller.Nu": [2, 0]}}, "controller.Nu = 0: must be >= 1"),
    ({"grid": {"controller.foo": [1]}}, "FLMPCController has no parameter 'foo'"),
    ({"grid": {"plant.m2": [-1.0]}}, "plant.m2 = -1.0: must be > 0"),
    ({"grid": {"controller.technique": ["tech3"]}}, "controller.technique = 'tech3': must be one of"),
    ({"grid": {"controller.Nu": [25]}}, "controller.Nu"),                     # Nu <= N2 = 20
    ({"grid": {"controller.Nu": 2.5}}, "controller.Nu = 2.5: must be an integer"),
    ({"grid": {"plant.saturate": {"scale": [2.0]}}}, "scale applies to the plant's arm parameters only"),
    ({"grid": {"plant.m2": {"scale": [0.0]}}}, "scale = 0.0: must be a number > 0"),
    ({"grid": {"wheel.m2": [1.0]}}, "wheel.m2: unknown name"),
    ({"grid": {"reference": [{"kind": "triangle"}]}}, "reference kind = 'triangle'"),
    ({"master": "parallel"}, "master = 'parallel': must be one of"),
    ({"stop_time": -1}, "stop_time = -1: must be a number > 0"),
    ({"grids": {}}, "grids: unknown key (did you mean grid?)"),
    ({"grid": {"controller.lamda": [1e-3]}}, "FLMPCController has no parameter 'lamda' (did you mean lambda?)"),
    ({"grid": {"plant.tau_max": [150.0]}}, "no parameter 'tau_max' (did you mean tau_max[1], tau_max[2]?)"),
    ({"grid": {"contoller.Nu": [2]}}, "contoller.Nu: unknown name (did you mean controller?)"),
    ({"random": {"samples": 2, "controller.lambda": {"uniform": [0, 1]}}}, "seed = None"),
    ({"random": {"samples": 2, "seed": 1, "controller.lambda": {"normal": [0, 1]}}}, "must be one of {uniform"),
])
def test_spec_errors_are_one_line(data, message):
    with pytest.raises(UserError) as error:
        spec_from_dict(data, Path("s.toml"))
    text = str(error.value)
    assert message in text and "\n" not in text and text.startswith("sweep spec s.toml: ")


def test_cli_spec_error_before_anything_runs(fmu_dir, tmp_path):
    spec = write_spec(tmp_path, '[grid]\n"controller.lambda" = [1e-4, -1.0]\n')
    result = twolink("sweep", str(spec), "--out", str(tmp_path / "out"), "--fmu-dir", str(fmu_dir))
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "controller.lambda = -1.0: must be >= 0" in result.stderr
    assert not (tmp_path / "out").exists()


# --- running ----------------------------------------------------------------------------------

def sweep_args(spec, out, fmu_dir, *more):
    return [sys.executable, "-m", "orchestrator.cli", "sweep", str(spec), "--out", str(out),
            "--fmu-dir", str(fmu_dir), *more]


def results(out: Path) -> pd.DataFrame:
    frame = pd.read_csv(out / "results.csv", dtype={"point": str})
    return frame.sort_values("point").reset_index(drop=True)


@pytest.fixture(scope="module")
def local_small(fmu_dir, tmp_path_factory):
    """examples/sweep-small.toml run locally with two workers."""
    out = tmp_path_factory.mktemp("small-local")
    done = subprocess.run(sweep_args(SMALL, out, fmu_dir, "--workers", "2"), capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    (out.parent / "small-local.stderr").write_text(done.stderr)
    return out


def test_a_sweep_without_a_terminal_prints_progress_lines(local_small):
    lines = (local_small.parent / "small-local.stderr").read_text().splitlines()
    assert [line.split(" points")[0] for line in lines] == [f"sweep: {n}/8" for n in range(1, 9)]  # every 10 %
    assert all(", 0 failed, " in line and " points/s, about " in line for line in lines)


def test_local_sweep_writes_table_parquet_and_spec(local_small):
    frame = results(local_small)
    assert len(frame) == 8 and (frame["status"] == "ok").all()
    assert frame["point"].is_unique
    assert (frame["iae_q1"] > 0).all() and (frame["max_abs_tau1"] <= 200 + 1e-9).all()
    parquet = pd.read_parquet(local_small / "results.parquet").sort_values("point").reset_index(drop=True)
    pd.testing.assert_frame_equal(parquet, frame, check_dtype=False)
    assert (local_small / "spec.toml").read_text() == SMALL.read_text()


def test_killed_sweep_resumes_without_loss_or_duplicates(fmu_dir, local_small, tmp_path):
    out = tmp_path / "out"
    scratch = tmp_path / "tmp"  # SIGKILL leaves the sweep's temporary FMU copies: here, not in /tmp
    scratch.mkdir()
    process = subprocess.Popen(sweep_args(SMALL, out, fmu_dir, "--workers", "1"), cwd=ROOT,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
                               env={**os.environ, "TMPDIR": str(scratch)})
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            if (out / "results.csv").exists() and len((out / "results.csv").read_text().splitlines()) >= 3:
                break
            time.sleep(0.05)
    finally:
        os.killpg(process.pid, signal.SIGKILL)  # the sweep and its runner, mid-sweep
        process.wait()
    first = (out / "results.csv").read_text()
    finished = len(first.splitlines()) - 1
    assert 2 <= finished < 8 and first.endswith("\n")
    rerun = subprocess.run(sweep_args(SMALL, out, fmu_dir, "--workers", "2"), capture_output=True, text=True,
                           timeout=120, cwd=ROOT)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{finished} already done" in rerun.stdout
    assert f"already holds {finished} of the 8 points: skipping them, running {8 - finished}" in rerun.stderr
    text = (out / "results.csv").read_text()
    assert text.startswith(first)  # nothing finished was lost or rewritten
    frame = results(out)
    assert len(frame) == 8 and frame["point"].is_unique
    same = [c for c in frame.columns if c not in TIMING_COLUMNS]
    pd.testing.assert_frame_equal(frame[same], results(local_small)[same])


def test_failing_points_are_recorded_not_fatal(fmu_dir, tmp_path):
    # Ts = 0.015 is a valid setting the 10 ms master cannot run; scipy's DOP853 at rtol 1e-13 (about 0.5 ms a
    # step, 50x rk8) overruns the time-out over 30 s, rk8 takes about 0.3 s
    spec = write_spec(tmp_path, 'stop_time = 30.0\ntimeout = 1.0\n[grid]\n"plant.integrator" = ["dop853", "rk8"]\n'
                                '"plant.rtol" = [1e-13]\n"plant.atol" = [1e-14]\n"controller.Ts" = [0.01, 0.015]\n')
    out = tmp_path / "out"
    done = subprocess.run(sweep_args(spec, out, fmu_dir, "--workers", "1"), capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    frame = pd.read_csv(out / "results.csv")
    status = {(row["plant.integrator"], row["controller.Ts"]): row["status"] for _, row in frame.iterrows()}
    assert status[("dop853", 0.01)] == "timeout: no result after 1 s"
    assert "does not divide the sampling time Ts = 0.015" in status[("rk8", 0.015)]
    assert "does not divide" in status[("dop853", 0.015)]
    assert status[("rk8", 0.01)] == "ok"  # after a runner was killed for its time-out, the next one ran it
    assert "4 points, 0 already done, 1 ok, 3 failed" in done.stdout


# --- Dask ---------------------------------------------------------------------------------------

def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def dask_cluster(tmp_path, workers: int):
    """A Dask scheduler and `workers` single-thread workers on 127.0.0.1: (address, scheduler process)."""
    pytest.importorskip("distributed")
    dask = str(Path(sys.executable).parent / "dask")
    address = f"tcp://127.0.0.1:{free_port()}"
    env = {**os.environ, "TMPDIR": str(tmp_path)}  # where the workers write the shipped FMUs
    started = []

    def start(*args):
        started.append(subprocess.Popen([dask, *args], env=env, cwd=tmp_path, stdout=subprocess.DEVNULL,
                                        stderr=open(tmp_path / f"dask-{len(started)}.log", "w"),
                                        start_new_session=True))

    try:
        start("scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1], "--no-dashboard")
        for _ in range(workers):
            start("worker", address, "--host", "127.0.0.1", "--nthreads", "1", "--no-dashboard", "--no-nanny")
        from distributed import Client
        with Client(address, timeout=60) as client:
            client.wait_for_workers(workers, timeout=60)
        yield address, started[0]
    finally:
        for process in started:
            try:
                os.killpg(process.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        for process in started:
            try:
                process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()


def test_dask_cluster_equals_local_run(fmu_dir, local_small, tmp_path):
    with dask_cluster(tmp_path, 2) as (address, _):
        out = tmp_path / "out"
        done = subprocess.run(sweep_args(SMALL, out, fmu_dir, "--scheduler", address), capture_output=True,
                              text=True, timeout=180, cwd=ROOT)
        assert done.returncode == 0, done.stderr
    frame, local = results(out), results(local_small)
    assert (frame["status"] == "ok").all()
    same = [c for c in frame.columns if c not in TIMING_COLUMNS]
    pd.testing.assert_frame_equal(frame[same], local[same])


def test_points_a_lost_scheduler_did_not_run_are_left_for_a_rerun(fmu_dir, tmp_path):
    spec = write_spec(tmp_path, 'stop_time = 4.0\n[grid]\n"controller.lambda" = [1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 0.1]\n')
    out = tmp_path / "out"
    with dask_cluster(tmp_path, 1) as (address, scheduler):
        sweep = subprocess.Popen(sweep_args(spec, out, fmu_dir, "--scheduler", address), cwd=ROOT, text=True,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (
                (out / "results.csv").exists() and len((out / "results.csv").read_text().splitlines()) >= 2):
            time.sleep(0.05)
        os.killpg(scheduler.pid, signal.SIGKILL)  # the scheduler, mid-sweep
        stdout, stderr = sweep.communicate(timeout=120)
    frame = pd.read_csv(out / "results.csv")
    assert sweep.returncode == 1, stderr
    assert 1 <= len(frame) < 6 and (frame["status"] == "ok").all()  # no point recorded as failed by the loss
    assert f"twolink sweep: {6 - len(frame)} points did not run (" in stderr and "rerun the same command" in stderr


def test_plot_sweep_ratio_against_a_baseline(local_small, tmp_path):
    result = twolink("plot-sweep", str(local_small), "--x", "controller.lambda", "--y", "plant.m2.scale",
                     "--metric", "iae", "--where", "controller.technique=variable",
                     "--baseline", "controller.technique=tech1", "--out", str(tmp_path / "ratio.png"),
                     "--table", str(tmp_path / "cells.csv"))
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "ratio.png").stat().st_size > 0
    cells, frame = pd.read_csv(tmp_path / "cells.csv"), results(local_small)
    frame["iae"] = frame["iae_q1"] + frame["iae_q2"]
    by = frame.set_index(["controller.technique", "controller.lambda", "plant.m2.scale"])["iae"]
    for _, cell in cells.iterrows():
        key = (cell["controller.lambda"], cell["plant.m2.scale"])
        assert cell["value"] == pytest.approx(by[("variable", *key)] / by[("tech1", *key)], rel=1e-5)
    assert len(cells) == 4 and (cells["failed"] == 0).all()


@pytest.mark.parametrize("args, message", [
    (["--out", "/nonexistent/p.png"], "figure file /nonexistent/p.png: folder /nonexistent does not exist"),
    (["--table", "/nonexistent/t.csv"], "table file /nonexistent/t.csv: folder /nonexistent does not exist"),
])
def test_plot_sweep_checks_its_outputs_before_drawing(local_small, tmp_path, args, message):
    result = twolink("plot-sweep", str(local_small), "--x", "controller.lambda", "--y", "plant.m2.scale",
                     "--metric", "iae", *args)
    assert result.returncode == 2 and message in result.stderr and "Traceback" not in result.stderr
    assert not list(local_small.glob("plot-*.png"))


@pytest.mark.parametrize("workers", ["0", "-1", "two"])
def test_sweep_refuses_a_worker_count_below_one(tmp_path, workers):
    result = twolink("sweep", str(SMALL), "--out", str(tmp_path / "out"), "--workers", workers)
    assert result.returncode == 2 and f"argument --workers: '{workers}': must be a whole number >= 1" in result.stderr
    assert not (tmp_path / "out").exists()


def test_the_python_api_sweeps_and_resumes_like_the_command(fmu_dir, local_small, tmp_path):
    import shutil

    import orchestrator

    out = tmp_path / "small"
    shutil.copytree(local_small, out)
    (out / "results.csv").write_text("".join((local_small / "results.csv").read_text().splitlines(True)[:-2]))
    frame = orchestrator.sweep(SMALL, out, fmu_dir, workers=1)  # the two points removed run again
    frame = frame.sort_values("point").reset_index(drop=True)
    same = [c for c in frame.columns if c not in TIMING_COLUMNS]
    pd.testing.assert_frame_equal(frame[same], results(local_small)[same])


REUSE_CHECK = """
import json, sys
from pathlib import Path
from orchestrator.studies.sweep.worker import METRIC_COLUMNS, TIMING_COLUMNS, PointRunner
requests = json.loads(sys.argv[2])
reused = PointRunner(Path(sys.argv[1]))
rows = [reused.run(request) for request in requests]
fresh = []
for request in requests:
    runner = PointRunner(Path(sys.argv[1]))  # a new loop for this point alone
    fresh.append(runner.run(request))
    runner.close()
kept = [c for c in METRIC_COLUMNS if c not in TIMING_COLUMNS]
print(json.dumps([[{c: row[c] for c in kept} for row in rows], [{c: row[c] for c in kept} for row in fresh]]))
"""


def test_a_reset_loop_gives_each_point_what_fresh_instances_give(fmu_dir):
    # the previous point's settings, state and failure must not reach the next one
    requests = [{"controller": c, "plant": p, "master": "gauss-seidel", "stop_time": 1.0} for c, p in (
        ({"technique": "tech1", "tail": "hold", "lambda": 1e-4}, {"m2": 6.0}), ({}, {}),
        ({"technique": "variable", "reference": "sine", "Nu": 5}, {"I2": 0.5}),
        ({"Ts": 0.015}, {}), ({}, {"saturate": False, "qd_start[1]": 1e150}), ({}, {}))]
    done = subprocess.run([sys.executable, "-c", REUSE_CHECK, str(fmu_dir), json.dumps(requests)],
                          capture_output=True, text=True, timeout=300, env={**os.environ, "TMPDIR": "/dev/shm"})
    assert done.returncode == 0, done.stderr
    reused, fresh = json.loads(done.stdout.splitlines()[-1])
    assert reused == fresh  # bit for bit (NaN, the metrics of a failed point, equal as JSON's NaN)
    assert [row["status"] == "ok" for row in reused] == [True, True, True, False, False, True], reused
