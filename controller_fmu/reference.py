"""Reference signals r(t) = [q1_ref, q2_ref] and their preview for the MPC.

The paper's Fig. 6 (square) and Fig. 7 (sine) are lost with their values;
the defaults below are ours (DEFAULTS), chosen by closed-loop runs of the
default controller from rest upright (x0 = 0) so that both torques run into
their limits |tau1| <= 200, |tau2| <= 100 N.m again and again while the
tracking still works (tests/test_closed_loop.py checks both):

- square: amplitude (0.5, 1.0) rad about upright, period 4 s. Every edge
  asks for a 1 rad (joint 1) and 2 rad (joint 2) jump within the MPC's
  0.2 s horizon: both torques saturate at every edge (about 26 % and 8 % of
  the time), and 2 s per level lets the arm settle.
- sine: amplitude (0.4, 1.25) rad, period 1.1 s. Joint 1 also takes link
  2's reaction (H12 cos(q1 - q2) qdd2) and the Coriolis torque of its swing:
  both torques saturate near every extreme (about 22 % of the time each
  after the first period) while the error stays about 0.05 / 0.1 rad RMS.
  It sits near the edge of what the arm can follow: 1.5 rad on joint 2 or a
  1.0 s period and joint 1 saturates most of the time and loses the sine;
  equal amplitudes saturate joint 1 long before joint 2.

kind "step": offset + amplitude from t = 0 on (period unused).
kind "square": offset + amplitude for the first half of each period, offset - amplitude for the second.
kind "sine": offset + amplitude sin(2 pi t / period).
"""
from __future__ import annotations

import math

import numpy as np

REFERENCE_KINDS = ("step", "square", "sine")
DEFAULTS = {"step": {"amplitude": (0.5, 1.0)},
            "square": {"amplitude": (0.5, 1.0), "period": 4.0},
            "sine": {"amplitude": (0.4, 1.25), "period": 1.1}}


class ReferenceGenerator:
    def __init__(self, kind: str = "square", amplitude=(0.5, 1.0), period: float = 4.0, offset=(0.0, 0.0)):
        if kind not in REFERENCE_KINDS:
            raise ValueError(f"reference kind {kind!r}: must be one of {', '.join(REFERENCE_KINDS)}")
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"reference period {period!r}: must be a finite number > 0")
        for name, pair in (("amplitude", amplitude), ("offset", offset)):
            if len(pair) != 2 or not all(math.isfinite(a) for a in pair):
                raise ValueError(f"reference {name} {pair!r}: must be two finite numbers")
        self.kind, self.period = kind, float(period)
        self.amplitude = np.array(amplitude, dtype=float)
        self.offset = np.array(offset, dtype=float)
        self._preview_offsets = {}

    @classmethod
    def default(cls, kind: str) -> "ReferenceGenerator":
        """The documented default of `kind` (module docstring)."""
        if kind not in DEFAULTS:
            raise ValueError(f"reference kind {kind!r}: must be one of {', '.join(REFERENCE_KINDS)}")
        return cls(kind, **DEFAULTS[kind])

    def _shape(self, t: np.ndarray) -> np.ndarray:
        if self.kind == "step":
            return np.ones_like(t)
        phase = t / self.period
        if self.kind == "square":
            return np.where(phase - np.floor(phase) < 0.5, 1.0, -1.0)
        return np.sin(2.0 * np.pi * phase)

    def values(self, times) -> np.ndarray:
        """r at each of `times`, shape (len(times), 2)."""
        return self.offset + self._shape(np.asarray(times, dtype=float))[:, None] * self.amplitude

    def value(self, t: float) -> tuple[float, float]:
        """r(t), in plain floats: the FMU calls it every sample, where numpy on 2-vectors costs 15x more."""
        if self.kind == "step":
            shape = 1.0
        elif self.kind == "square":
            phase = t / self.period
            shape = 1.0 if phase - math.floor(phase) < 0.5 else -1.0
        else:
            shape = math.sin(2.0 * math.pi * (t / self.period))
        (a1, a2), (o1, o2) = self.amplitude, self.offset
        return o1 + a1 * shape, o2 + a2 * shape

    def preview(self, t: float, N2: int, Ts: float) -> np.ndarray:
        """r(t + Ts), ..., r(t + N2 Ts): shape (N2, 2), what FlMpcController.step takes."""
        offsets = self._preview_offsets.get((N2, Ts))
        if offsets is None:  # once per (N2, Ts): the preview runs every sample
            offsets = self._preview_offsets[(N2, Ts)] = Ts * np.arange(1, N2 + 1)
        return self.offset + self._shape(t + offsets)[:, None] * self.amplitude
