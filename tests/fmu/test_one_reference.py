"""One definition of each built-in reference (controller_fmu/reference.py DEFAULTS), one name for its column:
the controller FMU with only `reference` set, the scenario of `twolink simulate --reference` and the loop
without FMI give the same r(t), in the column controller.r_used[i]."""
import json
import warnings

import numpy as np
import pytest

from controller_fmu.reference import DEFAULTS, ReferenceGenerator
from orchestrator.api import simulate_in_process
from orchestrator.cosim.description import SystemDescription
from orchestrator.studies.scenario import closed_loop_system, run_closed_loop

STOP = 0.6
R = ["controller.r_used[1]", "controller.r_used[2]"]


def system_file(tmp_path, fmu_dir, controller_parameters) -> SystemDescription:
    """The closed loop as a user writes it in a system file, the controller's parameters as given."""
    loop = closed_loop_system(fmu_dir)
    text = {"components": [{"name": "controller", "fmu": str(fmu_dir / "FLMPCController.fmu"),
                            "parameters": controller_parameters},
                           {"name": "plant", "fmu": str(fmu_dir / "TwoLinkPlant.fmu")}],
            "connections": [list(c) for c in loop.connections], "step": loop.step}
    path = tmp_path / "loop.json"
    path.write_text(json.dumps(text))
    return SystemDescription.from_json(path)


@pytest.mark.parametrize("kind", sorted(DEFAULTS))
def test_fmu_with_only_the_kind_set_gives_the_documented_reference(tmp_path, fmu_dir, kind):
    from_file = run_closed_loop(system_file(tmp_path, fmu_dir, {"reference": kind}), STOP)
    from_option = run_closed_loop(closed_loop_system(fmu_dir, reference=kind), STOP)
    assert np.array_equal(from_file[R].to_numpy(), from_option[R].to_numpy())
    # the row at t + h holds the reference of the sample at t
    expected = ReferenceGenerator.default(kind).at(from_file["time"].to_numpy()[:-1])
    assert np.allclose(from_file[R].to_numpy()[1:], expected, rtol=0, atol=1e-12)


def test_a_value_set_in_the_file_wins_even_if_it_equals_the_start_value(tmp_path, fmu_dir):
    """reference_period = 4 (the FMI start value, the square's) set with the sine is the sine of period 4 s."""
    frame = run_closed_loop(system_file(tmp_path, fmu_dir, {"reference": "sine", "reference_period": 4.0}), STOP)
    t = frame["time"].to_numpy()[:-1]
    assert np.allclose(frame["controller.r_used[1]"].to_numpy()[1:], 0.4 * np.sin(2 * np.pi * t / 4.0), atol=1e-12)


def test_in_process_loop_names_the_reference_column_as_the_cosimulation():
    frame, _ = simulate_in_process(reference="sine", stop_time=0.1)
    expected = ReferenceGenerator.default("sine").at(frame["time"].to_numpy())
    assert np.allclose(frame[R].to_numpy(), expected, rtol=0, atol=1e-12)
    assert "reference.r[1]" not in frame.columns
    with pytest.warns(DeprecationWarning, match="controller.r_used"):
        old = frame["reference.r[1]"]
    assert np.array_equal(old, frame["controller.r_used[1]"])


def test_lam_is_the_deprecated_name_of_lambda_():
    from controller_fmu import ControllerSettings

    with pytest.warns(DeprecationWarning, match="lambda_"):
        old = ControllerSettings(lam=1e-3)
    assert old == ControllerSettings(lambda_=1e-3)
    with pytest.warns(DeprecationWarning):
        assert old.lam == 1e-3
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        from dataclasses import replace
        assert replace(old, N1=3).lambda_ == 1e-3  # replace() does not go through the old name
