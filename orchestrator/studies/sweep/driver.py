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

The rooms: store.py (results, key, lock), fmus.py (the FMUs read, checked, shipped), local.py (runners and
their pool), cluster.py (Dask), progress.py; this module drives them.
"""
from __future__ import annotations

import contextlib
import shutil
import sys
import time
from pathlib import Path

from orchestrator.errors import UserError
from orchestrator.defaults import CONNECT_TIMEOUT, MAX_POINTS
from orchestrator.studies.sweep.cluster import (
    MAX_CONNECT_TIMEOUT,
    dask_client,
    run_dask,
    scheduler_address,
)
from orchestrator.studies.sweep.fmus import check_fmus, fmu_blobs
from orchestrator.studies.sweep.local import keep_log, launched_runners, run_local
from orchestrator.studies.sweep.progress import Progress
from orchestrator.studies.sweep.store import RUNNERS_LOG, ResultTable

PARQUET_EVERY = 30.0   # s between rewrites of results.parquet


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
        runners, log = ([], None) if scheduler else launched_runners(stack, blobs, workers, say)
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
            stack.callback(keep_log, log, out_dir / RUNNERS_LOG)
        return _run_points(spec, table, blobs, runners, client, progress, say)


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
