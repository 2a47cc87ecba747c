"""The C toolchain of every build (the compiled steps' library, the standalone FMUs, the bench's floor FMUs):
compiler discovery, the source lists and flags of native/sources (the one list native/CMakeLists.txt reads too),
one compile call, and its error (the compiler's first error line)."""
from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import tempfile
from pathlib import Path

from orchestrator.errors import NativeBuildError, UserError

ROOT = Path(__file__).resolve().parent.parent
NATIVE_DIR = ROOT / "native"  # the project's C tree
SOURCES_FILE = NATIVE_DIR / "sources"
WINDOWS_COMPILER = "x86_64-w64-mingw32-gcc"  # Debian: gcc-mingw-w64-x86-64
AARCH64_COMPILER = "aarch64-linux-gnu-gcc"  # Debian: gcc-aarch64-linux-gnu


def find_compiler() -> list[str] | None:
    """The system C compiler's command: $CC (split as a shell would), else cc or gcc on PATH; None if there is none.
    A $CC no shell would take (an unclosed quote) is a one-line UserError."""
    try:
        command = shlex.split(os.environ.get("CC", ""))
    except ValueError as error:
        raise UserError(f"CC = {os.environ['CC']!r}: not a command line ({error})") from None
    command = command or [shutil.which("cc") or shutil.which("gcc") or ""]
    if os.name == "nt" or not shutil.which(command[0]):
        return None
    return command


def cross_compiler(name: str) -> list[str] | None:
    """A cross compiler by its name on PATH (WINDOWS_COMPILER, AARCH64_COMPILER), or None."""
    path = shutil.which(name)
    return [path] if path else None


def source_lists(path: Path = SOURCES_FILE) -> dict[str, tuple[str, ...]]:
    """native/sources: NAME -> its files or flags."""
    lists = {}
    for line in path.read_text().splitlines():
        words = line.split("#", 1)[0].split()
        if words:
            lists[words[0]] = tuple(words[1:])
    return lists


def sources(name: str) -> list[Path]:
    """The files of native/sources' list `name`, as paths in native/."""
    return [NATIVE_DIR / file for file in source_lists()[name]]


def flags(*names: str) -> tuple[str, ...]:
    """FLAGS, then the lists `names` (e.g. FMU_FLAGS) of native/sources."""
    lists = source_lists()
    return tuple(flag for name in ("FLAGS", *names) for flag in lists[name])


def first_error(stderr: str) -> str:
    """The compiler's first line that says error, else its first line."""
    lines = [line.strip() for line in stderr.splitlines() if line.strip()]
    return next((line for line in lines if "error" in line.lower()), lines[0] if lines else "no message")


def compile_library(compiler: list[str], sources: list[Path], target: Path, extra=(), failure: str = "",
                    lists=()) -> Path:
    """sources compiled and linked into the shared library target with FLAGS, the flag lists `lists` of
    native/sources (FMU_FLAGS) and extra (include folders, definitions, -fPIC, ...). NativeBuildError "failure: the
    compiler's first error" if they do not compile."""
    command = [*compiler, *flags(*lists), "-shared", *extra, "-o", str(target), *map(str, sources), "-lm"]
    returncode, stderr = run_compiler(command)
    if returncode != 0:
        failure = failure or f"compiling {target.name} with {' '.join(compiler)} failed"
        raise NativeBuildError(f"{failure}: {first_error(stderr)}")
    return target


def run_compiler(command: list[str]) -> tuple[int, str]:
    """(exit status, stderr) of a compiler's command line. Its temporary files (cc*.s, cc*.o) go to a folder of
    their own, removed after it: a Ctrl-C or SIGTERM that stops it midway leaves nothing in $TMPDIR (seen with
    subprocess.run, which kills the compiler: a cc*.s left behind)."""
    with tempfile.TemporaryDirectory(prefix="twolink-cc-") as scratch, \
            subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env={**os.environ, "TMPDIR": scratch}) as compiling:
        try:
            _, stderr = compiling.communicate()
        except BaseException:
            compiling.terminate()
            compiling.wait()
            raise
    return compiling.returncode, stderr


INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.MULTILINE)


def include_graph(folder: Path = NATIVE_DIR) -> dict[str, list[str]]:
    """Which file of the C tree includes which (#include "..."), by file name, in the order written."""
    return {path.name: INCLUDE.findall(path.read_text()) for path in sorted(folder.glob("*.[ch]"))}
