import pytest

from orchestrator.build import build_fmus


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """Every FMU of the project, built once per test session into a temporary folder."""
    out = tmp_path_factory.mktemp("fmus")
    build_fmus(out)
    return out
