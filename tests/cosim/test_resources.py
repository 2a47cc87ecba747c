"""The machine's memory, read once for the master's size check, a SPEC's listing and the sweep's runners: without
/proc/meminfo the physical memory, without that too None (unknown)."""
import os

from orchestrator.cosim import resources


def no_sysconf(name):
    raise ValueError(name)


def test_memory_falls_back_to_physical_memory_then_to_unknown(monkeypatch, tmp_path):
    monkeypatch.setattr(resources, "MEMINFO", tmp_path / "meminfo")
    assert resources.available_memory() == os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    monkeypatch.setattr(os, "sysconf", no_sysconf)
    assert resources.available_memory() is None
