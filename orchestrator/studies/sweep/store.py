"""A sweep folder's result store: DIR/results.csv, a whole line per point in one checked write(2); results.parquet
rewritten from it; the SPEC's key and copy that make the folder the SPEC's; the lock that keeps a second sweep
out (fcntl.flock). The file names of a sweep folder live here."""
from __future__ import annotations

import csv
import io
import os
import stat
import tomllib
from pathlib import Path

from orchestrator.errors import UserError
from orchestrator.studies.sweep.worker import METRIC_COLUMNS

RESULTS_CSV, RESULTS_PARQUET, SPEC_COPY = "results.csv", "results.parquet", "spec.toml"
SPEC_KEY, LOCK, RUNNERS_LOG = "spec.sha256", ".twolink-sweep.lock", "runners.log"
TEXT_COLUMNS = ("point", "status", "worker")  # read as text whatever they hold
MAX_RESULTS_FILE = 1 << 31  # bytes of a results.csv read back (about 2 million points)


class ResultTable:
    """DIR/results.csv, appended one whole line per point; the keys of the points it already holds.

    The folder is the SPEC's: DIR/spec.sha256 holds the key of the SPEC as run (spec_hash), and a folder
    holding another SPEC's results, or a results.csv no sweep wrote, is refused before anything in it is
    touched. A lock (DIR/.twolink-sweep.lock, held while the table is open) keeps out a second sweep.
    """

    def __init__(self, out_dir: Path, spec):
        self.path = out_dir / RESULTS_CSV
        self.settings_columns = spec.columns
        self.columns = ["point", *spec.columns, *METRIC_COLUMNS]
        self.done: set[str] = set()
        self._lock = _locked(out_dir)
        try:
            self._open(out_dir, spec)
        except BaseException:
            self.close()
            raise

    def _open(self, out_dir: Path, spec):
        from orchestrator.cosim.outputs import atomic_output

        if os.path.lexists(self.path):
            keep = self._resume(out_dir, spec)
            if keep is not None:  # a line torn by a power cut: cut off, now that the table is known to be ours
                os.truncate(self.path, keep)
            if self.path.stat().st_size:
                return
        for name, text in ((SPEC_KEY, spec.key + "\n"), (SPEC_COPY, spec.text)):
            with atomic_output(out_dir / name) as tmp:
                Path(tmp).write_text(text)
        self._append(self.columns)

    def _resume(self, out_dir: Path, spec) -> int | None:
        """Reads the table (changing nothing); the length to cut it to if its last line is torn."""
        if not self.path.is_file():
            raise UserError(f"{self.path}: is not a file: use another --out")
        if _stored_key(out_dir) != spec.key:
            raise UserError(f"{out_dir} holds the results of another SPEC (or no sweep's: {out_dir}/{SPEC_KEY} "
                            f"differs or is missing): use another --out")
        data = _read_table(self.path)
        complete = data[:data.rfind(b"\n") + 1]
        rows = _parsed_rows(self.path, complete)
        if rows and rows[0] != self.columns:
            raise UserError(f"{self.path}: its columns are not those of this SPEC: use another --out")
        self.done = {row[0] for row in rows[1:]}
        return len(complete) if len(complete) < len(data) else None

    def _append(self, values: list):
        buffer = io.StringIO()
        csv.writer(buffer, lineterminator="\n").writerow(values)
        data = buffer.getvalue().encode()
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            before = os.fstat(fd).st_size  # the lock keeps other writers out
            try:
                problem: str | None
                written, problem = os.write(fd, data), "the disk is full"  # one write: the whole line or nothing
            except OSError as error:
                written, problem = 0, error.strerror
            if written != len(data):
                os.ftruncate(fd, before)  # no half row
                raise UserError(f"{self.path}: cannot write a row ({problem}); the rows before it are kept: "
                                "make room and rerun the same command to resume")
        finally:
            os.close(fd)

    def add(self, point, row: dict):
        self._append([point.key] + [point.settings[c] for c in self.settings_columns]
                     + [row.get(c) for c in METRIC_COLUMNS])
        self.done.add(point.key)

    def write_parquet(self):
        """results.parquet from results.csv through pyarrow alone: no pandas import in the process that drives
        the runners (half a second of CPU taken from them, or added to the sweep's end)."""
        import pyarrow.csv
        import pyarrow.parquet

        from orchestrator.cosim.outputs import atomic_output

        text = pyarrow.csv.ConvertOptions(column_types={name: pyarrow.string() for name in TEXT_COLUMNS})
        with open(self.path, "rb") as source:  # files opened here: pyarrow refuses a path that is not UTF-8
            table = pyarrow.csv.read_csv(source, convert_options=text)
        try:
            with atomic_output(self.path.parent / RESULTS_PARQUET) as tmp, open(tmp, "wb") as sink:
                pyarrow.parquet.write_table(table, sink)
        except OSError as error:
            raise UserError(f"{self.path.parent / RESULTS_PARQUET}: cannot write it ({error.strerror or error}); "
                            f"{self.path} holds every result") from None

    def close(self):
        os.close(self._lock)


def _locked(out_dir: Path) -> int:
    """An exclusive lock on DIR/.twolink-sweep.lock (released when the process ends, however it ends)."""
    import fcntl

    try:  # never through a link (it would create or lock a file outside DIR), never waiting on a FIFO
        fd = os.open(out_dir / LOCK, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK, 0o644)
    except OSError as error:
        kind = "is a symlink" if os.path.islink(out_dir / LOCK) else f"cannot open it ({error.strerror})"
        raise UserError(f"{out_dir / LOCK}: {kind}: remove it (a sweep makes its own)") from None
    try:
        if stat.S_ISREG(os.fstat(fd).st_mode):
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return fd
        problem = f"{out_dir / LOCK}: is not a regular file: remove it (a sweep makes its own)"
    except OSError:
        problem = f"{out_dir}: another sweep is running into it: wait for it, or use another --out"
    os.close(fd)
    raise UserError(problem)


def _stored_key(out_dir: Path) -> str | None:
    """The SPEC key a sweep folder was made for; a folder of a version before the key: that of its spec.toml."""
    from orchestrator.cosim.files import read_bounded
    from orchestrator.studies.sweep.spec import MAX_SPEC_FILE, spec_hash

    try:
        if (out_dir / SPEC_KEY).is_file():
            return read_bounded(out_dir / SPEC_KEY, "sweep key", 1024).decode().strip()
        return spec_hash(tomllib.loads(read_bounded(out_dir / SPEC_COPY, "sweep spec", MAX_SPEC_FILE).decode()))
    except (UserError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return None


def _parsed_rows(path: Path, data: bytes) -> list[list[str]]:
    """The rows of a result table, every one complete; a one-line UserError for anything a sweep never writes."""
    try:
        text = data.decode()
    except UnicodeDecodeError as error:
        raise UserError(f"{path}: not UTF-8 text (byte {error.start}): not a sweep's result table") from None
    reader = csv.reader(io.StringIO(text), strict=True)
    rows: list[list[str]] = []
    try:
        for row in reader:
            if rows and len(row) != len(rows[0]):
                raise UserError(f"{path}: line {reader.line_num}: {len(row)} fields where the header has "
                                f"{len(rows[0])} (a blank or damaged line): repair or remove it")
            rows.append(row)
    except csv.Error as error:
        raise UserError(f"{path}: line {reader.line_num}: {error} (an unclosed quote?): repair or remove it") from None
    return rows


def read_results(out_dir: Path):
    """The result table of a sweep folder as a DataFrame (text columns kept as text); a UserError (one line)
    for a missing, damaged or foreign table."""
    import pandas as pd

    path = Path(out_dir) / RESULTS_CSV
    if not os.path.lexists(path):
        raise UserError(f"{path}: not found (no sweep in {out_dir}?)")
    data = _read_table(path)
    rows = _parsed_rows(path, data)
    missing = [c for c in ("point", *METRIC_COLUMNS) if not rows or c not in rows[0]]
    if missing:
        raise UserError(f"{path}: not a sweep's result table (no column {missing[0]!r})")
    return pd.read_csv(io.BytesIO(data), dtype={name: str for name in TEXT_COLUMNS})


def _read_table(path: Path) -> bytes:
    """The bytes of a sweep's results.csv, a regular file of at most MAX_RESULTS_FILE bytes (else one line)."""
    from orchestrator.cosim.files import read_bounded

    return read_bounded(path, "sweep results", MAX_RESULTS_FILE, "a file")
