"""The project from Python: one function for each of `twolink`'s commands, named and keyworded as it is.

The keyword arguments are the command's options (``reference``, ``master``, ``step``, ``stop_time``,
``delay_compensation``, ``technique`` ... ``lambda_`` (``--lambda``) ... ``Nu``, ``param``, ``strict``); left out,
they take the command's defaults (``orchestrator/defaults.py``). Any FMU parameter goes in by name
(``controller={"lambda": 1e-3}``, ``plant={"m2": 6.0}``, or ``param={"plant.m2": 6.0}`` as ``--param``;
``twolink parameters`` or :func:`parameters` lists them). Values are checked against the declarations before
anything runs; a bad one raises :class:`~orchestrator.errors.UserError` naming ``component.parameter``, an unknown
keyword a TypeError naming the closest.

Results are :class:`Result` pairs ``(frame, metrics)``: a pandas DataFrame with one row per
communication point, columns ``time``, ``plant.q[1]``, ``controller.tau[1]``, ... (as the
command writes them), and the metrics of ``twolink simulate`` as a dict.

The command is a thin layer over this package: each of its commands parses, makes one call here, prints
(tests/test_layering.py holds it to that). ``interrupts`` is how a program takes Ctrl-C and SIGTERM between FMI
calls as the command does (``with interrupts.installed(): ...``). Each name is imported on first use.
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from orchestrator.api.fmus import (
        SspRun,
        benchmark,
        build_fmus,
        export_fmu,
        export_ssp,
        host_environment,
        parameters,
        run_ssp,
        validate,
    )
    from orchestrator.api.options import CONTROLLER_KEYWORDS, CONTROLLER_MODEL
    from orchestrator.api.runs import (
        Comparison,
        Result,
        compare,
        plot_sweep,
        simulate,
        simulate_in_process,
        simulate_plant,
        sweep,
    )
    from orchestrator.cosim import interrupts

_HOME = {**dict.fromkeys(("SspRun", "benchmark", "build_fmus", "export_fmu", "export_ssp", "host_environment",
                          "parameters", "run_ssp", "validate"), "orchestrator.api.fmus"),
         **dict.fromkeys(("Comparison", "Result", "compare", "plot_sweep", "simulate", "simulate_in_process",
                          "simulate_plant", "sweep"), "orchestrator.api.runs"),
         **dict.fromkeys(("CONTROLLER_KEYWORDS", "CONTROLLER_MODEL"), "orchestrator.api.options"),
         "interrupts": "orchestrator.cosim.interrupts"}  # a module
__all__ = sorted(_HOME, key=str.lower)


def __getattr__(name: str) -> Any:
    if name in _HOME:
        module = importlib.import_module(_HOME[name])
        value = module if module.__name__.endswith(f".{name}") else getattr(module, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'orchestrator.api' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
