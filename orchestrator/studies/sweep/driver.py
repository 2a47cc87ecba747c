"""`twolink sweep SPEC --out DIR`: the points of a SPEC (orchestrator.studies.sweep.spec), each one closed loop
through both FMUs, run by a local process pool or on a Dask cluster, into one result table.

Results: DIR/results.csv, a row per point: `point` (the key of its settings), the settings columns, the
metrics of `compare` (orchestrator.studies.metrics.summary), the controller's step-time median and p99, the
per-point overhead `setup_s` (the point's system description, FMU extraction, instantiation,
initialization and freeing: all but the co-simulation steps) and the point's wall time, the `worker` that ran it, and `status`
("ok", or the one-line reason the point failed: an FMU error, "timeout: ...", "runner died: ...").
DIR/results.parquet holds the same table; DIR/spec.toml is the SPEC as run.

Resumable and crash-safe: each finished point is appended to results.csv as one complete line in a
single write(2) (O_APPEND), so a crash or Ctrl-C never loses a finished point nor leaves half a row
(a line torn by a power cut, the only way to get one, is cut off on the next run). A rerun with the
same SPEC and --out skips every point already in results.csv (by its key), failed ones included
(delete their rows to run them again). results.parquet is rewritten from the CSV (to a temporary file,
then renamed) every 30 s, at the end and on Ctrl-C or SIGTERM.

Where points run: runner processes (orchestrator.studies.sweep.worker), each loading the FMUs once and running
many points; a runner that overruns the SPEC's per-point `timeout` is killed and replaced.
- Local (default): `--workers N` runners (default: the CPU count) driven by this process. The FMUs of
  --fmu-dir are copied first to a private folder, so rebuilding them mid-sweep cannot reach a live runner.
- Dask (`--scheduler ADDRESS`, e.g. tcp://10.0.0.5:8786): the FMUs are *shipped*: read here, scattered
  to every worker once (broadcast), written on each worker host under its temporary folder by their
  SHA-256, no shared file system needed. Each Dask worker thread keeps one runner for those FMUs (a
  changed FMU gets a new runner). The workers need this project installed in their environment (same
  version, e.g. `pip install -e '.[cluster]'`); start them with `dask worker ADDRESS --nthreads 1`,
  one process a core (`--nworkers N`).
A progress bar (done, failed, time left) is drawn only when stderr is a terminal.
"""
from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from orchestrator.errors import UserError
from orchestrator.studies.sweep.worker import METRIC_COLUMNS, SCRATCH_PREFIX, failed_row

RESULTS_CSV, RESULTS_PARQUET, SPEC_COPY = "results.csv", "results.parquet", "spec.toml"
READY_TIMEOUT = 120.0  # s for a runner to start (import, load the FMUs)
PARQUET_EVERY = 30.0   # s between rewrites of results.parquet


def runner_tmpdir(base: str | None = None) -> str:
    """A private folder for a runner's FMU extractions: under `base`, else on tmpfs if there is one (fast rmdir)."""
    if base is None and os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK):
        base = "/dev/shm"
    return tempfile.mkdtemp(prefix=SCRATCH_PREFIX, dir=base)


class Runner:
    """A runner process (orchestrator.studies.sweep.worker) for the FMUs in `fmu_dir`; started on first use.

    `scratch_base`: where its TMPDIR goes (default: /dev/shm if there is one, else the temporary folder).
    """

    def __init__(self, fmu_dir: Path, stderr=None, scratch_base: str | None = None):
        self.fmu_dir, self.stderr, self.scratch_base = Path(fmu_dir), stderr, scratch_base
        self.process: Any = None  # the runner's subprocess.Popen, with pipes
        self.tmpdir = None
        self._lock = threading.Lock()  # stop() may come from another thread (an interrupted sweep)

    def _start(self):
        self.tmpdir = runner_tmpdir(self.scratch_base)
        env = {**os.environ, "TMPDIR": self.tmpdir}
        self.process = subprocess.Popen([sys.executable, "-m", "orchestrator.studies.sweep.worker", str(self.fmu_dir)],
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.stderr,
                                        env=env, start_new_session=True)
        ready = self._read(READY_TIMEOUT)
        if not (isinstance(ready, dict) and "ready" in ready):
            reason = self._death()
            raise RuntimeError(f"runner did not start: {reason}")

    def _read(self, timeout: float):
        """The next JSON line from the runner, or None at time-out or end of output."""
        readable, _, _ = select.select([self.process.stdout], [], [], timeout)
        if not readable:
            return None
        line = self.process.stdout.readline()
        return json.loads(line) if line else None

    def _death(self) -> str:
        code = self.process.poll()
        self.stop()
        return "still running" if code is None else f"exit status {code}"

    def run(self, request: dict, timeout: float) -> dict:
        """The result row of one point; a time-out or a dead runner is the point's status."""
        start = time.perf_counter()
        try:
            if self.process is None or self.process.poll() is not None:
                self._start()
            self.process.stdin.write((json.dumps(request) + "\n").encode())
            self.process.stdin.flush()
            row = self._read(timeout)
        except (OSError, RuntimeError, ValueError) as error:
            self.stop()
            return failed_row(f"runner failed: {error}", time.perf_counter() - start)
        if row is None:
            running = self.process.poll() is None
            reason = self._death()
            status = f"timeout: no result after {timeout:g} s" if running else f"runner died ({reason})"
            return failed_row(status, time.perf_counter() - start)
        return row

    def stop(self):
        """Kill the runner process (if any) and remove its folder."""
        with self._lock:
            process, self.process = self.process, None
            tmpdir, self.tmpdir = self.tmpdir, None
        if process is not None:
            if process.poll() is None:
                process.kill()
            process.wait()
            for stream in (process.stdin, process.stdout):
                try:
                    stream.close()
                except OSError:
                    pass
        if tmpdir:
            shutil.rmtree(tmpdir, ignore_errors=True)


class ResultTable:
    """DIR/results.csv, appended one whole line per point; the keys of the points it already holds."""

    def __init__(self, out_dir: Path, settings_columns: tuple[str, ...]):
        self.path = out_dir / RESULTS_CSV
        self.settings_columns = settings_columns
        self.columns = ["point", *settings_columns, *METRIC_COLUMNS]
        self.done: set[str] = set()
        if self.path.exists() and self.path.stat().st_size:
            self._resume()
        else:
            self._append(self.columns)

    def _resume(self):
        data = self.path.read_bytes()
        if not data.endswith(b"\n"):  # a line torn by a power cut: cut it off
            with open(self.path, "r+b") as f:
                f.truncate(data.rfind(b"\n") + 1)
            data = data[:data.rfind(b"\n") + 1]
        rows = list(csv.reader(io.StringIO(data.decode())))
        if not rows or rows[0] != self.columns:
            raise UserError(f"{self.path}: its columns are not those of this SPEC (another sweep?): "
                            "use another --out")
        self.done = {row[0] for row in rows[1:]}

    def _append(self, values: list):
        buffer = io.StringIO()
        csv.writer(buffer, lineterminator="\n").writerow(values)
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, buffer.getvalue().encode())  # one write: the whole line or nothing
        finally:
            os.close(fd)

    def add(self, point, row: dict):
        self._append([point.key] + [point.settings[c] for c in self.settings_columns]
                     + [row.get(c) for c in METRIC_COLUMNS])
        self.done.add(point.key)

    def write_parquet(self):
        from orchestrator.cosim.outputs import atomic_output

        frame = read_results(self.path.parent)
        with atomic_output(self.path.parent / RESULTS_PARQUET) as tmp:
            frame.to_parquet(tmp, index=False)


def read_results(out_dir: Path):
    """The result table of a sweep folder as a DataFrame (text columns kept as text)."""
    import pandas as pd

    path = Path(out_dir) / RESULTS_CSV
    if not path.is_file():
        raise UserError(f"{path}: not found (no sweep in {out_dir}?)")
    return pd.read_csv(path, dtype={"point": str, "status": str, "worker": str})


def fmu_snapshot(fmu_dir: Path) -> tuple[Path, dict[str, bytes]]:
    """The FMU files of `fmu_dir`, checked, and their contents."""
    from orchestrator.cosim.files import checked_fmu
    from orchestrator.registry import MODELS

    blobs = {}
    for model in MODELS.values():
        checked_fmu(fmu_dir / model.fmu, model.name)
        blobs[model.fmu] = (fmu_dir / model.fmu).read_bytes()
    return fmu_dir, blobs


def write_fmus(blobs: dict[str, bytes], base: str | None = None) -> Path:
    """The FMUs `blobs` in a folder named by their hash under `base` (the temp folder), written once."""
    digest = hashlib.sha256(b"".join(hashlib.sha256(blobs[n]).digest() for n in sorted(blobs))).hexdigest()[:20]
    folder = Path(base or tempfile.gettempdir()) / f"twolink-fmus-{digest}"
    if not all((folder / name).is_file() for name in blobs):
        staging = Path(tempfile.mkdtemp(prefix=".twolink-fmus-", dir=folder.parent))
        for name, data in blobs.items():
            (staging / name).write_bytes(data)
        try:
            os.rename(staging, folder)
        except OSError:  # another process was first: theirs is as good
            shutil.rmtree(staging, ignore_errors=True)
    return folder


def run_local(points, fmu_dir: Path, workers: int, timeout: float, on_row, log):
    """Runs `points` on `workers` runners (threads driving processes); on_row(point, row) in this thread."""
    import queue

    todo: queue.Queue = queue.Queue()
    results: queue.Queue = queue.Queue()
    for point in points:
        todo.put(point)
    runners = [Runner(fmu_dir, log) for _ in range(max(1, min(workers, len(points))))]
    stop = threading.Event()

    def drive(runner):
        while not stop.is_set():
            try:
                point = todo.get_nowait()
            except queue.Empty:
                break
            try:
                row = runner.run(point.request(), timeout)
            except Exception as error:  # stopped under our feet (Ctrl-C), or a bug: the point's status
                row = failed_row(f"runner failed: {type(error).__name__}: {error}")
            results.put((point, row))
        runner.stop()

    threads = [threading.Thread(target=drive, args=(r,), daemon=True) for r in runners]
    for t in threads:
        t.start()
    try:
        for _ in range(len(points)):
            on_row(*results.get())
    finally:
        stop.set()
        for runner in runners:
            runner.stop()  # an interrupted sweep: kill what is running now
        for t in threads:
            t.join(timeout=10)


# Runners of this Dask worker process: {(thread, FMU folder): Runner}
_DASK_RUNNERS: dict = {}
_DASK_LOCK = threading.Lock()


def dask_point(request: dict, blobs: dict[str, bytes], timeout: float) -> dict:
    """A Dask task: one point on this worker's runner for the FMUs `blobs` (written here once)."""
    with _DASK_LOCK:
        folder = write_fmus(blobs)
        key = (threading.get_ident(), str(folder))
        if key not in _DASK_RUNNERS:
            _DASK_RUNNERS[key] = Runner(folder)
        runner = _DASK_RUNNERS[key]
    return runner.run(request, timeout)


def run_dask(points, blobs: dict[str, bytes], scheduler: str, timeout: float, on_row):
    """Runs `points` on the Dask cluster at `scheduler`; on_row(point, row) as they finish."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise UserError("--scheduler needs dask.distributed: pip install -e '.[cluster]'") from None
    try:
        client = Client(scheduler, timeout=30)
    except (OSError, TimeoutError) as error:
        raise UserError(f"--scheduler {scheduler}: cannot connect ({error})") from None
    with client:
        shipped = client.scatter(blobs, broadcast=True)
        by_future = {client.submit(dask_point, point.request(), shipped, timeout, pure=False,
                                   key=f"twolink-point-{point.key}-{os.getpid()}-{time.time_ns()}"): point
                     for point in points}
        try:
            for future in as_completed(by_future):
                point = by_future[future]
                try:
                    row = future.result()
                except Exception as error:  # the task failed on the cluster (a lost worker, ...)
                    row = failed_row(f"dask: {type(error).__name__}: {error}")
                on_row(point, row)
        finally:
            client.cancel(list(by_future))


def run_sweep(spec_path: Path, out_dir: Path, fmu_dir: Path, workers: int | None = None,
              scheduler: str | None = None, progress: bool | None = None) -> dict:
    """Runs the points of the SPEC not yet in out_dir/results.csv; returns counts of the run."""
    from orchestrator.cosim.outputs import atomic_output
    from orchestrator.studies.sweep.spec import load_spec

    spec = load_spec(spec_path)
    _, blobs = fmu_snapshot(Path(fmu_dir))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    table = ResultTable(out_dir, spec.columns)
    with atomic_output(out_dir / SPEC_COPY) as tmp:
        Path(tmp).write_text(spec.text)
    points = [p for p in spec.points if p.key not in table.done]
    counts = {"points": len(spec.points), "skipped": len(spec.points) - len(points), "ok": 0, "failed": 0}
    show = sys.stderr.isatty() if progress is None else progress
    from tqdm import tqdm
    bar = tqdm(total=len(points), desc="sweep", unit="point", disable=not show, file=sys.stderr)
    last_parquet = [time.monotonic()]

    def on_row(point, row):
        table.add(point, row)
        counts["ok" if row["status"] == "ok" else "failed"] += 1
        bar.set_postfix(failed=counts["failed"], refresh=False)
        bar.update()
        if time.monotonic() - last_parquet[0] > PARQUET_EVERY:
            table.write_parquet()
            last_parquet[0] = time.monotonic()

    try:
        if points and scheduler:
            run_dask(points, blobs, scheduler, spec.timeout, on_row)
        elif points:
            with tempfile.TemporaryDirectory(prefix="twolink-sweep-fmus-") as private, \
                    open(out_dir / "runners.log", "ab") as log:
                run_local(points, write_fmus(blobs, private), workers or os.cpu_count() or 1, spec.timeout,
                          on_row, log)
    finally:
        bar.close()
        table.write_parquet()
    return counts
