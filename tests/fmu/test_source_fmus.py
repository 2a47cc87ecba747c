"""The standalone FMUs as source FMUs: their C in sources/ (FMI 2.0 <SourceFiles>, FMI 3.0
sources/buildDescription.xml), `--no-sources` without it, and `fmpy compile` (FMPy's CMake project) on a copy
without binaries/ builds each one, whose closed loop equals the prebuilt FMUs'."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description

from helpers import missing_tool, rewritten_fmus, simulated_csv, twolink
from orchestrator.registry import CONTROLLER, PLANT
from orchestrator.standalone.build import MODELS, build_model

NAMES = (PLANT.fmu, CONTROLLER.fmu)
FMI_HEADERS = re.compile(r"fmi[23]\w*\.h")  # the importer's (FMPy's c-code/)


def fmu_dirs(standalone_dir, standalone3_dir):
    return {2: standalone_dir, 3: standalone3_dir}


@pytest.mark.parametrize("version", [2, 3])
def test_both_versions_carry_their_sources_and_each_include_is_there(standalone_dir, standalone3_dir, version):
    for name in NAMES:
        fmu = fmu_dirs(standalone_dir, standalone3_dir)[version] / name
        units = read_model_description(str(fmu)).buildConfigurations[0].sourceFileSets[0].sourceFiles
        with zipfile.ZipFile(fmu) as archive:
            shipped = {n[len("sources/"):] for n in archive.namelist() if n.startswith("sources/")}
            includes = {included for n in shipped if n.endswith((".c", ".h"))
                        for included in re.findall(r'#\s*include\s+"([^"]+)"', archive.read(f"sources/{n}").decode())}
        assert units[0] == f"fmi{version}_glue.c" and set(units) <= shipped
        assert {i for i in includes if not FMI_HEADERS.fullmatch(i)} <= shipped
        assert ("buildDescription.xml" in shipped) == (version == 3)


def test_no_sources_leaves_them_out(tmp_path):
    fmu = build_model(MODELS[0], tmp_path, [], windows=False, fmi_version=3, sources=False)
    with zipfile.ZipFile(fmu) as archive:
        assert not [n for n in archive.namelist() if n.startswith("sources/")]
    fmu = build_model(MODELS[0], tmp_path, [], windows=False, fmi_version=2, sources=False)
    assert read_model_description(str(fmu)).buildConfigurations == []


@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_compile_builds_them_and_the_loop_equals_the_prebuilt_one(standalone_dir, standalone3_dir, tmp_path,
                                                                       version):
    """Within 1e-9 rad and 1e-6 N.m: FMPy's CMake project compiles without this project's flags (no
    -ffp-contract=off), so another compiler may fuse multiply-adds; on x86-64 GCC does not and the bits agree."""
    if shutil.which("cmake") is None:
        missing_tool("cmake is not installed (Debian: apt-get install cmake): fmpy compile needs it")
    prebuilt = fmu_dirs(standalone_dir, standalone3_dir)[version]
    sources = rewritten_fmus(prebuilt, tmp_path / "sources",
                             lambda fmu, name, data: None if name.startswith("binaries/") else data)
    for name in NAMES:
        result = subprocess.run([sys.executable, "-c", "from fmpy.cli import main; main()", "compile",
                                 str(sources / name)], capture_output=True, text=True)
        assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    compiled = simulated_csv(sources, tmp_path / "compiled.csv", 5.0)
    reference = simulated_csv(prebuilt, tmp_path / "prebuilt.csv", 5.0)
    assert len(compiled) == len(reference) == 501
    angles = [c for c in reference.columns if c.startswith("plant.q[")]
    torques = [c for c in reference.columns if c.startswith("controller.tau")]
    assert np.max(np.abs(compiled[angles].to_numpy() - reference[angles].to_numpy())) <= 1e-9
    assert np.max(np.abs(compiled[torques].to_numpy() - reference[torques].to_numpy())) <= 1e-6


def test_no_sources_without_standalone_is_one_line(tmp_path):
    run = twolink("build", "--no-sources", "--out", str(tmp_path / "fmus"))
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert run.stderr.strip() == ("twolink build: error: sources=False (--no-sources): only the standalone FMUs carry "
                                  "sources (standalone=True, --standalone)")
