"""`twolink compare`: the paper's comparison (Fig. 6, 7), metrics.csv and the figures."""
from __future__ import annotations

import sys

from orchestrator.cli.options import DEFAULT_FMU_DIR, MASTER_HELP, add_strict_option, positive_number


def cmd_compare(args) -> int:
    from orchestrator.api import compare
    from orchestrator.cosim.outputs import OutputSet

    from orchestrator.cli.options import parsed_assignments
    from orchestrator.studies.scenario import closed_loop_system

    given = parsed_assignments(closed_loop_system(args.fmu_dir, master=args.master), args.param) if args.param else {}
    output = compare(args.fmu_dir, args.out, stop_time=args.stop_time, master=args.master, strict=args.strict,
                     param={f"{instance}.{name}": value for instance, values in given.items()
                            for name, value in values.items()})
    args.written.extend(output.written)
    for path in output.written:
        print(f"wrote {path}")
    for path in output.removed:
        print(f"removed {path} (a previous comparison's, not produced by this one)")
    for name in output.refused:
        print(f"left {name!r} alone: {OutputSet.MANIFEST} names it, but it is no file a comparison writes in "
              f"{args.out}", file=sys.stderr)
    for path in output.foreign:
        print(f"left {path} as it was: not written by a comparison here")
    return 0


def add_parsers(sub) -> None:
    from orchestrator.cosim.master import MASTERS

    p = sub.add_parser("compare", help="the paper's comparison (Fig. 6, 7): metrics.csv and figures",
                       description="The paper's comparison. The files go into --out together once every run and "
                                   "figure succeeded (nothing on an error or Ctrl-C); the files a previous "
                                   "comparison wrote there (listed in OUT/.twolink-files) and this one does not "
                                   "are removed; other files are left and named.")
    p.add_argument("--fmu-dir", default=str(DEFAULT_FMU_DIR), help="folder of the built FMUs (default: fmus)")
    p.add_argument("--out", default="results", help="folder for metrics.csv and the figures (created if missing; "
                                                     "its parent must exist)")
    p.add_argument("--stop-time", type=positive_number, default=10.0, help="s, each run (default 10)")
    p.add_argument("--master", choices=MASTERS, default="gauss-seidel", help=MASTER_HELP)
    p.add_argument("--param", action="append", default=[], metavar="INSTANCE.NAME=VALUE",
                   help="an FMU parameter of every run, e.g. plant.m2=7.5 controller.arm.m2=7.5 plant.tau_max[1]=150 "
                        "(repeatable): the comparison for your arm and limits; the figures' titles name them")
    add_strict_option(p)
    p.set_defaults(run=cmd_compare)
