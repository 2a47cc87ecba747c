"""A newcomer's mistakes (issue 31), each re-run as the issue wrote it: what ran silently now says so in one line,
a typo gets the closest names, and strict makes every warning an error."""
from __future__ import annotations

import json
import warnings

import pytest

from orchestrator.api import simulate
from orchestrator.cli.main import main
from orchestrator.errors import SystemWarning, UserError
from orchestrator.studies.checks import system_warnings
from orchestrator.studies.scenario import closed_loop_system
from orchestrator.studies.sweep.plot import metric_frame

SHORT = ["--stop-time", "0.05", "--no-timing"]


def twolink(capsys, *args):
    """(exit status, stdout, stderr lines) of `twolink ARGS`, in process."""
    status = main(list(args))
    out, err = capsys.readouterr()
    return status, out, err.strip().splitlines()


def system_file(fmu_dir, tmp_path, edit) -> str:
    """The closed loop as a system file, `edit`ed as a dict first (FMU paths absolute)."""
    data = json.loads(closed_loop_system(fmu_dir).to_json())
    edit(data)
    path = tmp_path / "loop.json"
    path.write_text(json.dumps(data))
    return str(path)


def test_plant_only_torque_limits_are_said_with_both_values(fmu_dir, tmp_path, capsys):
    status, _, err = twolink(capsys, "simulate", "--fmu-dir", str(fmu_dir), *SHORT, "--out", str(tmp_path / "r.csv"),
                             "--param", "plant.tau_max[1]=150", "--param", "plant.tau_max[2]=80")
    assert status == 0
    assert err == [f"twolink simulate: warning: plant.tau_max[{i}] = {limit} N.m, but controller plans with "
                   f"tau_min[{i}], tau_max[{i}] = -{old}, {old} N.m (set controller.tau_min[{i}] and "
                   f"controller.tau_max[{i}] too, unless it is meant)" for i, limit, old in ((1, 150, 200),
                                                                                           (2, 80, 100))]


def test_limits_set_on_both_fmus_say_nothing_and_strict_refuses_a_mismatch(fmu_dir, tmp_path, capsys):
    both = ["--param", "plant.tau_max[1]=150", "--param", "controller.tau_min[1]=-150",
            "--param", "controller.tau_max[1]=150"]
    status, _, err = twolink(capsys, "simulate", "--fmu-dir", str(fmu_dir), *SHORT, "--out", str(tmp_path / "r.csv"),
                             *both)
    assert (status, err) == (0, [])
    status, _, err = twolink(capsys, "simulate", "--fmu-dir", str(fmu_dir), *SHORT, "--strict",
                             "--out", str(tmp_path / "s.csv"), "--param", "plant.m2=7.5")
    assert status == 2 and len(err) == 1 and not (tmp_path / "s.csv").exists()
    assert err[0].startswith("twolink simulate: error: model mismatch: plant's arm is not controller's model of it: "
                             "m2 7.5 (plant) vs 5 (controller.arm.m2) kg") and err[0].endswith("--strict)")


def test_an_arm_mismatch_is_one_line_naming_each_parameter(fmu_dir):
    system = closed_loop_system(fmu_dir, controller={"arm.m2": 7.5, "arm.l1": 1.2}, plant={"m2": 7.5})
    assert system_warnings(system) == ["model mismatch: plant's arm is not controller's model of it: l1 1 (plant) "
                                       "vs 1.2 (controller.arm.l1) m (meant for a robustness study? then ignore this)"]


def test_an_input_nothing_sets_is_said(fmu_dir, tmp_path, capsys):
    path = system_file(fmu_dir, tmp_path, lambda d: d["connections"].remove(["controller.tau[2]", "plant.tau[2]"]))
    status, _, err = twolink(capsys, "simulate", "--system", path, *SHORT, "--out", str(tmp_path / "r.csv"))
    assert status == 0
    assert err == ["twolink simulate: warning: plant.tau[2]: no connection and no value set it (it keeps its start "
                   "value 0 all run)"]


def test_the_reference_inputs_count_only_when_the_controller_reads_them(fmu_dir):
    assert system_warnings(closed_loop_system(fmu_dir)) == []
    found = system_warnings(closed_loop_system(fmu_dir, controller={"reference": "input"}))
    assert [line.split(":")[0] for line in found] == ["controller.r[1]", "controller.r[2]"]


def test_the_plant_listed_first_delays_the_torque_under_gauss_seidel(fmu_dir, tmp_path, capsys):
    def plant_first(data):
        data["components"].reverse()
        del data["order"]

    path = system_file(fmu_dir, tmp_path, plant_first)
    status, _, err = twolink(capsys, "simulate", "--system", path, *SHORT, "--out", str(tmp_path / "r.csv"))
    assert status == 0
    assert err == ["twolink simulate: warning: order ['plant', 'controller']: plant.tau[1], plant.tau[2] get "
                   "controller's output one step late under gauss-seidel (step it first: \"order\": "
                   "['controller', 'plant'], unless the delay is meant)"]
    assert system_warnings(closed_loop_system(fmu_dir, master="jacobi")) == []  # Jacobi's delay is its definition


def test_fmu_dir_beside_system_is_refused(fmu_dir, tmp_path, capsys):
    path = system_file(fmu_dir, tmp_path, lambda d: None)
    status, _, err = twolink(capsys, "simulate", "--system", path, "--fmu-dir", "standalone", *SHORT)
    assert status == 2 and err == [f"twolink simulate: error: --fmu-dir standalone with --system {path}: the system "
                                   "file names its FMUs (paths relative to the file); drop --fmu-dir or edit the "
                                   "file's \"fmu\" paths"]


def test_angles_in_degrees_are_refused(fmu_dir, capsys):
    for setting in ("controller.reference_amplitude[1]=30", "plant.q_start[2]=90", "controller.reference_offset[1]=-45"):
        status, _, err = twolink(capsys, "simulate", "--fmu-dir", str(fmu_dir), *SHORT, "--param", setting)
        assert status == 2 and len(err) == 1 and "must be >= -6.28319 and <= 6.28319" in err[0], err


@pytest.mark.parametrize("setting, suggestion", [("controller.lamda=1e-3", "(did you mean lambda?)"),
                                                 ("plant.tau_max=150", "(did you mean tau_max[1], tau_max[2]?)")])
def test_a_mistyped_parameter_gets_the_closest_names(fmu_dir, capsys, setting, suggestion):
    status, _, err = twolink(capsys, "simulate", "--fmu-dir", str(fmu_dir), *SHORT, "--param", setting)
    assert status == 2 and len(err) == 1 and err[0].endswith(suggestion), err


def test_a_mistyped_option_gets_the_closest_and_the_command_s_help(capsys):
    with pytest.raises(SystemExit) as exit:
        main(["simulate", "--techniqe", "variable"])
    assert exit.value.code == 2
    assert capsys.readouterr().err == ("twolink simulate: error: unrecognized arguments: --techniqe variable "
                                       "(did you mean --technique?) (see twolink simulate --help)\n")


def test_the_metric_and_where_value_of_a_plot_name_what_there_is():
    import pandas as pd

    frame = pd.DataFrame({"point": ["a", "b"], "controller.technique": ["tech1", "variable"], "iae_q1": [1.0, 2.0],
                          "iae_q2": [0.0, 0.0], "max_violation": [0.0, 0.0], "status": ["ok", "ok"]})
    with pytest.raises(UserError, match=r"^--metric 'IAE': not a metric of the results \(did you mean iae\?\) "
                                        r"\(metrics: iae, iae_q1, iae_q2, max_violation\)$"):
        metric_frame(frame, "IAE", [], None)
    with pytest.raises(UserError, match=r"^--where controller.technique=varible: no point has it \(did you mean "
                                        r"variable\?\) \(values: tech1, variable\)$"):
        metric_frame(frame, "iae", ["controller.technique=varible"], None)


def test_the_api_warns_once_keeps_the_warnings_and_strict_raises(fmu_dir):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = simulate(fmu_dir, stop_time=0.05, plant={"tau_max[2]": 80.0})
    assert [str(w.message) for w in caught if w.category is SystemWarning] == result.warnings
    assert len(result.warnings) == 1 and result.warnings[0].startswith("plant.tau_max[2] = 80 N.m")
    with pytest.raises(UserError, match=r"^plant.tau_max\[2\] = 80 N.m, .* \(an error with strict, --strict\)$"):
        simulate(fmu_dir, stop_time=0.05, plant={"tau_max[2]": 80.0}, strict=True)
