"""The README's speed tables are `twolink bench`'s output for today's targets, and its words agree with them:
every target of orchestrator/bench/targets.py has its row with its comparison and limit, and the README
says "every target is met" only if no row says otherwise (issue 20)."""
import re
from pathlib import Path

from orchestrator.bench.targets import TARGETS, met

ROOT = Path(__file__).resolve().parents[2]


def speed_rows() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text[text.index("\n## Speed"):]
    section = section[:section.index("\n## ", 1)]
    return [line for line in section.splitlines() if line.startswith("| ")]


def test_every_target_has_its_row_with_its_comparison_and_limit():
    verdicts = [cells.split(" | ")[-1].rstrip(" |") for cells in speed_rows()]
    for name, (_, comparison, limit, _) in TARGETS.items():
        prefix = met({"comparison": comparison, "limit": limit, "value": 0.0, "met": True}).split(": ")[0]
        assert any(v.startswith(prefix + ": ") or f"; {prefix}: " in v for v in verdicts), (name, prefix)


def test_the_words_say_what_the_rows_say():
    text = (ROOT / "README.md").read_text()
    not_met = [row for row in speed_rows() if "**not met**" in row]
    assert bool(not_met) == ("Not every target is met" in text)
    assert not (not_met and re.search(r"(?<!not )every target is met", text, re.IGNORECASE))
