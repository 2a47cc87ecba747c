"""Builds the project's FMUs with pythonfmu, with the plant's compiled step when a C compiler is there."""
from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from pythonfmu import FmuBuilder

from orchestrator.registry import MODELS
from plant_fmu import native

ROOT = Path(__file__).resolve().parent.parent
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


def build_fmus(out_dir: Path, compiled: bool = True) -> list[Path]:
    """Build every FMU of the project into out_dir; returns their paths.

    compiled: bundle the compiled steps (the plant's Runge-Kutta step, bit-identical to the Python one, and the
    controller's) if they compile."""
    out_dir.mkdir(parents=True, exist_ok=True)
    built = []
    with tempfile.TemporaryDirectory(prefix="twolink_native_") as scratch:
        library = compile_native_step(Path(scratch)) if compiled else None
        for model in MODELS.values():
            target = out_dir / model.fmu
            files = [ROOT / package for package in model.packages] + ([library] if library else [])
            FmuBuilder.build_FMU(ROOT / model.slave, dest=target, project_files=files)
            built.append(target)
    return built
