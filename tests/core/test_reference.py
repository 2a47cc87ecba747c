"""The built-in reference: value(t), the preview and the FMU's sample are one signal."""
import math

import numpy as np
import pytest

from controller_fmu.reference import ReferenceGenerator, ReferenceSettings

TIMES = np.arange(0.0, 10.0, 0.01)


def scalar_signal(generator, t):
    """The documented formula, written out with math on floats."""
    s = generator.settings
    if s.kind == "step":
        shape = 1.0
    elif s.kind == "square":
        phase = t / s.period
        shape = 1.0 if phase - math.floor(phase) < 0.5 else -1.0
    else:
        shape = math.sin(2.0 * math.pi * (t / s.period))
    return s.offset[0] + s.amplitude[0] * shape, s.offset[1] + s.amplitude[1] * shape


@pytest.mark.parametrize("kind", ["step", "square", "sine"])
def test_preview_and_value_are_the_signal_bit_for_bit(kind):
    generator = ReferenceGenerator.default(kind)
    for t in TIMES:
        rows = generator.preview(t, 20, 0.01, now=True)
        now, preview = tuple(rows[0].tolist()), generator.preview(t, 20, 0.01)
        assert now == generator.value(t) == scalar_signal(generator, t)
        assert np.array_equal(preview, rows[1:])
        assert preview.shape == (20, 2)
        assert [tuple(row) for row in preview.tolist()] == [generator.value(t + 0.01 * j) for j in range(1, 21)]


def test_offset_and_types():
    generator = ReferenceGenerator(ReferenceSettings(kind="sine", amplitude=(1.0, 2.0), offset=(0.5, -0.5), period=2.0))
    r1, r2 = generator.value(0.5)
    assert (type(r1), type(r2)) == (float, float)
    assert (r1, r2) == (1.5, 1.5)
