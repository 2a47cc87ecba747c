"""An SSP archive (orchestrator.ssp.writer) run in libcosim (libcosimpy, an optional dependency)."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from orchestrator.cosim.master import communication_steps
from orchestrator.errors import FmuStepRefused, UserError
from orchestrator.ssp.writer import output_connectors


def run_ssp_libcosim(path: Path, stop_time: float, step: float) -> pd.DataFrame:
    """The archive run in libcosim: "time" and every output connector at t = 0, step, .., stop_time (the result
    files' convention: the row at t = 0 holds the outputs after initialization)."""
    try:
        import libcosimpy  # noqa: F401  (an optional dependency)
    except ModuleNotFoundError:
        raise UserError("libcosim: libcosimpy is not installed (pip install libcosimpy==0.0.6)") from None
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimObserver import CosimObserver

    steps = communication_steps(stop_time, step)
    outputs = output_connectors(path)
    log_output_level(CosimLogLevel.WARNING)
    try:
        execution = CosimExecution.from_ssp_file(str(path), step_size=round(step * 1e9))  # time in ns
    except AssertionError:
        raise UserError(f"SSP {path}: libcosim cannot load it ({get_last_error_message()})") from None
    observer, first = CosimObserver.create_last_value(), CosimObserver.create_time_series()
    execution.add_observer(observer)
    execution.add_observer(first)
    groups = _libcosim_groups(execution, outputs)
    read = {"Real": observer.last_real_values, "Integer": observer.last_integer_values}
    rows = []
    for k in range(1, steps + 1):
        if k == 1:
            _observe(first, groups, CosimVariableType, start=True)
        if not execution.step():
            raise FmuStepRefused(f"SSP {path}: libcosim: step {k} at t = {(k - 1) * step:g} s failed "
                                 f"({get_last_error_message().strip()})")
        if k == 1:  # libcosim initializes in its first step: the time series holds the outputs it observed then
            rows.append([0.0] + _observe(first, groups, CosimVariableType, start=False))
        rows.append([k * step] + [value for index, kind, refs, _ in groups for value in read[kind](index, refs)])
    return pd.DataFrame(rows, columns=["time"] + [column for *_, columns in groups for column in columns])


def _observe(series, groups, types, start: bool) -> list:
    """start: the time series of every output started; else their samples of step 0 (after initialization), in
    the groups' order, the series stopped. libcosimpy 0.0.6 drops a sample of step number 0 from the end of what
    it returns: asked for two from step 0, it returns that one."""
    kinds = {"Real": types.REAL, "Integer": types.INTEGER}
    samples = {"Real": series.time_series_real_samples, "Integer": series.time_series_integer_samples}
    values = []
    for index, kind, refs, _ in groups:
        for ref in refs:
            if start:
                series.start_time_series(index, ref, kinds[kind])
                continue
            _, step_numbers, found = samples[kind](index, ref, from_step=0, sample_count=2)
            if list(step_numbers) != [0]:
                raise FmuStepRefused(f"libcosim: no sample of the outputs after initialization ({step_numbers})")
            values.append(found[0])
            series.stop_time_series(index, ref, kinds[kind])
    return values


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
