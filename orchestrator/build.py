"""Builds the project's FMUs with pythonfmu, with the compiled steps when a C compiler is there."""
from __future__ import annotations

import os
import tempfile
import warnings
from pathlib import Path

from pythonfmu import FmuBuilder

from orchestrator import toolchain
from orchestrator.errors import NativeBuildError, NoCompilerWarning, UserError, kind_of
from orchestrator.registry import MODELS
from orchestrator.toolchain import find_compiler
from plant_fmu import native

ROOT = toolchain.ROOT
# The compiled steps, one library (plant_fmu/native.py, controller_fmu/native.py): native/sources' NATIVE list.
NATIVE_SOURCES = tuple(toolchain.sources("NATIVE"))


NO_COMPILER = "no C compiler (cc, gcc or $CC): the FMUs will run the Python steps (about 10x slower)"




def check_outputs(out_dir: Path, names) -> None:
    """Before anything is compiled, for both flavours: `out_dir` (created if missing) must take new files, and
    nothing at out_dir/NAME may be anything but a regular file: a link, a FIFO, a folder named X.fmu are never
    replaced nor written into. Also checks $CC."""
    toolchain.find_compiler()  # $CC: a command line, or a one-line error before anything is written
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


def compile_native_step(out_dir: Path, sources=None) -> Path | None:
    """The sources (default NATIVE_SOURCES) compiled into one library in out_dir; None without a compiler
    (find_compiler; then the FMUs run the pure-Python steps, plant_fmu/native.py, controller_fmu/native.py).

    Raises NativeBuildError if they do not compile or the library does not load: the project's C is broken."""
    compiler = find_compiler()
    if compiler is None:
        return None
    target = toolchain.compile_library(compiler, list(sources or NATIVE_SOURCES), out_dir / native.LIBRARY_NAME,
                                       ["-fPIC", f"-I{toolchain.NATIVE_DIR}"], "the compiled steps do not compile")
    if native.load(target) is None:
        raise NativeBuildError(f"the compiled steps' library {target.name} does not load")
    return target


def build_fmus(out_dir: Path, compiled: bool = True, standalone: bool = False, notes: list | None = None,
               fmi_version: int = 2, sources: bool = True) -> list[Path]:
    """Build every FMU of the project into out_dir; returns their paths.

    compiled: bundle the compiled steps (the plant's Runge-Kutta step, bit-identical to the Python one, and the
    controller's); without a C compiler they are left out, with a warning (NO_COMPILER). NativeBuildError if the
    project's C does not compile (compiled=False builds without it). standalone: the C-only twins instead
    (orchestrator/standalone/build.py; raises its StandaloneBuildError without a compiler), what was not built
    (win64 without mingw-w64) appended to notes.
    fmi_version: 2, or 3 for the standalone FMUs as FMI 3.0 co-simulation FMUs (the pythonfmu ones are FMI 2.0).
    sources: the standalone FMUs carry their C in sources/ (source FMUs too)."""
    if not sources and not standalone:
        raise UserError("sources=False (--no-sources): only the standalone FMUs carry sources (standalone=True, "
                        "--standalone)")
    if fmi_version != 2 and not standalone:
        raise UserError(f"fmi_version={fmi_version} (--fmi-version): only the standalone FMUs are built for FMI 3.0 "
                        "(standalone=True, --standalone)")
    check_outputs(out_dir, [model.fmu for model in MODELS.values()])
    if standalone:
        from orchestrator.standalone.build import build_standalone_fmus

        built, skipped = build_standalone_fmus(out_dir, fmi_version, sources)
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
