"""native/ as a C project of its own: the committed generated headers are the declarations' (a stale one fails),
and `cmake -S native -B build && cmake --build build` with no Python on PATH makes binaries that, put into the
standalone FMUs, give `twolink simulate`'s numbers."""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np

from helpers import missing_tool, rewritten_fmus, simulated_csv
from orchestrator import toolchain
from orchestrator.registry import PLANT
from orchestrator.standalone import build

PLATFORM_FOLDERS = {2: "linux64", 3: "x86_64-linux"}


def stale_headers(folder: Path) -> list[str]:
    """The models whose folder / <identifier> / generated.h is not what the declarations generate."""
    return [model.identifier for model in build.MODELS
            if (folder / model.identifier / "generated.h").read_text() != build.generated_header(model)]


def test_the_committed_generated_headers_are_the_declarations():
    assert stale_headers(build.GENERATED_DIR) == [], f"stale: regenerate them with {build.REGENERATE}"


def test_a_stale_header_is_seen(tmp_path):
    copy = tmp_path / "generated"
    shutil.copytree(build.GENERATED_DIR, copy)
    header = copy / PLANT.fmu[:-4] / "generated.h"
    header.write_text(header.read_text().replace("#define STRING_SIZE 256", "#define STRING_SIZE 255"))
    assert stale_headers(copy) == [PLANT.fmu[:-4]]


def test_the_build_is_stable_and_the_guid_is_in_the_header():
    """Two generations give the same header; each FMI version's GUID in it is the one the description gets."""
    for model in build.MODELS:
        made = build.interface(model)
        assert made.header == build.generated_header(model)
        for guid in made.guids.values():
            assert f'#define MODEL_GUID "{guid}"' in made.header


def path_without_python(folder: Path) -> str:
    """A PATH folder with every program of /usr/bin and /bin but Python's."""
    folder.mkdir()
    for directory in ("/usr/bin", "/bin"):
        for program in Path(directory).iterdir():
            if "python" not in program.name.lower() and not (folder / program.name).exists():
                (folder / program.name).symlink_to(program)
    assert shutil.which("python3", path=str(folder)) is None
    return str(folder)


def cmake_build(tmp_path: Path) -> Path:
    if shutil.which("cmake") is None:
        missing_tool("cmake is not installed (Debian: apt-get install cmake)")
    path = path_without_python(tmp_path / "bin")
    environment = {"PATH": path, "HOME": str(tmp_path)}
    out = tmp_path / "build"
    for command in (["cmake", "-S", str(toolchain.NATIVE_DIR), "-B", str(out)], ["cmake", "--build", str(out)]):
        result = subprocess.run(command, capture_output=True, text=True, env=environment)
        assert result.returncode == 0, result.stdout + result.stderr
    return out


def with_binaries(fmu_dir: Path, binaries: Path, version: int, out: Path) -> Path:
    """Copies of the standalone FMUs whose binary for this machine is CMake's."""
    def entry(fmu: str, name: str, data: bytes) -> bytes:
        own = f"binaries/{PLATFORM_FOLDERS[version]}/{fmu[:-4]}.so"
        return (binaries / f"fmi{version}" / f"{fmu[:-4]}.so").read_bytes() if name == own else data

    return rewritten_fmus(fmu_dir, out, entry)


def test_cmake_builds_without_python_and_its_binaries_give_twolink_simulates_numbers(
        standalone_dir, standalone3_dir, tmp_path):
    binaries = cmake_build(tmp_path)
    assert (binaries / f"twolink_native{'.dll' if os.name == 'nt' else '.so'}").is_file()
    for version, fmu_dir in ((2, standalone_dir), (3, standalone3_dir)):
        reference = simulated_csv(fmu_dir, tmp_path / f"reference{version}.csv", 2.0)
        cmake = simulated_csv(with_binaries(fmu_dir, binaries, version, tmp_path / f"cmake{version}"),
                              tmp_path / f"cmake{version}.csv", 2.0)
        assert list(cmake.columns) == list(reference.columns)
        assert len(reference) > 100
        np.testing.assert_array_equal(cmake.to_numpy(), reference.to_numpy())  # the same flags: the same bits
