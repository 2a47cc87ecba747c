"""Checks on FMU files before FMPy touches them, and their validation."""
from __future__ import annotations

import functools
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
    if not path.is_file():
        raise UserError(f"FMU file {path}: not found (run 'twolink build' first?)")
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
    return description


def validation_problems(path: Path) -> list[str]:
    """FMPy's validation problems of the FMU at `path` (an empty list if it is valid)."""
    checked_fmu(path)
    return validate_fmu(str(path))
