"""`twolink export-fmu`: the closed loop (or a --system file) as one co-simulation FMU, FMPy's container FMU holding
the components' FMUs (orchestrator/cosim/container.py)."""
from __future__ import annotations

from orchestrator.cli.options import add_scenario_options, system_keywords
from orchestrator.defaults import CONTAINER_MASTER, FMU_DIR


def cmd_export_fmu(args) -> int:
    from orchestrator import api

    path = api.export_fmu(args.out, pythonfmu=args.pythonfmu, **system_keywords(args), stop_time=args.stop_time,
                          strict=args.strict)
    args.written.append(path)
    print(f"wrote {path}")
    return 0


def add_parsers(sub) -> None:
    p = sub.add_parser("export-fmu", help="write the closed loop as one co-simulation FMU (FMPy's container FMU)")
    add_scenario_options(p, master=CONTAINER_MASTER)  # the container steps Jacobi-fashion
    p.add_argument("--pythonfmu", action="store_true",
                   help=f"put the pythonfmu FMUs of --fmu-dir (default {FMU_DIR}, from 'twolink build') inside; "
                        "default: the standalone FMUs, built now as 'twolink build --standalone' builds them "
                        "(or those of --fmu-dir)")
    p.add_argument("--out", required=True, help="the .fmu file")
    p.set_defaults(run=cmd_export_fmu)
