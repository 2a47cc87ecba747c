"""Settings declared once (twolink_shared/declarations.py): what derives from them."""
import json
from pathlib import Path

import pandas as pd
import pytest
from helpers import twolink
from fmpy import read_model_description

from controller_fmu.core import ControllerSettings
from controller_fmu.reference import ReferenceGenerator
from orchestrator.errors import UserError
from orchestrator.registry import CONTROLLER, MODELS, PLANT, checked_settings, declared_parameters
from orchestrator.studies.inprocess import run_in_process
from orchestrator.studies.metrics import summary
from orchestrator.studies.scenario import closed_loop_system, run_closed_loop
from plant_fmu.model import ArmParameters
from plant_fmu.plant import PlantSettings
from twolink_shared.declarations import build, parameters, values

ROOT = Path(__file__).parents[2]
FMI_TYPE = {bool: "Boolean", int: "Integer", float: "Real", str: "String"}
SETTINGS_CLASSES = [cls for model in MODELS.values() for cls in model.settings]


@pytest.mark.parametrize("cls", SETTINGS_CLASSES, ids=lambda cls: cls.__name__)
def test_values_and_build_are_inverse(cls):
    default = cls()
    assert build(cls, values(default)) == default
    assert list(values(default)) == [p.name for p in parameters(cls)]


def test_build_sets_nested_and_pair_values_by_fmi_name():
    s = build(ControllerSettings, {"lambda": 1e-3, "tau_max[2]": 80.0, "arm.m2": 6, "delay_compensation": True})
    assert (s.lambda_, s.tau_max, s.arm.m2, s.delay_compensation) == (1e-3, (200.0, 80.0), 6.0, True)
    assert isinstance(s.arm.m2, float)  # an int given for a Real is converted
    with pytest.raises(ValueError, match="^arm.mass: no such parameter"):
        build(ControllerSettings, {"arm.mass": 6.0})


@pytest.mark.parametrize("name, text, value", [
    ("saturate", "false", False), ("saturate", "TRUE", True), ("saturate", "1", True), ("saturate", "0", False),
    ("substeps", "3", 3), ("rtol", "1e-8", 1e-8),
    ("integrator", "rk4", "rk4")])
def test_text_is_parsed_by_the_declared_type(name, text, value):
    parsed = declared_parameters("TwoLinkPlant")[name].parse(text)
    assert parsed == value and type(parsed) is type(value)


@pytest.mark.parametrize("name, text, message", [
    ("saturate", "maybe", "saturate = 'maybe': must be true or false"),
    ("substeps", "2.5", "substeps = '2.5': must be an integer"),
    ("substeps", "0", "substeps = 0: must be >= 1 and <= 1000"),
    ("rtol", "nan", "rtol = nan: must be a finite number"),
    ("tau_max[2]", "0", r"tau_max\[2\] = 0.0: must be > 0 and <= 1e\+06"),
    ("integrator", "euler", "integrator = 'euler': must be one of rk8, rk4, dop853")])
def test_bad_text_is_a_message_naming_the_parameter(name, text, message):
    with pytest.raises(ValueError, match=f"^{message}$"):
        declared_parameters("TwoLinkPlant")[name].parse(text)


def test_cross_setting_rules_are_checked_with_the_component_named():
    with pytest.raises(UserError, match=r"^controller.Nu = 12: must be <= N2 = 10$"):
        checked_settings("controller", "FLMPCController", {"Nu": "12", "N2": "10"})
    with pytest.raises(UserError, match=r"^plant.lc2 = 2.0: must be <= l2 = 1.0$"):
        checked_settings("plant", "TwoLinkPlant", {"lc2": 2.0})


def test_parameters_of_an_unknown_model_is_one_line():
    result = twolink("parameters", "Nope")
    assert result.returncode == 2 and "invalid choice: 'Nope'" in result.stderr and "Traceback" not in result.stderr


def test_parameters_without_a_model_lists_both():
    result = twolink("parameters")
    assert result.returncode == 0, result.stderr
    assert [line for line in result.stdout.splitlines() if not line.startswith(" ")] == [f"{m}:" for m in MODELS]


@pytest.mark.parametrize("model", MODELS)
def test_every_declared_setting_is_in_the_model_description_and_the_cli(fmu_dir, model):
    """Same name, type, default, unit and range in the FMU's modelDescription and in `twolink parameters`;
    and the FMU has no parameter that is not declared."""
    description = read_model_description(str(fmu_dir / MODELS[model].fmu))
    assert description.modelName == model  # the registry's record is the FMU it builds
    fmu_parameters = {v.name: v for v in description.modelVariables if v.causality == "parameter"}
    declared = declared_parameters(model)
    assert set(fmu_parameters) == set(declared)
    listing = twolink("parameters", model).stdout.splitlines()
    for name, p in declared.items():
        v = fmu_parameters[name]
        assert v.type == FMI_TYPE[p.kind], name
        assert v.variability == "fixed" and p.parse(v.start or "") == p.default, name
        assert v.unit == p.unit, name
        if p.declared.minimum is not None and p.kind in (int, float):
            assert float(v.min) == p.declared.minimum, name
        unit = f" {p.unit}" if p.unit else ""
        assert any(line.strip().startswith(f"{name} = {p.default!r}{unit} ") for line in listing), name


def test_metrics_measure_violation_against_the_runs_own_limits(fmu_dir):
    """Limits other than the paper's: exact never asks beyond them; box's violation is what the clip removed."""
    def run(**limits):
        controller = {f"{name}[{j}]": value[j - 1] for name, value in limits.items() for j in (1, 2)}
        mapping = "exact" if limits["tau_max"][0] > 200 else "box"
        frame = run_closed_loop(closed_loop_system(fmu_dir, controller={"mapping": mapping, **controller}), 1.0)
        return frame, summary(frame, limits["tau_min"], limits["tau_max"])

    frame, metrics = run(tau_min=(-300.0, -150.0), tau_max=(300.0, 150.0))
    assert metrics["max_abs_tau_mpc1"] > 200.0  # beyond the paper's limit, within the run's
    assert metrics["max_violation"] <= 1e-9
    frame, metrics = run(tau_min=(-150.0, -80.0), tau_max=(150.0, 80.0))
    clipped = max((frame[f"controller.tau_mpc[{j}]"] - frame[f"controller.tau[{j}]"]).abs().max() for j in (1, 2))
    assert clipped > 50.0
    assert metrics["max_violation"] == pytest.approx(clipped, abs=1e-9)


def test_cli_param_reaches_both_fmus_and_metrics_json_holds_the_printed_summary(fmu_dir, tmp_path):
    out, metrics = tmp_path / "run.csv", tmp_path / "metrics.json"
    result = twolink("simulate", "--fmu-dir", str(fmu_dir), "--stop-time", "1", "--out", str(out),
                     "--metrics", str(metrics), "--param", "controller.lambda=1e-3", "--param", "plant.m2=6",
                     "--param", "controller.tau_max[1]=150", "--param", "plant.saturate=false")
    assert result.returncode == 0, result.stderr
    cosim = pd.read_csv(out)
    settings = ControllerSettings(lambda_=1e-3, tau_max=(150.0, 100.0))
    in_process = run_in_process(settings, ReferenceGenerator.default("square"), 1.0,
                                      plant=PlantSettings(saturate=False), arm=ArmParameters(m2=6.0))
    assert (cosim["plant.q[1]"] - in_process["plant.q[1]"]).abs().max() <= 1e-12
    assert cosim["controller.tau[1]"].max() <= 150.0
    written = json.loads(metrics.read_text())
    assert f"{written['iae_q1']:.4f}, {written['iae_q2']:.4f} rad.s" in result.stdout
    assert written["max_violation"] == summary(cosim, settings.tau_min, settings.tau_max)["max_violation"]


def test_metrics_json_is_strict_json_without_timing(fmu_dir, tmp_path):
    """--no-timing leaves the step-time metrics undefined: null, not NaN (which strict JSON readers refuse)."""
    metrics = tmp_path / "metrics.json"
    result = twolink("simulate", "--fmu-dir", str(fmu_dir), "--stop-time", "0.2", "--no-timing",
                     "--out", str(tmp_path / "run.csv"), "--metrics", str(metrics))
    assert result.returncode == 0, result.stderr
    written = json.loads(metrics.read_text(), parse_constant=lambda name: pytest.fail(f"{name} in the JSON"))
    assert written["step_time_us_median"] is None and written["iae_q1"] > 0


@pytest.mark.parametrize("args, message", [
    (["--param", "controller.lambda=-1"], "controller.lambda = -1.0: must be >= 0"),
    (["--param", "plant.mass=6"], "(plant): no variable named 'mass'"),
    (["--param", "controller.N2=1"], "controller.N2 = 1: must be >= N1 = 2"),
    (["--param", "arm.m1=1"], "no component named 'arm' (components: controller, plant)"),
    (["--param", "controller.lambda"], "must be INSTANCE.NAME=VALUE"),
    (["--Ts", "nan"], "argument --Ts: Ts = nan: must be a finite number"),
    (["--Ts", "0"], "argument --Ts: Ts = 0.0: must be >= 0.0001 and <= 1"),
    (["--lambda", "x"], "argument --lambda: lambda = 'x': must be a number"),
    (["--stop-time", "inf"], "argument --stop-time: 'inf': must be a finite number > 0"),
])
def test_bad_parameters_are_one_line_errors_before_the_run(fmu_dir, tmp_path, args, message):
    out = tmp_path / "run.csv"
    result = twolink("simulate", "--fmu-dir", str(fmu_dir), "--stop-time", "1", "--out", str(out), *args)
    assert result.returncode == 2
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "co-simulation" not in result.stderr and not out.exists()


# -- bounds on the settings whose size drives memory and time: declared once, refused alike everywhere ---------

BEYOND_BOUNDS = [  # (model, parameter, value beyond its bound, the one line): each ran for minutes, or warned
    ("FLMPCController", "N2", 1_000_000, "N2 = 1000000: must be >= 1 and <= 500"),
    ("FLMPCController", "Nu", 17, "Nu = 17: must be >= 1 and <= 16"),
    ("FLMPCController", "N1", 501, "N1 = 501: must be >= 1 and <= 500"),
    ("FLMPCController", "Ts", 1e300, "Ts = 1e+300: must be >= 0.0001 and <= 1"),
    ("FLMPCController", "lambda", 1e300, "lambda = 1e+300: must be >= 0 and <= 1e+06"),
    ("FLMPCController", "tau_max[1]", 1e308, "tau_max[1] = 1e+308: must be >= -1e+06 and <= 1e+06"),
    ("FLMPCController", "reference_period", 1e-320, "reference_period = 1e-320: must be >= 0.001 and <= 1e+06"),
    ("FLMPCController", "reference_amplitude[2]", 1e308, "reference_amplitude[2] = 1e+308: must be >= -6.28319"),
    ("TwoLinkPlant", "substeps", 1_000_000_000, "substeps = 1000000000: must be >= 1 and <= 1000"),
    ("TwoLinkPlant", "q_start[1]", 1e308, "q_start[1] = 1e+308: must be >= -6.28319 and <= 6.28319"),
    ("TwoLinkPlant", "qd_start[2]", -1e308, "qd_start[2] = -1e+308: must be >= -1000 and <= 1000"),
    ("TwoLinkPlant", "atol", 1e-300, "atol = 1e-300: must be >= 1e-14 and <= 1"),
]


@pytest.mark.parametrize("model, name, value, message", BEYOND_BOUNDS)
def test_a_setting_beyond_its_bound_is_refused_by_the_declaration_the_cli_and_the_sweep_alike(model, name, value,
                                                                                             message):
    from orchestrator.studies.sweep.spec import spec_from_dict
    component = "controller" if model == "FLMPCController" else "plant"
    with pytest.raises(UserError) as error:
        checked_settings(component, model, {name: str(value)})  # as --param gives it
    assert str(error.value).startswith(f"{component}.{message}")
    with pytest.raises(UserError) as error:
        spec_from_dict({"grid": {f"{component}.{name}": [value]}}, Path("s.toml"))
    assert f"{component}.{message}" in str(error.value) and "\n" not in str(error.value)


def test_the_cli_and_the_fmu_refuse_a_horizon_beyond_its_bound_in_one_line_at_once(fmu_dir):
    """Was: --param controller.N2=1000000 ran 10 minutes at 1.7 GB; plant.substeps=1e9 needed SIGKILL."""
    from orchestrator.cosim.instance import FmuInstance
    from orchestrator.errors import FmuStepRefused
    result = twolink("simulate", "--fmu-dir", str(fmu_dir), "--param", "controller.N2=1000000", timeout=60)
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert "controller.N2 = 1000000: must be >= 1 and <= 500" in result.stderr
    for fmu_name, name, value in ((CONTROLLER.fmu, "N2", 1_000_000), (PLANT.fmu, "substeps", 1_000_000_000)):
        with FmuInstance(fmu_dir / fmu_name, "bounded") as fmu:
            fmu.set(name, value)
            with pytest.raises(FmuStepRefused, match=f"initialization failed: {name} = {value}: must be >= 1 and <="):
                fmu.initialize()
