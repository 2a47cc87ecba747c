"""`twolink export-ssp`: the closed loop (or a --system file) as an SSP 1.0 archive for other tools."""
from __future__ import annotations

from pathlib import Path

from orchestrator.cli.options import add_scenario_options, scenario_from


def cmd_export_ssp(args) -> int:
    from orchestrator.api import export_ssp
    from orchestrator.cosim.outputs import checked_output

    checked_output(Path(args.out))
    path = export_ssp(args.out, system=scenario_from(args, Path(args.fmu_dir)), stop_time=args.stop_time)
    args.written.append(path)
    print(f"wrote {path}")
    return 0


def add_parsers(sub) -> None:
    p = sub.add_parser("export-ssp", help="write the closed loop as an SSP 1.0 archive for other tools")
    add_scenario_options(p)
    p.set_defaults(master="jacobi")  # what SSP runners do: the archive says so
    p.add_argument("--out", required=True, help="the .ssp file")
    p.set_defaults(run=cmd_export_ssp)
