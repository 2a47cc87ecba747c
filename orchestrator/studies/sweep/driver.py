"""`twolink sweep SPEC --out DIR`: the points of a SPEC (orchestrator.studies.sweep.spec), each one closed loop
through both FMUs, run by a local process pool or on a Dask cluster, into one result table.

Results: DIR/results.csv, a row per point: `point` (the key of its settings), the settings columns, the
metrics of `compare` (orchestrator.studies.metrics.summary), the controller's step-time median and p99, the
per-point overhead `setup_s` (the point's system description, resetting or loading the loop, initialization:
all but the co-simulation steps) and the point's wall time, the `worker` that ran it, and `status`
("ok", or the one-line reason the point failed: an FMU error, "timeout: ...", "runner died: ...").
DIR/results.parquet holds the same table; DIR/spec.toml is the SPEC as run, DIR/spec.sha256 its key.

Resumable and crash-safe: each finished point is appended to results.csv as one complete line in a
single checked write(2) (O_APPEND; a short write, a full disk, is cut back and ends the sweep in one
line), so a crash, Ctrl-C or a full disk never loses a finished point nor leaves half a row (a line
torn by a power cut is cut off on the next run). A rerun with the same SPEC and --out skips every point
already in results.csv (by its key), failed ones included (delete their rows to run them again); a DIR
of another SPEC, or a results.csv no sweep wrote, is refused before anything in it changes, and
DIR/.twolink-sweep.lock keeps a second sweep out. Points a lost Dask cluster did not run are not
recorded: the counts say how many. results.parquet is rewritten from the CSV (to a temporary file,
then renamed) every 30 s, at the end and on Ctrl-C or SIGTERM.

Where points run: runner processes (orchestrator.studies.sweep.worker), each loading the FMUs once and running
many points; a runner that overruns the SPEC's per-point `timeout` is killed and replaced.
- Local (default): `--workers N` runners (default and at most: one a core, as many as the memory holds)
  driven by this process. The FMUs of --fmu-dir are copied first to a private folder, so rebuilding them
  mid-sweep cannot reach a live runner; the runners start on them before the SPEC is checked.
- Dask (`--scheduler tcp://HOST:PORT`, e.g. tcp://10.0.0.5:8786; the scheduler must answer within the
  connect time-out before anything is written): the FMUs are *shipped*: read here, scattered
  to every worker once (broadcast), written on each worker host under its temporary folder by their
  SHA-256, no shared file system needed. Each Dask worker thread keeps one runner for those FMUs (a
  changed FMU gets a new runner). The workers need this project installed in their environment (same
  version, e.g. `pip install -e '.[cluster]'`); start them with `dask worker ADDRESS --nthreads 1`,
  one process a core (`--nworkers N`).
Progress (done, failed, rate, time left): a bar when stderr is a terminal, else a line every 10 % or 30 s.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import os
import select
import shutil
import socket
import stat
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from orchestrator.cosim.resources import available_memory, usable_cores
from orchestrator.errors import UserError
from orchestrator.studies.sweep.progress import Progress
from orchestrator.studies.sweep.store import RUNNERS_LOG, ResultTable
from orchestrator.studies.sweep.worker import SCRATCH_PREFIX, failed_row, one_line

READY_TIMEOUT = 120.0  # s for a runner to start (import, load the FMUs)
PARQUET_EVERY = 30.0   # s between rewrites of results.parquet
MAX_POINTS = 100_000   # a SPEC of more points is refused unless the caller allows more (--max-points)
CONNECT_TIMEOUT = 5.0  # s for a Dask scheduler to answer (--connect-timeout)
MAX_CONNECT_TIMEOUT = 3600.0  # s: the socket's time-out must fit the platform's time_t (1e308 overflowed)
RUNNER_MEMORY = 150e6  # bytes a runner takes, about (resident: the interpreter, numpy, FMPy, both FMUs)
PRIVATE_PREFIX = "twolink-sweep-fmus-"  # the FMU copies of a local sweep
FOLDER_LOCK = ".twolink-alive"  # in a sweep's private folders: locked while the process that made them lives


def runner_tmpdir(base: str | None = None) -> tuple[str, int]:
    """A private folder for a runner's FMU extractions, under `base`, else on tmpfs if there is one (fast rmdir),
    and the descriptor of its lock (locked_folder)."""
    if base is None and os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK):
        base = "/dev/shm"
    return locked_folder(SCRATCH_PREFIX, base)


def locked_folder(prefix: str, base: str | None = None) -> tuple[str, int]:
    """A new private folder under `base` (the temporary folder) and the descriptor of the lock on its file
    FOLDER_LOCK, which this process holds until it closes it or ends, however it ends (fcntl.flock: no PID,
    which another PID namespace sharing the folder could reuse). The lock file is locked before it takes its
    name: a folder whose FOLDER_LOCK can be locked is one whose maker is gone (remove_stale_folders)."""
    import fcntl

    folder = tempfile.mkdtemp(prefix=prefix, dir=base)
    fd, held = tempfile.mkstemp(dir=folder)
    fcntl.flock(fd, fcntl.LOCK_EX)
    os.rename(held, os.path.join(folder, FOLDER_LOCK))
    return folder, fd


def remove_stale_folders():
    """Removes the FMU copies and runner folders of sweeps whose process is gone (killed: kill -9, a crash): a
    folder of this user's whose FOLDER_LOCK nobody holds. Anything else is left alone: another user's folders,
    links, folders without a lock (of older versions, or made an instant ago)."""
    for base in {tempfile.gettempdir(), "/dev/shm"}:
        try:
            entries = list(os.scandir(base))
        except OSError:
            continue
        for entry in entries:
            if entry.name.startswith((PRIVATE_PREFIX, SCRATCH_PREFIX)):
                lock = _lock_of_dead_folder(entry)
                if lock is not None:
                    shutil.rmtree(entry.path, ignore_errors=True)
                    os.close(lock)


def _lock_of_dead_folder(entry: os.DirEntry) -> int | None:
    """The descriptor of the lock of `entry`, taken, if it is a folder of this user's (not a link) whose maker
    is gone; else None."""
    import fcntl

    try:
        if not entry.is_dir(follow_symlinks=False) or entry.stat(follow_symlinks=False).st_uid != os.geteuid():
            return None
        fd = os.open(os.path.join(entry.path, FOLDER_LOCK), os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:
        return None
    try:
        status = os.fstat(fd)
        if stat.S_ISREG(status.st_mode) and status.st_uid == os.geteuid():
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return fd
    except OSError:
        pass  # held: its maker lives
    os.close(fd)
    return None


class Runner:
    """A runner process (orchestrator.studies.sweep.worker) for the FMUs in `fmu_dir`; started on first use.

    `scratch_base`: where its TMPDIR goes (default: /dev/shm if there is one, else the temporary folder).
    """

    def __init__(self, fmu_dir: Path, stderr=None, scratch_base: str | None = None):
        self.fmu_dir, self.stderr, self.scratch_base = Path(fmu_dir), stderr, scratch_base
        self.process: Any = None  # the runner's subprocess.Popen, with pipes
        self.tmpdir: str | None = None
        self._tmpdir_lock: int | None = None
        self.ready = False
        self._lock = threading.Lock()  # stop() may come from another thread (an interrupted sweep)

    def launch(self):
        """Starts the runner process without waiting for it: it imports and loads the FMUs meanwhile."""
        self.stop()  # a runner that died: its folder and lock go before a new one is made
        self.tmpdir, self._tmpdir_lock = runner_tmpdir(self.scratch_base)
        # One BLAS thread unless the user chose: a runner computes one point at a time, one a core, and
        # OpenBLAS's own pool costs 0.1 s of CPU at numpy's import (its threads spin), taken from the others.
        env = {"OPENBLAS_NUM_THREADS": "1", **os.environ, "TMPDIR": self.tmpdir}
        self.process = subprocess.Popen([sys.executable, "-m", "orchestrator.studies.sweep.worker", str(self.fmu_dir)],
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.stderr,
                                        env=env, start_new_session=True)
        self.ready = False

    def _start(self):
        if self.process is None or self.process.poll() is not None:
            self.launch()
        ready = self._read(READY_TIMEOUT)
        if not (isinstance(ready, dict) and "ready" in ready):
            reason = self._death()
            raise RuntimeError(f"runner did not start: {reason}")
        self.ready = True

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
            if not self.ready or self.process is None or self.process.poll() is not None:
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
            lock, self._tmpdir_lock = self._tmpdir_lock, None
            self.ready = False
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
        if lock is not None:
            os.close(lock)


def fmu_blobs(fmu_dir: Path) -> dict[str, bytes]:
    """The contents of the FMU files of `fmu_dir` (read only: check_fmus checks them); a missing or unreadable
    one is checked at once, for its one-line error."""
    from orchestrator.cosim.files import MAX_FMU_SIZE, read_bounded
    from orchestrator.registry import MODELS

    try:
        return {model.fmu: read_bounded(fmu_dir / model.fmu, "FMU file", MAX_FMU_SIZE, "an FMU file")
                for model in MODELS.values()}
    except UserError:
        check_fmus(fmu_dir)  # the error of a missing FMU says to build it
        raise


def check_fmus(fmu_dir: Path):
    """A one-line UserError unless `fmu_dir` holds the two FMUs, readable, of their models."""
    from orchestrator.cosim.files import checked_fmu
    from orchestrator.registry import MODELS

    for model in MODELS.values():
        checked_fmu(fmu_dir / model.fmu, model.name)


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


def run_local(points, runners: list[Runner], timeout: float, on_row):
    """Runs `points` on `runners` (threads driving processes); on_row(point, row) in this thread."""
    import queue

    todo: queue.Queue = queue.Queue()
    results: queue.Queue = queue.Queue()
    for point in points:
        todo.put(point)
    for runner in runners[len(points):]:  # more runners than points
        runner.stop()
    runners = runners[:len(points)]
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


def scheduler_address(address: str) -> tuple[str, int]:
    """(host, port) of a --scheduler address tcp://HOST:PORT; a one-line UserError for anything else."""
    scheme, separator, rest = address.partition("://")
    host, colon, port = rest.rpartition(":")
    host = host.removeprefix("[").removesuffix("]")
    if scheme != "tcp" or not separator or not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise UserError(f"--scheduler {address!r}: must be tcp://HOST:PORT, a Dask scheduler's address "
                        "(e.g. tcp://10.0.0.5:8786)")
    return host, int(port)


def probe_scheduler(address: str, timeout: float):
    """A UserError (one line) unless a Dask scheduler answers at `address` within `timeout` s.

    A Dask endpoint sends its handshake (msgpack, naming its pickle protocol) as soon as a connection is
    accepted: a refused port fails at once, a port that accepts and stays silent (an HTTP server, ...)
    at the time-out, where distributed's own connect waits for ever."""
    host, port = scheduler_address(address)
    data = b""
    try:
        with socket.create_connection((host, port), timeout=timeout) as connection:
            deadline = time.monotonic() + timeout
            while b"pickle-protocol" not in data and time.monotonic() < deadline:
                connection.settimeout(max(deadline - time.monotonic(), 1e-3))
                chunk = connection.recv(4096)
                if not chunk:
                    break
                data += chunk
    except socket.timeout:
        pass
    except OSError as error:
        raise UserError(f"--scheduler {address}: cannot connect ({error.strerror or error})") from None
    if b"pickle-protocol" not in data:
        raise UserError(f"--scheduler {address}: no Dask scheduler answered within {timeout:g} s "
                        "(--connect-timeout)")


def dask_client(address: str, timeout: float):
    """A distributed.Client of the scheduler at `address`, connected within about `timeout` s."""
    try:
        from distributed import Client
    except ImportError:
        raise UserError("--scheduler needs dask.distributed: pip install -e '.[cluster]'") from None
    probe_scheduler(address, timeout)
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError) as error:
        raise UserError(f"--scheduler {address}: cannot connect ({error})") from None


def run_dask(points, blobs: dict[str, bytes], client, timeout: float, on_row) -> tuple[int, str]:
    """Runs `points` on the Dask cluster of `client`; on_row(point, row) as they finish.

    A point the cluster failed (its scheduler or worker lost, ...) is no result of the point: it is left
    unrecorded, so that a rerun runs it. Returns how many such points there were and the first reason.
    """
    from distributed import as_completed

    not_run, reason = 0, ""
    shipped = client.scatter(blobs, broadcast=True)
    by_future = {client.submit(dask_point, point.request(), shipped, timeout, pure=False,
                               key=f"twolink-point-{point.key}-{os.getpid()}-{time.time_ns()}"): point
                 for point in points}
    try:
        for future in as_completed(by_future):
            try:
                row = future.result()
            except Exception as error:  # dask_point returns every failure of the point itself
                not_run, reason = not_run + 1, reason or one_line(f"{type(error).__name__}: {error}")
                continue
            on_row(by_future[future], row)
    finally:
        try:
            client.cancel(list(by_future))
        except Exception:  # the scheduler is gone: nothing to cancel
            pass
    return not_run, reason


def runner_count(requested: int | None, say) -> int:
    """The local runners to start: `requested` (default: one a core), at most one a core and as many as
    the available memory holds (RUNNER_MEMORY each); a capped request is said in one line."""
    cores, memory = usable_cores(), available_memory()
    limit = cores if memory is None else min(cores, max(1, int(memory // RUNNER_MEMORY)))
    if requested and requested > limit:
        available = "memory unknown" if memory is None else f"{memory / 1e9:.1f} GB available"
        say(f"--workers {requested}: using {limit} ({cores} cores, {available}, "
            f"about {RUNNER_MEMORY / 1e6:.0f} MB a runner)")
    return max(1, min(requested or cores, limit))


def run_sweep(spec_path: Path, out_dir: Path, fmu_dir: Path, workers: int | None = None,
              scheduler: str | None = None, progress: bool | None = None, max_points: int | None = None,
              connect_timeout: float = CONNECT_TIMEOUT) -> dict:
    """Runs the points of the SPEC not yet in out_dir/results.csv; returns counts of the run.

    `progress`: None (default) a bar on a terminal and a line every 10 % or 30 s otherwise; True the bar;
    False nothing. The counts: points, skipped (already done), ok, failed, not_run (points a lost Dask
    cluster did not run: left for a rerun) and not_run_reason.
    """
    if scheduler:
        scheduler_address(scheduler)
    if not 0 < connect_timeout <= MAX_CONNECT_TIMEOUT:
        raise UserError(f"--connect-timeout {connect_timeout:g}: must be > 0 and at most {MAX_CONNECT_TIMEOUT:g} s")
    blobs = fmu_blobs(Path(fmu_dir))
    quiet = progress is False
    say = (lambda line: None) if quiet else (lambda line: print(f"sweep: {line}", file=sys.stderr, flush=True))
    with contextlib.ExitStack() as stack:
        # First the local runners, on copies of the FMUs: their start (imports, loading the FMUs) is most of
        # a sweep's start-up, and goes on while this process imports and checks everything else.
        runners, log = ([], None) if scheduler else _launched_runners(stack, blobs, workers, say)
        from orchestrator.cosim.outputs import checked_output_folder
        from orchestrator.studies.sweep.spec import load_spec

        check_fmus(Path(fmu_dir))
        out_dir = checked_output_folder(Path(out_dir), "sweep folder --out")
        spec = load_spec(spec_path, max_points or MAX_POINTS, say)
        client = stack.enter_context(dask_client(scheduler, connect_timeout)) if scheduler else None
        created = not out_dir.exists()
        try:
            out_dir.mkdir(exist_ok=True)
            table = ResultTable(out_dir, spec)
        except BaseException:
            if created:
                shutil.rmtree(out_dir, ignore_errors=True)
            raise
        stack.callback(table.close)
        if log is not None:
            stack.callback(_keep_log, log, out_dir / RUNNERS_LOG)
        return _run_points(spec, table, blobs, runners, client, progress, say)


def _launched_runners(stack: contextlib.ExitStack, blobs, workers, say) -> tuple[list[Runner], Path]:
    """The local runners, started (stopped, and their private FMU copies removed, when `stack` closes), and the
    file their stderr goes to."""
    remove_stale_folders()
    folder, lock = locked_folder(PRIVATE_PREFIX)
    stack.callback(os.close, lock)
    stack.callback(shutil.rmtree, folder, ignore_errors=True)
    private = Path(folder)
    fmus = write_fmus(blobs, str(private))
    log = stack.enter_context(open(private / RUNNERS_LOG, "ab"))
    runners = [Runner(fmus, log) for _ in range(runner_count(workers, say))]
    for runner in runners:
        stack.callback(runner.stop)
        runner.launch()
    return runners, private / RUNNERS_LOG


def _keep_log(log: Path, kept: Path):
    """What the runners said (FMU messages, a crash), appended to DIR/runners.log."""
    if log.is_file() and log.stat().st_size:
        with open(kept, "ab") as f:
            f.write(log.read_bytes())


def _run_points(spec, table: ResultTable, blobs, runners, client, progress, say) -> dict:
    points = [p for p in spec.points if p.key not in table.done]
    counts = {"points": len(spec.points), "skipped": len(spec.points) - len(points), "ok": 0, "failed": 0,
              "not_run": 0, "not_run_reason": ""}
    if counts["skipped"]:
        say(f"{table.path} already holds {counts['skipped']} of the {counts['points']} points: skipping them, "
            f"running {len(points)}")
    bar = Progress(len(points), sys.stderr.isatty() if progress is None else bool(progress), progress is False)
    last_parquet = [time.monotonic()]

    def on_row(point, row):
        table.add(point, row)
        counts["ok" if row["status"] == "ok" else "failed"] += 1
        bar.update(row["status"] == "ok")
        if time.monotonic() - last_parquet[0] > PARQUET_EVERY:
            table.write_parquet()
            last_parquet[0] = time.monotonic()

    try:
        if client is not None:
            counts["not_run"], counts["not_run_reason"] = run_dask(points, blobs, client, spec.timeout, on_row)
        elif points:
            run_local(points, runners, spec.timeout, on_row)
    except BaseException:
        bar.close()
        try:
            table.write_parquet()  # what finished, for an interrupted sweep
        except UserError:
            pass  # the error on its way says more
        raise
    bar.close()
    table.write_parquet()
    return counts
