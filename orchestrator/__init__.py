"""Builds, validates and co-simulates the project's FMUs with FMPy: the `twolink` command, and its Python API.

Rooms, each importing only those before it (README, "How the pieces fit"; tests/test_layering.py):
errors.py (one home per exception); registry.py (the project's FMU models, one record each: name, FMU
file, declared settings, slave, bundled packages); standalone/ (the FMUs' C-only twins); build.py (the
FMUs) and host_env.py; cosim/ (the
co-simulation runtime: the system description, the master, FMU instances, result files, interrupts);
ssp/ (the SSP writer and the FMPy and libcosim runners); studies/ (the closed loop, in-process runs,
metrics, the paper's comparison, sweeps); bench/ (twolink bench); api/ (the Python API); cli/ (the
twolink command, a thin layer over the API).

The public API (api/, re-exported here; imported on first use, so that `twolink` starts fast): a function for
each command (build_fmus, validate, parameters, host_environment, simulate, simulate_plant, compare, sweep,
plot_sweep, export_ssp, run_ssp, export_fmu, benchmark), simulate_in_process, and their results (Result, Comparison,
SspRun); the system description (SystemDescription, Component) and the master that runs one (System); UserError,
SystemWarning.
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from orchestrator.api import (
        benchmark,
        build_fmus,
        compare,
        Comparison,
        export_fmu,
        export_ssp,
        host_environment,
        parameters,
        plot_sweep,
        Result,
        run_ssp,
        simulate,
        simulate_in_process,
        simulate_plant,
        SspRun,
        sweep,
        validate,
    )
    from orchestrator.cosim.description import Component, SystemDescription
    from orchestrator.cosim.master import System
    from orchestrator.errors import SystemWarning, UserError

_API = ["build_fmus", "validate", "parameters", "host_environment", "simulate", "simulate_plant", "simulate_in_process",
        "compare", "sweep", "plot_sweep", "export_ssp", "run_ssp", "export_fmu", "benchmark", "Result", "Comparison", "SspRun"]
__all__ = [*_API, "SystemDescription", "Component", "System", "UserError", "SystemWarning"]

_HOME = {**dict.fromkeys(_API, "api"), "SystemDescription": "cosim.description", "Component": "cosim.description",
         "System": "cosim.master", "UserError": "errors", "SystemWarning": "errors"}


def __getattr__(name: str) -> Any:
    if name in _HOME:
        value = getattr(importlib.import_module(f"orchestrator.{_HOME[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'orchestrator' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
