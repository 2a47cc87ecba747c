"""Builds the project's FMUs with pythonfmu, with the compiled steps when a C compiler is there."""
from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

from pythonfmu import FmuBuilder

from orchestrator.errors import UserError, kind_of
from orchestrator.registry import MODELS
from plant_fmu import native

ROOT = Path(__file__).resolve().parent.parent
# The compiled steps, one library (plant_fmu/native.py, controller_fmu/native.py).
NATIVE_SOURCES = (ROOT / "native" / "rk_native.c", ROOT / "native" / "step_native.c")
# No -ffast-math, no fused multiply-add: the compiled steps must give the Python steps' bits.
C_FLAGS = ("-O2", "-shared", "-fPIC", "-ffp-contract=off", "-fno-fast-math")


NO_COMPILER = "no C compiler (cc, gcc or $CC): the FMUs will run the Python steps (about 10x slower)"


class NoCompilerWarning(UserWarning):
    """build_fmus found no C compiler: the FMUs run the Python steps."""


class NativeBuildError(UserError):
    """The project's C sources did not compile (or the library did not load): the compiler's first error."""


def find_compiler() -> list[str] | None:
    """The C compiler's command: $CC (split as a shell would), else cc or gcc on PATH; None if there is none."""
    command = _cc_command() or [shutil.which("cc") or shutil.which("gcc") or ""]
    if os.name == "nt" or not shutil.which(command[0]):
        return None
    return command


def _cc_command() -> list[str]:
    """$CC split as a shell would; a one-line UserError for one no shell would take (an unclosed quote)."""
    try:
        return shlex.split(os.environ.get("CC", ""))
    except ValueError as error:
        raise UserError(f"CC = {os.environ['CC']!r}: not a command line ({error})") from None


def check_outputs(out_dir: Path, names) -> None:
    """Before anything is compiled, for both flavours: `out_dir` (created if missing) must take new files, and
    nothing at out_dir/NAME may be anything but a regular file: a link, a FIFO, a folder named X.fmu are never
    replaced nor written into. Also checks $CC."""
    _cc_command()
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise UserError(f"output folder {out_dir}: cannot create it ({error.strerror})") from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".twolink-probe.", dir=out_dir)  # the only test that holds for root
        os.close(fd)
        os.remove(probe)
    except OSError as error:
        raise UserError(f"output folder {out_dir}: cannot write in it ({error.strerror})") from None
    for name in names:
        try:
            kind = kind_of(os.lstat(out_dir / name).st_mode)
        except FileNotFoundError:
            continue
        if kind:
            raise UserError(f"output file {out_dir / name}: is {kind}: not replacing it with an FMU (remove it, or "
                            "build into another folder)")


def _first_error(stderr: str) -> str:
    """The compiler's first line that says error, else its first line."""
    lines = [line.strip() for line in stderr.splitlines() if line.strip()]
    return next((line for line in lines if "error" in line.lower()), lines[0] if lines else "no message")


def compile_native_step(out_dir: Path, sources=None) -> Path | None:
    """The sources (default NATIVE_SOURCES) compiled into one library in out_dir; None without a compiler
    (find_compiler; then the FMUs run the pure-Python steps, plant_fmu/native.py, controller_fmu/native.py).

    Raises NativeBuildError if they do not compile or the library does not load: the project's C is broken."""
    compiler = find_compiler()
    if compiler is None:
        return None
    target = out_dir / native.LIBRARY_NAME
    result = subprocess.run([*compiler, *C_FLAGS, "-o", str(target), *map(str, sources or NATIVE_SOURCES), "-lm"],
                            capture_output=True, text=True)
    if result.returncode != 0:
        raise NativeBuildError(f"the compiled steps do not compile: {_first_error(result.stderr)}")
    if native.load(target) is None:
        raise NativeBuildError(f"the compiled steps' library {target.name} does not load")
    return target


def build_fmus(out_dir: Path, compiled: bool = True, standalone: bool = False, notes: list | None = None,
               fmi_version: int = 2) -> list[Path]:
    """Build every FMU of the project into out_dir; returns their paths.

    compiled: bundle the compiled steps (the plant's Runge-Kutta step, bit-identical to the Python one, and the
    controller's); without a C compiler they are left out, with a warning (NO_COMPILER). NativeBuildError if the
    project's C does not compile (compiled=False builds without it). standalone: the C-only twins instead
    (orchestrator/standalone/build.py; raises its StandaloneBuildError without a compiler), what was not built
    (win64 without mingw-w64) appended to notes.
    fmi_version: 2, or 3 for the standalone FMUs as FMI 3.0 co-simulation FMUs (the pythonfmu ones are FMI 2.0)."""
    if fmi_version != 2 and not standalone:
        raise ValueError("the pythonfmu FMUs are FMI 2.0 only: fmi_version=3 needs standalone=True")
    check_outputs(out_dir, [model.fmu for model in MODELS.values()])
    if standalone:
        from orchestrator.standalone.build import build_standalone_fmus

        built, skipped = build_standalone_fmus(out_dir, fmi_version)
        if notes is not None:
            notes.extend(skipped)
        return built
    built = []
    with tempfile.TemporaryDirectory(prefix="twolink_native_") as scratch:
        library = compile_native_step(Path(scratch)) if compiled else None
        if compiled and library is None:
            warnings.warn(NO_COMPILER, NoCompilerWarning, stacklevel=2)
        for model in MODELS.values():
            target = out_dir / model.fmu
            files = [ROOT / package for package in model.packages] + ([library] if library else [])
            FmuBuilder.build_FMU(ROOT / model.slave, dest=target, project_files=files)
            built.append(target)
    return built
