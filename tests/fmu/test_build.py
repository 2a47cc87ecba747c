"""orchestrator/build.py's three cases for the compiled steps: a compiler and good C (the library is bundled), no
compiler (the FMUs run the Python steps, said in one line), C that does not compile (an error with the compiler's
first error line, unless the Python steps are asked for)."""
import subprocess
import sys
import warnings
import zipfile

import pytest

from orchestrator.build import NATIVE_SOURCES, NO_COMPILER, build_fmus, compile_native_step
from orchestrator.errors import NativeBuildError, NoCompilerWarning, UserError
from plant_fmu import native

# `twolink build` with the controller's C step replaced by argv[1] (a planted error), into argv[2].
BUILD_WITH_SOURCES = """
import sys
import orchestrator.build as build
build.NATIVE_SOURCES = (build.NATIVE_SOURCES[0], sys.argv[1])
from orchestrator.cli import main
sys.exit(main(["build", "--out", sys.argv[2], *sys.argv[3:]]))
"""


@pytest.fixture
def broken_source(tmp_path):
    """A copy of step_native.c with a missing semicolon planted in its first function."""
    text = NATIVE_SOURCES[1].read_text()
    planted = text.replace("*max_moves = MAX_MOVES;", "*max_moves = MAX_MOVES", 1)
    assert planted != text
    path = tmp_path / "step_native.c"
    path.write_text(planted)
    return path


def build_command(source, out, *options, env=None):
    return subprocess.run([sys.executable, "-c", BUILD_WITH_SOURCES, str(source), str(out), *options],
                          capture_output=True, text=True, env=env)


def bundled(out):
    return [f"resources/{native.LIBRARY_NAME}" in zipfile.ZipFile(fmu).namelist() for fmu in sorted(out.glob("*.fmu"))]


def test_good_sources_compile_into_a_library_that_loads(tmp_path, compiler):
    path = compile_native_step(tmp_path)
    assert path is not None and native.load(path) is not None


def test_without_a_compiler_the_build_says_so_in_one_line_and_bundles_no_library(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    assert compile_native_step(tmp_path) is None
    with pytest.warns(NoCompilerWarning, match="Python steps"):
        build_fmus(tmp_path / "api")
    out = build_command(NATIVE_SOURCES[1], tmp_path / "cli", env={"PATH": "", "CC": str(tmp_path / "no-such-cc")})
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[0] == f"twolink build: {NO_COMPILER}" and "Traceback" not in out.stderr
    assert bundled(tmp_path / "cli") == [False, False]


def test_sources_that_do_not_compile_are_an_error_with_the_compilers_first_error(tmp_path, compiler, broken_source):
    with pytest.raises(NativeBuildError, match=r"step_native\.c:\d+:\d+: error: "):
        compile_native_step(tmp_path, (NATIVE_SOURCES[0], broken_source))


def test_twolink_build_refuses_c_that_does_not_compile_in_one_line(tmp_path, compiler, broken_source):
    out = build_command(broken_source, tmp_path / "fmus")
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("twolink build: error: the compiled steps do not compile: ")
    assert "step_native.c" in lines[0] and "error" in lines[0].split("compile: ", 1)[1]
    assert not (tmp_path / "fmus").exists() or not list((tmp_path / "fmus").glob("*.fmu"))  # nothing half-built


def test_asked_for_the_python_steps_the_build_ignores_the_c(tmp_path, broken_source):
    out = build_command(broken_source, tmp_path / "fmus", "--python-steps")
    assert out.returncode == 0, out.stderr
    assert bundled(tmp_path / "fmus") == [False, False] and "compiler" not in out.stdout
    with warnings.catch_warnings():
        warnings.simplefilter("error", NoCompilerWarning)  # asked for: no warning
        build_fmus(tmp_path / "api", compiled=False)


def test_where_the_compiled_steps_are_required_a_missing_compiler_fails_the_test(monkeypatch):
    import conftest

    monkeypatch.setattr(conftest, "REQUIRE_COMPILED", True)
    with pytest.raises(pytest.fail.Exception, match="TWOLINK_REQUIRE_COMPILED=1"):
        conftest.skip_without_compiler()
    monkeypatch.setattr(conftest, "REQUIRE_COMPILED", False)
    with pytest.raises(pytest.skip.Exception, match="no C compiler"):
        conftest.skip_without_compiler()


@pytest.mark.parametrize("standalone", [False, True])
def test_an_output_folder_that_cannot_be_made_is_one_line(tmp_path, standalone):
    """`twolink build --out` under a file (or in /proc) was a FileNotFoundError traceback; now a UserError."""
    (tmp_path / "a_file").write_text("")
    with pytest.raises(UserError, match=r"^output folder .*a_file/fmus: cannot create it \(Not a directory\)$"):
        build_fmus(tmp_path / "a_file" / "fmus", standalone=standalone)
