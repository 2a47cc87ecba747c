"""Closed loop in plain Python (orchestrator.studies.inprocess): plant model + controller core, no FMU."""
import numpy as np
import pytest

from controller_fmu.core import TECHNIQUES, ControllerSettings, Status
from controller_fmu.mappings import MAPPINGS
from controller_fmu.reference import ReferenceGenerator
from orchestrator.studies.inprocess import COLUMNS, run_in_process
from orchestrator.studies.metrics import overshoot
from plant_fmu.plant import Plant, PlantSettings

LIMITS = (200.0, 100.0)
SQUARE, SINE = ReferenceGenerator.default("square"), ReferenceGenerator.default("sine")
QP_TOLERANCE = 1e-6  # N.m


@pytest.fixture(scope="module")
def runs():
    """The default controller (variable + exact) on the default square (two periods) and sine (four)."""
    return {"square": run_in_process(ControllerSettings(), SQUARE, 2 * SQUARE.period),
            "sine": run_in_process(ControllerSettings(), SINE, 4 * SINE.period)}


def error(frame, joint):
    return (frame[f"controller.r_used[{joint}]"] - frame[f"plant.q[{joint}]"]).to_numpy()


def excess(frame, column):
    return max(float(np.max(np.abs(frame[f"{column}[{j}]"]) - limit)) for j, limit in zip((1, 2), LIMITS))


@pytest.mark.parametrize("kind", ["square", "sine"])
def test_exact_mapping_never_asks_for_torque_beyond_the_limits(runs, kind):
    frame = runs[kind]
    assert excess(frame, "controller.tau_mpc") <= QP_TOLERANCE
    assert (frame["controller.status"] == Status.OK).all()


@pytest.mark.parametrize("kind", ["square", "sine"])
def test_the_references_drive_both_torques_into_their_limits_again_and_again(runs, kind):
    frame = runs[kind]
    later = frame[frame["time"] >= (SQUARE if kind == "square" else SINE).period]  # not only the start
    for j, limit in zip((1, 2), LIMITS):
        at_limit = np.abs(later[f"controller.tau[{j}]"].to_numpy()) >= limit - QP_TOLERANCE
        episodes = np.count_nonzero(np.diff(at_limit.astype(int)) == 1)
        assert episodes >= 2, f"joint {j}"


def test_square_tracking_settles_after_every_edge(runs):
    frame = runs["square"]
    t = frame["time"].to_numpy()
    half = SQUARE.period / 2
    for edge in np.arange(half, 2 * SQUARE.period, half):  # 2, 4, 6 s
        settled = (t >= edge + 1.0) & (t < edge + half - 0.2)  # 1 s after the edge until the MPC sees the next
        for j, amplitude in zip((1, 2), SQUARE.settings.amplitude):
            assert np.max(np.abs(error(frame, j)[settled])) < 0.02 * 2 * amplitude  # 2 % of the jump


def test_sine_tracking_error_settles_to_a_small_periodic_error(runs):
    frame = runs["sine"]
    t, T = frame["time"].to_numpy(), SINE.period
    for j, amplitude in zip((1, 2), SINE.settings.amplitude):
        e = error(frame, j)
        worst = [np.max(np.abs(e[(t >= k * T) & (t < (k + 1) * T)])) for k in (2, 3)]
        assert worst[1] == pytest.approx(worst[0], rel=0.05)  # periodic: settled
        assert np.sqrt(np.mean(e[t >= T] ** 2)) < 0.15 * amplitude  # and following the sine


@pytest.mark.parametrize("technique", TECHNIQUES)
@pytest.mark.parametrize("mapping", MAPPINGS)
def test_the_torque_sent_is_always_within_the_limits(technique, mapping):
    frame = run_in_process(ControllerSettings(technique=technique, mapping=mapping), SQUARE, 2.5)
    assert excess(frame, "controller.tau") <= 0.0
    assert frame["controller.status"].isin([Status.OK, Status.RELAXED]).all()


@pytest.mark.parametrize("mapping", ["box", "decoupled"])
def test_the_paper_mappings_ask_for_torques_far_beyond_the_limits(mapping):
    frame = run_in_process(ControllerSettings(mapping=mapping), SQUARE, 2.5)
    assert excess(frame, "controller.tau_mpc") > 100.0  # outer approximations: the final saturation acts


def test_rows_hold_the_state_and_the_output_computed_from_it():
    settings = ControllerSettings()
    frame = run_in_process(settings, SQUARE, 0.5, plant=PlantSettings.from_state((0.1, 0.0, -0.2, 0.0)))
    assert tuple(frame.columns) == COLUMNS and len(frame) == 51
    assert np.allclose(frame["time"], 0.01 * np.arange(51))
    assert tuple(frame.loc[0, ["plant.q[1]", "plant.qd[1]", "plant.q[2]", "plant.qd[2]"]]) == (0.1, 0.0, -0.2, 0.0)
    assert np.allclose(frame["controller.r_used[1]"], [SQUARE.value(t)[0] for t in frame["time"]])
    assert np.array_equal(frame["plant.tau_applied[1]"], frame["controller.tau[1]"])  # no delay
    plant = Plant(settings=PlantSettings.from_state(tuple(frame.loc[10, ["plant.q[1]", "plant.qd[1]", "plant.q[2]", "plant.qd[2]"]])))
    plant.step(*frame.loc[10, ["controller.tau[1]", "controller.tau[2]"]], settings.Ts)
    assert np.allclose(plant.x, frame.loc[11, ["plant.q[1]", "plant.qd[1]", "plant.q[2]", "plant.qd[2]"]],
                       rtol=0, atol=1e-12)


def test_one_step_delay_applies_the_previous_rows_torque():
    frame = run_in_process(ControllerSettings(), SQUARE, 0.3, delay_steps=1)
    for j in (1, 2):
        assert frame.loc[0, f"plant.tau_applied[{j}]"] == 0.0
        assert np.array_equal(frame[f"plant.tau_applied[{j}]"].to_numpy()[1:],
                              frame[f"controller.tau[{j}]"].to_numpy()[:-1])


def square_overshoot(frame):
    return overshoot(frame, 1)


def test_delay_compensation_recovers_the_undelayed_response():
    undelayed = square_overshoot(run_in_process(ControllerSettings(), SQUARE, 8.0))
    late = square_overshoot(run_in_process(ControllerSettings(), SQUARE, 8.0, delay_steps=1))
    compensated = square_overshoot(run_in_process(ControllerSettings(delay_compensation=True), SQUARE, 8.0,
                                                        delay_steps=1))
    assert late > undelayed + 5.0  # the delay costs overshoot (%) ...
    assert abs(compensated - undelayed) < 1.0  # ... and the prediction gives it back


def test_held_reference_without_preview_lags_the_square():
    previewed = run_in_process(ControllerSettings(), SQUARE, 2.5)
    held = run_in_process(ControllerSettings(), SQUARE, 2.5, preview=False)
    t = held["time"].to_numpy()
    before_edge = (t > 1.85) & (t < 2.0)
    assert np.allclose(held["plant.q[1]"].to_numpy()[before_edge], SQUARE.settings.amplitude[0], atol=1e-3)
    assert not np.allclose(previewed["plant.q[1]"].to_numpy()[before_edge], SQUARE.settings.amplitude[0], atol=1e-3)
