import inspect
import os
import shutil
import subprocess
from pathlib import Path

import fmpy
import pytest

from orchestrator.build import build_fmus, compile_native_step, find_compiler
from orchestrator.errors import NativeBuildError, StandaloneBuildError
from plant_fmu import native

# Set by .ci/run (CI has a compiler): a test of the compiled steps may not skip for want of one.
REQUIRE_COMPILED = os.environ.get("TWOLINK_REQUIRE_COMPILED") == "1"


def skip_without_compiler():
    """Skip the calling test (no C compiler); a failure when TWOLINK_REQUIRE_COMPILED=1."""
    reason = "no C compiler: the compiled steps cannot be built (the FMUs then run the Python steps)"
    if REQUIRE_COMPILED:
        pytest.fail(f"{reason}, and TWOLINK_REQUIRE_COMPILED=1 requires them")
    pytest.skip(reason)


@pytest.fixture(scope="session", autouse=True)
def environment_unchanged():
    """No test leaks a switch into the process's environment: the compiled steps are chosen by argument
    (native=...), TWOLINK_NATIVE only in the subprocesses of the tests of the edges."""
    before = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
    yield
    after = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
    changed = sorted(k for k in before.keys() | after.keys() if before.get(k) != after.get(k))
    assert not changed, f"the tests changed the environment: {changed}"


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """Every FMU of the project, built once per test session into a temporary folder."""
    out = tmp_path_factory.mktemp("fmus")
    try:
        build_fmus(out)
    except NativeBuildError as error:
        pytest.exit(f"the project's C: {error}", returncode=1)
    return out


def _standalone_fmus(tmp_path_factory, fmi_version: int):

    out = tmp_path_factory.mktemp(f"standalone{fmi_version}")
    try:
        build_fmus(out, standalone=True, fmi_version=fmi_version)
    except StandaloneBuildError as error:
        if "no C compiler" not in str(error):
            raise
        skip_without_compiler()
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
    without a C compiler. C that does not compile ends the session at once, failed, with the compiler's first
    error line."""
    try:
        path = compile_native_step(tmp_path_factory.mktemp("native"))
    except NativeBuildError as error:
        pytest.exit(f"the project's C: {error}", returncode=1)
    return None if path is None else native.load(path)


@pytest.fixture(scope="session")
def lib(library_or_none):
    """The compiled library; the test is skipped without a C compiler (skip_without_compiler)."""
    if library_or_none is None:
        skip_without_compiler()
    return library_or_none


HOST_SOURCE = Path(__file__).parent / "fmu" / "c_host" / "fmi2_host.c"
STATE_LAYOUT_SOURCE = Path(__file__).parent / "fmu" / "c_host" / "state_layout.c"  # the state_layouts fixture's


@pytest.fixture(scope="session")
def host_binary(tmp_path_factory) -> Path:
    """The C host, compiled with the system compiler against FMPy's FMI 2.0 headers."""
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.skip("no C compiler (cc or gcc) on PATH: the C host cannot be built")
    binary = tmp_path_factory.mktemp("c_host") / "fmi2_host"
    headers = Path(fmpy.__file__).parent / "c-code"
    build = subprocess.run([compiler, "-std=c99", "-Wall", "-Wextra", "-Werror", f"-I{headers}",
                            "-o", str(binary), str(HOST_SOURCE), "-ldl"], capture_output=True, text=True)
    assert build.returncode == 0, f"compiling {HOST_SOURCE.name} failed:\n{build.stderr}"
    return binary


@pytest.fixture(scope="session")
def state_layouts(tmp_path_factory) -> dict:
    """Standalone FMU name -> where each field of its state block lies, as JSON {"size", "fields", "variables"}
    (tests/fmu/c_host/state_layout.c, built in place of the model layer's file): for tests that forge states."""
    import ctypes
    import dataclasses
    import json
    import zipfile

    from orchestrator.standalone.build import MODELS, build_model

    layouts = {}
    for model in MODELS:
        out = tmp_path_factory.mktemp("layout")
        which = "CONTROLLER" if model.file_name.startswith("FLMPC") else "PLANT"
        try:
            fmu = build_model(dataclasses.replace(model, layer=STATE_LAYOUT_SOURCE), out, [], windows=False,
                              sources=False, extra_flags=(f"-DLAYOUT_OF_{which}",))
        except StandaloneBuildError as error:
            if "no C compiler" not in str(error):
                raise
            skip_without_compiler()
        library = f"binaries/linux64/{model.file_name[:-4]}.so"
        with zipfile.ZipFile(fmu) as archive:
            archive.extract(library, out)
        text = ctypes.create_string_buffer(1 << 16)
        ctypes.CDLL(str(out / library)).twolink_state_layout(text, len(text))
        layouts[model.file_name] = json.loads(text.value)
    return layouts


@pytest.fixture
def compiler():
    """The C compiler's command (find_compiler); the test is skipped without one (skip_without_compiler)."""
    command = find_compiler()
    if command is None:
        skip_without_compiler()
    return command


# Markers (declared in pyproject.toml, --strict-markers) from what a test needs, so that subsets are chosen by
# marker (`-m "not fmu"`, mutmut's selection in setup.cfg, .ci/run's `-m tools`) rather than by lists of files.
FIXTURE_MARKERS = {"fmu_dir": ("fmu",), "standalone_dir": ("fmu", "tools"), "standalone3_dir": ("fmu", "tools"),
                   "state_layouts": ("fmu",),
                   "lib": ("compiled",), "library_or_none": ("compiled",), "compiler": ("compiled",)}


def uses_optional_tool(item) -> bool:
    """The test's own code asks for an optional tool (helpers.missing_tool) or a newcomer's PATH."""
    function = getattr(item, "function", None)
    try:
        source = inspect.getsource(function) if function is not None else ""
    except (OSError, TypeError):
        return False
    return "missing_tool(" in source or "newcomer_path(" in source


def pytest_collection_modifyitems(config, items):
    for item in items:
        for fixture, markers in FIXTURE_MARKERS.items():
            if fixture in item.fixturenames:
                for marker in markers:
                    item.add_marker(marker)
        if uses_optional_tool(item):
            item.add_marker("tools")
        if item.path.parent.name == "cli":
            item.add_marker("cli")
