"""`twolink validate` on hostile FMUs built here: a binary that ends the process or loops when loaded, paths that
are no FMU file (a folder, a /dev/zero symlink, a missing file), several FMUs at once."""
from __future__ import annotations

import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from helpers import twolink

from orchestrator.cosim.probe import probe_problems
from orchestrator.registry import PLANT

CONSTRUCTORS = {  # a library whose constructor runs when the FMU's binary is loaded
    "exit0": "#include <stdlib.h>\n__attribute__((constructor)) static void leave(void) { exit(0); }\n",
    "loop": "#include <unistd.h>\n__attribute__((constructor)) static void spin(void) { for (;;) pause(); }\n",
}


def hostile_fmu(fmu_dir: Path, folder: Path, kind: str) -> Path:
    """The plant FMU with its binary replaced by a tiny library compiled from CONSTRUCTORS[kind]."""
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.skip("no C compiler: the hostile binaries cannot be built")
    source, library = folder / f"{kind}.c", folder / f"{kind}.so"
    source.write_text(CONSTRUCTORS[kind])
    subprocess.run([compiler, "-shared", "-fPIC", "-o", str(library), str(source)], check=True)
    fmu = folder / f"{kind}.fmu"
    with zipfile.ZipFile(fmu_dir / PLANT.fmu) as good, zipfile.ZipFile(fmu, "w") as bad:
        for item in good.infolist():
            data = library.read_bytes() if item.filename.endswith("/TwoLinkPlant.so") else good.read(item)
            bad.writestr(item, data)
    return fmu


def test_validate_fails_a_binary_that_ends_the_process_when_loaded(fmu_dir, tmp_path):
    """Was: `0 problem(s)`, exit 0: the probe's child exited 0 inside the FMU's constructor, before any step."""
    fmu = hostile_fmu(fmu_dir, tmp_path, "exit0")
    result = twolink("validate", str(fmu), timeout=180)
    assert result.returncode == 1, result.stdout + result.stderr
    assert "ended the process early (exit status 0 before the step reported back)" in result.stdout


def test_the_probe_kills_a_binary_that_loops_when_loaded(fmu_dir, tmp_path):
    """Was: `validate` hung. The probe's time limit (120 s in `validate`; 5 s here) kills the child."""
    fmu = hostile_fmu(fmu_dir, tmp_path, "loop")
    assert probe_problems(fmu, timeout=5.0) == ["instantiating and stepping it once did not finish in 5 s (killed)"]


def test_validate_says_what_a_path_is_and_reports_every_fmu(fmu_dir, tmp_path):
    """Was: a folder or a /dev/zero symlink was "not found", and validate stopped at the first of them."""
    (tmp_path / "folder.fmu").mkdir()
    (tmp_path / "zero.fmu").symlink_to("/dev/zero")
    (tmp_path / "dangling.fmu").symlink_to(tmp_path / "gone")
    paths = [tmp_path / name for name in ("folder.fmu", "zero.fmu", "dangling.fmu", "missing.fmu")]
    result = twolink("validate", *map(str, paths), str(fmu_dir / PLANT.fmu), timeout=180)
    assert result.returncode == 1, result.stdout + result.stderr
    out = result.stdout
    assert f"FMU file {paths[0]}: is a folder, not an FMU file" in out
    assert f"FMU file {paths[1]}: is a character device (a symlink to /dev/zero), not an FMU file" in out
    assert f"FMU file {paths[2]}: not found (a symlink to a missing file)" in out
    assert f"FMU file {paths[3]}: not found" in out
    assert f"{fmu_dir / PLANT.fmu}: 0 problem(s)" in out and out.count("1 problem(s)") == 4
    assert os.path.exists("/dev/zero")  # untouched


@pytest.mark.parametrize("extra, problem", [
    (("../evil.txt", b"x"), "entry '../evil.txt': must be a relative path with forward slashes, no '..'"),
    (("resources/zeros.bin", bytes(300_000_000)), "its entries unpack to 287 MiB, more than 256 MiB"),
])
def test_an_fmu_that_would_unpack_outside_its_folder_or_beyond_the_limit_is_never_extracted(fmu_dir, tmp_path,
                                                                                            extra, problem):
    """Was: extracted (`..` entries are dropped by zipfile, 300 MB written to TMPDIR), then run or validated."""
    fmu = tmp_path / PLANT.fmu
    shutil.copy(fmu_dir / PLANT.fmu, fmu)
    with zipfile.ZipFile(fmu, "a", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(*extra)
    result = twolink("validate", str(fmu), timeout=180)
    assert result.returncode == 1 and f"FMU file {fmu}: {problem}" in result.stdout, result.stdout + result.stderr
