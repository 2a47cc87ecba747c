"""The plant FMU through FMPy: validation, agreement with the model, bad input."""
import math

import pytest
from helpers import twolink
from fmpy.validation import validate_fmu

from orchestrator.cosim.instance import FmuInstance
from orchestrator.errors import FmuStepRefused
from plant_fmu.plant import Plant, PlantSettings


@pytest.fixture
def plant_fmu(fmu_dir):
    return fmu_dir / "TwoLinkPlant.fmu"


def test_validates_with_zero_problems(plant_fmu):
    assert validate_fmu(str(plant_fmu)) == []


def test_description_carries_units_and_a_default_experiment(plant_fmu):
    with FmuInstance(plant_fmu, "plant") as instance:
        units = {name: v.unit for name, v in instance.vars.items() if v.type == "Real"}
        assert units["tau[1]"] == "N.m" and units["q[2]"] == "rad" and units["I1"] == "kg.m2"
        assert all(v.description for v in instance.vars.values())
        experiment = instance.description.defaultExperiment
        assert tuple(map(float, (experiment.startTime, experiment.stopTime, experiment.stepSize))) == (0.0, 10.0, 0.01)


def test_fmu_steps_like_the_model(plant_fmu):
    with FmuInstance(plant_fmu, "plant") as fmu:
        check_against_model(fmu)


def check_against_model(fmu):
    fmu.set("q_start[1]", 0.4)
    fmu.set("qd_start[2]", -1.0)
    fmu.initialize()
    model = Plant(settings=PlantSettings.from_state((0.4, 0.0, 0.0, -1.0)))
    for k in range(50):
        tau = (300.0 * math.sin(0.1 * k), 50.0)
        fmu.set("tau[1]", tau[0])
        fmu.set("tau[2]", tau[1])
        fmu.do_step(0.01 * k, 0.01)
        model.step(*tau, 0.01)
    got = [fmu.get(n) for n in ("q[1]", "qd[1]", "q[2]", "qd[2]")]
    assert got == list(model.x)
    assert fmu.get("tau_applied[1]") == model.tau_applied[0]
    assert fmu.get("energy") == pytest.approx(model.energy, rel=1e-15)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_torque_is_refused_with_a_message_and_the_state_kept(plant_fmu, bad):
    with FmuInstance(plant_fmu, "plant") as fmu:
        check_refuses_non_finite_torque(fmu.initialize(), bad)


def check_refuses_non_finite_torque(fmu, bad):
    fmu.set("tau[1]", 10.0)
    fmu.do_step(0.0, 0.01)
    kept = fmu.get("q[1]")
    fmu.set("tau[2]", bad)
    with pytest.raises(FmuStepRefused, match=r"t = 0.01 s: .*input tau\[2\] = (nan|inf)"):
        fmu.do_step(0.01, 0.01)
    assert fmu.get("q[1]") == kept
    assert all(status != "fatal" for _, status, _ in fmu.log.messages)
    fmu.set("tau[2]", 0.0)  # the instance lives on
    fmu.do_step(0.01, 0.01)
    assert fmu.get("q[1]") != kept


@pytest.mark.parametrize("name, value, expected", [
    ("m1", 0.0, "m1"), ("I2", -0.4, "I2"), ("l2", 0.0, "l2"), ("lc1", 1.2, r"lc1 = 1.2: must be <= l1 = 1.0"),
    ("tau_max[2]", 0.0, r"tau_max\[2\].*> 0"), ("substeps", 0, "substeps.*>= 1"),
    ("integrator", "euler", "integrator.*rk8, rk4, dop853"),
])
def test_invalid_parameters_fail_initialization_naming_them(plant_fmu, name, value, expected):
    with FmuInstance(plant_fmu, "plant") as fmu:
        fmu.set(name, value)
        with pytest.raises(FmuStepRefused, match=f"initialization failed: .*{expected}"):
            fmu.initialize()


def test_invalid_tolerance_fails_initialization(plant_fmu):
    with FmuInstance(plant_fmu, "plant") as fmu:
        fmu.set("integrator", "dop853")
        fmu.set("rtol", -1.0)
        with pytest.raises(FmuStepRefused, match="rtol"):
            fmu.initialize()


def test_cli_validate_and_simulate_plant(plant_fmu, tmp_path):
    result = twolink("validate", str(plant_fmu))
    assert result.returncode == 0 and "0 problem(s)" in result.stdout
    out = tmp_path / "plant.csv"
    result = twolink("simulate-plant", "--fmu", str(plant_fmu), "--stop-time", "1", "--out", str(out))
    assert result.returncode == 0, result.stderr
    header = out.read_text().splitlines()[0]
    assert header.startswith('"time","plant.q[1]"')
    assert len(out.read_text().splitlines()) == 102


def test_cli_reports_bad_files_in_one_line(plant_fmu, tmp_path):
    corrupt = tmp_path / "corrupt.fmu"
    corrupt.write_bytes(b"not a zip")
    for args, text in [(("validate", str(tmp_path / "missing.fmu")), "missing.fmu: not found"),
                       (("validate", str(corrupt)), "corrupt.fmu: not an FMU")]:  # validate: each FMU's report
        result = twolink(*args)
        assert result.returncode == 1 and text in result.stdout and "1 problem(s)" in result.stdout, result
    for args, text in [(("simulate-plant", "--fmu", str(plant_fmu), "--integrator", "euler",
                         "--out", str(tmp_path / "x.csv")), "integrator = 'euler'")]:
        result = twolink(*args)
        assert result.returncode == 2
        assert text in result.stderr and "Traceback" not in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.csv").exists()
