"""The arm with its actuators, stepped over communication intervals: what the plant FMU wraps."""
from __future__ import annotations

import math

from plant_fmu.integrators import make_integrator
from plant_fmu.model import ArmParameters, acceleration_law, total_energy

TAU_MAX = (200.0, 100.0)  # N.m, the paper's actuator limits


class NonFiniteInput(ValueError):
    """A NaN or infinite input; the step is refused and the state kept."""


class Plant:
    """The two-link arm, its torque limits and an integrator; x = [q1, q1dot, q2, q2dot]."""

    def __init__(self, params: ArmParameters = ArmParameters(), x0=(0.0, 0.0, 0.0, 0.0),
                 tau_max=TAU_MAX, saturate: bool = True, integrator: str = "rk8",
                 substeps: int = 1, rtol: float = 1e-10, atol: float = 1e-12):
        for i, limit in enumerate(tau_max, start=1):
            if not (math.isfinite(limit) and limit > 0):
                raise ValueError(f"parameter tau_max[{i}] = {limit!r}: must be a finite number > 0")
        for name, value in zip(("q_start[1]", "qd_start[1]", "q_start[2]", "qd_start[2]"), x0):
            if not math.isfinite(value):
                raise ValueError(f"parameter {name} = {value!r}: must be finite")
        self.coefficients = params.coefficients()
        self.tau_max = tuple(float(t) for t in tau_max)
        self.saturate = bool(saturate)
        self.integrator = make_integrator(acceleration_law(self.coefficients), integrator,
                                          substeps, rtol, atol)
        self.x = tuple(float(v) for v in x0)
        self.tau_applied = (0.0, 0.0)

    @property
    def energy(self) -> float:
        return total_energy(self.coefficients, self.x)

    def actuate(self, tau1: float, tau2: float) -> tuple[float, float]:
        """The torque the actuators apply: clipped to +-tau_max when saturating."""
        if not self.saturate:
            return tau1, tau2
        m1, m2 = self.tau_max
        return min(max(tau1, -m1), m1), min(max(tau2, -m2), m2)

    def step(self, tau1: float, tau2: float, dt: float):
        """Advance the arm over dt with the torque held; returns the new state."""
        for name, value in (("tau[1]", tau1), ("tau[2]", tau2)):
            if not math.isfinite(value):
                raise NonFiniteInput(f"input {name} = {value!r} is not finite")
        applied = self.actuate(tau1, tau2)
        try:
            x = self.integrator.step(self.x, applied[0], applied[1], dt)
        except ValueError as error:  # math.sin of an angle that overflowed to inf within the step
            raise ArithmeticError(f"the state became non-finite over the step: {error}") from error
        if not all(math.isfinite(v) for v in x):
            raise ArithmeticError(f"the state became non-finite over the step: {x}")
        self.x, self.tau_applied = x, applied
        return x
