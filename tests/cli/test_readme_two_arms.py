"""The README's two-arm system file, as printed there, through every command the README runs on it."""
import re
import shlex
from pathlib import Path

import numpy as np
import pandas as pd
from helpers import twolink

from controller_fmu.reference import ReferenceGenerator

README = Path(__file__).parents[2] / "README.md"
STOP = "1"  # the commands' own stop time is 10 s: 1 s keeps the test short, the files the same kind


def snippet() -> str:
    """The ```json block after the README's "Two arms" paragraph."""
    text = README.read_text()
    return re.search(r"Two arms, each with its controller.*?```json\n(.*?)```", text, re.S).group(1)


def commands() -> list[list[str]]:
    """The README's `twolink ...` lines that use two.json or what they write (two.ssp), in order."""
    found = []
    for line in README.read_text().splitlines():
        if line.startswith("twolink ") and ("two.json" in line or "two.ssp" in line):
            found.append(shlex.split(line.partition("#")[0])[1:])
    return found


def test_readme_two_arm_snippet_runs_with_every_command_the_readme_gives(fmu_dir, tmp_path):
    (tmp_path / "two.json").write_text(snippet())
    (tmp_path / "fmus").symlink_to(fmu_dir, target_is_directory=True)  # the snippet's FMU paths: fmus/...
    ran = []
    for words in commands():
        if words[0] in ("simulate", "export-ssp"):
            words = words + ["--stop-time", STOP]
        result = twolink(*words, cwd=tmp_path)
        assert result.returncode == 0, f"twolink {' '.join(words)}:\n{result.stderr}"
        ran.append(words[0])
    assert ran == ["simulate", "export-ssp", "run-ssp"]
    simulated, from_ssp = pd.read_csv(tmp_path / "two.csv"), pd.read_csv(tmp_path / "two-ssp.csv")
    q = [c for c in from_ssp.columns if ".q[" in c]
    assert len(from_ssp) == len(simulated) and from_ssp["time"].equals(simulated["time"])  # one convention
    assert len(q) == 4 and np.allclose(from_ssp[q], simulated[q], rtol=0, atol=1e-9)  # both jacobi


def test_two_controllers_of_one_fmu_keep_their_own_references_in_a_runner_without_bindings(fmu_dir, tmp_path):
    """Each component has its configured copy: FMPy's plain simulate_ssp runs controller1's sine and
    controller2's square, though both come from one FMU file."""
    from fmpy.ssp.simulation import simulate_ssp

    (tmp_path / "two.json").write_text(snippet())
    (tmp_path / "fmus").symlink_to(fmu_dir, target_is_directory=True)
    result = twolink("export-ssp", "--system", "two.json", "--out", "two.ssp", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    rows = simulate_ssp(str(tmp_path / "two.ssp"))  # 1 s at 10 ms, no parameter set
    for component, kind in (("controller1", "sine"), ("controller2", "square")):
        expected = ReferenceGenerator.default(kind).at(rows["time"])  # FMPy stamps a row with its step's start
        used = np.column_stack([rows[f"{component}.r_used[{i}]"] for i in (1, 2)])
        assert np.allclose(used, expected, rtol=0, atol=1e-9), component
