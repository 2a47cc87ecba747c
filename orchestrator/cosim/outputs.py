"""Writing results without leaving half-written files behind, checked before the run, with the user's umask,
never over what is not a regular file (a FIFO or device is written through, a symlink's target written)."""
from __future__ import annotations

import io
import json
import math
import os
import shutil
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from orchestrator.errors import UserError

if TYPE_CHECKING:  # the table's type only: no command imports pandas to write its files
    from orchestrator.cosim.table import Table



def _missing_folder_problem(folder: Path) -> str:
    """Why `folder` (which does not exist) cannot be written in: a missing folder or a file on its way."""
    for ancestor in (folder, *folder.parents):
        if ancestor.exists():
            if not ancestor.is_dir():
                return f"{ancestor} is a file, not a folder"
            break
    return f"folder {folder} does not exist"


def _probe_writable(folder: Path, what: str, path: Path):
    """Create and remove a file in `folder`: the only test of write permission that holds for root too."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".twolink-probe.", dir=folder)
    except OSError as error:
        raise UserError(f"{what} {path}: cannot write in {folder} ({error.strerror})") from None
    os.close(fd)
    os.remove(probe)


# Files that are not regular: written through (a FIFO, a character device such as /dev/null) or refused.
STREAMED_KINDS = {stat.S_IFIFO: "FIFO", stat.S_IFCHR: "character device"}
REFUSED_KINDS = {stat.S_IFBLK: "block device", stat.S_IFSOCK: "socket"}


def _target(path: Path) -> Path:
    """Where writing to `path` lands: a symlink's final target (the link itself is kept), else `path` as given."""
    return Path(os.path.realpath(path)) if os.path.islink(path) else Path(path)


def _kind(path: Path) -> int | None:
    """The file type (stat.S_IFMT) of what is at `path`, following symlinks; None if nothing is there."""
    try:
        return stat.S_IFMT(os.stat(path).st_mode)
    except OSError:
        return None


def streamed(path: Path) -> bool:
    """True if `path` is (or links to) a FIFO or a character device: written through, never replaced."""
    return _kind(path) in STREAMED_KINDS


def checked_output(path: Path, what: str = "output file") -> Path:
    """`path` if a result file can be put there; else a one-line UserError naming it. Call before running anything.

    A symlink is followed (its target is written, the link kept); a FIFO or a character device is
    written through; a block device or a socket is refused. Otherwise the target's folder must
    exist, be a folder and be writable, and the target must not be a folder, nor an existing file
    that cannot be replaced.
    """
    path = Path(path)
    target = _target(path)
    kind = _kind(target)
    if kind == stat.S_IFDIR:
        raise UserError(f"{what} {path}: is a folder")
    if kind in REFUSED_KINDS:
        raise UserError(f"{what} {path}: is a {REFUSED_KINDS[kind]}, not a file: not writing to it")
    if kind is not None and not os.access(target, os.W_OK):
        raise UserError(f"{what} {path}: exists and is not writable")
    if kind in STREAMED_KINDS:
        return path
    folder = target.parent
    if not folder.is_dir():
        raise UserError(f"{what} {path}: {_missing_folder_problem(folder)}")
    _probe_writable(folder, what, path)
    return path


def checked_output_folder(path: Path, what: str = "output folder") -> Path:
    """`path` if result files can be written into it (it may not exist yet: its parent must); else a UserError."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UserError(f"{what} {path}: is a file, not a folder")
    if path.is_dir():
        _probe_writable(path, what, path)
    else:
        if not path.parent.is_dir():
            raise UserError(f"{what} {path}: {_missing_folder_problem(path.parent)}")
        _probe_writable(path.parent, what, path)
    return path


def current_umask() -> int:
    """The process's umask, read without changing it where Linux shows it (/proc), else by setting it back."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def install(tmp: Path, path: Path, written: list[Path] | None = None):
    """Put the finished file `tmp` at `path`: moved onto a regular file (or a symlink's target) with the mode
    of the file it replaces, else 0666 less the umask; copied into a FIFO or character device, never over it."""
    target = _target(path)
    if streamed(target):
        with open(tmp, "rb") as source, open(target, "wb") as sink:
            shutil.copyfileobj(source, sink)
        os.remove(tmp)
    else:
        try:
            mode = stat.S_IMODE(os.stat(target).st_mode)
        except FileNotFoundError:
            mode = 0o666 & ~current_umask()
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    if written is not None:  # the twolink command's list of the files it put in place (named on Ctrl-C)
        written.append(Path(path))


def write_problem(error: OSError) -> str:
    """What went wrong in a write, in a few words (a full disk: 'No space left on device')."""
    return os.strerror(error.errno) if error.errno else str(error)


@contextmanager
def atomic_output(path: Path, what: str = "output file", written: list[Path] | None = None):
    """Yields the path to write `path`'s contents to: a temporary file beside it (beside a symlink's target)
    that replaces it only if the block succeeds; for a FIFO or character device the device itself.

    An OSError in the block or in putting the file in place (a full disk, a file too large) is a
    one-line UserError; the temporary file is removed on every way out.
    """
    path = checked_output(path, what)
    target = _target(path)
    if streamed(target):
        try:
            yield target
        except OSError as error:
            raise UserError(f"{what} {path}: cannot write it ({write_problem(error)})") from None
        if written is not None:
            written.append(path)
        return
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        install(Path(tmp), path, written)
    except OSError as error:
        raise UserError(f"{what} {path}: cannot write it ({write_problem(error)})") from None
    finally:
        if os.path.lexists(tmp):
            os.remove(tmp)


def arrow_column(values):
    """A column as a pyarrow array, NaN kept as NaN (not null). Numbers go in as their buffer: pyarrow.array
    would import pandas (half a second of `twolink simulate`'s start-up) to check what it was given."""
    import numpy as np
    import pyarrow

    array = np.ascontiguousarray(values)
    if array.dtype.kind in "fiu":
        return pyarrow.Array.from_buffers(pyarrow.from_numpy_dtype(array.dtype), len(array),
                                          [None, pyarrow.py_buffer(array)])
    return pyarrow.array(array)


def write_results(frame: Table, path: Path, written: list[Path] | None = None):
    """CSV with a quoted header, time first, as in the FMI cross-check result format; or Parquet by suffix.

    `frame`: a pandas DataFrame or the master's RunTable, written through pyarrow either way (no pandas
    import). The CSV by pyarrow's C++ writer: each float in its shortest form that reads back exactly (0.1,
    5e-324, 1.7976931348623157e+308, -0, nan, inf), about 10x faster than pandas' to_csv.
    """
    import pyarrow

    columns = [arrow_column(frame[name]) for name in frame.columns]
    table = pyarrow.Table.from_arrays(columns, names=[str(name) for name in frame.columns])
    path = Path(path)
    with atomic_output(path, written=written) as tmp:
        if path.suffix == ".parquet":  # built in memory: Parquet's writer seeks, which a FIFO cannot
            import pyarrow.parquet

            buffer = io.BytesIO()
            pyarrow.parquet.write_table(table, buffer)
            with open(tmp, "wb") as file:
                file.write(buffer.getbuffer())
        else:
            import pyarrow.csv

            with open(tmp, "wb") as file:  # opened here: pyarrow refuses a path that is not UTF-8
                pyarrow.csv.write_csv(table, file)


def write_json(data: dict, path: Path, written: list[Path] | None = None):
    """The flat dict `data` as indented, strict JSON at `path`, written atomically: a NaN or infinite
    number (e.g. the step-time metrics under --no-timing) is null, which every JSON reader accepts."""
    strict = {key: None if isinstance(value, float) and not math.isfinite(value) else value
              for key, value in data.items()}
    with atomic_output(path, written=written) as tmp:
        Path(tmp).write_text(json.dumps(strict, indent=2, allow_nan=False) + "\n")


class OutputSet:
    """The files of one run, put into `folder` together or not at all, replacing those of the previous run.

    Use as a context manager; write each file at `path(name)` (a staging folder inside `folder`),
    then `commit()`: every file is moved in (Ctrl-C deferred meanwhile), the files the previous run
    listed in `folder/MANIFEST` and this run did not write are removed, and the manifest lists
    this run's files. Without a commit (an error, Ctrl-C) `folder` is left as it was: the staging
    folder goes, and so does `folder` if the set created it. Files no run of the set wrote are kept.

    The manifest is only a list in a file anyone can edit: a line is removed only if it is a plain name
    in `folder` matching one of `owned` (the names the set writes) and a regular file there, not a
    link; any other line (`../x`, `/abs`, a folder, a link, another name) is left alone and listed in
    `refused`.
    """

    MANIFEST = ".twolink-files"
    MANIFEST_LIMIT = 1 << 20  # bytes: a line for each file of a comparison

    def __init__(self, folder: Path, owned: tuple[str, ...] = ("*",)):
        self.folder = checked_output_folder(folder)
        self.owned = owned
        self.names: list[str] = []
        self.written: list[Path] = []
        self.removed: list[Path] = []
        self.refused: list[str] = []

    def __enter__(self):
        self._created = not self.folder.exists()
        try:
            self.folder.mkdir(exist_ok=True)
            self._stage = Path(tempfile.mkdtemp(prefix=".twolink-staging.", dir=self.folder))
        except OSError as error:
            raise UserError(f"output folder {self.folder}: {error.strerror}") from None
        return self

    def path(self, name: str) -> Path:
        self.names.append(name)
        return self._stage / name

    def previous(self) -> list[str]:
        from orchestrator.cosim.files import read_bounded

        manifest = self.folder / self.MANIFEST
        if not manifest.is_file():
            return []
        text = read_bounded(manifest, "manifest", self.MANIFEST_LIMIT).decode(errors="surrogateescape")
        return text.split("\n")[:-1]

    def _ours(self, name: str) -> bool:
        """Whether the manifest line `name` may name a file of the set: a plain owned name, no link, no folder."""
        from fnmatch import fnmatchcase

        plain = name not in ("", ".", "..") and "/" not in name and os.sep not in name and "\0" not in name
        if not (plain and any(fnmatchcase(name, pattern) for pattern in self.owned)):
            return False
        path = self.folder / name
        return not path.is_symlink() and (path.is_file() or not os.path.lexists(path))

    def commit(self) -> list[Path]:
        from orchestrator.cosim import interrupts

        with interrupts.deferred():
            stale = [name for name in self.previous() if name not in self.names]
            for name in self.names:
                install(self._stage / name, self.folder / name)
                self.written.append(self.folder / name)
            for name in stale:
                path = self.folder / name
                if not self._ours(name):
                    self.refused.append(name)
                elif path.is_file():
                    path.unlink()
                    self.removed.append(path)
            manifest = self._stage / self.MANIFEST
            manifest.write_text("".join(f"{name}\n" for name in self.names))
            os.replace(manifest, self.folder / self.MANIFEST)
        return self.written

    def __exit__(self, *exc):
        shutil.rmtree(self._stage, ignore_errors=True)
        if self._created and not self.written:
            try:
                self.folder.rmdir()
            except OSError:
                pass
        return False
