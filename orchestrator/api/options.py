"""The API's keywords, as the command's options: the closed loop's scenario (``reference=``, ``master=``, ``step=``,
``delay_compensation=``), the controller's options (``technique=``, ..., ``lambda_=``: ``--lambda``), ``param=``
(``--param``), and the system they make."""
from __future__ import annotations

import functools
import inspect
from pathlib import Path
from typing import Any, Mapping

from orchestrator.cosim.description import SystemDescription
from orchestrator.defaults import FMU_DIR, MASTER, REFERENCE, STEP
from orchestrator.errors import UserError, did_you_mean
from orchestrator.registry import CONTROLLER
from orchestrator.studies.models import checked, with_assignments
from orchestrator.studies.scenario import closed_loop_system

PathLike = str | Path
Parameters = Mapping[str, Any]

# The controller parameters with a keyword (and an option, --NAME) of their own: keyword -> FMU parameter name.
CONTROLLER_KEYWORDS = {"technique": "technique", "mapping": "mapping", "solver": "solver", "backend": "backend",
                       "tail": "tail", "lambda_": "lambda", "Ts": "Ts", "N1": "N1", "N2": "N2", "Nu": "Nu"}


def takes_controller_options(*, exclude: tuple[str, ...] = ()):
    """The decorated function (which ends in ``**options``) takes the controller's options as keywords of its
    signature (CONTROLLER_KEYWORDS less `exclude`); any other keyword is a TypeError naming the closest ones."""
    def decorate(function):
        signature = inspect.signature(function)
        fixed = [p for p in signature.parameters.values() if p.kind is not inspect.Parameter.VAR_KEYWORD]
        offered = [inspect.Parameter(k, inspect.Parameter.KEYWORD_ONLY, default=None, annotation="Any")
                   for k in CONTROLLER_KEYWORDS if k not in exclude]
        full = signature.replace(parameters=fixed + offered)

        @functools.wraps(function)
        def checked_call(*args, **kwargs):
            try:
                full.bind(*args, **kwargs)
            except TypeError as error:
                unknown = next((k for k in kwargs if k not in full.parameters), "")
                hint = did_you_mean(unknown, full.parameters) if unknown else ""
                raise TypeError(f"{function.__name__}(): {error}{hint}; any other parameter of the FMUs goes into "
                                "controller={...}, plant={...} or param={'INSTANCE.NAME': value}") from None
            return function(*args, **kwargs)

        checked_call.__signature__ = full  # type: ignore[attr-defined]
        return checked_call
    return decorate


def controller_parameters(controller: Parameters | None, options: dict[str, Any]) -> dict[str, Any]:
    """`controller` with the options given as keywords (by FMU name); one given both ways is a UserError."""
    merged = dict(controller or {})
    for keyword, value in options.items():
        name = CONTROLLER_KEYWORDS[keyword]
        if value is None:
            continue
        if name in merged and merged[name] != value:
            raise UserError(f"controller {name!r} given twice: {keyword}={value!r} and controller={{{name!r}: "
                            f"{merged[name]!r}}}")
        merged[name] = value
    return merged


def system_of(system: SystemDescription | PathLike | None, param: Parameters | None = None, *,
              fmu_dir: PathLike | None = None, reference: str | None = None, master: str | None = None,
              step: float | None = None, delay_compensation: bool | None = None, controller: Parameters | None = None,
              plant: Parameters | None = None, options: dict[str, Any] | None = None,
              default_master: str = MASTER) -> SystemDescription:
    """The system given (or the one in its JSON file), else the closed loop of the scenario's keywords (None: the
    default; ``options``: the controller's keywords); then `param` ({"INSTANCE.NAME": value}) over it. A scenario
    keyword beside a system is a UserError: the system sets them itself."""
    options = {k: v for k, v in (options or {}).items() if v is not None}
    if system is not None:
        scenario = dict(fmu_dir=fmu_dir, reference=reference, master=master, step=step,
                        delay_compensation=delay_compensation, controller=controller, plant=plant)
        given = [k for k, v in scenario.items() if v is not None] + list(options)
        if given:
            named = [f"{k} (--{CONTROLLER_KEYWORDS.get(k, k).replace('_', '-')})" for k in given]
            raise UserError(f"{', '.join(named)} with a system: the system sets its FMUs and parameters itself; "
                            "change them with param={'INSTANCE.NAME': value} (--param)")
        described = checked(system if isinstance(system, SystemDescription) else
                            SystemDescription.from_json(Path(system)))
    else:
        described = closed_loop_system(Path(FMU_DIR if fmu_dir is None else fmu_dir), reference or REFERENCE,
                                       master or default_master,
                                       STEP if step is None else step, delay_compensation,
                                       controller_parameters(controller, options),
                                       dict(plant or {}))
    return with_assignments(described, param or {})


CONTROLLER_MODEL = CONTROLLER.name  # the model whose parameters CONTROLLER_KEYWORDS name (api.parameters' key)
