import pytest

from orchestrator.build import build_fmus, compile_native_step
from plant_fmu import native


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """Every FMU of the project, built once per test session into a temporary folder."""
    out = tmp_path_factory.mktemp("fmus")
    build_fmus(out)
    return out


def _standalone_fmus(tmp_path_factory, fmi_version: int):
    from orchestrator.standalone.build import StandaloneBuildError

    out = tmp_path_factory.mktemp(f"standalone{fmi_version}")
    try:
        build_fmus(out, standalone=True, fmi_version=fmi_version)
    except StandaloneBuildError as error:
        if "no C compiler" not in str(error):
            raise
        pytest.skip(str(error))
    return out


@pytest.fixture(scope="session")
def standalone_dir(tmp_path_factory):
    """The standalone FMUs (`twolink build --standalone`), built once per session; skipped without a C compiler."""
    return _standalone_fmus(tmp_path_factory, 2)


@pytest.fixture(scope="session")
def standalone3_dir(tmp_path_factory):
    """The standalone FMUs as FMI 3.0 FMUs (`twolink build --standalone --fmi-version 3`), built once per session."""
    return _standalone_fmus(tmp_path_factory, 3)


@pytest.fixture(scope="session")
def library_or_none(tmp_path_factory):
    """The project's compiled library (the plant's and the controller's steps), built once per session; None
    without a C compiler."""
    path = compile_native_step(tmp_path_factory.mktemp("native"))
    return None if path is None else native.load(path)


@pytest.fixture(scope="session")
def lib(library_or_none):
    """The compiled library; the test is skipped without a C compiler."""
    if library_or_none is None:
        pytest.skip("no C compiler: the compiled steps cannot be built (the FMUs then run the Python steps)")
    return library_or_none


# Markers (declared in pyproject.toml, --strict-markers) from what a test needs, so that subsets are chosen by
# marker (`-m "not fmu"`, mutmut's selection in setup.cfg) rather than by lists of files.
FIXTURE_MARKERS = {"fmu_dir": "fmu", "standalone_dir": "fmu", "standalone3_dir": "fmu", "lib": "compiled",
                   "library_or_none": "compiled"}


def pytest_collection_modifyitems(config, items):
    for item in items:
        for fixture, marker in FIXTURE_MARKERS.items():
            if fixture in item.fixturenames:
                item.add_marker(marker)
        if item.path.parent.name == "cli":
            item.add_marker("cli")
