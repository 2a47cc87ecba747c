"""orchestrator.studies.metrics on small tables whose metrics are worked out by hand in each test."""
import math

import numpy as np
import pandas as pd
import pytest

from orchestrator.studies.metrics import format_summary, iae, overshoot, summary


def table(time, r1, q1, r2=None, q2=None, **columns):
    n = len(time)
    frame = {"time": time, "controller.r_used[1]": r1, "plant.q[1]": q1,
             "controller.r_used[2]": r2 if r2 is not None else [0.0] * n,
             "plant.q[2]": q2 if q2 is not None else [0.0] * n}
    frame.update(columns)
    return pd.DataFrame({name: np.asarray(values, dtype=float) for name, values in frame.items()})


def test_iae_is_the_rectangle_rule_of_the_error_on_the_uneven_grid():
    # |r - q| = 1, 0.5, 0.5, 0 held over 0.1, 0.2, 0.3 s (the last row starts no interval)
    frame = table([0.0, 0.1, 0.3, 0.6], [1.0] * 4, [0.0, 0.5, 1.5, 7.0],
                  r2=[0.0, -1.0, -1.0, -1.0], q2=[0.2, 0.0, -1.0, -1.0])
    assert iae(frame, 1) == pytest.approx(1 * 0.1 + 0.5 * 0.2 + 0.5 * 0.3, rel=1e-14)
    assert iae(frame, 2) == pytest.approx(0.2 * 0.1 + 1.0 * 0.2, rel=1e-14)


def step_response(r, q):
    return table(np.arange(len(r)) * 0.01, r, q)


def test_overshoot_of_a_step_is_how_far_q_goes_past_relative_to_the_jump():
    r = [0.0] * 2 + [2.0] * 18
    q = [0.0, 0.0, 1.0, 2.3, 2.5, 2.1] + [2.0] * 14
    assert overshoot(step_response(r, q), 1) == pytest.approx(100 * 0.5 / 2.0)


def test_overshoot_of_a_downward_step_counts_downward():
    r = [1.0] * 2 + [-1.0] * 18
    q = [1.0, 1.0, 0.0, -1.3, -1.1] + [-1.0] * 15
    assert overshoot(step_response(r, q), 1) == pytest.approx(100 * 0.3 / 2.0)


def test_no_overshoot_when_q_stays_short_of_the_new_value():
    r = [0.0] * 2 + [1.0] * 18
    q = [0.0, 0.0] + list(np.linspace(0.1, 0.9, 18))
    assert overshoot(step_response(r, q), 1) == 0.0


def test_overshoot_of_a_square_is_the_worst_edge_each_relative_to_its_own_jump():
    r = [0.0] * 3 + [1.0] * 10 + [-1.0] * 10 + [1.0] * 10
    q = ([0.0] * 3 + [0.5, 1.1] + [1.0] * 8            # +10 % of 1
         + [0.0, -1.3] + [-1.0] * 8                      # 0.3 past a jump of 2: 15 %
         + [0.0, 1.2] + [1.0] * 8)                       # 0.2 of 2: 10 %, and not 1.2 - (-1) of the step before
    assert overshoot(step_response(r, q), 1) == pytest.approx(15.0)


def test_overshoot_of_a_step_ignores_the_dip_before_the_rise():
    """Measured past the new value only: an initial swing the wrong way (which a band measure would count) is not."""
    r = [0.0] * 2 + [0.5] * 18
    q = [0.0, 0.0, -0.3, 0.2, 0.55] + [0.5] * 15
    assert overshoot(step_response(r, q), 1) == pytest.approx(100 * 0.05 / 0.5)


def test_each_jump_is_measured_from_the_level_just_before_it_even_one_sample_long():
    r = [0.0] * 3 + [1.0] + [2.0] * 16
    q = [0.0] * 3 + [1.0, 2.3] + [2.0] * 15  # 0.3 past 2 after a jump of 1: 30 %
    assert overshoot(step_response(r, q), 1) == pytest.approx(30.0)


@pytest.mark.parametrize("n_jumps, expected", [(5, 10.0), (6, 30.0)])
def test_up_to_a_quarter_of_the_samples_jumping_is_still_piecewise_constant(n_jumps, expected):
    """22 samples: 5 jumps (<= 22 // 4) are steps, each measured on its own; 6 make it a varying reference.

    Levels alternate 1 / 0 from sample 2 on (jumps at 2, 5, 8, ...); q dips to -0.3 at each rise, then passes
    1 by 0.1. As steps: 0.1 past a jump of 1 (10 %), the dip is no overshoot. As a band of width 1: 0.3 below it.
    """
    r = [0.0] * 22
    for k in range(n_jumps):
        for i in range(2 + 3 * k, 22):
            r[i] = float((k + 1) % 2)
    q = [value + 0.1 if value == 1.0 else value for value in r]
    for i in range(1, 22):
        if r[i] > r[i - 1]:
            q[i] = -0.3
    assert overshoot(step_response(r, q), 1) == pytest.approx(expected)


def test_overshoot_of_a_varying_reference_is_relative_to_the_band_it_spans():
    t = np.arange(200) * 0.01
    r = np.sin(2 * np.pi * t)  # spans [-1, 1]: a band 2 wide
    high = table(t, r, 1.1 * r)  # 0.1 beyond on both sides
    assert overshoot(high, 1) == pytest.approx(100 * 0.1 / 2.0, rel=1e-3)
    low = table(t, r, r - 0.3)  # 0.3 below the band's lower edge, never above
    assert overshoot(low, 1) == pytest.approx(100 * 0.3 / 2.0, rel=1e-3)
    above = table(t, r, r + 0.2)  # 0.2 above the band, and 0.2 inside its lower edge
    assert overshoot(above, 1) == pytest.approx(100 * 0.2 / 2.0, rel=1e-3)
    inside = table(t, r, 0.5 * r)
    assert overshoot(inside, 1) == 0.0


def test_overshoot_of_a_constant_reference_is_zero():
    frame = table([0.0, 0.01, 0.02, 0.03], [0.5] * 4, [0.0, 0.7, 0.9, 0.5])
    assert overshoot(frame, 1) == 0.0


def test_summary_of_a_small_run():
    limits = (200.0, 100.0)
    frame = table([0.0, 0.01, 0.02, 0.03, 0.04, 0.05], [1.0] * 6, [0.0, 0.5, 1.0, 1.0, 1.0, 1.0],
                  r2=[0.0] * 6, q2=[0.1, 0.0, 0.0, 0.0, 0.0, 0.0],
                  **{"controller.tau[1]": [0.0, 150.0, -200.0, 10.0, 0.0, 0.0],
                     "controller.tau[2]": [0.0, -100.0, 40.0, 0.0, 0.0, 0.0],
                     "controller.tau_mpc[1]": [0.0, 150.0, -280.0, 10.0, 0.0, 0.0],
                     "controller.tau_mpc[2]": [0.0, -145.0, 40.0, 0.0, 0.0, 0.0],
                     "controller.step_time_us": [1000.0, 5.0, 0.0, 7.0, 9.0, 0.5]})
    m = summary(frame, (-limits[0], -limits[1]), limits)
    assert m["iae_q1"] == pytest.approx(1.0 * 0.01 + 0.5 * 0.01)
    assert m["iae_q2"] == pytest.approx(0.1 * 0.01)
    assert (m["max_abs_tau1"], m["max_abs_tau2"]) == (200.0, 100.0)
    assert (m["max_abs_tau_mpc1"], m["max_abs_tau_mpc2"]) == (280.0, 145.0)
    assert m["max_violation"] == pytest.approx(max(280.0 - limits[0], 145.0 - limits[1]))
    assert m["overshoot_q1"] == 0.0 and m["overshoot_q2"] == 0.0
    # The first row (1000 us) and the rows between samples (0) are left out: 0.5, 5, 7, 9 us.
    assert m["step_time_us_median"] == 6.0
    assert m["step_time_us_p99"] == pytest.approx(7.0 + 0.97 * (9.0 - 7.0))  # linear, rank 0.99 * (4 - 1)
    # The run's own limits, per joint: -280 is 30 N.m below -250 with -145 within +-150; -145 is 25 N.m below
    # -120 with -280 within +-300.
    assert summary(frame, (-250.0, -150.0), (250.0, 150.0))["max_violation"] == pytest.approx(30.0)
    assert summary(frame, (-300.0, -120.0), (300.0, 120.0))["max_violation"] == pytest.approx(25.0)
    text = format_summary(m)
    for expected in ("0.0150, 0.0010 rad.s", "200.0, 100.0 N.m", "280.0, 145.0 N.m", "80.00 N.m",
                     "0.0, 0.0 %", "median 6.0 us", "p99 8.9 us"):
        assert expected in text
    assert [line.split(":")[0] for line in text.split("\n")] == [
        "IAE q1, q2", "max |tau| sent 1, 2", "max |tau| asked 1, 2", "max torque beyond the limits", "overshoot q1, q2",
        "controller step time"]


def test_summary_has_no_violation_within_the_limits_and_no_step_time_without_samples():
    frame = table([0.0, 0.01, 0.02], [0.0] * 3, [0.0] * 3,
                  **{"controller.tau[1]": [0.0, -150.0, 0.0], "controller.tau[2]": [0.0, 50.0, 0.0],
                     "controller.tau_mpc[1]": [0.0, -150.0, 0.0], "controller.tau_mpc[2]": [0.0, 50.0, 0.0],
                     "controller.step_time_us": [3.0, 0.0, 0.0]})
    m = summary(frame, (-200.0, -100.0), (200.0, 100.0))
    assert m["max_violation"] == 0.0
    assert m["max_abs_tau1"] == 150.0 and m["max_abs_tau2"] == 50.0
    assert math.isnan(m["step_time_us_median"]) and math.isnan(m["step_time_us_p99"])


def test_every_metric_is_a_plain_float_also_past_a_jump():
    """The square's overshoot divided by a numpy jump gave np.float64 (issue 31): the dict holds floats only."""
    frame = table([0.0, 0.01, 0.02, 0.03, 0.04, 0.05], [0.0, 0.0, 1.0, 1.0, 1.0, 1.0], [0.0, 0.0, 0.6, 1.2, 1.1, 1.0],
                  **{"controller.tau[1]": [0.0] * 6, "controller.tau[2]": [0.0] * 6,
                     "controller.tau_mpc[1]": [0.0] * 6, "controller.tau_mpc[2]": [0.0] * 6,
                     "controller.step_time_us": [3.0, 1.0, 2.0, 0.0, 0.0, 0.0]})
    m = summary(frame, (-200.0, -100.0), (200.0, 100.0))
    assert m["overshoot_q1"] == pytest.approx(20.0)
    assert {name: type(value) for name, value in m.items()} == {name: float for name in m}


def test_max_violation_is_the_largest_torque_excess_of_any_row_nan_rows_counting_for_nothing():
    from controller_fmu.mappings import torque_excess

    rng = np.random.default_rng(7)
    asked = rng.normal(0.0, 250.0, size=(400, 2))
    asked[::37, 0] = np.nan  # a joint's torque not a number on some rows: the other joint's still counts
    lower, upper = (-200.0, -120.0), (180.0, 100.0)
    frame = table(list(np.arange(400) * 0.01), [0.0] * 400, [0.0] * 400,
                  **{"controller.tau[1]": [0.0] * 400, "controller.tau[2]": [0.0] * 400,
                     "controller.tau_mpc[1]": list(asked[:, 0]), "controller.tau_mpc[2]": list(asked[:, 1]),
                     "controller.step_time_us": [1.0] * 400})
    by_rows = max(torque_excess(tuple(row), lower, upper) for row in asked.tolist())
    assert summary(frame, lower, upper)["max_violation"] == by_rows > 0
