"""`twolink compare`: the paper's comparison (Fig. 6, 7), metrics.csv and the figures, for any arm."""
from __future__ import annotations

import sys

from orchestrator.cli.options import add_controller_options, add_master_option, add_strict_option, \
    add_system_options, positive_number, system_keywords
from orchestrator.defaults import RESULTS_DIR, STOP_TIME


def cmd_compare(args) -> int:
    from orchestrator import api

    output = api.compare(out_dir=args.out, stop_time=args.stop_time, strict=args.strict, **system_keywords(args))
    args.written.extend(output.written)
    for path in output.written:
        print(f"wrote {path}")
    for path in output.removed:
        print(f"removed {path} (a previous comparison's, not produced by this one)")
    for name in output.refused:
        print(f"left {name!r} alone: {output.MANIFEST} names it, but it is no file a comparison writes in "
              f"{args.out}", file=sys.stderr)
    for path in output.foreign:
        print(f"left {path} as it was: not written by a comparison here")
    return 0


def add_parsers(sub) -> None:
    from orchestrator import api

    p = sub.add_parser("compare", help="the paper's comparison (Fig. 6, 7): metrics.csv and figures, for any arm",
                       description="The paper's comparison: every technique and mapping, on the square and the sine "
                                   "reference, with both tails; for the paper's arm, or yours (--param, --system). "
                                   "The files go into --out together once every run and "
                                   "figure succeeded (nothing on an error or Ctrl-C); the files a previous "
                                   "comparison wrote there (listed in OUT/.twolink-files) and this one does not "
                                   "are removed; other files are left and named.")
    add_system_options(p)
    p.add_argument("--out", default=str(RESULTS_DIR), help="folder for metrics.csv and the figures (created if "
                                                           "missing; its parent must exist)")
    p.add_argument("--stop-time", type=positive_number, default=STOP_TIME, help=f"s, each run (default {STOP_TIME:g})")
    add_master_option(p)
    add_controller_options(p, taken_by=api.compare)  # not the technique, mapping, tail it varies
    add_strict_option(p)
    p.set_defaults(run=cmd_compare)
