"""Integrators for the arm over one communication step, the torque held (zero-order hold).

They advance x = [q1, q1dot, q2, q2dot] under an acceleration law
qdd(q1, qd1, q2, qd2, tau1, tau2) -> (qdd1, qdd2) (plant_fmu.model). Plain
Python floats: the fixed-step methods are the plant FMU's hot path (the textbook Runge-Kutta loop on numpy
arrays they must equal: tests/core/test_plant_model.py).

- `rk8`: the 8th-order solution of Dormand and Prince's DOP853 tableau, fixed
  step. The default: one 10 ms step costs 12 evaluations and keeps the
  energy of the chaotic free swing to < 1e-8 relative over 10 s.
- `rk4`: classic Runge-Kutta, fixed step (needs > 10 substeps for the same).
  Both fixed-step methods run in C when the plant FMU bundles the compiled step
  (plant_fmu/native.py, rk_native.c): the same bits at a fraction of the cost.
- `dop853`: scipy's tolerance-controlled DOP853 (rtol, atol), about 50x slower; the only one that
  imports scipy.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from plant_fmu import native
from plant_fmu.dop853_tableau import RK8_A, RK8_B
from plant_fmu.model import derivatives

@dataclass(frozen=True)
class ButcherTableau:
    """An explicit Runge-Kutta method: rows[i] = ((j, a_ij), ...) with a_ij != 0, weights ((j, b_j), ...)."""

    rows: tuple
    weights: tuple

    @classmethod
    def from_dense(cls, a, b):
        stages = len(b)
        rows = tuple(tuple((j, float(a[i][j])) for j in range(i) if a[i][j] != 0) for i in range(stages))
        return cls(rows, tuple((j, float(b[j])) for j in range(stages) if b[j] != 0))

    def compiled_step(self, h: float):
        """A function step(qdd, x, tau1, tau2) -> x advancing x by h, with this tableau unrolled.

        The stage sums are written out as Python source with the coefficients
        h * a_ij inlined: the loops over the tableau cost more than the 12
        evaluations of the arm's equations themselves.
        """
        def combination(base, terms, stage_name):
            return " + ".join([base] + [f"{h * a!r} * {stage_name}{j}" for j, a in terms])

        lines = ["def step(qdd, x, tau1, tau2):", "    q1, w1, q2, w2 = x"]
        for i, row in enumerate(self.rows):
            # stage i: velocities v (the derivative of q) and accelerations a
            lines.append(f"    v1_{i} = {combination('w1', row, 'a1_')}")
            lines.append(f"    v2_{i} = {combination('w2', row, 'a2_')}")
            lines.append(f"    a1_{i}, a2_{i} = qdd({combination('q1', row, 'v1_')}, v1_{i}, "
                         f"{combination('q2', row, 'v2_')}, v2_{i}, tau1, tau2)")
        w = self.weights
        lines.append(f"    return ({combination('q1', w, 'v1_')}, {combination('w1', w, 'a1_')},"
                     f" {combination('q2', w, 'v2_')}, {combination('w2', w, 'a2_')})")
        namespace: dict = {}
        exec(compile("\n".join(lines), f"<explicit Runge-Kutta step, h = {h!r}>", "exec"), namespace)
        return namespace["step"]


RK4 = ButcherTableau.from_dense(
    [[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1, 0]], [1 / 6, 1 / 3, 1 / 3, 1 / 6])
RK8 = ButcherTableau(RK8_A, RK8_B)
FIXED_STEP_METHODS = {"rk4": RK4, "rk8": RK8}


class FixedStepIntegrator:
    """Advances the arm over dt in `substeps` equal steps of a fixed-step method.

    With the arm's `coefficients` and the compiled library `lib` (plant_fmu/native.py) the steps run in C,
    bit-identical to the Python step; else (None) in Python. `native` says which. A non-finite state raises
    ArithmeticError in the C path.
    """

    def __init__(self, qdd, method: str, substeps: int, coefficients=None, lib=None):
        if method not in FIXED_STEP_METHODS:
            raise ValueError(f"integrator {method!r}: must be one of {sorted(FIXED_STEP_METHODS)}")
        if substeps < 1:
            raise ValueError(f"substeps = {substeps!r}: must be an integer >= 1")
        self.qdd, self.tableau, self.substeps = qdd, FIXED_STEP_METHODS[method], substeps
        self._lib = lib if coefficients is not None else None
        self.coefficients, self.native = coefficients, self._lib is not None
        self._h: float | None = None
        self._step: Callable | None = None
        self._native_step: native.NativeStep | None = None

    def step(self, x, tau1: float, tau2: float, dt: float):
        if dt != self._h:
            self._prepare(dt)
        if self._native_step is not None:
            return self._native_step(x, tau1, tau2)
        step = self._step
        assert step is not None  # _prepare set it
        for _ in range(self.substeps):
            x = step(self.qdd, x, tau1, tau2)
        return x

    def _prepare(self, dt: float):
        h = dt / self.substeps
        self._h, self._step = dt, self.tableau.compiled_step(h)
        self._native_step = native.NativeStep.make(self._lib, self.coefficients, self.tableau, h, self.substeps)
        self.native = self._native_step is not None


class AdaptiveIntegrator:
    """Advances the arm over dt with scipy's tolerance-controlled DOP853."""

    def __init__(self, qdd, rtol: float, atol: float):
        if not (rtol > 0 and atol > 0):
            raise ValueError(f"rtol = {rtol!r}, atol = {atol!r}: both must be > 0")
        self.qdd, self.rtol, self.atol = qdd, rtol, atol

    def step(self, x, tau1: float, tau2: float, dt: float):
        from scipy.integrate import solve_ivp  # only here: the FMUs import no scipy by default (dop853_tableau.py)

        sol = solve_ivp(lambda t, y: derivatives(self.qdd, y, tau1, tau2), (0.0, dt), x,
                        method="DOP853", rtol=self.rtol, atol=self.atol)
        if not sol.success:
            raise RuntimeError(f"DOP853 failed: {sol.message}")
        return tuple(float(v) for v in sol.y[:, -1])


INTEGRATORS = ("rk8", "rk4", "dop853")


def make_integrator(qdd, method: str, substeps: int = 1, rtol: float = 1e-10, atol: float = 1e-12,
                    coefficients=None, lib=None):
    """The integrator called `method`, one of INTEGRATORS; with the arm's `coefficients` and the compiled library
    `lib` the fixed-step ones run compiled (FixedStepIntegrator)."""
    if method not in INTEGRATORS:
        raise ValueError(f"integrator {method!r}: must be one of {', '.join(INTEGRATORS)}")
    if method == "dop853":
        return AdaptiveIntegrator(qdd, rtol, atol)
    return FixedStepIntegrator(qdd, method, substeps, coefficients, lib)
