"""`twolink bench`: the speed figures with their floors, measured in one run (the README's table)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from orchestrator.cli.options import whole_number


def cmd_bench(args) -> int:
    from orchestrator.bench.suite import run_bench
    from orchestrator.bench.targets import line
    from orchestrator.cosim.outputs import atomic_output, checked_output

    if args.json:
        checked_output(Path(args.json), "JSON file")  # before minutes of measuring
    report = run_bench(args.rounds, args.quick, progress=lambda m: print(m, file=sys.stderr))
    env = report["environment"]
    print(f"{env['cpu_count']} CPUs, load {env['load_average']}, Python {env['python']}, {args.rounds} rounds")
    print(report["table"])
    for verdict in report["targets"].values():
        print(line(verdict))
    if args.json:
        with atomic_output(Path(args.json), args.written) as tmp:
            tmp.write_text(json.dumps(report, indent=1))
        print(f"wrote {args.json}")
    return 0


def add_parsers(sub) -> None:
    p = sub.add_parser("bench", help="speed figures with their floors, measured in one run (the README's table)")
    p.add_argument("--json", metavar="FILE", help="also write every figure, the CPU count and the versions as JSON")
    p.add_argument("--rounds", type=whole_number, default=5, help="interleaved rounds (default 5)")
    p.add_argument("--quick", action="store_true", help="fewer samples per round")
    p.set_defaults(run=cmd_bench)
