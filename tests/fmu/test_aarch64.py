"""The FMI 3.0 standalone FMUs' aarch64-linux binaries (built where aarch64-linux-gnu-gcc is installed), run under
qemu-user by the project's FMI 3.0 C host cross-compiled: each FMU's run equals x86-64's (-ffp-contract=off makes
the arithmetic the same; GCC fuses multiply-adds on aarch64 without it)."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from helpers import missing_tool
from orchestrator import registry, toolchain
from test_standalone_fmi3 import fmi3_command, host3  # noqa: F401 (host3: the x86-64 host, a fixture)
from test_standalone_hosts import CONTROLLER_RUN, Extracted, compiled, rows_of

SYSROOT = Path("/usr/aarch64-linux-gnu")  # Debian's aarch64 C library (libc6-arm64-cross)
ELF_MACHINE_AARCH64 = 183


@pytest.fixture(scope="module")
def qemu_host(tmp_path_factory) -> list[str]:
    """tests/fmu/c_host/fmi3_host.c for aarch64, run by qemu-aarch64 with the aarch64 C library."""
    cross, qemu = shutil.which(toolchain.AARCH64_COMPILER), shutil.which("qemu-aarch64")
    if cross is None or qemu is None:
        missing_tool("aarch64-linux-gnu-gcc or qemu-aarch64 is not installed (Debian: gcc-aarch64-linux-gnu, "
                     "qemu-user)")
    host = compiled(cross, "fmi3_host.c", tmp_path_factory.mktemp("aarch64") / "fmi3_host", ["-ldl"])
    return [qemu, "-L", str(SYSROOT), str(host)]


def as_aarch64_host_sees_it(fmu: Extracted) -> None:
    """The aarch64 binary where the host, whose platform folder is fixed at x86_64-linux for any Linux, opens it."""
    binary = fmu.folder / "binaries" / "aarch64-linux" / f"{fmu.identifier}.so"
    assert binary.read_bytes()[18] == ELF_MACHINE_AARCH64  # e_machine, little-endian
    shutil.copy(binary, fmu.folder / "binaries" / "x86_64-linux" / binary.name)


@pytest.mark.parametrize("name, outputs, values", [
    (registry.PLANT.fmu, ["q[1]", "q[2]", "qd[2]", "energy"], {"q_start[1]": 0.5, "tau[1]": 250.0}),
    (registry.CONTROLLER.fmu, *CONTROLLER_RUN)])
def test_the_aarch64_binaries_under_qemu_equal_x86_64s(standalone_dir, standalone3_dir, host3, qemu_host, tmp_path,
                                                       name, outputs, values):
    """300 steps each; within 1e-9 (rad, N.m): the same C and flags, another CPU's libm (sin, cos) aside."""
    twin = Extracted(standalone_dir / name, tmp_path / "fmi2")
    x86 = Extracted(standalone3_dir / name, tmp_path / "x86_64")
    arm = Extracted(standalone3_dir / name, tmp_path / "aarch64")
    as_aarch64_host_sees_it(arm)
    reference = subprocess.run(fmi3_command(x86, twin, host3, 300, outputs, values), capture_output=True, text=True,
                               timeout=60)
    emulated = subprocess.run([*qemu_host[:-1], *fmi3_command(arm, twin, Path(qemu_host[-1]), 300, outputs, values)],
                              capture_output=True, text=True, timeout=300)
    assert reference.returncode == 0 and emulated.returncode == 0, emulated.stderr[-2000:]
    rows, expected = rows_of(emulated.stdout), rows_of(reference.stdout)
    assert rows.shape == expected.shape == (301, len(outputs) + 1)
    assert not np.array_equal(expected[1, 1:], expected[-1, 1:])
    np.testing.assert_allclose(rows, expected, rtol=0, atol=1e-9)


def test_without_the_cross_compiler_the_build_says_so_in_one_line(tmp_path, monkeypatch):
    from orchestrator.standalone.build import MODELS, build_model

    monkeypatch.setattr(toolchain, "cross_compiler", lambda name: None)
    notes: list[str] = []
    fmu = build_model(MODELS[0], tmp_path, notes, windows=False, fmi_version=3, sources=False)
    assert notes == ["aarch64-linux not built: aarch64-linux-gnu-gcc not found (Debian: apt-get install "
                     "gcc-aarch64-linux-gnu)"]
    assert fmu.is_file()
