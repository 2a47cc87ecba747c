"""A text-mutation pass over the project's C, every file of native/ (make mutate-c; docs/mutation.md): one small
change at a time (+ / -, * / /, < / <=, > / >=, == / !=, && / ||, a dropped !, a numeric constant changed), planted
in the file into a copy of the checkout (the files git knows, committed or not: the checkout itself is never
touched), the C recompiled, the tests that build it run there; the copy's file is restored after each mutant.

Every file of native/ is in the standalone FMUs (the compiled steps through arm.c and controller_model.c): each
mutant is compiled into them (linux64, FMI 2.0 and 3.0) and STANDALONE_TESTS run against it (they build the
standalone C from the copy's native/); a mutant of a compiled step (NATIVE_SOURCES) is compiled into its library
too and STEP_TESTS run first.

killed: the tests fail (or time out), or the library is refused at load (its layout check: the build fails);
survived: they pass; stillborn: the mutant does not compile (not counted).
score = killed / (killed + survived). Results, one JSON object a mutant, in mutants-c.jsonl; survivors printed.

    python tools/mutate_c.py [--sample N] [--seed S] [--file PATH]...
"""
from __future__ import annotations

import argparse
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from orchestrator.build import NATIVE_SOURCES, compile_native_step  # noqa: E402
from orchestrator.errors import NativeBuildError  # noqa: E402

STEP_TESTS = ("tests/core/test_controller_native.py", "tests/core/test_native.py")
# The tests that build the standalone C, the quick ones first (-x stops at the first failure).
STANDALONE_TESTS = ("tests/fmu/test_standalone_setup.py", "tests/fmu/test_fmu_state.py", "tests/fmu/test_standalone.py",
                    "tests/fmu/test_standalone_fmi3.py", "tests/fmu/test_standalone_hosts.py",
                    "tests/fmu/test_standalone_fmi3_cosim.py",
                    "-k", "not ten_thousand and not valgrind and not wine")  # the slowest: ASan sees what valgrind does
C_FILES = tuple(sorted((ROOT / "native").glob("*.c")))
STEP_FILES = tuple(source.relative_to(ROOT) for source in NATIVE_SOURCES)
TIMEOUT = 1800  # s per mutant's tests; an unmutated run of STANDALONE_TESTS takes about 10 minutes here
BUILD = """import sys
from pathlib import Path
from orchestrator.standalone.build import MODELS, build_model
for version in (2, 3):
    for model in MODELS:
        build_model(model, Path(sys.argv[1]), [], windows=False, fmi_version=version)
"""
SWAPS = {" + ": " - ", " - ": " + ", " * ": " / ", " / ": " * ", "<=": "<", ">=": ">", "==": "!=", "!=": "==",
         "&&": "||", "||": "&&", "!(": "("}
# Operators as whole tokens: < and > not part of <=, >=, ->, <<, >>, #include <...>.
OPERATOR = re.compile(r" \+ | - | \* | / |<=|>=|==|!=|&&|\|\||!\(|(?<![<>\-=])<(?![<=])|(?<![<>\-])>(?![>=])")
NUMBER = re.compile(r"(?<![\w.])(\d+\.\d*(?:e[-+]?\d+)?|\d+e[-+]?\d+|\d+)(?![\w.])")


def code_mask(text: str) -> str:
    """text with comments and #include lines blanked (same length): mutants go in code only."""
    blank = lambda match: re.sub(r"[^\n]", " ", match.group(0))  # noqa: E731
    return re.sub(r"/\*.*?\*/|//[^\n]*|#include[^\n]*", blank, text, flags=re.S)


def changed_number(literal: str) -> str:
    """An integer n -> n + 1 (0 -> 1); a float x -> 2 x (0.0 -> 1.0), e.g. a tolerance 1e-9 -> 2e-09."""
    if re.fullmatch(r"\d+", literal):
        return str(int(literal) + 1)
    value = float(literal)
    return repr(2 * value) if value else "1.0"


def mutants(path: Path):
    """(path, offset, original, replacement, line) of every mutant of the file, in order."""
    text = path.read_text()
    code = code_mask(text)
    for match in OPERATOR.finditer(code):
        token = match.group(0)
        yield path, match.start(), token, SWAPS.get(token, {"<": "<=", ">": ">="}.get(token)), text.count(
            "\n", 0, match.start()) + 1
    for match in NUMBER.finditer(code):
        yield path, match.start(), match.group(0), changed_number(match.group(0)), text.count(
            "\n", 0, match.start()) + 1


def copy_of_checkout(to: Path) -> Path:
    """The checkout's files that git knows (tracked or not ignored) copied under `to`."""
    listed = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"], cwd=ROOT,
                            capture_output=True, text=True, check=True).stdout.split("\0")
    for name in filter(None, listed):
        if (ROOT / name).is_file():
            (to / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, to / name)
    return to


def compiles(workspace: Path, path: Path) -> str | None:
    """None if the copy's C builds (the compiled steps' library for a file of theirs, the standalone FMUs), else
    the outcome: refused (the library's layout check refuses it) or stillborn (it does not compile)."""
    with tempfile.TemporaryDirectory(prefix="twolink_mutant_") as scratch:
        if path.relative_to(workspace) in STEP_FILES:
            try:
                compile_native_step(Path(scratch), [workspace / s.relative_to(ROOT) for s in NATIVE_SOURCES])
            except NativeBuildError as error:  # a library whose layout check refuses it fails the build: killed
                return "refused" if "does not load" in str(error) else "stillborn"
        built = subprocess.run([sys.executable, "-c", BUILD, scratch], cwd=workspace, capture_output=True)
        return None if built.returncode == 0 else "stillborn"


def run_mutant(workspace: Path, path: Path, offset: int, original: str, replacement: str) -> str:
    """killed, survived, timeout, refused or stillborn, of the mutant in the copy `workspace`; its file restored."""
    relative = path.relative_to(ROOT)
    path = workspace / relative
    text = path.read_text()
    assert text[offset:offset + len(original)] == original
    try:
        path.write_text(text[:offset] + replacement + text[offset + len(original):])
        failed_build = compiles(workspace, path)
        if failed_build:
            return failed_build
        env = {**os.environ, "TWOLINK_REQUIRE_COMPILED": "1"}
        for tests in ((STEP_TESTS,) if relative in STEP_FILES else ()) + (STANDALONE_TESTS,):
            command = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests]
            try:
                done = subprocess.run(command, cwd=workspace, env=env, capture_output=True, timeout=TIMEOUT)
            except subprocess.TimeoutExpired:
                return "timeout"
            if done.returncode != 0:
                return "killed"
        return "survived"
    finally:
        path.write_text(text)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sample", type=int, default=0, help="run this many mutants, drawn at random (0: all)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--file", action="append", type=Path, help="a C file (default: every file of native/)")
    parser.add_argument("--out", type=Path, default=ROOT / "mutants-c.jsonl")
    args = parser.parse_args()
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # the copy is removed on the way out
    every = [m for path in (args.file or C_FILES) for m in mutants(Path(path).resolve())]
    chosen = sorted(random.Random(args.seed).sample(every, args.sample)) if 0 < args.sample < len(every) else every
    print(f"{len(every)} mutants, running {len(chosen)}", flush=True)
    counts = {"killed": 0, "timeout": 0, "refused": 0, "survived": 0, "stillborn": 0}
    with args.out.open("w") as log, tempfile.TemporaryDirectory(prefix="twolink_mutate_c_") as scratch:
        workspace = copy_of_checkout(Path(scratch))
        for i, (path, offset, original, replacement, line) in enumerate(chosen, 1):
            outcome = run_mutant(workspace, path, offset, original, replacement)
            counts[outcome] += 1
            where = f"{path.relative_to(ROOT)}:{line}"
            log.write(json.dumps({"where": where, "offset": offset, "from": original, "to": replacement,
                                  "outcome": outcome}) + "\n")
            log.flush()
            print(f"[{i}/{len(chosen)}] {outcome:9s} {where} {original.strip()!r} -> {replacement.strip()!r}",
                  flush=True)
    killed = counts["killed"] + counts["timeout"] + counts["refused"]
    scored = killed + counts["survived"]
    print(f"killed {killed} (timeouts {counts['timeout']}, refused at load {counts['refused']}), survived {counts['survived']}, stillborn "
          f"{counts['stillborn']}; score {killed / scored:.1%}" if scored else "no mutant ran")
    return 0


if __name__ == "__main__":
    sys.exit(main())
