"""The arm with its actuators, stepped over communication intervals: what the plant FMU wraps."""
from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass
from math import isfinite

from twolink_shared.declarations import check, setting
from plant_fmu.integrators import INTEGRATORS, make_integrator
from plant_fmu.model import ArmParameters, acceleration_law, total_energy

PAPER_TORQUE_LIMITS = (200.0, 100.0)  # N.m, |tau1| <= 200, |tau2| <= 100: the paper's actuators

# Bounds of the settings whose size drives a step's time or its round-off (one declaration for the FMU,
# `--param` and the sweep files, each refusing a value beyond in one line):
MAX_ANGLE = 1e3  # rad: beyond, sin and cos of the angle lose digits (ulp(1e3) ~ 1e-13; 1e308 warned)
# rad, a turn: a start angle or reference beyond is almost surely in degrees (30 would be 30 rad, ~5 turns)
MAX_SETTING_ANGLE = 2 * math.pi
MAX_SPEED = 1e3  # rad/s, 160 turns a second: a 10 ms step already turns a link 10 rad
MAX_TORQUE = 1e6  # N.m, 5000 times the paper's actuators (the controller's limits too)
MAX_SUBSTEPS = 1000  # 10 us substeps at 10 ms, far below the arm's time constants; the cost is linear in them
MIN_ATOL = 1e-14  # dop853: below, a joint at rest (|x| ~ 0) forces steps of round-off size: no bound on time
MAX_STEP = 0.1  # s, the longest communication step the plant takes: dop853 at rtol 1e-13 takes 6 ms (0.27 s for 1 s)


@dataclass(frozen=True)
class PlantSettings:
    """The plant's settings beside the arm's physics: start state, actuators, integrator.

    Examples
    --------
    >>> from plant_fmu import PlantSettings
    >>> PlantSettings.from_state((0.1, 0.0, -0.2, 0.0), integrator="rk4").q_start
    (0.1, -0.2)
    """

    q_start: tuple = setting((0.0, 0.0), "Initial angle of link {i}", "rad", minimum=-MAX_SETTING_ANGLE,
                             maximum=MAX_SETTING_ANGLE)
    qd_start: tuple = setting((0.0, 0.0), "Initial angular velocity of link {i}", "rad/s",
                              minimum=-MAX_SPEED, maximum=MAX_SPEED)
    tau_max: tuple = setting(PAPER_TORQUE_LIMITS, "Actuator limit of joint {i}", "N.m",
                             minimum=0.0, exclusive_minimum=True, maximum=MAX_TORQUE)
    saturate: bool = setting(True, "If true the actuators clip tau to +-tau_max; tau_applied shows what was applied")
    integrator: str = setting("rk8", "Integrator over each communication step (rk8: fixed-step 8th order, "
                              "default; rk4: fixed-step; dop853: tolerance-controlled)", choices=INTEGRATORS)
    substeps: int = setting(1, "Fixed-step integrators: equal substeps per communication step", minimum=1,
                            maximum=MAX_SUBSTEPS)
    rtol: float = setting(1e-10, "dop853: relative tolerance (scipy's floor is 100 machine epsilons)",
                          minimum=1e-13, maximum=0.1)
    atol: float = setting(1e-12, "dop853: absolute tolerance", minimum=MIN_ATOL, maximum=1.0)

    def __post_init__(self):
        check(self)

    @classmethod
    def from_state(cls, x0, **others) -> "PlantSettings":
        """The settings starting at x0 = [q1, q1dot, q2, q2dot], the others as given.

        Parameters
        ----------
        x0 : sequence of 4 floats
            The start state, rad and rad/s.
        **others
            The other settings by field name (``integrator="rk4"``, ...).
        """
        return cls(q_start=(x0[0], x0[2]), qd_start=(x0[1], x0[3]), **others)

    @property
    def x0(self) -> tuple[float, float, float, float]:
        """The start state [q1, q1dot, q2, q2dot]."""
        (q1, q2), (qd1, qd2) = self.q_start, self.qd_start
        return q1, qd1, q2, qd2


class NonFiniteInput(ValueError):
    """A NaN or infinite input; the step is refused and the state kept."""


class Plant:
    """The two-link arm, its torque limits and an integrator; x = [q1, q1dot, q2, q2dot].

    The plant FMU runs exactly this object. ``x`` (rad, rad/s) is the current state,
    ``tau_applied`` (N.m) what the actuators applied over the last step.

    Parameters
    ----------
    params : ArmParameters, optional
        The arm's physics (Table 1 by default).
    settings : PlantSettings, optional
        Start state, actuator limits, integrator.
    native : ctypes.CDLL or None, optional
        The project's compiled library (``plant_fmu.native.library()``, as the plant FMU passes it, or
        ``plant_fmu.native.load(path)``): ``rk8`` and ``rk4`` then run in C, bit-identical. None (the
        default): the Python steps.

    Examples
    --------
    >>> from plant_fmu import ArmParameters, Plant, PlantSettings
    >>> plant = Plant(ArmParameters(m2=6.0), PlantSettings(q_start=(0.5, -0.3)))
    >>> x = plant.step(0.0, 0.0, 0.01)   # a free swing over 10 ms
    >>> len(x), plant.actuate(500.0, -50.0)
    (4, (200.0, -50.0))
    """

    def __init__(self, params: ArmParameters = ArmParameters(), settings: PlantSettings = PlantSettings(),
                 native: ctypes.CDLL | None = None):
        self.params, self.settings = params, settings
        self.coefficients = params.coefficients()
        self.tau_max = settings.tau_max
        self.saturate = settings.saturate
        self.integrator = make_integrator(acceleration_law(self.coefficients), settings.integrator,
                                          settings.substeps, settings.rtol, settings.atol, self.coefficients,
                                          native)
        self.x = settings.x0
        self.tau_applied = (0.0, 0.0)

    @property
    def energy(self) -> float:
        """Kinetic plus potential energy, J (potential zero with both links horizontal)."""
        return total_energy(self.coefficients, self.x)

    def actuate(self, tau1: float, tau2: float) -> tuple[float, float]:
        """The torque the actuators apply: clipped to +-tau_max when saturating.

        Parameters
        ----------
        tau1, tau2 : float
            The torque asked, N.m.
        """
        if not self.saturate:
            return tau1, tau2
        m1, m2 = self.tau_max
        return min(max(tau1, -m1), m1), min(max(tau2, -m2), m2)

    def step(self, tau1: float, tau2: float, dt: float) -> tuple[float, float, float, float]:
        """Advance the arm over dt with the torque held; returns the new state.

        Parameters
        ----------
        tau1, tau2 : float
            The torque asked of the actuators, N.m (clipped to +-tau_max when saturating).
        dt : float
            The step, s.

        Returns
        -------
        tuple of 4 floats
            The new state [q1, q1dot, q2, q2dot] (rad, rad/s), also in ``x``.

        Raises
        ------
        NonFiniteInput
            A NaN or infinite torque (a ValueError); the state is kept.
        ArithmeticError
            The state diverged over the step; the state is kept.
        """
        if not (isfinite(tau1) and isfinite(tau2)):
            name, value = ("tau[1]", tau1) if not isfinite(tau1) else ("tau[2]", tau2)
            raise NonFiniteInput(f"input {name} = {value!r} is not finite")
        if self.saturate:  # actuate(), inlined: the hot path
            m1, m2 = self.tau_max
            tau1, tau2 = min(max(tau1, -m1), m1), min(max(tau2, -m2), m2)
        try:
            x = self.integrator.step(self.x, tau1, tau2, dt)  # the C step checks finiteness itself
        except (ArithmeticError, ValueError):  # math.sin of an infinite angle, an overflow, the C step's check
            x = (math.nan,) * 4
        if not (isfinite(x[0]) and isfinite(x[1]) and isfinite(x[2]) and isfinite(x[3])):
            raise ArithmeticError(
                f"the arm's state diverged over the step of {dt:g} s from x = {tuple(self.x)} with the torque "
                f"{(tau1, tau2)} applied{'' if self.saturate else ' (saturate is false: the torque is not limited)'}"
                f"; the state is kept")
        self.x, self.tau_applied = x, (tau1, tau2)
        return x
