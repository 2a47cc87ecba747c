"""The two-link arm of Son, Choi, Ryu, Kwon, eq. (17)-(18) and Table 1.

The one place where the arm's equations live. Written like a Modelica model:
parameters with units and defaults, the state x = [q1, q1dot, q2, q2dot]
(the paper's x1..x4), and the derivative equation

    H(q) qdd + C(q, qd) qd + g(q) = tau                          # eq. (17)

Angles are absolute (the coupling uses q1 - q2); q = 0 is upright and
q1 = q2 = pi hangs down. Plain Python floats throughout: a 10 ms step with
RK4 substeps must cost tens of microseconds, and numpy on 2-vectors would
cost more than the arithmetic (eq. (17)-(18) as numpy matrices, which these must
equal: tests/core/test_plant_model.py printed_matrices).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from twolink_shared.declarations import check, setting


def _positive(default: float, unit: str, description: str):
    return setting(default, description, unit, minimum=0.0, exclusive_minimum=True)


@dataclass(frozen=True)
class ArmParameters:
    """Physical parameters of the arm, Table 1 defaults; validated on construction.

    Examples
    --------
    >>> from plant_fmu import ArmParameters
    >>> ArmParameters(m2=6.0).m2
    6.0
    >>> ArmParameters(lc1=2.0)
    Traceback (most recent call last):
    ...
    ValueError: lc1 = 2.0: must be <= l1 = 1.0
    """

    m1: float = _positive(10.0, "kg", "Mass of link 1")
    m2: float = _positive(5.0, "kg", "Mass of link 2")
    l1: float = _positive(1.0, "m", "Length of link 1")
    l2: float = _positive(1.0, "m", "Length of link 2")
    lc1: float = _positive(0.5, "m", "Distance from joint 1 to the centre of mass of link 1 (<= l1)")
    lc2: float = _positive(0.5, "m", "Distance from joint 2 to the centre of mass of link 2 (<= l2)")
    I1: float = _positive(0.833, "kg.m2", "Moment of inertia of link 1 about its centre of mass")
    I2: float = _positive(0.417, "kg.m2", "Moment of inertia of link 2 about its centre of mass")
    g: float = _positive(9.8, "m/s2", "Gravitational acceleration")

    def __post_init__(self):
        check(self)
        for lc, l in (("lc1", "l1"), ("lc2", "l2")):
            if getattr(self, lc) > getattr(self, l):
                raise ValueError(f"{lc} = {getattr(self, lc)!r}: must be <= {l} = {getattr(self, l)!r}")

    def coefficients(self) -> "ArmCoefficients":
        """The lumped coefficients of eq. (18)."""
        return ArmCoefficients(
            H11=self.m1 * self.lc1**2 + self.m2 * self.l1**2 + self.I1,
            H22=self.m2 * self.lc2**2 + self.I2,
            H12=self.m2 * self.l1 * self.lc2,
            h=self.m2 * self.l1 * self.lc2,
            g11=-(self.m1 * self.lc1 + self.m2 * self.l1) * self.g,
            g22=-self.m2 * self.lc2 * self.g,
        )


@dataclass(frozen=True)
class ArmCoefficients:
    """Eq. (18). H12 = H21 is the amplitude of the cos(q1 - q2) coupling."""

    H11: float
    H22: float
    H12: float
    h: float
    g11: float
    g22: float


def linearizing_law(c: ArmCoefficients):
    """beta(x) = H(q) and alpha(x) = C(q, qd) qd + g(q) of eq. (17), the terms of the feedback linearization (21):
    a function x = [q1, q1dot, q2, q2dot] -> (beta, alpha), beta a symmetric 2x2 nested tuple
    ((H11, H12 cos(q1 - q2)), (H12 cos(q1 - q2), H22)), alpha the Coriolis, centripetal and gravity torques.

    The coefficients are bound as locals of a closure (as in acceleration_law): this runs once per
    constrained move and control step.
    """
    H11, H22, H12, h, g11, g22 = c.H11, c.H22, c.H12, c.h, c.g11, c.g22
    sin, cos = math.sin, math.cos

    def terms(x):
        q1, qd1, q2, qd2 = x
        m12 = H12 * cos(q1 - q2)
        s = h * sin(q1 - q2)
        return ((H11, m12), (m12, H22)), (s * qd2 * qd2 + g11 * sin(q1), -s * qd1 * qd1 + g22 * sin(q2))

    return terms


def linearizing_terms(c: ArmCoefficients, x):
    """beta(x) = H(q) (a 2x2 nested tuple) and alpha(x), eq. (21): tau = beta v + alpha (see linearizing_law)."""
    return linearizing_law(c)(x)


def acceleration_law(c: ArmCoefficients):
    """Eq. (17) solved for qdd: a function (q1, qd1, q2, qd2, tau1, tau2) -> (qdd1, qdd2).

    The coefficients are bound as locals of a closure: this is the integrators'
    hot path, and attribute look-ups would double its cost.
    """
    H11, H22, H12, h, g11, g22 = c.H11, c.H22, c.H12, c.h, c.g11, c.g22
    sin, cos = math.sin, math.cos

    def qdd(q1, qd1, q2, qd2, tau1, tau2):
        d = q1 - q2
        s = h * sin(d)
        m12 = H12 * cos(d)
        r1 = tau1 - s * qd2 * qd2 - g11 * sin(q1)
        r2 = tau2 + s * qd1 * qd1 - g22 * sin(q2)
        inv_det = 1.0 / (H11 * H22 - m12 * m12)
        return (H22 * r1 - m12 * r2) * inv_det, (H11 * r2 - m12 * r1) * inv_det

    return qdd


def derivatives(qdd, x, tau1: float, tau2: float) -> tuple[float, float, float, float]:
    """dx/dt for x = [q1, q1dot, q2, q2dot] under the acceleration law `qdd`."""
    a1, a2 = qdd(x[0], x[1], x[2], x[3], tau1, tau2)
    return x[1], a1, x[3], a2


def total_energy(c: ArmCoefficients, x) -> float:
    """Kinetic plus potential energy, J; the potential is zero with both links horizontal.

    The gravity torques of (17) are the gradient of V = -g11 cos q1 - g22 cos q2.
    """
    q1, qd1, q2, qd2 = x
    H12 = c.H12 * math.cos(q1 - q2)
    kinetic = 0.5 * (c.H11 * qd1 * qd1 + 2.0 * H12 * qd1 * qd2 + c.H22 * qd2 * qd2)
    return kinetic - c.g11 * math.cos(q1) - c.g22 * math.cos(q2)
