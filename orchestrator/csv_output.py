"""Writing results without leaving half-written files behind."""
from __future__ import annotations

import csv
import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import pandas as pd

from orchestrator.errors import UserError


@contextmanager
def atomic_output(path: Path):
    """Yields a temporary path beside `path`; it replaces `path` only if the block succeeds."""
    path = Path(path)
    if path.parent and not path.parent.exists():
        raise UserError(f"output file {path}: folder {path.parent} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent or ".")
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_results(frame: pd.DataFrame, path: Path):
    """CSV with a quoted header, time first, as in the FMI cross-check result format; or Parquet by suffix."""
    path = Path(path)
    with atomic_output(path) as tmp:
        if path.suffix == ".parquet":
            frame.to_parquet(tmp, index=False)
        else:
            with open(tmp, "w", newline="") as f:
                csv.writer(f, quoting=csv.QUOTE_ALL).writerow(frame.columns)
                frame.to_csv(f, header=False, index=False, float_format="%.17g")


def write_json(data: dict, path: Path):
    """`data` as indented JSON at `path`, written atomically."""
    with atomic_output(path) as tmp:
        Path(tmp).write_text(json.dumps(data, indent=2) + "\n")
