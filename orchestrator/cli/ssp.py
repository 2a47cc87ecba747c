"""`twolink export-ssp` (the closed loop or a --system file as an SSP 1.0 archive for other tools) and
`twolink run-ssp` (an archive in the project's FMPy or libcosim runner)."""
from __future__ import annotations

from pathlib import Path

from orchestrator.cli.options import add_scenario_options, positive_number, scenario_from

RUNNERS = ("fmpy", "libcosim")


def cmd_export_ssp(args) -> int:
    from orchestrator.api import export_ssp
    from orchestrator.cosim.outputs import checked_output

    checked_output(Path(args.out))
    path = export_ssp(args.out, system=scenario_from(args), stop_time=args.stop_time,
                      strict=args.strict)
    args.written.append(path)
    print(f"wrote {path}")
    return 0


def cmd_run_ssp(args) -> int:
    from orchestrator.cosim.outputs import checked_output, write_results
    from orchestrator.ssp.archive import check_archive, checked_steps
    from orchestrator.ssp.writer import experiment

    path, out = Path(args.file), Path(args.out)
    check_archive(path)
    checked_output(out)
    archive_step, archive_stop = experiment(path)
    chosen_step = _chosen(path, args.step, "--step", archive_step, "baseStepSize")
    chosen_stop = _chosen(path, args.stop_time, "--stop-time", archive_stop, "stopTime")
    checked_steps(path, chosen_step, chosen_stop)
    step, stop_time = chosen_step[1], chosen_stop[1]
    frame = _runner(args.runner)(path, stop_time, step)
    write_results(frame, out, args.written)
    print(f"wrote {out}: {len(frame)} rows ({args.runner}, step {step:g} s, stop time {stop_time:g} s)")
    return 0


def _chosen(path: Path, given: float | None, option: str, archived: float | None, attribute: str) -> tuple[str, float]:
    """(where it came from, value): the option's value, else the archive's; a UserError if neither gives one."""
    from orchestrator.errors import UserError

    if given:
        return option, given
    if archived is None:
        raise UserError(f"SSP {path}: its DefaultExperiment gives no {option[2:].replace('-', ' ')}: pass {option}")
    return f"the archive's {attribute}", archived


def _runner(name: str):
    if name == "fmpy":
        from orchestrator.ssp.fmpy_runner import run_ssp_fmpy
        return run_ssp_fmpy
    from orchestrator.ssp.libcosim_runner import run_ssp_libcosim
    return run_ssp_libcosim


def add_parsers(sub) -> None:
    p = sub.add_parser("export-ssp", help="write the closed loop as an SSP 1.0 archive for other tools")
    add_scenario_options(p)
    p.set_defaults(master="jacobi")  # what SSP runners do: the archive says so
    p.add_argument("--out", required=True, help="the .ssp file")
    p.set_defaults(run=cmd_export_ssp)

    p = sub.add_parser("run-ssp", help="run an SSP archive in the project's FMPy or libcosim runner")
    p.add_argument("file", metavar="FILE", help="the .ssp archive (e.g. from export-ssp)")
    p.add_argument("--runner", choices=RUNNERS, default="fmpy",
                   help="fmpy (FMPy's SSP runner, given the bindings and the step it ignores; default) or libcosim")
    p.add_argument("--step", type=positive_number, help="communication step, s (default: the archive's)")
    p.add_argument("--stop-time", type=positive_number, help="s (default: the archive's, else required)")
    p.add_argument("--out", required=True, help="result file: .csv, or .parquet")
    p.set_defaults(run=cmd_run_ssp)
