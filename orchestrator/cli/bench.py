"""`twolink bench`: the speed figures with their floors, measured in one run (the README's table)."""
from __future__ import annotations

import sys

from orchestrator.cli.options import whole_number


def cmd_bench(args) -> int:
    from orchestrator import api

    report = api.benchmark(args.rounds, args.quick, progress=lambda m: print(m, file=sys.stderr), json=args.json)
    env = report["environment"]
    print(f"{env['cpu_count']} CPUs, load {env['load_average']}, Python {env['python']}, {args.rounds} rounds")
    print(report["table"])
    for line in report["target_lines"]:
        print(line)
    if args.json:
        args.written.append(args.json)
        print(f"wrote {args.json}")
    return 0


def add_parsers(sub) -> None:
    p = sub.add_parser("bench", help="speed figures with their floors, measured in one run (the README's table)")
    p.add_argument("--json", metavar="FILE", help="also write every figure, the CPU count and the versions as JSON")
    p.add_argument("--rounds", type=whole_number, default=5, help="interleaved rounds (default 5)")
    p.add_argument("--quick", action="store_true", help="fewer samples per round")
    p.set_defaults(run=cmd_bench)
