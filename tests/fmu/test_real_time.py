"""Real-time use of the standalone FMUs: their doStep allocates nothing after instantiation. The project's C hosts
run each FMU for a few steps and for many, with tests/fmu/c_host/count_allocations.c preloaded (it counts malloc,
calloc and realloc): the counts are equal. The active-set solver's iteration bound is in docs/other_tools.md."""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from orchestrator import registry
from test_standalone_fmi3 import fmi3_command, host3  # noqa: F401 (host3: a fixture)
from test_standalone_hosts import CONTROLLER_RUN, Extracted, compiled, host  # noqa: F401 (host: a fixture)

RUNS = {registry.PLANT.fmu: (["q[1]", "energy"], {"q_start[1]": 0.5, "tau[1]": 250.0}),
        registry.CONTROLLER.fmu: CONTROLLER_RUN}
SHORT, LONG = 10, 5000


@pytest.fixture(scope="module")
def counter(tmp_path_factory) -> Path:
    return compiled(shutil.which("cc") or shutil.which("gcc"), "count_allocations.c",
                    tmp_path_factory.mktemp("counter") / "count_allocations.so", flags=("-shared", "-fPIC", "-O2"))


def allocations(command: list[str], counter: Path) -> int:
    result = subprocess.run(command, capture_output=True, text=True, timeout=120, env={"LD_PRELOAD": str(counter)})
    assert result.returncode == 0, result.stderr[-2000:]
    return int(re.findall(r"^allocations: (\d+)$", result.stderr, re.MULTILINE)[-1])


@pytest.mark.parametrize("name", RUNS)
@pytest.mark.parametrize("version", [2, 3])
def test_do_step_allocates_nothing_after_instantiation(standalone_dir, standalone3_dir, host, host3, counter,
                                                       tmp_path, name, version):
    outputs, values = RUNS[name]
    twin = Extracted(standalone_dir / name, tmp_path / "fmi2")
    if version == 2:
        def command(steps):
            return twin.host_command(host, steps, outputs, values)
    else:
        fmu = Extracted(standalone3_dir / name, tmp_path / "fmi3")

        def command(steps):
            return fmi3_command(fmu, twin, host3, steps, outputs, values)
    short, long = allocations(command(SHORT), counter), allocations(command(LONG), counter)
    assert short >= 4  # the counter sees the instantiation's: the instance, its name, resources, model
    assert long == short, f"{long - short} allocations in {LONG - SHORT} more steps"
