"""The FL-CMBPC controller of Son, Choi, Ryu, Kwon: feedback linearization plus constrained MPC.

Each step (paper sections II-III):

1. FL (19)-(21): z = Ts(x), and beta(x), alpha(x) of tau = beta v + alpha,
   from the controller's own arm model (settings.arm, which may differ from
   the plant's). The arm's equations live in plant_fmu.model only.
2. Prediction (6): b = [r - F z; 0] with r = r(k+N1..k+N2); Gamma = [H; sqrt(lam) I]
   is fixed and factorized once by the QP solver (controller_fmu.qp), which is
   handed the unconstrained minimum v0 = Gamma^+ b and the moves' constraints.
3. Constraints on the moves from the torque limits, by a technique
   (TECHNIQUES) and a mapping (MAPPINGS, controller_fmu.mappings):
   - unconstrained: none; the final saturation clips the torque.
   - tech1 (13): the constraints of the first move, at x(k), on every move.
   - tech2 (14): the constraints of the first move only.
   - variable (15)-(16): move j constrained at the state x(k+j|k-1) predicted
     with the previous step's optimal sequence, shifted (zeros at the first
     step and after a safe-torque step).
4. QP (6): min ||Gamma V - b||^2 s.t. S V >= h. If infeasible, drop the
   constraints of the last move, then of the last two, ... until feasible,
   but never the first move's: if that alone is infeasible the safe torque
   is sent (FALLBACK). With the mappings here each move's set is non-empty
   and the moves' constraints are separate, so infeasibility is numerical
   trouble (seen only at absurd speeds, ~1e150 rad/s).
5. tau_mpc = beta v(k) + alpha; tau = tau_mpc clipped to the limits: the
   torque handed out is always within them, the violation reported beside.

Safe torque (Status FALLBACK, BAD_INPUT): with a finite state, the FL torque
of v = 0, alpha(x) (gravity, Coriolis and centripetal compensation: the arm
coasts at its current velocity), clipped to the limits; with a non-finite
state, the last torque sent (zero before the first step).

Delay compensation (settings.delay_compensation): when the torque computed
from x(k) only acts from k+1 on (Jacobi masters), the controller predicts
x(k+1) with its own arm model (plant_fmu.plant.Plant) under the torque sent
at the previous step, and controls that state; the preview r(k+1..k+N2) is
then read one row later (r(k+1+N1..k+N2), the last row held).

A non-finite state, or a non-finite value in the reference rows the cost
uses, is Status.BAD_INPUT; a reference of another shape is a ValueError.

Compiled step (controller_fmu/native.py, step_native.c): with the ldp solver
and the project's compiled library passed as `native` (the controller FMU passes
the one `twolink build` bundles), steps 1-5 and the LDP/NNLS run in C, one call a step; delay compensation, the
time budget and the safe torque stay here. The pure-Python step is the
reference and the fallback (`native` says which runs); the two agree to
round-off (tests/core/test_controller_native.py).

Defaults (ControllerSettings): tail = "zero" (the paper's printed H) and lambda = 1e-4, chosen by
benchmarks/lambda_study.py; the table and the reasons are in docs/studies.md.
"""
from __future__ import annotations

import ctypes
import math
import time
import functools
import warnings
from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from controller_fmu.mappings import MAPPING_FUNCTIONS, MAPPINGS, reported_box, torque
from controller_fmu.native import MAX_MOVES, CompiledStep
from controller_fmu.prediction import TAILS, inverse_state_transform, predicted_states, prediction_matrices, \
    state_transform
from controller_fmu.qp import QP_SOLVERS, make_qp_solver, violated_move
from twolink_shared.declarations import check, nested, setting
from twolink_shared.data import fields, real, reals
from plant_fmu.model import ArmParameters, linearizing_law
from plant_fmu.plant import MAX_TORQUE, PAPER_TORQUE_LIMITS, Plant, PlantSettings

TECHNIQUES = ("unconstrained", "tech1", "tech2", "variable")
__all__ = ["TECHNIQUES", "MAPPINGS", "TAILS", "QP_SOLVERS", "ControllerSettings", "Status", "ControlOutput",
           "FlMpcController"]


def step_divides(step: float, Ts: float) -> bool:
    """True if a communication step of `step` s divides the sampling time Ts (to round-off)."""
    if not step > 0:
        return False
    ratio = Ts / step
    return round(ratio) >= 1 and abs(ratio - round(ratio)) < 1e-9 * ratio


SAMPLE_TOLERANCE = 0.01  # of the communication step h: how far a host's time may lie from k Ts (sample_instant)
MAX_SAMPLES = 2 ** 53  # beyond, k and k Ts are no longer exact in a float


def sample_instant(t: float, h: float, Ts: float, next_sample: int) -> int | None:
    """The sample k that the communication step [t, t + h] starts (h divides Ts), or None: the outputs are held.

    A host's time is its own sum of steps: t += h gives 3.8199999999999625 for 382 steps of 0.01 s, not 3.82.
    So the time only names a sample instant: t stands for k Ts, k = round(t / Ts), when
    |t - k Ts| <= SAMPLE_TOLERANCE h, and everything the sample computes from time uses k Ts and (k + j) Ts,
    never t. The tolerance is a fraction of the step, not of eps |t|: t += h drifts from k h by about n^2 eps h
    after n steps (measured: 2e-11 h at n = 1e3, 2e-5 h at 1e6, 1.6e-3 h at 1e7, whatever h), so 1 % of h
    accepts the round-off of ~2.5e7 summed steps (70 h of time at 10 ms) and stays far from the next
    communication point (h away): it cannot take one point for another. A sample already computed
    (k < next_sample: the host repeats a time) is not computed again.

    Parameters
    ----------
    t, h : float
        The step's start (the host's time) and size, s.
    Ts : float
        The sampling time, s.
    next_sample : int
        The first sample not computed yet.

    Raises
    ------
    ValueError
        A time that stands for no sample instant: the step strides over one (starts beyond the tolerance
        before it and ends after it), or t is not finite or beyond MAX_SAMPLES Ts.

    Examples
    --------
    >>> t = 0.0
    >>> for _ in range(382):
    ...     t += 0.01
    >>> t, sample_instant(t, 0.01, 0.01, 0)
    (3.8199999999999625, 382)
    >>> sample_instant(0.005, 0.005, 0.01, 1) is None   # between samples: hold
    True
    """
    if not abs(t) <= MAX_SAMPLES * Ts:
        raise ValueError(f"time {t!r} s: must be finite and within {MAX_SAMPLES} Ts")
    k, tolerance = round(t / Ts), SAMPLE_TOLERANCE * h
    if abs(t - k * Ts) <= tolerance:
        return k if k >= next_sample else None
    after = math.floor(t / Ts) + 1
    if t + h > after * Ts + tolerance:
        raise ValueError(f"time {t!r} s stands for no sample instant: the step to {t + h!r} s strides over "
                         f"{after} Ts = {after * Ts!r} s, and a sample is taken where a step starts, at a time "
                         f"within {SAMPLE_TOLERANCE:g} h of k Ts")
    return None


# Upper (and lower) bounds of the settings whose size drives a step's memory and time, or its round-off; one
# declaration for the FMU, `--param` and the sweep files (each refuses a value beyond in one line).
MIN_TS, MAX_TS = 1e-4, 1.0  # s: a step costs 10-100 us, so a sample faster than 10 kHz is not served in time;
# beyond 1 s the arm (time constants of ~0.1 s) runs open loop between samples (and Ts^2 overflowed at 1e300)
MAX_N2 = 500  # samples of the cost horizon: 5 s at Ts = 10 ms, 25 times the paper's 20; the prediction matrices
# stay 1000 x 32 (256 kB for [K, -K F]); at N2 = 500, Nu = 16 the compiled step takes ~0.6 ms (median), the
# Python LDP step 0.1-0.3 s (docs/reliability.md)
# Nu <= MAX_MOVES = 16: the compiled step's fixed buffers (step_native.c); the QP grows as (2 Nu)^2 rows
MAX_LAMBDA = 1e6  # beyond, the moves' weight swamps every tracking term of (5) (H^T H ~ N2 Ts^4 << 1): v = 0
# tau_min, tau_max within +-MAX_TORQUE (plant_fmu.plant): beyond, beta v + alpha and its bounds lose all digits
MAX_STEP_TIME_US = 1e7  # a budget beyond 10 s is no budget


@dataclass(frozen=True)
class ControllerSettings:
    """Every setting of the controller, declared once (declarations): the FMU's parameters derive from it.

    Fields are named as the FMU's parameters, ``lambda`` spelled ``lambda_`` (a Python keyword; ``lam`` is
    its deprecated old name, still accepted with a DeprecationWarning);
    ``declarations.build(ControllerSettings, {"lambda": 1e-3})`` takes the FMU's names. Invalid values raise
    ValueError naming the FMU parameter.

    Examples
    --------
    >>> from controller_fmu import ControllerSettings
    >>> ControllerSettings(lambda_=1e-3, technique="tech1").N2
    20
    >>> ControllerSettings(N1=3, N2=2)
    Traceback (most recent call last):
    ...
    ValueError: N2 = 2: must be >= N1 = 3
    """

    Ts: float = setting(0.01, "Sampling time; the communication step must divide it", "s",
                        minimum=MIN_TS, maximum=MAX_TS)
    N1: int = setting(2, "Lower cost horizon N1 of eq. (5)", minimum=1, maximum=MAX_N2)
    N2: int = setting(20, "Upper cost horizon N2 of eq. (5) (>= N1)", minimum=1, maximum=MAX_N2)
    Nu: int = setting(2, "Control horizon Nu of eq. (5) (<= N2)", minimum=1, maximum=MAX_MOVES)
    lambda_: float = setting(1e-4, "Weight lambda of the moves in the cost (5)", minimum=0.0, maximum=MAX_LAMBDA,
                             fmi_name="lambda")
    tau_min: tuple = setting(tuple(-limit for limit in PAPER_TORQUE_LIMITS), "Lower torque limit of joint {i}",
                             "N.m", minimum=-MAX_TORQUE, maximum=MAX_TORQUE)
    tau_max: tuple = setting(PAPER_TORQUE_LIMITS, "Upper torque limit of joint {i}", "N.m",
                             minimum=-MAX_TORQUE, maximum=MAX_TORQUE)
    technique: str = setting("variable", "Constraint technique: unconstrained, tech1 (13), tech2 (14), "
                             "variable (15)-(16)", choices=TECHNIQUES)
    mapping: str = setting("exact", "Mapping of the torque box onto v: box (eq. 10), decoupled (eq. 12), "
                           "exact (the polytope tau_min - alpha <= beta v <= tau_max - alpha)", choices=MAPPINGS)
    solver: str = setting("ldp", "QP solver (ldp: the paper's SVD + LDP/NNLS)", choices=QP_SOLVERS)
    backend: str = setting("", "cvxpy backend solver; empty: the project's default")
    tail: str = setting("zero", "Prediction after the Nu moves: zero (v = 0, H as printed) or hold "
                        "(last move held)", choices=TAILS)
    arm: ArmParameters = nested(ArmParameters, "arm.", "Controller's arm model: ")
    delay_compensation: bool = setting(False, "Control the state predicted one step ahead from the torque "
                                       "already sent: for masters that step all FMUs before exchanging values "
                                       "(Jacobi), where the torque arrives one step late")
    max_step_time_us: float = setting(0.0, "Time budget of one control step: a step that takes longer sends the "
                                      "safe torque (status 4); 0: no budget", "us", minimum=0.0,
                                      maximum=MAX_STEP_TIME_US)

    def __post_init__(self):
        check(self)
        if self.N2 < self.N1:
            raise ValueError(f"N2 = {self.N2!r}: must be >= N1 = {self.N1}")
        if self.Nu > self.N2:
            raise ValueError(f"Nu = {self.Nu!r}: must be <= N2 = {self.N2}")
        for i, (lo, hi) in enumerate(zip(self.tau_min, self.tau_max), start=1):
            if lo >= hi:
                raise ValueError(f"tau_min[{i}] = {lo!r}: must be < tau_max[{i}] = {hi!r}")
        if self.backend and self.solver != "cvxpy":
            raise ValueError(f"backend = {self.backend!r}: only the cvxpy solver has a backend")
        if self.lambda_ == 0 and self.N2 - self.N1 + 1 < self.Nu:
            raise ValueError("lambda = 0: needs N2 - N1 + 1 >= Nu, or Gamma = [H; 0] is rank deficient")


def _deprecated_lam():
    warnings.warn("ControllerSettings: lam is deprecated, use lambda_ (the FMU parameter lambda)",
                  DeprecationWarning, stacklevel=3)


def _accepting_lam(init):
    """ControllerSettings(lam=...), the old name of lambda_, still works (with a DeprecationWarning)."""
    @functools.wraps(init)
    def __init__(self, *args, lam=None, **kwargs):
        if lam is not None:
            _deprecated_lam()
            kwargs["lambda_"] = lam
        init(self, *args, **kwargs)
    return __init__


def _lam(settings: ControllerSettings) -> float:
    _deprecated_lam()
    return settings.lambda_


ControllerSettings.__init__ = _accepting_lam(ControllerSettings.__init__)  # type: ignore[method-assign]
ControllerSettings.lam = property(_lam)  # type: ignore[attr-defined]  # the old name, read


class Status(IntEnum):
    """The controller's status codes, also the FMU's Integer output `status`."""

    OK = 0         # the QP solved with every constraint
    RELAXED = 1    # infeasible: the constraints of the last n_dropped > 0 moves (never the first) were dropped
    FALLBACK = 2   # the QP failed (raised, no solution, a non-finite or infeasible move): safe torque
    BAD_INPUT = 3  # NaN or infinite state or reference: safe torque
    OVERTIME = 4   # the step took longer than max_step_time_us: safe torque


UNBOUNDED = ((-math.inf, -math.inf), (math.inf, math.inf))


class ControlOutput(NamedTuple):  # immutable; a NamedTuple is cheaper to create than a frozen dataclass
    """What one :meth:`FlMpcController.step` returns; the controller FMU's outputs of the same names.

    Parameters
    ----------
    tau : tuple of 2 floats
        The torque sent, N.m: always within [tau_min, tau_max].
    tau_mpc : tuple of 2 floats
        The torque the MPC asked for, beta v + alpha, N.m, before the final saturation.
    v : tuple of 2 floats
        The first move of the linearized system (rad/s2).
    v_lb, v_ub : tuple of 2 floats
        The bounds in force on the first move (exact mapping: the polytope's bounding box;
        +-inf when unconstrained).
    status : int
        A :class:`Status` code.
    n_dropped : int
        Moves whose constraints were dropped (status RELAXED).
    violation : float
        How far tau_mpc lies beyond the limits, N.m (max over joints, >= 0).
    reason : str
        Why the status is not OK, in one line ("" when OK).
    """

    tau: tuple[float, float]      # sent: always within [tau_min, tau_max]
    tau_mpc: tuple[float, float]  # asked for by the MPC, before the final saturation
    v: tuple[float, float]        # first move
    v_lb: tuple[float, float]     # bounds in force on the first move (exact: the polytope's bounding box)
    v_ub: tuple[float, float]
    status: int
    n_dropped: int        # moves whose constraints were dropped
    violation: float      # max over joints of how far tau_mpc lies beyond the limits (>= 0)
    reason: str = ""      # why the status is not OK, in one line


LARGEST = 1e150  # a state or reference beyond it is numerical trouble: its products overflow (safe torque)
ANSWER_TOL = 1e-6  # a solver's move violating its constraints by more (relative to 1 + |bound|) is refused

# Why the safe torque is sent, (status, reason), in both steps; the compiled step's failure codes (step_native.c).
NON_FINITE_STATE = (Status.BAD_INPUT, "non-finite state")
NON_FINITE_REFERENCE = (Status.BAD_INPUT, "non-finite reference")
BEYOND_LARGEST = (Status.FALLBACK, f"the state or reference is beyond {LARGEST:g}")
BOUNDS_OVERFLOW = (Status.FALLBACK, "the mapped torque limits overflowed")
PREDICTION_DIVERGED = (Status.FALLBACK, "the one-step prediction diverged")
NON_FINITE_MOVE = (Status.FALLBACK, "the QP solver returned a non-finite move")
FIRST_MOVE_INFEASIBLE = (Status.FALLBACK, "the QP is infeasible even with only the first move constrained")
COMPILED_FAILURES = {-1: NON_FINITE_STATE, -2: NON_FINITE_REFERENCE, -3: BEYOND_LARGEST, -4: BOUNDS_OVERFLOW,
                     -5: (Status.FALLBACK, "the QP solver failed (status error)"), -6: NON_FINITE_MOVE,
                     -7: FIRST_MOVE_INFEASIBLE}


class _SafeTorque(Exception):
    """Raised inside a step: send the safe torque with this (status, reason)."""


def _finite_bounds(constraints) -> bool:
    """False on overflow in the mapping, i.e. numerical trouble (M is finite)."""
    total = 0.0
    for _, (lower1, lower2), (upper1, upper2) in constraints:
        total += lower1 + lower2 - upper1 - upper2
    return math.isfinite(total)


class FlMpcController:
    """The FL-CMBPC controller in plain Python: the pure-Python entry point, no FMI.

    Call :meth:`step` once per sample, every ``settings.Ts`` seconds, with the measured
    state and the reference; it returns the torque to apply until the next sample. The
    controller FMU runs exactly this object.

    Parameters
    ----------
    settings : ControllerSettings, optional
        Horizons, lambda, torque limits, technique, mapping, solver, tail and the
        controller's own arm model (``settings.arm``); the defaults are the FMU's.
    native : ctypes.CDLL or None, optional
        The project's compiled library (``plant_fmu.native.library()``, as the controller FMU passes it,
        or ``plant_fmu.native.load(path)``): with the ``ldp`` solver and ``Nu`` <= 16 the step then runs
        in C (``native`` is then True). None (the default): the Python step.

    Examples
    --------
    The closed loop around the arm, in ten lines (``examples/in_process_loop.py`` plots it):

    >>> from controller_fmu import ControllerSettings, FlMpcController, ReferenceGenerator
    >>> from plant_fmu import Plant
    >>> settings = ControllerSettings(technique="variable", mapping="exact")
    >>> controller, plant = FlMpcController(settings), Plant()
    >>> reference = ReferenceGenerator.default("square")
    >>> for k in range(100):                                     # 1 s at Ts = 10 ms
    ...     out = controller.step(plant.x, reference.sample_preview(k, settings.N2, settings.Ts))
    ...     x = plant.step(*out.tau, settings.Ts)
    >>> round(x[0], 2), round(x[2], 2)                           # q1, q2 (rad) near r = (0.5, 1.0)
    (0.5, 1.0)
    """

    def __init__(self, settings: ControllerSettings = ControllerSettings(), native: ctypes.CDLL | None = None):
        self.settings = s = settings
        self._coefficients = s.arm.coefficients()
        self._linearize = linearizing_law(self._coefficients)  # x -> (beta, alpha), eq. (21)
        self._tau_lb, self._tau_ub = tuple(map(float, s.tau_min)), tuple(map(float, s.tau_max))
        self._map = MAPPING_FUNCTIONS[s.mapping]
        F, H = prediction_matrices(s.Ts, s.N1, s.N2, s.Nu, s.tail)
        Gamma = np.vstack([H, math.sqrt(s.lambda_) * np.eye(2 * s.Nu)])  # eq. (6)
        self._solver = make_qp_solver(s.solver, Gamma, backend=s.backend or None)
        n_outputs = s.N2 - s.N1 + 1
        # The unconstrained minimum of (6), v0 = Gamma^+ b = K (r - F z) = [K, -K F] [r; z], with K the columns
        # of Gamma^+ = (Gamma^T Gamma)^-1 Gamma^T on r - f (b's tail is zero); [r; z] lives in this buffer.
        K = np.linalg.pinv(Gamma)[:, :2 * n_outputs]
        self._minimum_gain = np.hstack([K, -K @ F])
        self._reference_and_state = np.zeros(2 * n_outputs + 4)
        self._reference_part = self._reference_and_state[:2 * n_outputs].reshape(n_outputs, 2)
        self._state_part = self._reference_and_state[2 * n_outputs:]
        # The rows of a preview r(k+1..k+N2) that are r(k+N1..k+N2); with delay compensation one row later,
        # the last one held. Row i of a preview is r(t + (i + 1) Ts).
        rows = ([min(j, s.N2 - 1) for j in range(s.N1, s.N2 + 1)] if s.delay_compensation else
                list(range(s.N1 - 1, s.N2)))
        self._preview_rows: slice | list[int] = rows if s.delay_compensation else slice(s.N1 - 1, None)  # a view
        self._predictor = Plant(s.arm, PlantSettings(saturate=False), native) if s.delay_compensation else None
        self._compiled = CompiledStep.make(s, self._minimum_gain, getattr(self._solver, "metric", None),
                                           self._reference_and_state, [i + 1 for i in rows], native)
        self.native = self._compiled is not None  # the compiled step runs (module docstring)
        self.reset()

    def reset(self) -> None:
        """Forget the previous moves and the last torque sent."""
        self._forget_moves()
        self._last_tau = (0.0, 0.0)

    def _forget_moves(self) -> None:
        self._previous_moves = [(0.0, 0.0)] * self.settings.Nu
        if self._compiled is not None:
            self._compiled.set_memory(self._previous_moves)

    def state(self) -> dict:
        """Everything that changes between steps, as plain data (JSON-able): see restore."""
        moves, solver = ((self._previous_moves, self._solver.state()) if self._compiled is None
                         else self._compiled.memory())
        return {"previous_moves": [list(move) for move in moves], "last_tau": list(self._last_tau), "solver": solver}

    def restore(self, state: dict) -> None:
        """Continue from a state() of a controller with the same settings; ValueError if it does not fit.

        Every field is checked before anything changes (a refused state leaves the controller as it was):
        Nu finite moves, a last torque within the limits (the safe torque may send it), the solver's own.

        Parameters
        ----------
        state : dict
            What :meth:`state` returned (JSON-able: it may have been through ``json``).
        """
        fields(state, "controller state", ("previous_moves", "last_tau", "solver"))
        moves = state["previous_moves"]
        if not isinstance(moves, list) or len(moves) != self.settings.Nu:
            raise ValueError(f"previous_moves: must be Nu = {self.settings.Nu} moves")
        moves = [reals(move, f"previous_moves[{j}]", 2) for j, move in enumerate(moves, start=1)]
        tau1, tau2 = (real(tau, f"last_tau[{i}]", lo, hi) for i, (tau, lo, hi) in
                      enumerate(zip(reals(state["last_tau"], "last_tau", 2), self._tau_lb, self._tau_ub), start=1))
        last_tau = (tau1, tau2)
        self._solver.restore(state["solver"])  # checks before it changes anything, the last check
        self._previous_moves, self._last_tau = moves, last_tau
        if self._compiled is not None:
            self._compiled.set_memory(moves, self._solver.state())

    # -- the step -----------------------------------------------------------------------------

    def step(self, x, reference) -> ControlOutput:
        """The torque for one sample: FL, prediction, mapped constraints, QP, saturation.

        Parameters
        ----------
        x : sequence of 4 floats
            The measured state [q1, q1dot, q2, q2dot] (rad, rad/s); q = 0 upright.
        reference : array_like, shape (2,) or (N2, 2)
            r(k) = [q1_ref, q2_ref] (rad), held over the horizon; or the preview
            r(k+1), ..., r(k+N2), one row a sample (:meth:`ReferenceGenerator.preview`).

        Returns
        -------
        ControlOutput
            ``tau`` (N.m) to apply until the next sample, always within the limits; the
            torque asked (``tau_mpc``), the move ``v``, the status and why.

        Raises
        ------
        ValueError
            A reference of another shape. A non-finite state or reference is no error:
            the safe torque comes back with ``status`` BAD_INPUT.
        """
        start = time.perf_counter() if self.settings.max_step_time_us else 0.0
        return self._step(tuple(map(float, x)), self._reference_rows(reference), start)

    def step_at(self, x, k: int, generator) -> tuple[ControlOutput, tuple[float, float]]:
        """The step of sample k with a built-in reference: ``step(x, generator.sample_preview(k, N2, Ts))`` and
        r(k Ts): the reference at (k + j) Ts, whatever time a host counts (sample_instant).

        With the compiled step the preview is evaluated in C, its rows never formed in Python
        (the FMU's sample with reference = step, square or sine).

        Parameters
        ----------
        x : sequence of 4 floats
            The measured state [q1, q1dot, q2, q2dot] (rad, rad/s).
        k : int
            The sample's index: its time is k Ts.
        generator : ReferenceGenerator
            The built-in reference.

        Returns
        -------
        tuple of (ControlOutput, tuple of 2 floats)
            What :meth:`step` returns, and r(k Ts) (rad).
        """
        if self._compiled is None:
            rows = generator.sample_preview(k, self.settings.N2, self.settings.Ts, now=True)  # r(k Ts), the preview
            r1, r2 = rows[0].tolist()
            return self.step(x, rows[1:]), (r1, r2)
        start = time.perf_counter() if self.settings.max_step_time_us else 0.0
        now = self._compiled.reference(generator.settings, k)
        return self._step(tuple(map(float, x)), None, start), now

    def _step(self, x, r, start: float) -> ControlOutput:
        """The step from the state x (floats) and the cost's rows r (None: in the compiled step's buffer)."""
        try:
            if not all(map(math.isfinite, x)):
                raise _SafeTorque(*NON_FINITE_STATE)
            if self._predictor is not None:
                x = self._predict_one_step(x)
            out = self._python_step(x, r) if self._compiled is None else self._compiled_step(x, r)
            budget = self.settings.max_step_time_us
            if budget and (time.perf_counter() - start) * 1e6 > budget:
                raise _SafeTorque(Status.OVERTIME, f"the step took longer than max_step_time_us = {budget:g}")
        except _SafeTorque as safe:
            return self._safe_output(x, *safe.args)
        self._last_tau = out.tau
        return out

    def _python_step(self, x, r) -> ControlOutput:
        beta, alpha = self._linearize(x)  # eq. (21)
        z = state_transform(x)  # eq. (19)
        v0 = self._unconstrained_minimum(r, z)
        if v0 is None:
            raise _SafeTorque(*(NON_FINITE_REFERENCE if not np.isfinite(r).all() else BEYOND_LARGEST))
        constraints = self._move_constraints(z, beta, alpha)
        if not _finite_bounds(constraints):
            raise _SafeTorque(*BOUNDS_OVERFLOW)
        moves, n_dropped = self._solve(v0, constraints)
        self._previous_moves = [(moves[i], moves[i + 1]) for i in range(0, len(moves), 2)]
        v = self._previous_moves[0]
        tau_mpc = torque(beta, alpha, v)
        if len(constraints) > n_dropped:
            bounds = reported_box(constraints[0], beta, alpha, self._tau_lb, self._tau_ub)
            if self.settings.mapping == "exact":
                # The exact set is the torque box itself: what lies beyond it is the solver's round-off, within
                # ANSWER_TOL (_solve checked), e.g. 1e-7 N.m at 1e6 rad/s; the torque asked is the box's.
                tau_mpc = self._clip(tau_mpc)
        else:
            bounds = UNBOUNDED
        return self._output(tau_mpc, v, bounds, Status.RELAXED if n_dropped else Status.OK, n_dropped)

    def _compiled_step(self, x, r) -> ControlOutput:
        compiled = self._compiled
        assert compiled is not None
        if r is not None:
            self._reference_part[...] = r
        n_dropped, out = compiled.step(x)
        if n_dropped < 0:
            raise _SafeTorque(*COMPILED_FAILURES[n_dropped])
        o = out[:]
        return ControlOutput((o[0], o[1]), (o[2], o[3]), (o[4], o[5]), (o[6], o[7]), (o[8], o[9]),
                             Status.RELAXED if n_dropped else Status.OK, n_dropped, o[10])

    def _reference_rows(self, reference):
        """r(k+N1..k+N2) as an (N2 - N1 + 1, 2) array, or r(k) (2,) held."""
        r = np.asarray(reference, dtype=float)
        if r.shape == (2,):
            return r
        if r.shape != (self.settings.N2, 2):
            raise ValueError(f"reference of shape {r.shape}: must be (2,) (held) or (N2, 2) = ({self.settings.N2}, 2)")
        return r[self._preview_rows]

    def _unconstrained_minimum(self, r, z) -> list | None:
        """v0 = [K, -K F] [r; z] (see __init__) as a list, or None if [r; z] is not finite or so large
        (LARGEST) that its products would overflow. A held r(k) is broadcast over the horizon."""
        self._reference_part[...] = r
        self._state_part[:] = z
        reference_and_state = self._reference_and_state
        if not np.abs(reference_and_state).max() < LARGEST:  # not >=: a NaN fails
            return None
        return self._minimum_gain.dot(reference_and_state).tolist()

    def _predict_one_step(self, x):
        """x(k+1) from the controller's arm model under the torque already sent."""
        self._predictor.x = x
        try:
            return self._predictor.step(*self._last_tau, self.settings.Ts)
        except ArithmeticError:
            raise _SafeTorque(*PREDICTION_DIVERGED) from None

    def _move_constraints(self, z, beta, alpha) -> list:
        """The mapped constraints of each constrained move, first move first."""
        technique = self.settings.technique
        if technique == "unconstrained":
            return []
        first = self._map(beta, alpha, self._tau_lb, self._tau_ub)
        if technique == "tech2":  # eq. (14)
            return [first]
        if technique == "tech1":  # eq. (13)
            return [first] * self.settings.Nu
        # variable, eq. (15)-(16): z(k+j|k) from v(k+j-1|k-1), j = 1..Nu-1
        later = predicted_states(z, self._previous_moves[1:], self.settings.Ts)[1:]
        terms = [self._linearize(inverse_state_transform(zj)) for zj in later]
        return [first] + [self._map(beta_j, alpha_j, self._tau_lb, self._tau_ub) for beta_j, alpha_j in terms]

    def _solve(self, v0, constraints):
        """The QP (6) from its unconstrained minimum v0, dropping the last moves' constraints while infeasible
        (never the first move's): (moves, n_dropped); _SafeTorque if it fails. A solver's answer is checked,
        not trusted: an exception, a non-finite move or one outside its constraints is a failure."""
        n_constrained = len(constraints)
        for n_dropped in range(max(n_constrained, 1)):
            kept = constraints[:n_constrained - n_dropped]
            try:
                moves, status, _ = self._solver.solve(v0, kept)
            except Exception as error:  # a solver's bug must not take the controller down
                raise _SafeTorque(Status.FALLBACK, f"the QP solver raised {type(error).__name__}: {error}") from None
            if status == "optimal":
                if not all(map(math.isfinite, moves)):
                    raise _SafeTorque(*NON_FINITE_MOVE)
                checked = getattr(self._solver, "checks_its_solution", False)  # else check each move here
                violated = None if checked else violated_move(moves, kept, ANSWER_TOL)
                if violated is not None:
                    raise _SafeTorque(Status.FALLBACK, f"the QP solver's move {violated} violates its constraints")
                return moves, n_dropped
            if status != "infeasible":
                raise _SafeTorque(Status.FALLBACK, f"the QP solver failed (status {status})")
        raise _SafeTorque(*FIRST_MOVE_INFEASIBLE)

    # -- outputs ------------------------------------------------------------------------------

    def _output(self, tau_mpc, v, bounds, status, n_dropped) -> ControlOutput:
        tau = self._clip(tau_mpc)
        violation = max(abs(tau_mpc[0] - tau[0]), abs(tau_mpc[1] - tau[1]))  # = torque_excess(tau_mpc, ...)
        return ControlOutput(tau, tau_mpc, v, bounds[0], bounds[1], status, n_dropped, violation)

    def _clip(self, tau):
        lb, ub = self._tau_lb, self._tau_ub
        return min(max(tau[0], lb[0]), ub[0]), min(max(tau[1], lb[1]), ub[1])

    def _safe_output(self, x, status, reason: str) -> ControlOutput:
        """The safe torque (module docstring): clip(alpha(x)) for a finite x, else the last torque sent."""
        self._forget_moves()
        tau = self._last_tau
        if all(math.isfinite(value) for value in x):
            alpha = self._linearize(x)[1]
            if all(math.isfinite(a) for a in alpha):
                tau = self._clip(alpha)
        self._last_tau = tau
        return self._output(tau, (0.0, 0.0), UNBOUNDED, status, 0)._replace(reason=reason)
