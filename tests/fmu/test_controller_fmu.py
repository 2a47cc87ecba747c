"""The controller FMU: validation, agreement with the core and the in-process loop, timing, bad input."""
import math
import re
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from helpers import Bound, twolink
from fmpy.validation import validate_fmu

from controller_fmu.core import ControllerSettings, FlMpcController, Status
from controller_fmu.reference import ReferenceGenerator
from orchestrator.cosim.instance import FmuInstance
from orchestrator.errors import FmuStepRefused
from orchestrator.errors import UserError
from orchestrator.studies import metrics
from orchestrator.studies.inprocess import run_in_process
from orchestrator.studies.scenario import closed_loop_system, run_closed_loop


@pytest.fixture
def controller_fmu(fmu_dir):
    return fmu_dir / "FLMPCController.fmu"


def set_inputs(fmu, x, r=(0.0, 0.0)):
    for name, value in zip(("q[1]", "qd[1]", "q[2]", "qd[2]", "r[1]", "r[2]"), (*x, *r)):
        fmu.set(name, value)


def outputs(fmu, *names):
    return tuple(fmu.get(n) for n in names)


def test_validates_with_zero_problems(controller_fmu):
    assert validate_fmu(str(controller_fmu)) == []


def test_fmu_output_is_the_core_output(controller_fmu):
    """The FMU runs the compiled step where it was built with one, the core here the Python step: equal within
    the two steps' round-off bound (helpers.Bound, derived in tests/core/test_controller_native.py)."""
    core = FlMpcController(ControllerSettings(technique="tech1", mapping="box"))
    bound = Bound(core)
    rng = np.random.default_rng(4)
    with FmuInstance(controller_fmu, "controller") as fmu:
        fmu.set("technique", "tech1")
        fmu.set("mapping", "box")
        fmu.initialize()
        for k in range(20):
            x = tuple(rng.uniform(-2, 2, 4))
            r = tuple(rng.uniform(-1, 1, 2))
            set_inputs(fmu, x, r)
            fmu.do_step(0.01 * k, 0.01)
            expected = core.step(x, np.array(r))
            moves = bound.moves()
            for names, values in ((("tau[1]", "tau[2]"), expected.tau), (("tau_mpc[1]", "tau_mpc[2]"), expected.tau_mpc),
                                  (("v_lb[1]", "v_ub[2]"), (expected.v_lb[0], expected.v_ub[1]))):
                for got, value in zip(outputs(fmu, *names), values):
                    assert abs(got - value) <= bound.of(names[0][:-3], value, moves), (names, got, value)
            assert fmu.get("status") == expected.status and fmu.get("step_time_us") > 0


def test_output_is_held_between_samples_when_the_step_divides_Ts(controller_fmu):
    with FmuInstance(controller_fmu, "controller") as fmu:
        fmu.initialize()
        set_inputs(fmu, (0.0, 0.0, 0.0, 0.0), (0.5, -0.5))
        fmu.do_step(0.0, 0.005)
        first = outputs(fmu, "tau[1]", "tau[2]")
        set_inputs(fmu, (0.3, 0.0, -0.2, 0.0), (0.5, -0.5))
        fmu.do_step(0.005, 0.005)  # between samples: held
        assert outputs(fmu, "tau[1]", "tau[2]") == first
        fmu.do_step(0.01, 0.005)  # the next sample sees the new state
        assert outputs(fmu, "tau[1]", "tau[2]") != first


def test_a_step_that_does_not_divide_Ts_is_refused_with_a_message(controller_fmu):
    with FmuInstance(controller_fmu, "controller") as fmu:
        fmu.initialize()
        with pytest.raises(FmuStepRefused, match=r"communication step 0\.003 s does not divide .*Ts = 0\.01 s"):
            fmu.do_step(0.0, 0.003)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_inputs_give_a_safe_torque_and_a_status(controller_fmu, bad):
    with FmuInstance(controller_fmu, "controller") as fmu:
        fmu.initialize()
        set_inputs(fmu, (0.1, bad, 0.0, 0.0))
        fmu.do_step(0.0, 0.01)
        tau = outputs(fmu, "tau[1]", "tau[2]")
        assert fmu.get("status") == Status.BAD_INPUT
        assert abs(tau[0]) <= 200 and abs(tau[1]) <= 100 and all(map(math.isfinite, tau))
        set_inputs(fmu, (0.1, 0.0, 0.0, 0.0), (bad, 0.0))
        fmu.do_step(0.01, 0.01)
        assert fmu.get("status") == Status.BAD_INPUT


@pytest.mark.parametrize("name, value, expected", [
    ("N1", 0, "N1"), ("N2", 1, "N2"), ("Nu", 30, "Nu"), ("lambda", -1.0, "lambda = -1"),
    ("Ts", 0.0, "Ts"), ("tau_min[2]", 150.0, "tau_min"),
    ("technique", "tech3", "technique = 'tech3': must be one of unconstrained, tech1, tech2, variable"),
    ("mapping", "ellipse", "mapping = 'ellipse'"), ("solver", "quadprog", "solver = 'quadprog'"),
    ("tail", "ramp", "tail = 'ramp'"), ("reference", "triangle", "reference = 'triangle'"),
    ("arm.m2", -5.0, "m2"),
])
def test_invalid_settings_fail_initialization_naming_them(controller_fmu, name, value, expected):
    with FmuInstance(controller_fmu, "controller") as fmu:
        fmu.set(name, value)
        with pytest.raises(FmuStepRefused, match=f"initialization failed: .*{re.escape(expected)}"):
            fmu.initialize()


def scenario(fmu_dir, master, reference="square", **controller):
    return closed_loop_system(fmu_dir, reference=reference, master=master, controller=controller or None)


def in_process(delay_steps, reference="square", stop_time=2.0, **settings):
    return run_in_process(ControllerSettings(**settings), ReferenceGenerator.default(reference), stop_time,
                                delay_steps=delay_steps)


def test_gauss_seidel_cosimulation_gives_the_in_process_numbers(fmu_dir):
    """The FMU runs the compiled step, in-process the Python step: per step their torques differ by at most the
    round-off bound of tests/core/test_controller_native.py, ~2e-9 N.m at 200 N.m on these settings (the default:
    cond(Gamma) = 1.2, s ~ 300 |v|), 1e-8 with the loop carrying it on; held for Ts such a difference moves q by
    Ts^2 / 2 ||H^-1|| 1e-8 ~ 6e-13 rad, which the stable loop (pole radius 0.91) keeps within 10x: 1e-11.
    Seen: 6e-13 N.m and 1e-15 rad. A delay or ordering error gives O(1) differences."""
    cosim = run_closed_loop(scenario(fmu_dir, "gauss-seidel"), 2.0)
    reference = in_process(0)
    for column in ("plant.q[1]", "plant.q[2]", "plant.qd[1]"):
        assert np.max(np.abs(cosim[column] - reference[column])) <= 1e-11
    # the master records the torque computed at t on the row of t + Ts, when the plant has applied it
    np.testing.assert_allclose(cosim["controller.tau[1]"].to_numpy()[1:],
                               reference["controller.tau[1]"].to_numpy()[:-1], rtol=0, atol=1e-8)


@pytest.mark.parametrize("compensation", [False, True])
def test_jacobi_cosimulation_is_the_loop_with_one_step_of_delay(fmu_dir, compensation):
    cosim = run_closed_loop(scenario(fmu_dir, "jacobi", delay_compensation=compensation), 2.0)
    reference = in_process(1, delay_compensation=compensation)
    assert np.max(np.abs(cosim["plant.q[1]"] - reference["plant.q[1]"])) <= 1e-12


def test_delay_compensation_recovers_the_undelayed_tracking(fmu_dir):
    iae = {}
    for name, master, compensation in (("seidel", "gauss-seidel", False), ("jacobi", "jacobi", False),
                                       ("compensated", "jacobi", True)):
        frame = run_closed_loop(scenario(fmu_dir, master, "sine", delay_compensation=compensation), 4.0)
        iae[name] = metrics.iae(frame, 1)
    # the delay costs tracking; compensation wins back at least 90 % of it (the torque of the
    # first step is lost in any Jacobi master, so not all)
    assert iae["jacobi"] > 2.0 * iae["seidel"], iae
    assert iae["jacobi"] - iae["compensated"] >= 0.9 * (iae["jacobi"] - iae["seidel"]), iae


def test_the_orchestrator_refuses_a_step_that_does_not_divide_Ts(fmu_dir):
    description = replace(scenario(fmu_dir, "gauss-seidel"), step=0.003)
    with pytest.raises(UserError, match=r"communication step 0\.003 s does not divide"):
        run_closed_loop(description, 0.3)


def test_cli_simulate_writes_results_and_prints_metrics(fmu_dir, tmp_path):
    out = tmp_path / "run.csv"
    result = twolink("simulate", "--fmu-dir", str(fmu_dir), "--reference", "sine", "--technique", "tech2",
                     "--mapping", "decoupled", "--stop-time", "1", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "IAE q1, q2" in result.stdout and "max torque beyond the limits" in result.stdout
    frame = pd.read_csv(out)
    assert list(frame.columns[:2]) == ["time", "controller.tau[1]"] and len(frame) == 101
    assert (frame["controller.tau[1]"].abs() <= 200).all() and (frame["controller.tau[2]"].abs() <= 100).all()


@pytest.mark.parametrize("args, message", [
    (("--step", "0.003"), "communication step 0.003 s does not divide"),
    (("--fmu-dir", "/nonexistent"), "FLMPCController.fmu: not found"),
])
def test_cli_simulate_bad_input_is_one_line(fmu_dir, tmp_path, args, message):
    result = twolink("simulate", "--fmu-dir", str(fmu_dir), "--stop-time", "0.1", "--out",
                     str(tmp_path / "x.csv"), *args)
    assert result.returncode == 2 and message in result.stderr
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.csv").exists()


def test_cli_simulate_refuses_an_fmu_of_another_model(fmu_dir, tmp_path):
    (tmp_path / "FLMPCController.fmu").write_bytes((fmu_dir / "TwoLinkPlant.fmu").read_bytes())
    (tmp_path / "TwoLinkPlant.fmu").write_bytes((fmu_dir / "TwoLinkPlant.fmu").read_bytes())
    result = twolink("simulate", "--fmu-dir", str(tmp_path), "--stop-time", "0.1", "--out", str(tmp_path / "x.csv"))
    assert result.returncode == 2 and "model 'TwoLinkPlant', expected 'FLMPCController'" in result.stderr


def test_cli_simulate_writes_parquet_with_the_same_columns(fmu_dir, tmp_path):
    out = tmp_path / "run.parquet"
    result = twolink("simulate", "--fmu-dir", str(fmu_dir), "--stop-time", "0.5", "--out", str(out))
    assert result.returncode == 0, result.stderr
    frame = pd.read_parquet(out)
    assert frame.columns[0] == "time" and "plant.q[1]" in frame.columns and "controller.status" in frame.columns
    assert len(frame) == 51 and frame["time"].iloc[-1] == pytest.approx(0.5)


def test_cli_compare_writes_the_metrics_table_and_the_figures(fmu_dir, tmp_path):
    result = twolink("compare", "--fmu-dir", str(fmu_dir), "--stop-time", "1", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    for suffix in ("", "_tail-hold"):
        table = pd.read_csv(tmp_path / f"metrics{suffix}.csv")
        assert list(table.columns) == ["reference", "technique", "mapping", "iae_q1", "iae_q2", "max_abs_tau1",
                                       "max_abs_tau2", "max_violation", "overshoot_q1", "overshoot_q2"]
        assert len(table) == 16 and set(table["reference"]) == {"square", "sine"}
        exact = table[table["mapping"] == "exact"]
        assert (exact["max_violation"] <= 1e-9).all() and (exact["max_abs_tau1"] <= 200 + 1e-9).all()
        assert (table[table["technique"] == "unconstrained"]["max_violation"] > 10).all()  # it saturates
        for name in (f"fig6_square{suffix}.png", f"fig7_sine{suffix}.png"):
            assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
