"""Builds the project's FMUs with pythonfmu, with the plant's compiled step when a C compiler is there."""
from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from pythonfmu import FmuBuilder

from plant_fmu import native

ROOT = Path(__file__).resolve().parent.parent
PLANT_FMU = "TwoLinkPlant.fmu"
CONTROLLER_FMU = "FLMPCController.fmu"

# FMU file name -> (slave script, packages bundled into the FMU's resources)
FMU_SOURCES = {
    PLANT_FMU: ("plant_fmu/twolink_plant_slave.py", ("plant_fmu", "twolink_shared")),
    # The controller's FL uses the arm's equations: it bundles plant_fmu too.
    CONTROLLER_FMU: ("controller_fmu/flmpc_controller_slave.py", ("controller_fmu", "plant_fmu", "twolink_shared")),
}
# The compiled steps, one library (plant_fmu/native.py, controller_fmu/native.py).
NATIVE_SOURCES = (ROOT / "plant_fmu" / "rk_native.c", ROOT / "controller_fmu" / "step_native.c")
# No -ffast-math, no fused multiply-add: the compiled steps must give the Python steps' bits.
C_FLAGS = ("-O2", "-shared", "-fPIC", "-ffp-contract=off", "-fno-fast-math")


def compile_native_step(out_dir: Path) -> Path | None:
    """NATIVE_SOURCES compiled into one library in out_dir (the system's cc, or $CC); None without a compiler or
    if it fails.

    The FMUs then run the pure-Python steps (plant_fmu/native.py, controller_fmu/native.py)."""
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if compiler is None or os.name == "nt":
        return None
    target = out_dir / native.LIBRARY_NAME
    result = subprocess.run([compiler, *C_FLAGS, "-o", str(target), *map(str, NATIVE_SOURCES), "-lm"],
                            capture_output=True, text=True)
    if result.returncode != 0 or native.load(target) is None:
        return None
    return target


def build_fmus(out_dir: Path, compiled: bool = True, standalone: bool = False, notes: list | None = None,
               fmi_version: int = 2) -> list[Path]:
    """Build every FMU of the project into out_dir; returns their paths.

    compiled: bundle the compiled steps (the plant's Runge-Kutta step, bit-identical to the Python one, and the
    controller's) if they compile. standalone: the C-only twins instead (orchestrator/standalone/build.py; raises
    its StandaloneBuildError without a compiler), what was not built (win64 without mingw-w64) appended to notes.
    fmi_version: 2, or 3 for the standalone FMUs as FMI 3.0 co-simulation FMUs (the pythonfmu ones are FMI 2.0)."""
    if standalone:
        from orchestrator.standalone.build import build_standalone_fmus

        built, skipped = build_standalone_fmus(out_dir, fmi_version)
        if notes is not None:
            notes.extend(skipped)
        return built
    if fmi_version != 2:
        raise ValueError("the pythonfmu FMUs are FMI 2.0 only: fmi_version=3 needs standalone=True")
    out_dir.mkdir(parents=True, exist_ok=True)
    built = []
    with tempfile.TemporaryDirectory(prefix="twolink_native_") as scratch:
        library = compile_native_step(Path(scratch)) if compiled else None
        for name, (script, packages) in FMU_SOURCES.items():
            target = out_dir / name
            files = [ROOT / package for package in packages] + ([library] if library else [])
            FmuBuilder.build_FMU(ROOT / script, dest=target, project_files=files)
            built.append(target)
    return built
