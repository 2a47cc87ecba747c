"""`twolink export-ssp` (the closed loop or a --system file as an SSP 1.0 archive for other tools) and
`twolink run-ssp` (an archive in the project's FMPy or libcosim runner)."""
from __future__ import annotations

from orchestrator.cli.options import add_scenario_options, positive_number, system_keywords
from orchestrator.defaults import SSP_MASTER

RUNNERS = ("fmpy", "libcosim")


def cmd_export_ssp(args) -> int:
    from orchestrator import api

    path = api.export_ssp(args.out, **system_keywords(args), stop_time=args.stop_time, strict=args.strict)
    args.written.append(path)
    print(f"wrote {path}")
    return 0


def cmd_run_ssp(args) -> int:
    from orchestrator import api

    run = api.run_ssp(args.file, runner=args.runner, step=args.step, stop_time=args.stop_time, out=args.out)
    args.written.append(args.out)
    print(f"wrote {args.out}: {len(run.frame)} rows ({args.runner}, step {run.step:g} s, stop time {run.stop_time:g} s)")
    return 0


def add_parsers(sub) -> None:
    p = sub.add_parser("export-ssp", help="write the closed loop as an SSP 1.0 archive for other tools")
    add_scenario_options(p, master=SSP_MASTER)  # what SSP runners do: the archive says so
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
