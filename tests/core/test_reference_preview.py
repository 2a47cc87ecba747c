"""ReferenceGenerator against the documented signals, computed here from the formulas of its docstring.

preview(t, N2, Ts) must be r(t + Ts), ..., r(t + N2 Ts): the rows just before and after a square's edge
tell a preview one sample early (r(t), ..., r(t + (N2 - 1) Ts)) from the right one.
"""
import math
import re

import numpy as np
import pytest

from controller_fmu.reference import ReferenceGenerator, ReferenceSettings

AMPLITUDE, OFFSET = (0.5, 1.0), (0.1, -0.2)
TS, N2 = 0.01, 20


def square(t, period):
    """offset + amplitude for the first half of each period, offset - amplitude for the second."""
    sign = 1.0 if (t % period) < period / 2 else -1.0
    return OFFSET[0] + sign * AMPLITUDE[0], OFFSET[1] + sign * AMPLITUDE[1]


def sine(t, period):
    s = math.sin(2 * math.pi * t / period)
    return OFFSET[0] + AMPLITUDE[0] * s, OFFSET[1] + AMPLITUDE[1] * s


def generator(kind, period):
    return ReferenceGenerator(ReferenceSettings(kind, AMPLITUDE, period, OFFSET))


HIGH = (OFFSET[0] + AMPLITUDE[0], OFFSET[1] + AMPLITUDE[1])
LOW = (OFFSET[0] - AMPLITUDE[0], OFFSET[1] - AMPLITUDE[1])


@pytest.mark.parametrize("samples_before_edge", [1, 5, 19])
def test_square_preview_rows_just_before_the_falling_edge(samples_before_edge):
    """t half a sample off the grid so no row lands on the edge: the first k rows high, the rest low."""
    period = 4.0
    t = period / 2 - (samples_before_edge - 0.5) * TS  # t + j Ts < 2 s exactly for j < samples_before_edge
    preview = generator("square", period).preview(t, N2, TS)
    expected = [HIGH if j < samples_before_edge else LOW for j in range(1, N2 + 1)]
    assert len(preview) == N2 and all(len(row) == 2 for row in preview)
    np.testing.assert_allclose(preview, expected, rtol=0, atol=1e-15)


def test_square_preview_one_sample_before_the_edge_starts_low():
    """At t = edge - Ts/2, r(t) is still high but every row of the preview, r(t + Ts) on, is low."""
    period = 4.0
    square_wave = generator("square", period)
    t = period / 2 - 0.5 * TS
    assert square_wave.value(t) == pytest.approx(HIGH, abs=1e-15)
    np.testing.assert_allclose(square_wave.preview(t, N2, TS), [LOW] * N2, rtol=0, atol=1e-15)


def test_square_preview_across_the_rising_edge_of_the_next_period():
    period = 1.0
    t = period - 2.5 * TS  # rows 1, 2 low (before 1 s), 3.. high
    preview = generator("square", period).preview(t, N2, TS)
    np.testing.assert_allclose(preview, [LOW, LOW] + [HIGH] * (N2 - 2), rtol=0, atol=1e-15)


@pytest.mark.parametrize("t", [0.0, 0.137, 1.5, 3.99])
@pytest.mark.parametrize("kind, formula", [("square", square), ("sine", sine)])
def test_preview_is_the_signal_at_t_plus_j_Ts(kind, formula, t):
    period = 1.1
    expected = [formula(t + j * TS, period) for j in range(1, N2 + 1)]
    np.testing.assert_allclose(generator(kind, period).preview(t, N2, TS), expected, rtol=0, atol=1e-12)


def test_previews_of_another_length_and_sampling_time_are_their_own():
    sine_wave = generator("sine", 1.1)
    sine_wave.preview(0.2, N2, TS)  # fills the per-(N2, Ts) cache
    np.testing.assert_allclose(sine_wave.preview(0.2, 3, 0.05), [sine(0.2 + j * 0.05, 1.1) for j in (1, 2, 3)],
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("t", [0.0, 0.3, 0.55, 1.999, 2.0, 2.001, 3.7, 4.0, 5.2])
def test_value_follows_the_documented_formulas(t):
    period = 4.0
    for kind, formula in (("square", square), ("sine", sine)):
        assert generator(kind, period).value(t) == pytest.approx(formula(t, period), abs=1e-12)
    step = generator("step", period)
    assert step.value(t) == pytest.approx(HIGH, abs=1e-15)
    assert step.value(t + 1.0) == pytest.approx(HIGH, abs=1e-15)
    np.testing.assert_allclose(step.preview(t, 3, TS), [HIGH] * 3, rtol=0, atol=1e-15)


def test_defaults_are_the_documented_ones():
    square_default = ReferenceGenerator.default("square")
    assert (square_default.kind, square_default.period) == ("square", 4.0)
    assert square_default.settings == ReferenceSettings("square", (0.5, 1.0), 4.0, (0.0, 0.0))
    sine_default = ReferenceGenerator.default("sine")
    assert (sine_default.kind, sine_default.period) == ("sine", 1.1)
    assert sine_default.settings == ReferenceSettings("sine", (0.4, 1.25), 1.1, (0.0, 0.0))
    step_default = ReferenceGenerator.default("step")
    assert step_default.value(0.0) == (0.5, 1.0)
    assert ReferenceSettings.default("step") == ReferenceSettings("step", (0.5, 1.0), 4.0, (0.0, 0.0))
    # The declared defaults: the FMU's inputs, with the default square's shape for when a built-in kind is chosen.
    plain = ReferenceSettings()
    assert (plain.kind, plain.period, plain.amplitude, plain.offset) == ("input", 4.0, (0.5, 1.0), (0.0, 0.0))
    assert ReferenceSettings(kind="square") == ReferenceSettings.default("square")


@pytest.mark.parametrize("args, message", [
    (("ramp",), "reference = 'ramp': must be one of input, step, square, sine"),
    (("sine", (0.5, 1.0), 0.0), "reference_period = 0.0: must be >= 0.001 and <= 1e+06"),
    (("sine", (0.5, 1.0), math.inf), "reference_period = inf: must be a finite number"),
    (("sine", (0.5,)), "reference_amplitude = (0.5,): must be two values (joint 1, joint 2)"),
    (("sine", (0.5, math.nan)), "reference_amplitude[2] = nan: must be a finite number"),
    (("sine", (0.5, 1.0), 1.0, (0.0, math.inf)), "reference_offset[2] = inf: must be a finite number"),
])
def test_invalid_references_are_refused_naming_the_setting(args, message):
    with pytest.raises(ValueError, match="^" + re.escape(message) + "$"):
        ReferenceSettings(*args)


def test_a_generator_of_the_input_is_refused():
    with pytest.raises(ValueError, match="^reference = 'input': a generator needs one of step, square, sine$"):
        ReferenceGenerator(ReferenceSettings())


@pytest.mark.parametrize("kind", ["ramp", "input"])
def test_unknown_default_is_refused(kind):
    message = f"^reference = '{kind}': must be one of step, square, sine$"
    with pytest.raises(ValueError, match=message):
        ReferenceSettings.default(kind)
    with pytest.raises(ValueError, match=message):
        ReferenceGenerator.default(kind)
