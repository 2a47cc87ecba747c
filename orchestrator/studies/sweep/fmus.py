"""The FMUs a sweep runs: read and checked where it starts, written by their hash where runners load them (a
private copy for the local runners, each Dask worker host's temporary folder for the cluster's)."""
from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from pathlib import Path

from orchestrator.errors import UserError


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
