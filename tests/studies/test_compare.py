"""The paper's comparison from Python (orchestrator.compare) leaves the caller's matplotlib as it was."""
import subprocess
import sys

import pytest

CALLER = """
import sys
import matplotlib
matplotlib.use("svg")  # a notebook's or a script's own backend
from orchestrator import compare
written = compare(sys.argv[1], sys.argv[2], stop_time=0.02)
print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules, len(written))
"""


def test_compare_keeps_the_caller_s_backend_and_pyplot_untouched(fmu_dir, tmp_path):
    out = subprocess.run([sys.executable, "-c", CALLER, str(fmu_dir), str(tmp_path / "results")],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["svg", "False", "6"]


HEAVIER = {"plant.m2": 7.5, "controller.arm.m2": 7.5, "plant.tau_max[1]": 150.0, "plant.tau_max[2]": 80.0,
           "controller.tau_min[1]": -150.0, "controller.tau_max[1]": 150.0, "controller.tau_min[2]": -80.0,
           "controller.tau_max[2]": 80.0}


def test_the_caption_names_the_arm_and_the_limits(fmu_dir):
    from orchestrator.studies.compare import arm_caption
    from orchestrator.studies.scenario import closed_loop_system

    assert arm_caption(closed_loop_system(fmu_dir)) == "Table 1's arm; actuator limits |tau1| <= 200, |tau2| <= 100 N.m"
    loop = closed_loop_system(fmu_dir, controller={"arm.m2": 6.0}, plant={"m2": 7.5, "tau_max[2]": 80.0})
    assert arm_caption(loop) == ("arm: Table 1 but m2 = 7.5 kg (the controller's model: 6 kg); actuator limits "
                                 "|tau1| <= 200, |tau2| <= 80 N.m")


def test_compare_for_a_user_s_arm_from_the_command_and_from_python(fmu_dir, tmp_path):
    """`twolink compare --param ...` and `compare(param=...)` give the table of that arm and limits (issue 30)."""
    import pandas as pd

    from helpers import twolink
    from orchestrator.api import compare

    settings = [f"--param={name}={value}" for name, value in HEAVIER.items()]
    result = twolink("compare", "--fmu-dir", str(fmu_dir), "--out", str(tmp_path / "cli"), "--stop-time", "0.3",
                     *settings)
    assert result.returncode == 0 and "warning" not in result.stderr, result.stderr
    compare(fmu_dir, tmp_path / "api", stop_time=0.3, param=HEAVIER)
    compare(fmu_dir, tmp_path / "paper", stop_time=0.3)
    cli, api, paper = (pd.read_csv(tmp_path / folder / "metrics.csv") for folder in ("cli", "api", "paper"))
    pd.testing.assert_frame_equal(cli, api)
    limited = cli[cli["mapping"] == "exact"]
    assert (limited["max_abs_tau1"] <= 150.0 + 1e-9).all() and (limited["max_abs_tau2"] <= 80.0 + 1e-9).all()
    assert not cli[["iae_q1", "iae_q2"]].equals(paper[["iae_q1", "iae_q2"]])  # another arm tracks otherwise


def test_compare_of_a_system_file_is_the_comparison_of_its_arm(fmu_dir, tmp_path):
    """`twolink compare --system FILE.json` and `compare(system=...)`: the loop the file describes (its arm, limits and
    master), every case run on it; equal to the same arm given by --param (issue 30)."""
    import pandas as pd

    from helpers import twolink
    from orchestrator.api import compare
    from orchestrator.studies.scenario import closed_loop_system

    plant = {k.split(".", 1)[1]: v for k, v in HEAVIER.items() if k.startswith("plant.")}
    controller = {k.split(".", 1)[1]: v for k, v in HEAVIER.items() if k.startswith("controller.")}
    path = tmp_path / "heavier.json"  # a loop file with another technique set: the comparison sets its own
    path.write_text(closed_loop_system(fmu_dir, controller={**controller, "technique": "tech2"}, plant=plant).to_json())
    result = twolink("compare", "--system", str(path), "--out", str(tmp_path / "cli"), "--stop-time", "0.3")
    assert result.returncode == 0, result.stderr
    compare(system=path, out_dir=tmp_path / "api", stop_time=0.3)
    compare(fmu_dir, tmp_path / "param", stop_time=0.3, param=HEAVIER)
    cli, api, param = (pd.read_csv(tmp_path / folder / "metrics.csv") for folder in ("cli", "api", "param"))
    pd.testing.assert_frame_equal(cli, api)
    pd.testing.assert_frame_equal(cli, param)


def test_compare_refuses_what_it_sets_itself_and_a_system_with_scenario_keywords(fmu_dir, tmp_path):
    from orchestrator.api import compare
    from orchestrator.errors import UserError
    from orchestrator.studies.scenario import closed_loop_system

    with pytest.raises(UserError, match=r"^controller\.technique: the comparison runs every technique"):
        compare(fmu_dir, tmp_path / "a", controller={"technique": "tech1"})
    with pytest.raises(UserError, match=r"^controller\.reference_period: the comparison"):
        compare(fmu_dir, tmp_path / "b", param={"controller.reference_period": 4.0})
    with pytest.raises(TypeError, match="unexpected keyword argument 'technique'"):
        compare(fmu_dir, tmp_path / "c", technique="tech1")
    with pytest.raises(UserError, match=r"^master \(--master\) with a system: the system sets"):
        compare(system=closed_loop_system(fmu_dir), out_dir=tmp_path / "d", master="jacobi")
    assert not any((tmp_path / name).exists() for name in "abcd")
