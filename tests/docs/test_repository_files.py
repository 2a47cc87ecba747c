"""What the repository commits about installs and outputs: constraints.txt pins within pyproject's bounds,
and what the README's commands and the examples write into the checkout is ignored by git."""
import re
import shutil
import subprocess
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).parents[2]
README_OUTPUT = re.compile(r"--(?:out|table|metrics|json) ([\w./-]+)")
EXAMPLE_OUTPUTS = ["in_process_loop.png", "fig6_like.png", "square.csv", "custom_reference.csv"]
DEFAULT_OUTPUTS = ["closed_loop.csv"]  # twolink simulate without --out


def pinned_versions() -> dict[str, Version]:
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, _, version = line.partition("==")
            assert version, f"constraints.txt: {line!r} is not NAME==VERSION"
            pins[canonicalize_name(name)] = Version(version)
    return pins


def test_constraints_pin_every_requirement_within_its_bounds():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    requirements = [Requirement(text) for text in project["dependencies"]] + \
        [Requirement(text) for extra in project["optional-dependencies"].values() for text in extra]
    pins = pinned_versions()
    assert canonicalize_name(project["name"]) not in pins
    for requirement in requirements:
        name = canonicalize_name(requirement.name)
        assert name in pins, f"constraints.txt pins no version of {requirement.name} ('make lock')"
        assert requirement.specifier.contains(pins[name], prereleases=True), \
            f"constraints.txt: {name}=={pins[name]} is outside pyproject.toml's {requirement}"


def readme_outputs() -> list[str]:
    """The files and folders the README's commands write (placeholders such as DIR and FILE.json left out)."""
    names = set(README_OUTPUT.findall((ROOT / "README.md").read_text()))
    return sorted(name for name in names if not Path(name).stem.isupper())


def ignored(paths: list[str]) -> set[str]:
    done = subprocess.run(["git", "check-ignore", "--no-index", "--stdin"], cwd=ROOT, input="\n".join(paths),
                          capture_output=True, text=True)
    assert done.returncode in (0, 1), done.stderr
    return set(done.stdout.split())


@pytest.fixture(scope="module")
def git_checkout():
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")


def test_readme_commands_and_examples_write_only_ignored_files(git_checkout):
    outputs = readme_outputs()
    assert {"run.csv", "small", "study", "loop.ssp", "ratio.png"} <= set(outputs)  # the parse finds them
    paths = [name if Path(name).suffix else f"{name}/results.csv" for name in outputs + DEFAULT_OUTPUTS]
    paths += EXAMPLE_OUTPUTS + [f"examples/{name}" for name in EXAMPLE_OUTPUTS]
    paths += ["examples/executed.ipynb", ".venv-newest/bin/python"]
    assert set(paths) - ignored(paths) == set()


def test_sources_are_not_ignored(git_checkout):
    sources = ["docs/figures/new.png", "examples/new.toml", "examples/new.py", "tests/data/new.csv",
               "benchmarks/new.json", "docs/reference/new.rst", "constraints.txt"]
    assert ignored(sources) == set()
