"""Parameter studies: `twolink sweep` (run a SPEC's points, resumable) and `twolink plot-sweep` (heat maps)."""
from __future__ import annotations

import signal
import sys
from typing import cast

from orchestrator.cli.options import positive_number, whole_number
from orchestrator.defaults import CONNECT_TIMEOUT, FMU_DIR, MAX_POINTS
from orchestrator.errors import EXIT_INTERRUPTED, SweepIncomplete


def _terminated(signum, frame):
    raise KeyboardInterrupt  # SIGTERM stops a sweep as Ctrl-C does: runners killed, Parquet written


def _counts_line(out: str, counts: dict) -> str:
    return (f"{out}: {counts['points']} points, {counts['skipped']} already done, {counts['ok']} ok, "
            f"{counts['failed']} failed")


def cmd_sweep(args) -> int:
    from orchestrator import api

    signal.signal(signal.SIGTERM, _terminated)
    try:
        counts = cast(dict, api.sweep(args.spec, args.out, args.fmu_dir, workers=args.workers,
                                      scheduler=args.scheduler, max_points=args.max_points,
                                      connect_timeout=args.connect_timeout, progress=None, read=False))
    except KeyboardInterrupt:
        print(f"twolink sweep: interrupted; the finished points are in {args.out}/ (rerun the same command to "
              "resume)", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SweepIncomplete as incomplete:  # the cluster's failure, not the points': a rerun runs them
        print(_counts_line(args.out, incomplete.counts))
        print(f"twolink sweep: {incomplete}", file=sys.stderr)
        return 1
    print(_counts_line(str(counts["results_csv"]), counts))
    return 0  # failed points are results too: their status says why


def cmd_plot_sweep(args) -> int:
    from orchestrator import api

    path = api.plot_sweep(args.dir, args.x, args.y, args.metric, facet=args.facet, where=args.where,
                          baseline=args.baseline, aggregate=args.aggregate, out=args.out, table=args.table)
    args.written.extend([path, *([args.table] if args.table else [])])
    print(f"wrote {path}")
    if args.table:
        print(f"wrote {args.table}")
    return 0


def add_parsers(sub) -> None:
    p = sub.add_parser("sweep", help="run the points of a SPEC (TOML) locally or on a Dask cluster; resumable")
    p.add_argument("spec", help="the SPEC file (orchestrator/studies/sweep/spec.py; examples/sweep-small.toml)")
    p.add_argument("--out", required=True, help="folder for results.csv, results.parquet and spec.toml")
    p.add_argument("--fmu-dir", default=str(FMU_DIR), help=f"folder of the built FMUs (default: {FMU_DIR})")
    p.add_argument("--workers", type=whole_number, default=None,
                   help="local runner processes, >= 1 (default and at most: one a core, as many as the memory holds)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask cluster at ADDRESS (tcp://host:8786)")
    p.add_argument("--connect-timeout", type=positive_number, default=CONNECT_TIMEOUT, metavar="SECONDS",
                   help=f"for the scheduler to answer (default {CONNECT_TIMEOUT:g})")
    p.add_argument("--max-points", type=whole_number, default=MAX_POINTS, metavar="N",
                   help=f"refuse a SPEC of more points (default {MAX_POINTS:,})")
    p.set_defaults(run=cmd_sweep)

    p = sub.add_parser("plot-sweep", help="heat maps of a sweep's results (failures marked)")
    p.add_argument("dir", help="the sweep's --out folder")
    p.add_argument("--x", required=True, metavar="PARAM",
                   help="settings column on the x axis (a scaled arm parameter by its SPEC key too: plant.m2)")
    p.add_argument("--y", required=True, metavar="PARAM", help="settings column on the y axis (as --x)")
    p.add_argument("--metric", required=True, help="a result column, or iae (iae_q1 + iae_q2)")
    p.add_argument("--facet", action="append", default=[], metavar="PARAM",
                   help="one panel per value (first: columns, second: rows)")
    p.add_argument("--where", action="append", default=[], metavar="PARAM=VALUE", help="keep only these points")
    p.add_argument("--baseline", metavar="PARAM=VALUE",
                   help="plot metric / metric of the same point with PARAM=VALUE (e.g. controller.technique=tech1)")
    p.add_argument("--aggregate", choices=("median", "mean", "gmean", "max", "min"), default=None,
                   help="over the other settings in a cell (default: gmean with --baseline, else median)")
    p.add_argument("--out", help="the PNG (default DIR/plot-METRIC.png)")
    p.add_argument("--table", help="also write the cells as CSV")
    p.set_defaults(run=cmd_plot_sweep)
