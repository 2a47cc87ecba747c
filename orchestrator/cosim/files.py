"""Checks on FMU files before FMPy touches them, and their validation."""
from __future__ import annotations

import functools
import os
import stat
import zipfile
from pathlib import Path

from fmpy import read_model_description
from fmpy.validation import validate_fmu

from orchestrator.errors import UserError


def checked_fmu(path: Path, model_name: str | None = None):
    """The model description of the FMU at `path`, which must exist, be a zip and (optionally) be `model_name`.

    Read once per file version (path, size, modification time) and process: a sweep runner describes the
    same two FMUs for every point (about 20 ms each)."""
    path = Path(path)
    kind = _not_a_file(path)
    if kind:
        raise UserError(f"FMU file {path}: {kind}")
    status = path.stat()
    return _checked_fmu(path, status.st_size, status.st_mtime_ns, model_name)


@functools.lru_cache(maxsize=16)
def _checked_fmu(path: Path, size: int, mtime_ns: int, model_name: str | None):
    if not zipfile.is_zipfile(path):
        raise UserError(f"FMU file {path}: not an FMU (not a zip archive)")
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


_SPECIAL_FILES = ((stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                  (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket"))


def _not_a_file(path: Path) -> str:
    """"" if `path` is (a symlink to) a regular file, else what it is, never opening it (/dev/zero never ends)."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        broken = " (a symlink to a missing file)" if path.is_symlink() else ""
        return f"not found{broken} (run 'twolink build' first?)"
    except OSError as error:
        return f"cannot be read ({error.strerror})"
    target = f" (a symlink to {os.path.realpath(path)})" if path.is_symlink() else ""
    for test, name in _SPECIAL_FILES:
        if test(mode):
            return f"is {name}{target}, not an FMU file"
    return "" if stat.S_ISREG(mode) else f"is not a regular file{target}"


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
