"""Per-module mutation scores from mutmut's results in mutants/ (make mutate; docs/mutation.md).

killed = killed, timeout, segfault; score = killed / (killed + survived + no tests), over the mutants checked.
"""
from __future__ import annotations

import json
import sys
from collections import Counter
from pathlib import Path

from mutmut.stats import status_by_exit_code

KILLED = {"killed", "timeout", "segfault", "caught by type check"}


def scores(root: Path) -> dict[str, Counter]:
    result = {}
    for meta in sorted(root.rglob("*.py.meta")):
        counts = Counter()
        for exit_code in json.loads(meta.read_text())["exit_code_by_key"].values():
            status = status_by_exit_code[exit_code]
            counts["killed" if status in KILLED else status] += 1
        result[str(meta.relative_to(root))[:-len(".meta")]] = counts
    return result


def main(root: str = "mutants") -> None:
    print(f"{'module':30s} {'mutants':>7s} {'checked':>7s} {'killed':>6s} {'survived':>8s} {'no tests':>8s} {'score':>6s}")
    for module, c in scores(Path(root)).items():
        checked = c["killed"] + c["survived"] + c["no tests"]
        score = f"{100 * c['killed'] / checked:5.1f}%" if checked else "    -"
        print(f"{module:30s} {sum(c.values()):7d} {checked:7d} {c['killed']:6d} {c['survived']:8d} {c['no tests']:8d} {score:>6s}")


if __name__ == "__main__":
    main(*sys.argv[1:])
