"""Builds, validates and co-simulates the project's FMUs with FMPy: the `twolink` command, and its Python API.

Rooms, each importing only those before it (README, "How the pieces fit"; tests/test_layering.py):
errors.py (one home per exception); registry.py (the project's FMU models, one record each: name, FMU
file, declared settings, slave, bundled packages); standalone/ (the FMUs' C-only twins); build.py (the
FMUs) and host_env.py; cosim/ (the
co-simulation runtime: the system description, the master, FMU instances, result files, interrupts);
ssp/ (the SSP writer and the FMPy and libcosim runners); studies/ (the closed loop, in-process runs,
metrics, the paper's comparison, sweeps); api.py (the Python API); bench/ (twolink bench); cli/ (the
twolink command, a thin layer over the API).

The public API (api.py, re-exported here; imported on first use, so that `twolink` starts fast):
build_fmus, simulate, simulate_in_process, compare, sweep, export_ssp, export_fmu and their results (Result,
Comparison); the system description (SystemDescription, Component) and the master that runs one (System); UserError,
SystemWarning.
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from orchestrator.api import (
        Comparison,
        Result,
        build_fmus,
        compare,
        export_fmu,
        export_ssp,
        simulate,
        simulate_in_process,
        sweep,
    )
    from orchestrator.cosim.description import Component, SystemDescription
    from orchestrator.cosim.master import System
    from orchestrator.errors import SystemWarning, UserError

__all__ = ["build_fmus", "simulate", "simulate_in_process", "compare", "sweep", "export_ssp", "export_fmu", "Result",
           "Comparison", "SystemDescription", "Component", "System", "UserError", "SystemWarning"]

_HOME = {"build_fmus": "api", "simulate": "api", "simulate_in_process": "api", "compare": "api", "sweep": "api",
         "export_ssp": "api", "export_fmu": "api", "Result": "api", "Comparison": "api",
         "SystemDescription": "cosim.description", "Component": "cosim.description", "System": "cosim.master",
         "UserError": "errors", "SystemWarning": "errors"}


def __getattr__(name: str) -> Any:
    if name in _HOME:
        value = getattr(importlib.import_module(f"orchestrator.{_HOME[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'orchestrator' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
