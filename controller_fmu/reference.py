"""Reference signals r(t) = [q1_ref, q2_ref] and their preview for the MPC.

The paper's Fig. 6 (square) and Fig. 7 (sine) are lost with their values;
the defaults below are ours (DEFAULTS, the one table of the built-in
references: `ReferenceSettings.default`, which the command line, the API, the
sweep files and the comparison use, and the controller FMU, whose `reference =
sine` with nothing else set is this sine), chosen by closed-loop runs of the
default controller from rest upright (x0 = 0) so that both torques run into
their limits |tau1| <= 200, |tau2| <= 100 N.m again and again while the
tracking still works (tests/studies/test_closed_loop.py checks both):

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
from dataclasses import dataclass, replace
from typing import Any, Collection, Mapping

import numpy as np

from twolink_shared.declarations import build, check, setting, values
from plant_fmu.plant import MAX_SETTING_ANGLE

MIN_PERIOD, MAX_PERIOD = 1e-3, 1e6  # s: faster than 1 kHz is no reference for an arm (t / period overflowed at 1e-320)
REFERENCE_KINDS = ("step", "square", "sine")
REFERENCE_SOURCES = ("input",) + REFERENCE_KINDS  # input: r held from the controller FMU's inputs
DEFAULTS: dict[str, dict[str, Any]] = {"step": {"amplitude": (0.5, 1.0)},
                                       "square": {"amplitude": (0.5, 1.0), "period": 4.0},
                                       "sine": {"amplitude": (0.4, 1.25), "period": 1.1}}


@dataclass(frozen=True)
class ReferenceSettings:
    """Where the controller's reference comes from and, for a built-in one, its shape.

    Examples
    --------
    >>> from controller_fmu import ReferenceSettings
    >>> ReferenceSettings.default("sine").amplitude
    (0.4, 1.25)
    """

    kind: str = setting("input", "Reference source: input (r[1], r[2] held over the horizon) or a built-in "
                        "generator that gives the MPC exact preview", choices=REFERENCE_SOURCES,
                        fmi_name="reference")
    amplitude: tuple = setting(DEFAULTS["square"]["amplitude"], "Amplitude of the built-in reference of joint {i}; "
                               "if not set, the kind's (step, square: 0.5, 1.0; sine: 0.4, 1.25)",
                               "rad", minimum=-MAX_SETTING_ANGLE, maximum=MAX_SETTING_ANGLE,
                               fmi_name="reference_amplitude")
    period: float = setting(DEFAULTS["square"]["period"], "Period of the square and sine references; if not set, "
                            "the kind's (square: 4 s; sine: 1.1 s)", "s",
                            minimum=MIN_PERIOD, maximum=MAX_PERIOD, fmi_name="reference_period")
    offset: tuple = setting((0.0, 0.0), "Offset of the built-in reference of joint {i}", "rad",
                            minimum=-MAX_SETTING_ANGLE, maximum=MAX_SETTING_ANGLE, fmi_name="reference_offset")

    def __post_init__(self):
        check(self)

    @classmethod
    def default(cls, kind: str) -> "ReferenceSettings":
        """The documented default of a built-in `kind` (module docstring).

        Parameters
        ----------
        kind : {"step", "square", "sine"}
            The built-in reference.
        """
        if kind not in DEFAULTS:
            raise ValueError(f"reference = {kind!r}: must be one of {', '.join(REFERENCE_KINDS)}")
        return replace(cls(), kind=kind, **DEFAULTS[kind])

    @classmethod
    def from_parameters(cls, parameters: Mapping[str, Any], given: Collection[str]) -> "ReferenceSettings":
        """The settings an FMU's parameter values by FMI name make: for a built-in kind, a parameter not
        `given` (set by the host or the FMU's configuration) takes the kind's value in DEFAULTS, not its
        FMI start value (which is the square's: one start value serves every kind).

        Parameters
        ----------
        parameters : mapping of str to value
            Every parameter of these settings by FMI name (others are ignored).
        given : collection of str
            The FMI names whose values were set.

        Examples
        --------
        >>> fmu = {"reference": "sine", "reference_amplitude[1]": 0.5, "reference_amplitude[2]": 1.0,
        ...        "reference_period": 4.0, "reference_offset[1]": 0.0, "reference_offset[2]": 0.0}
        >>> ReferenceSettings.from_parameters(fmu, given={"reference"}) == ReferenceSettings.default("sine")
        True
        >>> ReferenceSettings.from_parameters(fmu, given={"reference", "reference_period"}).period
        4.0
        """
        own = {name: parameters[name] for name in values(cls())}
        kind = own.get("reference", "input")
        table = values(cls.default(kind)) if kind in DEFAULTS else {}
        return build(cls, {name: own[name] if name in given else table.get(name, own[name]) for name in own})


class ReferenceGenerator:
    """r(t) of a built-in reference and its preview, one vectorized formula (the FMU runs it every sample).

    :meth:`value` and :meth:`preview` both evaluate :meth:`at`: one definition of the signal.

    Parameters
    ----------
    settings : ReferenceSettings
        A built-in kind (``step``, ``square``, ``sine``) and its shape.

    Raises
    ------
    ValueError
        The kind ``input`` (no generator: the FMU's inputs).

    Examples
    --------
    >>> from controller_fmu import ReferenceGenerator
    >>> square = ReferenceGenerator.default("square")
    >>> square.value(0.0), square.value(3.0)
    ((0.5, 1.0), (-0.5, -1.0))
    >>> square.preview(0.0, 20, 0.01).shape
    (20, 2)
    """

    def __init__(self, settings: ReferenceSettings):
        if settings.kind not in REFERENCE_KINDS:
            raise ValueError(f"reference = {settings.kind!r}: a generator needs one of {', '.join(REFERENCE_KINDS)}")
        self.settings = settings
        self.kind, self.period = settings.kind, settings.period
        self._amplitude, self._offset = np.array(settings.amplitude, float), np.array(settings.offset, float)
        self._step_counts: dict = {}  # N2 -> [0, 1, ..., N2]

    @classmethod
    def default(cls, kind: str) -> "ReferenceGenerator":
        """The generator of the documented default of `kind`.

        Parameters
        ----------
        kind : {"step", "square", "sine"}
            The built-in reference.
        """
        return cls(ReferenceSettings.default(kind))

    def at(self, times) -> np.ndarray:
        """r at each of `times`, rows [q1_ref, q2_ref]: offset + amplitude shape(t), shape 1 (step), +-1
        (square: + in the first half period) or sin(2 pi t / period). The one definition of the signal.

        Parameters
        ----------
        times : array_like of float, shape (n,)
            Times, s.
        """
        if self.kind == "step":
            shape = np.ones(len(times))
        else:
            phase = np.divide(times, self.period)
            if self.kind == "square":
                shape = np.where(phase - np.floor(phase) < 0.5, 1.0, -1.0)
            else:
                shape = np.sin(2.0 * math.pi * phase)
        return self._offset + self._amplitude * shape[:, np.newaxis]

    def value(self, t: float) -> tuple[float, float]:
        """r(t) = [q1_ref, q2_ref] (:meth:`at`).

        Parameters
        ----------
        t : float
            Time, s.
        """
        r1, r2 = self.at([t])[0].tolist()
        return r1, r2

    def preview(self, t: float, N2: int, Ts: float, now: bool = False) -> np.ndarray:
        """r(t + Ts), ..., r(t + N2 Ts): the (N2, 2) rows FlMpcController.step takes; with `now`, r(t) first
        (N2 + 1 rows, one evaluation of :meth:`at`). At a sample instant, :meth:`sample_preview`.

        Parameters
        ----------
        t : float
            The time, s.
        N2 : int
            The controller's upper cost horizon (rows).
        Ts : float
            The sampling time, s.
        now : bool, optional
            Also r(t), as the first row.
        """
        rows = self.at(t + Ts * self._steps(N2))
        return rows if now else rows[1:]

    def sample_preview(self, k: int, N2: int, Ts: float, now: bool = False) -> np.ndarray:
        """r((k + 1) Ts), ..., r((k + N2) Ts), each time one product (k + j) Ts, as step_native.c's
        twolink_reference: the preview of sample k (with `now`, r(k Ts) first), whatever time a host counts.

        Parameters
        ----------
        k : int
            The sample's index.
        N2 : int
            The controller's upper cost horizon (rows).
        Ts : float
            The sampling time, s.
        now : bool, optional
            Also r(k Ts), as the first row.
        """
        rows = self.at((k + self._steps(N2)) * Ts)
        return rows if now else rows[1:]

    def _steps(self, N2: int) -> np.ndarray:
        """[0, 1, ..., N2] (integers), made once per N2: the preview runs every sample."""
        steps = self._step_counts.get(N2)
        if steps is None:
            steps = self._step_counts[N2] = np.arange(N2 + 1)
        return steps
