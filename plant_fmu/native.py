"""The compiled fixed-step Runge-Kutta step (native/rk_native.c), called through ctypes, and the
project's compiled library, which holds the controller's step too (controller_fmu/native.py).

`twolink build` compiles rk_native.c and native/step_native.c with the system compiler
(orchestrator/build.py) into one library and bundles it into both FMUs' resources, beside the
plant_fmu package (`candidates`). The library is optional: without it (no compiler at build
time, another platform, a checkout that was never built, or TWOLINK_NATIVE=0) `library()` is
None and the pure-Python step of plant_fmu/integrators.py runs, which stays the reference: the
compiled step gives the same bits (tests/core/test_native.py). Only ctypes is imported: nothing that
a host which does not finalize Python could trip over at exit (tests/fmu/test_c_host.py).
"""
from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path

LIBRARY_NAME = "twolink_native" + {"win32": ".dll", "darwin": ".dylib"}.get(sys.platform, ".so")
# The FMU's resources folder holds the plant_fmu package and the library side by side.
DEFAULT_LOCATION = Path(__file__).resolve().parent.parent / LIBRARY_NAME
MAX_STAGES, MAX_TERMS = 16, 128  # as rk_native.c


class RkMethod(ctypes.Structure):
    """rk_native.c's rk_method: the arm's coefficients and one tableau scaled by h."""

    _fields_ = [("arm", ctypes.c_double * 6), ("stages", ctypes.c_int),
                ("row_start", ctypes.c_int * (MAX_STAGES + 1)), ("column", ctypes.c_int * MAX_TERMS),
                ("ha", ctypes.c_double * MAX_TERMS), ("weights", ctypes.c_int),
                ("weight_column", ctypes.c_int * MAX_STAGES), ("hb", ctypes.c_double * MAX_STAGES),
                ("substeps", ctypes.c_int)]


def load(path) -> ctypes.CDLL | None:
    """The library at `path`, checked against this module's layout; None if it cannot be used."""
    try:
        lib = ctypes.CDLL(str(path))
        stages, terms = ctypes.c_int(), ctypes.c_int()
        size = lib.twolink_rk_limits(ctypes.byref(stages), ctypes.byref(terms))
    except (OSError, AttributeError):
        return None
    if (stages.value, terms.value, size) != (MAX_STAGES, MAX_TERMS, ctypes.sizeof(RkMethod)):
        return None
    lib.twolink_rk_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_void_p]
    lib.twolink_rk_step.restype = ctypes.c_int
    return lib


_loaded: dict = {}  # path -> library, once per process


def setting_problem() -> str | None:
    """What is wrong with TWOLINK_NATIVE if it names a library that cannot be used (else None): for the twolink
    command to say, where an FMU would silently run the Python steps."""
    value = os.environ.get("TWOLINK_NATIVE", "1")
    if value in ("", "0", "1") or load(Path(value)) is not None:
        return None
    return f"TWOLINK_NATIVE = {value!r}: not a loadable twolink library (0 switches the compiled steps off)"


def candidates():
    """Where the library may be: beside this plant_fmu package, then in every FMU resources folder on sys.path.

    pythonfmu puts an FMU's resources folder on sys.path, but a process that imported plant_fmu
    before (the twolink command, or two FMUs in one process) keeps that plant_fmu: the library
    is then found in the plant FMU's resources there (a folder holding a plant_fmu package too).
    """
    yield DEFAULT_LOCATION
    for entry in sys.path:
        folder = Path(entry)
        if folder.is_absolute() and (folder / "plant_fmu" / "native.py").is_file():
            yield folder / LIBRARY_NAME


def library() -> ctypes.CDLL | None:
    """The bundled library, or None (then the pure-Python steps run), as the environment says: read by the FMU slaves
    when they create their plant and controller (`Plant(..., native=library())`), nowhere else. TWOLINK_NATIVE=0
    switches it off; TWOLINK_NATIVE=PATH uses the library at PATH."""
    setting = os.environ.get("TWOLINK_NATIVE", "1")
    if setting == "0":
        return None
    for path in candidates() if setting in ("", "1") else [Path(setting)]:
        if path in _loaded:
            return _loaded[path]
        if path.is_file():
            lib = load(path)
            if lib is not None:
                _loaded[path] = lib
                return lib
    return None


class NativeStep:
    """step(x, tau1, tau2) -> x over `substeps` steps of h of `tableau`, in C; None from `make` if it does not fit."""

    def __init__(self, lib, method: RkMethod):
        self._method, self._state = method, (ctypes.c_double * 4)()
        self._call = lib.twolink_rk_step
        self._method_address, self._state_address = ctypes.addressof(method), ctypes.addressof(self._state)

    @classmethod
    def make(cls, lib, coefficients, tableau, h: float, substeps: int) -> "NativeStep | None":
        terms = [term for row in tableau.rows for term in row]
        if lib is None or len(tableau.rows) > MAX_STAGES or len(terms) > MAX_TERMS or len(tableau.weights) > MAX_STAGES:
            return None
        c = coefficients
        method = RkMethod(arm=(ctypes.c_double * 6)(c.H11, c.H22, c.H12, c.h, c.g11, c.g22),
                          stages=len(tableau.rows), weights=len(tableau.weights), substeps=substeps)
        start = 0
        for i, row in enumerate(tableau.rows):
            method.row_start[i] = start
            for j, a in row:
                method.column[start], method.ha[start] = j, h * a  # the product the Python step inlines
                start += 1
        method.row_start[len(tableau.rows)] = start
        for k, (j, b) in enumerate(tableau.weights):
            method.weight_column[k], method.hb[k] = j, h * b
        return cls(lib, method)

    def __call__(self, x, tau1: float, tau2: float):
        state = self._state
        state[:] = x
        if not self._call(self._method_address, tau1, tau2, self._state_address):
            raise ArithmeticError(f"the state became non-finite over the step from {tuple(x)}")
        return state[0], state[1], state[2], state[3]
