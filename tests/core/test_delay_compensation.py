"""Delay compensation: the controller that knows its torque acts one sample late is the plain controller
at the state predicted under the torque *sent*, fed the preview one row later (the last row held).

The preview here varies row by row, and the references ask for torques far beyond the limits under the
box and decoupled mappings, so a row off or the unclipped torque in the prediction changes the output.
"""
from dataclasses import replace

import numpy as np
import pytest

from controller_fmu.core import ControllerSettings, FlMpcController, Status
from plant_fmu.plant import Plant, PlantSettings

X0 = (0.3, 1.5, -0.6, -2.0)
X1 = (0.31, 1.4, -0.62, -1.9)
FAR = (2.0, 1.0)


def ramp_preview(start, N2=20):
    """A preview whose every row differs: r(k+j) for j = 1..N2."""
    j = np.arange(1, N2 + 1)[:, None]
    return np.asarray(start) + 0.3 * (j * np.array([0.03, -0.05]) + 0.2 * np.sin(0.7 * j) * np.array([1.0, -2.0]))


def shifted(preview):
    """r(k+2..k+N2+1) with r(k+N2+1) := r(k+N2): what the plain controller is fed at the predicted state."""
    preview = np.asarray(preview)
    return preview if preview.shape == (2,) else np.vstack([preview[1:], preview[-1:]])


def predicted(settings, x, tau):
    """x(k+1) from x(k) under tau, with the controller's arm model; the plant clips, tau is already within."""
    return Plant(settings.arm, PlantSettings.from_state(x, saturate=False)).step(*tau, settings.Ts)


def compare_two_steps(settings, references):
    """The compensated controller's two outputs, and the plain controller's at the predicted states."""
    compensated = FlMpcController(replace(settings, delay_compensation=True))
    plain = FlMpcController(replace(settings, delay_compensation=False))
    out0 = compensated.step(X0, references[0])
    expected0 = plain.step(predicted(settings, X0, (0.0, 0.0)), shifted(references[0]))  # nothing sent yet
    out1 = compensated.step(X1, references[1])
    expected1 = plain.step(predicted(settings, X1, out0.tau), shifted(references[1]))
    return (out0, out1), (expected0, expected1)


@pytest.mark.parametrize("settings", [ControllerSettings(), ControllerSettings(technique="tech1", mapping="box"),
                                      ControllerSettings(Nu=3, tail="hold", N1=1)])
def test_the_preview_is_read_one_row_later_the_last_row_held(settings):
    references = (ramp_preview((0.35, -0.65), settings.N2), ramp_preview((0.4, -0.7), settings.N2))
    got, expected = compare_two_steps(settings, references)
    assert got == expected
    # Guards: fed the unshifted preview, the plain controller gives another torque.
    unshifted = FlMpcController(settings).step(predicted(settings, X0, (0.0, 0.0)), references[0])
    assert np.max(np.abs(np.subtract(unshifted.tau_mpc, got[0].tau_mpc))) > 0.5


@pytest.mark.parametrize("mapping", ["box", "decoupled"])
@pytest.mark.parametrize("technique", ["variable", "tech2"])
def test_the_prediction_uses_the_torque_sent_not_the_one_asked_for(mapping, technique):
    settings = ControllerSettings(mapping=mapping, technique=technique)
    got, expected = compare_two_steps(settings, (FAR, FAR))
    # The outer mappings let the MPC ask for hundreds of N.m beyond what is sent.
    assert np.max(np.abs(np.subtract(got[0].tau_mpc, got[0].tau))) > 100.0
    assert got == expected
    # The torque sent is the one that acts on the plant: the saturating plant under tau_mpc moves alike.
    acting = Plant(settings.arm, PlantSettings.from_state(X1)).step(*got[0].tau_mpc, settings.Ts)
    np.testing.assert_allclose(acting, predicted(settings, X1, got[0].tau), rtol=0, atol=1e-15)
    # Guard: predicted under tau_mpc the velocities are off (10 ms of ~100 N.m more: ~0.1 rad/s), and the control too.
    wrong = FlMpcController(settings)
    wrong.step(predicted(settings, X0, (0.0, 0.0)), FAR)
    unclipped = wrong.step(predicted(settings, X1, got[0].tau_mpc), FAR)
    assert np.max(np.abs(np.subtract(unclipped.tau_mpc, got[1].tau_mpc))) > 0.1


def test_a_held_reference_is_the_same_with_and_without_the_shift():
    settings = ControllerSettings(delay_compensation=True)
    constant = np.tile(FAR, (settings.N2, 1))
    assert FlMpcController(settings).step(X0, FAR) == FlMpcController(settings).step(X0, constant)


def test_a_huge_state_is_a_fallback_not_an_exception():
    """The prediction overflows (sin of an infinite angle inside the step): safe torque, Status.FALLBACK."""
    out = FlMpcController(ControllerSettings(delay_compensation=True)).step((0.3, 1e100, 0.0, 0.0), (0.0, 0.0))
    assert out.status == Status.FALLBACK
    assert all(lo <= t <= hi for t, lo, hi in zip(out.tau, (-200.0, -100.0), (200.0, 100.0)))
