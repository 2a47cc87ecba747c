"""Checks on FMU files before FMPy touches them, and their validation."""
from __future__ import annotations

import functools
import os
import zipfile
from pathlib import Path

from fmpy import read_model_description
from fmpy.validation import validate_fmu

from orchestrator.errors import UserError, kind_of


def checked_fmu(path: Path, model_name: str | None = None):
    """The model description of the FMU at `path`, which must exist, be a zip and (optionally) be `model_name`.

    Read once per file version (path, size, modification time) and process: a sweep runner describes the
    same two FMUs for every point (about 20 ms each)."""
    path = Path(path)
    kind = not_a_file(path)
    if kind:
        raise UserError(f"FMU file {path}: {kind}")
    status = path.stat()
    return _checked_fmu(path, status.st_size, status.st_mtime_ns, model_name)


@functools.lru_cache(maxsize=16)
def _checked_fmu(path: Path, size: int, mtime_ns: int, model_name: str | None):
    if not zipfile.is_zipfile(path):
        raise UserError(f"FMU file {path}: not an FMU (not a zip archive)")
    try:
        with zipfile.ZipFile(path) as archive:
            extracted_size(archive, f"FMU file {path}", MAX_EXTRACTED)
    except (OSError, zipfile.BadZipFile) as error:
        raise UserError(f"FMU file {path}: not an FMU ({error})") from None
    try:
        description = read_model_description(str(path))
    except Exception as error:
        raise UserError(f"FMU file {path}: unreadable modelDescription.xml ({error})") from None
    if model_name is not None and description.modelName != model_name:
        raise UserError(f"FMU file {path}: model {description.modelName!r}, expected {model_name!r}")
    if description.coSimulation is None:
        kinds = [kind for kind, present in (("Model Exchange", description.modelExchange),
                                            ("Scheduled Execution", getattr(description, "scheduledExecution", None)))
                 if present]
        raise UserError(f"FMU file {path}: a {' and '.join(kinds) or 'non'} FMU (FMI {description.fmiVersion}): the "
                        "master runs co-simulation FMUs only")
    return _fmi2_type_names(description)


FMI2_TYPE_NAMES = {"Float64": "Real", "Int32": "Integer"}  # FMI 3.0 -> 2.0; Boolean and String keep their names


def _fmi2_type_names(description):
    """The description with an FMI 3.0 FMU's Float64 and Int32 variables under FMI 2.0's names (Real, Integer), the
    ones the orchestrator speaks (cosim/fmi3.py maps them back onto FMI 3.0 calls); its other types are kept, and
    no connection, parameter or recorded output takes them."""
    if description.fmiVersion.startswith("3"):
        for v in description.modelVariables:
            v.type = FMI2_TYPE_NAMES.get(v.type, v.type)
    return description


MAX_FMU_SIZE = 1 << 30  # bytes of an FMU file read whole (a sweep ships its FMUs): the project's are about 5 MB
MAX_EXTRACTED = 1 << 28  # bytes an FMU or an SSP archive may unpack to (the project's: 1-2 MB)


def extracted_size(archive: zipfile.ZipFile, what: str, limit: int) -> int:
    """The bytes the entries of `archive` unpack to (zipfile never writes more than an entry declares); a
    one-line UserError "{what}: ..." if that is more than `limit`, or an entry's name could land outside the
    folder it is unpacked into or is spelt so that some tools refuse it (FMPy: a backslash, a drive letter)."""
    total = 0
    for info in archive.infolist():
        name = info.filename
        parts = name.split("/")
        if name.startswith("/") or "\\" in name or ":" in name or ".." in parts or "\0" in name:
            raise UserError(f"{what}: entry {name!r}: must be a relative path with forward slashes, no '..', "
                            "no drive letter")
        total += info.file_size
    if total > limit:
        raise UserError(f"{what}: its entries unpack to {size_text(total)}, more than {size_text(limit)}")
    return total


def not_a_file(path: Path, what: str = "an FMU file") -> str:
    """"" if `path` is (a symlink to) a regular file, else what it is, never opening it (/dev/zero never ends)."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        broken = " (a symlink to a missing file)" if path.is_symlink() else ""
        return f"not found{broken}" + (" (run 'twolink build' first?)" if what == "an FMU file" else "")
    except OSError as error:
        return f"cannot be read ({error.strerror})"
    target = f" (a symlink to {os.path.realpath(path)})" if path.is_symlink() else ""
    kind = kind_of(mode)
    return f"is {kind}{target}, not {what}" if kind else ""


def read_bounded(path: Path, what: str, limit: int, kind: str = "a file") -> bytes:
    """The bytes of the regular file (or symlink to one) at `path`, at most `limit` of them; else a one-line
    UserError "{what} {path}: ..." saying what it is (a device, a FIFO, a folder: never read, never waited on)
    or how large. Opened without blocking (a FIFO put there after the check), its size checked on the open file."""
    problem = not_a_file(Path(path), kind)
    if problem:
        raise UserError(f"{what} {path}: {problem}")
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as error:
        raise UserError(f"{what} {path}: cannot read it ({error.strerror})") from None
    with os.fdopen(fd, "rb") as file:
        status = os.fstat(fd)
        if kind_of(status.st_mode):
            raise UserError(f"{what} {path}: is {kind_of(status.st_mode)}, not {kind}")
        data = file.read(limit + 1) if status.st_size <= limit else b""
    if status.st_size > limit or len(data) > limit:
        raise UserError(f"{what} {path}: larger than {size_text(limit)}, the most it may hold")
    return data


def size_text(size: int) -> str:
    """A size in bytes as people say it: 16 MiB, 64 KiB, 300 bytes."""
    for unit, scale in (("TiB", 1 << 40), ("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if size >= scale:
            return f"{size / scale:.3g} {unit}"
    return f"{size} bytes"


def file_problem(path: Path) -> str | None:
    """Why `path` is no readable FMU (missing, a folder, a device, not a zip, ...), or None."""
    try:
        checked_fmu(path)
    except UserError as error:
        return str(error)
    return None


def validation_problems(path: Path) -> list[str]:
    """FMPy's validation problems of the FMU at `path` (an empty list if it is valid)."""
    checked_fmu(path)
    return validate_fmu(str(path))
