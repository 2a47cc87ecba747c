"""What this machine offers a run: the cores this process may use and the memory available (the master's result
size check, a SPEC's listing, the sweep's local runners)."""
from __future__ import annotations

import os
from pathlib import Path

MEMINFO = Path("/proc/meminfo")


def usable_cores() -> int:
    """The cores this process may run on (its affinity where the platform has one)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation (Linux's MemAvailable, else physical memory); None unknown."""
    try:
        for line in MEMINFO.read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None
