"""Run a command as on a newcomer's machine: the same PATH, less the optional tools (README, "Optional tools").

    python tools/without_optional_tools.py COMMAND [ARG]...

PATH becomes one folder of links (build/newcomer-path) to every program on PATH except the optional tools'
(mingw-w64, wine, valgrind, the aarch64 cross-compiler, qemu-user, CMake, the FMI Compliance Checker), and
TWOLINK_REQUIRE_TOOLS is unset:
the tests that need a hidden tool must then skip with its name, the others must pass. `.ci/run` runs the tests
marked `tools` this way (issue 26); tests/fmu/test_standalone.py builds with `path_without_optional_tools`.
"""
from __future__ import annotations

import fnmatch
import os
import shutil
import subprocess
import sys
from pathlib import Path

# The optional tools' program names (shell patterns), by the Debian package that brings them.
OPTIONAL_PROGRAMS = {
    "gcc-mingw-w64-x86-64": ("x86_64-w64-mingw32-*", "i686-w64-mingw32-*"),
    "wine, wine64": ("wine*",),
    "valgrind": ("valgrind*", "vgdb", "callgrind*", "cg_*", "ms_print"),
    "gcc-aarch64-linux-gnu": ("aarch64-linux-gnu-*",),
    "qemu-user": ("qemu-*",),
    "cmake": ("cmake", "ctest", "cpack", "ccmake"),
    "the FMI Compliance Checker": ("fmuCheck*",),
}


def is_optional(name: str) -> bool:
    return any(fnmatch.fnmatchcase(name, pattern) for patterns in OPTIONAL_PROGRAMS.values() for pattern in patterns)


def path_without_optional_tools(folder: Path, path: str | None = None) -> str:
    """Fill `folder` with links to the programs on `path` (default: PATH), first one of a name wins, the optional
    tools left out; returns the PATH to use (that folder alone)."""
    for entry in (path if path is not None else os.environ.get("PATH", "")).split(os.pathsep):
        directory = Path(entry)
        if not entry or not directory.is_dir():
            continue
        for program in directory.iterdir():
            link = folder / program.name
            if is_optional(program.name) or link.exists() or link.is_symlink() or not os.access(program, os.X_OK):
                continue
            link.symlink_to(program)
    return str(folder)


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    # A folder that outlives the command (build/ is the checkout's scratch, ignored by git): a venv made under this
    # PATH links its python to the link here, which a temporary folder would take away with it.
    folder = Path(__file__).resolve().parents[1] / "build" / "newcomer-path"
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    environment = {k: v for k, v in os.environ.items() if k != "TWOLINK_REQUIRE_TOOLS"}
    environment["PATH"] = path_without_optional_tools(folder)
    return subprocess.run(argv, env=environment).returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
