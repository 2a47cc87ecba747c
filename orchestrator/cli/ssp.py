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
    path = export_ssp(args.out, system=scenario_from(args, Path(args.fmu_dir)), stop_time=args.stop_time)
    args.written.append(path)
    print(f"wrote {path}")
    return 0


def cmd_run_ssp(args) -> int:
    from orchestrator.cosim.outputs import checked_output, write_results
    from orchestrator.errors import UserError
    from orchestrator.ssp.archive import check_archive, checked_steps
    from orchestrator.ssp.writer import experiment

    path, out = Path(args.file), Path(args.out)
    check_archive(path)
    checked_output(out)
    archive_step, archive_stop = experiment(path)
    step = ("--step", args.step) if args.step else ("the archive's baseStepSize", archive_step)
    stop_time = ("--stop-time", args.stop_time) if args.stop_time else ("the archive's stopTime", archive_stop)
    for (_, value), option in ((step, "--step"), (stop_time, "--stop-time")):
        if value is None:
            raise UserError(f"SSP {path}: its DefaultExperiment gives no {option[2:].replace('-', ' ')}: pass {option}")
    checked_steps(path, step, stop_time)
    step, stop_time = step[1], stop_time[1]
    frame = _runner(args.runner)(path, stop_time, step)
    write_results(frame, out, args.written)
    print(f"wrote {out}: {len(frame)} rows ({args.runner}, step {step:g} s, stop time {stop_time:g} s)")
    return 0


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
