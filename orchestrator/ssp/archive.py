"""An SSP archive checked before a runner unpacks it or loads an FMU (`twolink run-ssp`): a one-line UserError
for an archive that is no regular file, an entry FMPy's unpacking refuses with a traceback (an absolute or
backslashed name) or that unpacks beyond a size limit, a component whose FMU is not in it, and a step or stop
time that `simulate` would refuse (not finite, below a nanosecond, a result beyond the memory)."""
from __future__ import annotations

import math
import zipfile
from pathlib import Path

from orchestrator.cosim.description import SMALLEST_STEP
from orchestrator.cosim.files import MAX_EXTRACTED, extracted_size, not_a_file
from orchestrator.cosim.master import check_result_size, communication_steps
from orchestrator.errors import UserError
from orchestrator.ssp.writer import NS, read_ssd

# Bytes a runner keeps per value of a result row: FMPy's records every connector as a Python float in a tuple.
VALUE_SIZE = 32


def check_archive(path: Path):
    """A one-line UserError unless `path` is an archive whose entries, and the FMUs its components name (each
    unpacked again for its component, as FMPy does), unpack to at most MAX_EXTRACTED bytes in all."""
    problem = not_a_file(path, "an SSP archive")
    if problem:
        raise UserError(f"SSP {path}: {problem}")
    sources = components(path)
    try:
        with zipfile.ZipFile(path) as archive:
            total = extracted_size(archive, f"SSP {path}", MAX_EXTRACTED)
            names = set(archive.namelist())
            for component, source in sources:
                if source not in names:
                    raise UserError(f"SSP {path}: component {component!r}: its FMU {source!r} is not in the archive")
                with archive.open(source) as member, zipfile.ZipFile(member) as fmu:
                    total += extracted_size(fmu, f"SSP {path}: {source}", MAX_EXTRACTED - total)
    except (OSError, EOFError, zipfile.BadZipFile) as error:
        raise UserError(f"SSP {path}: not a readable archive ({error})") from None


def components(path: Path) -> list[tuple[str, str]]:
    """(name, source) of every component of the archive's SSD."""
    return [(c.get("name", ""), c.get("source", ""))
            for c in read_ssd(path).iterfind(".//ssd:Elements/ssd:Component", NS)]


def checked_steps(path: Path, step: tuple[str, float], stop_time: tuple[str, float]) -> int:
    """The communication steps of a run of the archive, refused before any FMU loads as `simulate` refuses a
    run: `step` and `stop_time` as (where the value came from, value), finite, > 0, the step at least a
    nanosecond, the rows a runner keeps within half the memory available."""
    for (source, value), name in ((step, "step"), (stop_time, "stop time")):
        if not (math.isfinite(value) and value > 0):
            raise UserError(f"SSP {path}: {name} {value!r} ({source}): must be a finite number > 0")
    if step[1] < SMALLEST_STEP:
        raise UserError(f"SSP {path}: step {step[1]:g} s ({step[0]}): must be >= {SMALLEST_STEP:g} s (a nanosecond)")
    steps = communication_steps(stop_time[1], step[1])
    connectors = sum(1 for _ in read_ssd(path).iter(f"{{{NS['ssd']}}}Connector"))
    check_result_size(steps, 1 + connectors, stop_time[1], VALUE_SIZE, "run shorter (--stop-time)")
    return steps
