import subprocess
import sys

import pytest

from orchestrator.build import build_fmus


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """Every FMU of the project, built once per test session into a temporary folder."""
    out = tmp_path_factory.mktemp("fmus")
    build_fmus(out)
    return out


def twolink(*args, cwd=None, timeout=600):
    """The `twolink` command in a subprocess (a fresh interpreter, as a user runs it)."""
    return subprocess.run([sys.executable, "-m", "orchestrator.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout)
