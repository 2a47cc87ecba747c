"""An SSP archive (orchestrator.ssp.writer) run in libcosim (libcosimpy, an optional dependency)."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from orchestrator.cosim.master import communication_steps
from orchestrator.errors import FmuStepRefused, UserError
from orchestrator.ssp.writer import output_connectors


def run_ssp_libcosim(path: Path, stop_time: float, step: float) -> pd.DataFrame:
    """The archive run in libcosim: "time" and every output connector at t = step, 2 step, .., stop_time."""
    try:
        import libcosimpy  # noqa: F401  (an optional dependency)
    except ModuleNotFoundError:
        raise UserError("libcosim: libcosimpy is not installed (pip install libcosimpy==0.0.6)") from None
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    steps = communication_steps(stop_time, step)
    outputs = output_connectors(path)
    log_output_level(CosimLogLevel.WARNING)
    try:
        execution = CosimExecution.from_ssp_file(str(path), step_size=round(step * 1e9))  # time in ns
    except AssertionError:
        raise UserError(f"SSP {path}: libcosim cannot load it ({get_last_error_message()})") from None
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    groups = _libcosim_groups(execution, outputs)
    read = {"Real": observer.last_real_values, "Integer": observer.last_integer_values}
    rows = []
    for k in range(1, steps + 1):
        if not execution.step():
            raise FmuStepRefused(f"SSP {path}: libcosim: step {k} at t = {(k - 1) * step:g} s failed "
                                 f"({get_last_error_message().strip()})")
        rows.append([k * step] + [value for index, kind, refs, _ in groups for value in read[kind](index, refs)])
    return pd.DataFrame(rows, columns=["time"] + [column for *_, columns in groups for column in columns])


def _libcosim_groups(execution, outputs) -> list[tuple[int, str, list[int], list[str]]]:
    """(slave index, type, value references, columns) per component and type of the output connectors."""
    slaves = {info.name.decode(): info.index for info in execution.slave_infos()}
    references = {name: {v.name.decode(): v.reference for v in execution.slave_variables(index)}
                  for name, index in slaves.items()}
    groups: dict[tuple, tuple[list, list]] = {}
    for column, component, variable, kind in outputs:
        refs, columns = groups.setdefault((slaves[component], kind), ([], []))
        refs.append(references[component][variable])
        columns.append(column)
    return [(index, kind, refs, columns) for (index, kind), (refs, columns) in groups.items()]
