"""Every shell command and Python snippet of the README and docs/ runs (issue 31): read from the files, not copied.

Each document's code blocks run in order in a folder laid out like a checkout (links to the repository's
folders and its venv, `fmus/` holding the session's FMUs, `twolink-flmpc` a link to the folder itself), `sh`
blocks with bash (-e: a failing command fails the block), `python` blocks with the venv's Python. What may not
run says why, where it stands:
- Markdown: `<!-- not run: REASON -->` on the line before a block; `<!-- file: NAME -->` writes the block into
  the folder as NAME instead (a system file a later command reads);
- reStructuredText: a comment `.. not run: REASON` before the `.. code-block::`;
- one command of a block: a comment holding `not run: REASON` at its end.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "docs/reference").glob("*.rst"))]
RUN = ("sh", "python")
FENCE = re.compile(r"^```(\w*)\s*$")
MARK = re.compile(r"^\s*(?:<!--\s*(not run|file):\s*(.+?)\s*-->|\.\. (not run|file):\s*(.+?))\s*$")
CODE_BLOCK = re.compile(r"^\.\. code-block::\s*(\w+)\s*$")
NOT_RUN = re.compile(r"#.*\bnot run:")
TIMEOUT = 600  # s a block; the longest documented command that runs (a small sweep) takes seconds


@dataclass
class Block:
    path: Path
    line: int  # of its first line of code, 1-based
    language: str
    text: str
    mark: tuple[str, str] | None  # ("not run", reason) or ("file", name)

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


def _mark(lines: list[str], index: int) -> tuple[str, str] | None:
    """The marker on the line before lines[index] (blank lines between allowed in reST)."""
    k = index - 1
    while k >= 0 and not lines[k].strip() and lines[index].startswith(".."):
        k -= 1
    found = MARK.match(lines[k]) if k >= 0 else None
    if found is None:
        return None
    kind, value = (found.group(1), found.group(2)) if found.group(1) else (found.group(3), found.group(4))
    return kind, value


def markdown_blocks(path: Path) -> list[Block]:
    lines, blocks, k = path.read_text().splitlines(), [], 0
    while k < len(lines):
        opened = FENCE.match(lines[k])
        if opened is None:
            k += 1
            continue
        end = next(j for j in range(k + 1, len(lines)) if lines[j].startswith("```"))
        blocks.append(Block(path, k + 2, opened.group(1), "\n".join(lines[k + 1:end]) + "\n", _mark(lines, k)))
        k = end + 1
    return blocks


def rst_blocks(path: Path) -> list[Block]:
    lines, blocks = path.read_text().splitlines(), []
    for k, line in enumerate(lines):
        opened = CODE_BLOCK.match(line)
        if opened is None:
            continue
        body, j = [], k + 1
        while j < len(lines) and (not lines[j].strip() or lines[j].startswith("   ")):
            body.append(lines[j][3:])
            j += 1
        first = next(i for i, text in enumerate(body) if text.strip())
        blocks.append(Block(path, k + 2 + first, opened.group(1), "\n".join(body).strip("\n") + "\n", _mark(lines, k)))
    return blocks


def blocks_of(path: Path) -> list[Block]:
    return rst_blocks(path) if path.suffix == ".rst" else markdown_blocks(path)


def runnable(text: str) -> str:
    """The block without its commands marked `not run:` (a command continued over lines with \\ goes whole)."""
    kept, command = [], []
    for line in text.splitlines():
        command.append(line)
        if line.rstrip().endswith("\\"):
            continue
        if not any(NOT_RUN.search(part) for part in command):
            kept += command
        command = []
    return "\n".join(kept + command) + "\n"


def checkout_like(folder: Path, fmu_dir: Path) -> Path:
    """`folder` laid out like the repository's root: links to its entries and to the venv, the FMUs copied."""
    for entry in ROOT.iterdir():
        if entry.name not in (".git", ".venv", "fmus", "results", "build") and not entry.name.endswith(".egg-info"):
            (folder / entry.name).symlink_to(entry)
    (folder / ".venv").symlink_to(Path(sys.executable).parent.parent)
    shutil.copytree(fmu_dir, folder / "fmus")
    (folder / "twolink-flmpc").symlink_to(folder)
    for made in ("results", "tmp"):  # as after `make demo`; the blocks' temporary files
        (folder / made).mkdir()
    return folder


def run_block(block: Block, folder: Path) -> subprocess.CompletedProcess:
    environment = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    environment.pop("TWOLINK_REQUIRE_TOOLS", None)
    environment["TMPDIR"] = str(folder / "tmp")  # what a block makes with mktemp stays in the test's folder
    if block.language == "sh":
        command = ["bash", "-e", "-o", "pipefail", "-c", runnable(block.text)]
    else:
        command = [sys.executable, "-c", block.text]
    return subprocess.run(command, cwd=folder, env=environment, capture_output=True, text=True, timeout=TIMEOUT)


def test_every_block_that_looks_like_a_command_is_run_or_says_why_not():
    """A block of another language that holds a twolink or make command hides it from this test."""
    hidden = [b.where for path in DOCUMENTS for b in blocks_of(path)
              if b.language not in RUN and re.search(r"^\s*(\$ )?(twolink|make|\.venv/bin/)", b.text, re.M)]
    assert hidden == []


WITH_CODE = [path for path in DOCUMENTS if any(b.language in RUN for b in blocks_of(path))]


@pytest.mark.parametrize("path", WITH_CODE, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_documented_commands_run(path, fmu_dir, tmp_path):
    folder = checkout_like(tmp_path, fmu_dir)
    for block in blocks_of(path):
        if block.mark and block.mark[0] == "file":
            (folder / block.mark[1]).write_text(block.text)
        elif block.language in RUN and not (block.mark and block.mark[0] == "not run"):
            result = run_block(block, folder)
            assert result.returncode == 0, f"{block.where}: exit {result.returncode}\n{result.stderr[-3000:]}"


INLINE_CODE = re.compile(r"`{1,2}([^`\n]+)`{1,2}")


def documented_api_calls() -> list[tuple[str, str]]:
    """(where, code) of every inline code span of the docs that calls a function of the API: `simulate(...)`."""
    import orchestrator.api

    found = []
    for path in DOCUMENTS:
        for number, line in enumerate(path.read_text().splitlines(), start=1):
            for code in INLINE_CODE.findall(line):
                name = code.split("(", 1)[0].strip()
                if "(" in code and name in orchestrator.api.__all__:
                    found.append((f"{path.relative_to(ROOT)}:{number}", code))
    return found


def test_every_inline_api_call_of_the_docs_binds_to_the_function():
    """`build_fmus(DIR, standalone=True, fmi_version=3)` in the docs must be a call the API takes (issue 31)."""
    import ast
    import inspect

    import orchestrator.api

    calls = documented_api_calls()
    assert calls  # the docs do show calls
    wrong = []
    for where, code in calls:
        try:
            call = ast.parse(code.replace("...", "None"), mode="eval").body
        except SyntaxError:
            continue  # a fragment, not a call
        if not isinstance(call, ast.Call) or not isinstance(call.func, ast.Name):
            continue
        signature = inspect.signature(getattr(orchestrator.api, call.func.id))
        try:
            signature.bind(*[None] * len(call.args), **{k.arg: None for k in call.keywords if k.arg})
        except TypeError as error:
            wrong.append(f"{where}: {code}: {error}")
    assert wrong == []
