"""Parameter studies: `twolink sweep` (run a SPEC's points, resumable) and `twolink plot-sweep` (heat maps)."""
from __future__ import annotations

import signal
import sys
from pathlib import Path

from orchestrator.cli.options import DEFAULT_FMU_DIR, positive_number, whole_number
from orchestrator.errors import EXIT_INTERRUPTED


def _terminated(signum, frame):
    raise KeyboardInterrupt  # SIGTERM stops a sweep as Ctrl-C does: runners killed, Parquet written


def cmd_sweep(args) -> int:
    from orchestrator.studies.sweep.driver import run_sweep
    from orchestrator.studies.sweep.store import RESULTS_CSV

    signal.signal(signal.SIGTERM, _terminated)
    try:
        counts = run_sweep(Path(args.spec), Path(args.out), Path(args.fmu_dir), args.workers, args.scheduler,
                           max_points=args.max_points, connect_timeout=args.connect_timeout)
    except KeyboardInterrupt:
        print(f"twolink sweep: interrupted; the finished points are in {args.out}/{RESULTS_CSV} "
              "(rerun the same command to resume)", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"{args.out}/{RESULTS_CSV}: {counts['points']} points, {counts['skipped']} already done, "
          f"{counts['ok']} ok, {counts['failed']} failed")
    if counts["not_run"]:  # the cluster's failure, not the points': a rerun runs them
        print(f"twolink sweep: {counts['not_run']} points did not run ({counts['not_run_reason']}); rerun the same "
              "command to run them", file=sys.stderr)
        return 1
    return 0  # failed points are results too: their status says why


def cmd_plot_sweep(args) -> int:
    from orchestrator.studies.sweep.plot import plot_sweep

    path = plot_sweep(Path(args.dir), args.x, args.y, args.metric, args.facet, args.where, args.baseline,
                      args.aggregate, args.out, args.table)
    args.written.extend([path, *([Path(args.table)] if args.table else [])])
    print(f"wrote {path}")
    if args.table:
        print(f"wrote {args.table}")
    return 0


def add_parsers(sub) -> None:
    from orchestrator.studies.sweep.cluster import CONNECT_TIMEOUT
    from orchestrator.studies.sweep.driver import MAX_POINTS

    p = sub.add_parser("sweep", help="run the points of a SPEC (TOML) locally or on a Dask cluster; resumable")
    p.add_argument("spec", help="the SPEC file (orchestrator/studies/sweep/spec.py; examples/sweep-small.toml)")
    p.add_argument("--out", required=True, help="folder for results.csv, results.parquet and spec.toml")
    p.add_argument("--fmu-dir", default=str(DEFAULT_FMU_DIR), help="folder of the built FMUs (default: fmus)")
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
