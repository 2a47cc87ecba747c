"""The local runners: runner processes (orchestrator.studies.sweep.worker) driven by threads of this process, on
private copies of the FMUs (rebuilding them mid-sweep cannot reach a live runner); the folders of runners whose
sweep was killed are removed by the next."""
from __future__ import annotations

import contextlib
import json
import os
import select
import shutil
import stat
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from orchestrator.cosim.resources import available_memory, usable_cores
from orchestrator.studies.sweep.fmus import write_fmus
from orchestrator.studies.sweep.store import RUNNERS_LOG
from orchestrator.studies.sweep.worker import SCRATCH_PREFIX, failed_row

READY_TIMEOUT = 120.0  # s for a runner to start (import, load the FMUs)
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


def launched_runners(stack: contextlib.ExitStack, blobs, workers, say) -> tuple[list[Runner], Path]:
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


def keep_log(log: Path, kept: Path):
    """What the runners said (FMU messages, a crash), appended to DIR/runners.log."""
    if log.is_file() and log.stat().st_size:
        with open(kept, "ab") as f:
            f.write(log.read_bytes())
