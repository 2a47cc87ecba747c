"""ReferenceGenerator against the documented signals, computed here from the formulas of its docstring.

preview(t, N2, Ts) must be r(t + Ts), ..., r(t + N2 Ts): the rows just before and after a square's edge
tell a preview one sample early (r(t), ..., r(t + (N2 - 1) Ts)) from the right one.
"""
import math
import re

import numpy as np
import pytest

from controller_fmu.reference import ReferenceGenerator

AMPLITUDE, OFFSET = (0.5, 1.0), (0.1, -0.2)
TS, N2 = 0.01, 20


def square(t, period):
    """offset + amplitude for the first half of each period, offset - amplitude for the second."""
    sign = 1.0 if (t % period) < period / 2 else -1.0
    return OFFSET[0] + sign * AMPLITUDE[0], OFFSET[1] + sign * AMPLITUDE[1]


def sine(t, period):
    s = math.sin(2 * math.pi * t / period)
    return OFFSET[0] + AMPLITUDE[0] * s, OFFSET[1] + AMPLITUDE[1] * s


HIGH = (OFFSET[0] + AMPLITUDE[0], OFFSET[1] + AMPLITUDE[1])
LOW = (OFFSET[0] - AMPLITUDE[0], OFFSET[1] - AMPLITUDE[1])


@pytest.mark.parametrize("samples_before_edge", [1, 5, 19])
def test_square_preview_rows_just_before_the_falling_edge(samples_before_edge):
    """t half a sample off the grid so no row lands on the edge: the first k rows high, the rest low."""
    period = 4.0
    t = period / 2 - (samples_before_edge - 0.5) * TS  # t + j Ts < 2 s exactly for j < samples_before_edge
    preview = ReferenceGenerator("square", AMPLITUDE, period, OFFSET).preview(t, N2, TS)
    expected = [HIGH if j < samples_before_edge else LOW for j in range(1, N2 + 1)]
    assert preview.shape == (N2, 2)
    np.testing.assert_allclose(preview, expected, rtol=0, atol=1e-15)


def test_square_preview_one_sample_before_the_edge_starts_low():
    """At t = edge - Ts/2, r(t) is still high but every row of the preview, r(t + Ts) on, is low."""
    period = 4.0
    generator = ReferenceGenerator("square", AMPLITUDE, period, OFFSET)
    t = period / 2 - 0.5 * TS
    assert generator.value(t) == pytest.approx(HIGH, abs=1e-15)
    np.testing.assert_allclose(generator.preview(t, N2, TS), [LOW] * N2, rtol=0, atol=1e-15)


def test_square_preview_across_the_rising_edge_of_the_next_period():
    period = 1.0
    t = period - 2.5 * TS  # rows 1, 2 low (before 1 s), 3.. high
    preview = ReferenceGenerator("square", AMPLITUDE, period, OFFSET).preview(t, N2, TS)
    np.testing.assert_allclose(preview, [LOW, LOW] + [HIGH] * (N2 - 2), rtol=0, atol=1e-15)


@pytest.mark.parametrize("t", [0.0, 0.137, 1.5, 3.99])
@pytest.mark.parametrize("kind, formula", [("square", square), ("sine", sine)])
def test_preview_is_the_signal_at_t_plus_j_Ts(kind, formula, t):
    period = 1.1
    generator = ReferenceGenerator(kind, AMPLITUDE, period, OFFSET)
    expected = [formula(t + j * TS, period) for j in range(1, N2 + 1)]
    np.testing.assert_allclose(generator.preview(t, N2, TS), expected, rtol=0, atol=1e-12)


def test_previews_of_another_length_and_sampling_time_are_their_own():
    generator = ReferenceGenerator("sine", AMPLITUDE, 1.1, OFFSET)
    generator.preview(0.2, N2, TS)  # fills the per-(N2, Ts) cache
    np.testing.assert_allclose(generator.preview(0.2, 3, 0.05), [sine(0.2 + j * 0.05, 1.1) for j in (1, 2, 3)],
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("t", [0.0, 0.3, 0.55, 1.999, 2.0, 2.001, 3.7, 4.0, 5.2])
def test_value_and_values_follow_the_documented_formulas(t):
    period = 4.0
    for kind, formula in (("square", square), ("sine", sine)):
        generator = ReferenceGenerator(kind, AMPLITUDE, period, OFFSET)
        assert generator.value(t) == pytest.approx(formula(t, period), abs=1e-12)
        np.testing.assert_allclose(generator.values([t]), [formula(t, period)], rtol=0, atol=1e-12)
    step = ReferenceGenerator("step", AMPLITUDE, period, OFFSET)
    assert step.value(t) == pytest.approx(HIGH, abs=1e-15)
    np.testing.assert_allclose(step.values([t, t + 1.0]), [HIGH, HIGH], rtol=0, atol=1e-15)
    np.testing.assert_allclose(step.preview(t, 3, TS), [HIGH] * 3, rtol=0, atol=1e-15)


def test_defaults_are_the_documented_ones():
    square_default = ReferenceGenerator.default("square")
    assert (square_default.kind, square_default.period) == ("square", 4.0)
    assert tuple(square_default.amplitude) == (0.5, 1.0) and tuple(square_default.offset) == (0.0, 0.0)
    sine_default = ReferenceGenerator.default("sine")
    assert (sine_default.kind, sine_default.period, tuple(sine_default.amplitude)) == ("sine", 1.1, (0.4, 1.25))
    step_default = ReferenceGenerator.default("step")
    assert step_default.value(0.0) == (0.5, 1.0)
    plain = ReferenceGenerator()  # the constructor's defaults are the default square
    assert (plain.kind, plain.period, tuple(plain.amplitude), tuple(plain.offset)) == ("square", 4.0, (0.5, 1.0),
                                                                                      (0.0, 0.0))


@pytest.mark.parametrize("args, message", [
    (("ramp",), "reference kind 'ramp': must be one of step, square, sine"),
    (("sine", (0.5, 1.0), 0.0), "reference period 0.0: must be a finite number > 0"),
    (("sine", (0.5, 1.0), math.inf), "reference period inf"),
    (("sine", (0.5,)), "reference amplitude (0.5,): must be two finite numbers"),
    (("sine", (0.5, math.nan)), "reference amplitude (0.5, nan)"),
    (("sine", (0.5, 1.0), 1.0, (0.0, math.inf)), "reference offset (0.0, inf): must be two finite numbers"),
])
def test_invalid_references_are_refused_naming_the_setting(args, message):
    with pytest.raises(ValueError, match="^" + re.escape(message)):
        ReferenceGenerator(*args)


def test_unknown_default_is_refused():
    with pytest.raises(ValueError, match="^reference kind 'ramp': must be one of step, square, sine$"):
        ReferenceGenerator.default("ramp")
