"""The controller's compiled step (native/step_native.c), called through ctypes.

`twolink build` compiles step_native.c into the library of plant_fmu/native.py, beside the plant's
Runge-Kutta step, and bundles it into both FMUs. The compiled step covers the `ldp` solver with
Nu <= MAX_MOVES: FL, the mapping, the variable technique's prediction, the unconstrained minimum
and the LDP/NNLS with its warm start (the reference generator's preview too). Without the library
(FlMpcController's native=None, the default; in the FMU: no compiler at build time, another platform,
TWOLINK_NATIVE=0), or for another solver, FlMpcController runs its pure-Python step, which stays the reference: the compiled
step agrees with it to round-off (tests/core/test_controller_native.py).
"""
from __future__ import annotations

import ctypes

import numpy as np

DOUBLE_POINTER, INT_POINTER = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int)
TECHNIQUE_CODES = {"unconstrained": 0, "tech1": 1, "tech2": 2, "variable": 3}   # as step_native.c
MAPPING_CODES = {"box": 0, "decoupled": 1, "exact": 2}
REFERENCE_CODES = {"step": 0, "square": 1, "sine": 2}
MAX_MOVES = 16
INTERFACE_VERSION = 2  # as step_native.c: a library of another version is not used
OUTPUTS = 11  # tau, tau_mpc, v, v_lb, v_ub (2 each), violation


class ControllerData(ctypes.Structure):
    """step_native.c's controller: the settings, pointers to the matrices, what changes between steps."""

    _fields_ = [("arm", ctypes.c_double * 6), ("tau_lb", ctypes.c_double * 2), ("tau_ub", ctypes.c_double * 2),
                ("Ts", ctypes.c_double), ("moves", ctypes.c_int), ("outputs", ctypes.c_int),
                ("technique", ctypes.c_int), ("mapping", ctypes.c_int),
                ("gain", DOUBLE_POINTER), ("metric", DOUBLE_POINTER), ("reference_and_state", DOUBLE_POINTER),
                ("reference_kind", ctypes.c_int), ("amplitude", ctypes.c_double * 2),
                ("offset", ctypes.c_double * 2), ("period", ctypes.c_double), ("preview_steps", INT_POINTER),
                ("previous_moves", ctypes.c_double * (2 * MAX_MOVES)), ("active", ctypes.c_int * (4 * MAX_MOVES)),
                ("n_active", ctypes.c_int)]


def _functions(lib):
    """(step, reference) of the library, or None if it has no controller step of this layout."""
    if lib is None:
        return None
    try:
        max_moves, version = ctypes.c_int(), ctypes.c_int()
        size = lib.twolink_controller_layout(ctypes.byref(max_moves), ctypes.byref(version))
        step, reference = lib.twolink_controller_step, lib.twolink_reference
    except AttributeError:
        return None
    if (max_moves.value, version.value, size) != (MAX_MOVES, INTERFACE_VERSION, ctypes.sizeof(ControllerData)):
        return None
    step.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    step.restype = ctypes.c_int
    reference.argtypes = [ctypes.c_void_p, ctypes.c_longlong, ctypes.c_void_p]
    reference.restype = None
    return step, reference


class CompiledStep:
    """The C step of one controller; None from `make` where it does not apply (then the Python step runs).

    It reads the cost's reference rows and writes z in `reference_and_state`, the caller's buffer
    [r(k+N1..k+N2) row by row; z] (FlMpcController's), and keeps the previous moves and the LDP's
    active set itself (`memory`, `set_memory`).
    """

    def __init__(self, functions, data: ControllerData, arrays):
        (self._step, self._reference), self._data, self._arrays = functions, data, arrays  # arrays: kept alive
        self._address = ctypes.addressof(data)
        self._state, self._now = (ctypes.c_double * 4)(), (ctypes.c_double * 2)()
        self._out = (ctypes.c_double * OUTPUTS)()
        self._state_address, self._out_address = ctypes.addressof(self._state), ctypes.addressof(self._out)
        self._now_address = ctypes.addressof(self._now)
        self._reference_settings = None

    @classmethod
    def make(cls, settings, gain: np.ndarray, metric: np.ndarray | None, reference_and_state: np.ndarray,
             preview_steps, lib) -> "CompiledStep | None":
        """The compiled step in the library `lib` (plant_fmu/native.py; None: none) of a controller with these
        settings (ControllerSettings) and matrices.

        gain: [K, -K F] (2 Nu x 2 (N2 - N1 + 1) + 4); metric: W = (Gamma^T Gamma)^-1 (None: not the ldp solver);
        reference_and_state: the float64 buffer the step reads; preview_steps: row i of the cost is
        r((k + preview_steps[i]) Ts) at sample k.
        """
        if metric is None or settings.solver != "ldp" or settings.Nu > MAX_MOVES:
            return None
        functions = _functions(lib)
        if functions is None:
            return None
        c = settings.arm.coefficients()
        gain, metric = np.ascontiguousarray(gain, dtype=float), np.ascontiguousarray(metric, dtype=float)
        steps = (ctypes.c_int * len(preview_steps))(*preview_steps)
        data = ControllerData(arm=(ctypes.c_double * 6)(c.H11, c.H22, c.H12, c.h, c.g11, c.g22),
                              tau_lb=(ctypes.c_double * 2)(*settings.tau_min),
                              tau_ub=(ctypes.c_double * 2)(*settings.tau_max), Ts=settings.Ts, moves=settings.Nu,
                              outputs=len(preview_steps), technique=TECHNIQUE_CODES[settings.technique],
                              mapping=MAPPING_CODES[settings.mapping], gain=gain.ctypes.data_as(DOUBLE_POINTER),
                              metric=metric.ctypes.data_as(DOUBLE_POINTER),
                              reference_and_state=reference_and_state.ctypes.data_as(DOUBLE_POINTER),
                              preview_steps=ctypes.cast(steps, INT_POINTER))
        return cls(functions, data, (gain, metric, reference_and_state, steps))

    def step(self, x):
        """(n_dropped, outputs) for the state x (4 floats): n_dropped < 0 is a failure code of step_native.c
        (core.COMPILED_FAILURES); outputs: tau, tau_mpc, v, v_lb, v_ub (2 each), violation."""
        self._state[:] = x
        return self._step(self._address, self._state_address, self._out_address), self._out

    def reference(self, settings, k: int) -> tuple[float, float]:
        """The cost's rows of the built-in reference `settings` (ReferenceSettings) of sample k into the
        buffer (ReferenceGenerator.sample_preview's times (k + j) Ts), and r(k Ts)."""
        if settings is not self._reference_settings:
            data = self._data
            data.reference_kind, data.period = REFERENCE_CODES[settings.kind], settings.period
            data.amplitude[:], data.offset[:] = settings.amplitude, settings.offset
            self._reference_settings = settings
        self._reference(self._address, k, self._now_address)
        return self._now[0], self._now[1]

    def memory(self):
        """(previous moves as Nu pairs, the LDP's active set as a list)."""
        moves = self._data.previous_moves
        return ([(moves[2 * j], moves[2 * j + 1]) for j in range(self._data.moves)],
                list(self._data.active[:self._data.n_active]))

    def set_memory(self, moves, active=None) -> None:
        """Continue from these previous moves (Nu pairs) and active set (distinct rows < 4 Nu; None: kept)."""
        self._data.previous_moves[:2 * len(moves)] = [value for move in moves for value in move]
        if active is not None:
            self._data.active[:len(active)] = list(active)
            self._data.n_active = len(active)
