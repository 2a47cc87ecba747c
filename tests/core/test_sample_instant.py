"""core.sample_instant: the sample a host's time stands for, whatever the host's round-off, and a refusal for a
time that stands for none."""
import math

import pytest

from controller_fmu.core import MAX_SAMPLES, SAMPLE_TOLERANCE, sample_instant

TS = 0.01


@pytest.mark.parametrize("h", [TS, TS / 2, TS / 7])
def test_a_summed_time_names_the_instants_of_a_product(h):
    """t += h over 10^5 steps (1000 s at h = Ts, where t drifts 7.6e-8 h from k h): the samples are k = 0, 1, ...
    exactly where t = i h names one, held in between."""
    per_sample, t, next_sample = round(TS / h), 0.0, 0
    for i in range(100_000):
        k = sample_instant(t, h, TS, next_sample)
        assert k == (i // per_sample if i % per_sample == 0 else None), (i, t)
        if k is not None:
            next_sample = k + 1
        t += h
    assert t != 100_000 * h  # the sum did drift


@pytest.mark.parametrize("ulps", [-3, -1, 1, 3])
def test_a_time_a_few_ulps_off_is_the_instant(ulps):
    for k in (1, 382, 400, 10 ** 6):
        t = k * TS
        for _ in range(abs(ulps)):
            t = math.nextafter(t, math.copysign(math.inf, ulps))
        assert sample_instant(t, TS, TS, k) == k


def test_the_tolerance_is_a_fraction_of_the_step():
    h = TS / 2
    assert sample_instant(4.0 + 0.9 * SAMPLE_TOLERANCE * h, h, TS, 0) == 400
    assert sample_instant(4.0 - 0.9 * SAMPLE_TOLERANCE * h, h, TS, 0) == 400
    with pytest.raises(ValueError, match=r"time 3\.9995 s stands for no sample instant: the step to "
                                         r"4\.0045 s strides over 400 Ts = 4\.0 s"):
        sample_instant(4.0 - 10 * SAMPLE_TOLERANCE * h, h, TS, 0)
    assert sample_instant(4.0 + 10 * SAMPLE_TOLERANCE * h, h, TS, 0) is None  # after it, before the next: hold


def test_a_sample_already_computed_is_held():
    assert sample_instant(0.03, TS, TS, 4) is None
    assert sample_instant(0.04, TS, TS, 4) == 4


def test_a_host_that_starts_between_samples_is_refused_at_its_first_step():
    with pytest.raises(ValueError, match=r"time 0\.005 s stands for no sample instant: the step to 0\.015 s strides "
                                         r"over 1 Ts = 0\.01 s"):
        sample_instant(0.005, TS, TS, 0)


@pytest.mark.parametrize("t", [math.nan, math.inf, -math.inf, 2.0 * MAX_SAMPLES * TS])
def test_a_time_that_is_no_number_of_samples_is_refused(t):
    with pytest.raises(ValueError, match="must be finite and within"):
        sample_instant(t, TS, TS, 0)
