"""`twolink export-fmu`: the closed loop (or a --system file) as one co-simulation FMU, FMPy's container FMU holding
the components' FMUs (orchestrator/cosim/container.py)."""
from __future__ import annotations

import tempfile
from pathlib import Path

from orchestrator.cli.options import DEFAULT_FMU_DIR, add_scenario_options, scenario_from


def cmd_export_fmu(args) -> int:
    from orchestrator.api import export_fmu, standalone_fmu_dir
    from orchestrator.cosim.outputs import checked_output

    checked_output(Path(args.out))
    with tempfile.TemporaryDirectory(prefix="twolink-export-") as scratch:
        fmu_dir = args.fmu_dir or (DEFAULT_FMU_DIR if args.pythonfmu else None)
        if fmu_dir is None and not args.system:
            fmu_dir = standalone_fmu_dir(Path(scratch))
        path = export_fmu(args.out, system=scenario_from(args, Path(fmu_dir or DEFAULT_FMU_DIR)),
                          stop_time=args.stop_time)
    args.written.append(path)
    print(f"wrote {path}")
    return 0


def add_parsers(sub) -> None:
    p = sub.add_parser("export-fmu", help="write the closed loop as one co-simulation FMU (FMPy's container FMU)")
    add_scenario_options(p)
    p.set_defaults(master="container", fmu_dir=None)  # the container steps Jacobi-fashion
    p.add_argument("--pythonfmu", action="store_true",
                   help=f"put the pythonfmu FMUs of --fmu-dir (default {DEFAULT_FMU_DIR}, from 'twolink build') inside; "
                        "default: the standalone FMUs, built now as 'twolink build --standalone' builds them "
                        "(or those of --fmu-dir)")
    p.add_argument("--out", required=True, help="the .fmu file")
    p.set_defaults(run=cmd_export_fmu)
