"""The standalone controller's setup in C (native/mpc_setup.c) against the Python's numpy one.

The gain [K, -K F] of the unconstrained minimum (FlMpcController.__init__, K = pinv(Gamma)) and the LDP's metric
W = (Gamma^T Gamma)^-1 (qp.LdpSolver, by SVD) agree within what the conditioning allows: the C factorizes
A = Gamma^T Gamma by Cholesky and forms K = W H^T: relative errors bounded by a small multiple of
k cond(A) eps, k the length of the dot products (the cost rows plus the moves' entries).
"""
from __future__ import annotations

import ctypes

import numpy as np
import pytest

from controller_fmu.core import ControllerSettings, FlMpcController
from controller_fmu.prediction import prediction_matrices
from orchestrator import toolchain

EPS = np.finfo(float).eps
DOUBLES = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")


@pytest.fixture(scope="module")
def setup_library(tmp_path_factory):
    compiler = toolchain.find_compiler()
    if compiler is None:
        pytest.skip("no C compiler: mpc_setup.c cannot be built")
    target = tmp_path_factory.mktemp("setup") / "mpc_setup.so"
    toolchain.compile_library(compiler, [toolchain.NATIVE_DIR / "mpc_setup.c"], target, ["-fPIC"])
    lib = ctypes.CDLL(str(target))
    lib.prediction_matrices.argtypes = [ctypes.c_double, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_int,
                                        DOUBLES, DOUBLES]
    lib.mpc_gain.argtypes = [ctypes.c_int, ctypes.c_int, DOUBLES, DOUBLES, ctypes.c_double, DOUBLES, DOUBLES, DOUBLES]
    lib.mpc_gain.restype = ctypes.c_int
    return lib


def c_setup(lib, s: ControllerSettings):
    rows, n = 2 * (s.N2 - s.N1 + 1), 2 * s.Nu
    F, H = np.zeros((rows, 4)), np.zeros((rows, n))
    lib.prediction_matrices(s.Ts, s.N1, s.N2, s.Nu, int(s.tail == "hold"), F, H)
    gain, metric, work = np.zeros((n, rows + 4)), np.zeros((n, n)), np.zeros((n, n))
    assert lib.mpc_gain(rows, n, F, H, s.lambda_, gain, metric, work) == 1
    return F, H, gain, metric


SETTINGS = [dict(), dict(tail="hold"), dict(Nu=5, lambda_=1e-6), dict(Nu=16, N2=40, tail="hold"), dict(N1=1, N2=3, Nu=3),
            dict(Nu=8, lambda_=0.0, N2=30), dict(Nu=3, lambda_=1e-8, tail="hold", Ts=0.002), dict(Nu=1, lambda_=10.0)]


@pytest.mark.parametrize("values", SETTINGS)
def test_the_c_setup_equals_the_python_one_within_the_conditioning(setup_library, values):
    s = ControllerSettings(**values)
    F, H, gain, metric = c_setup(setup_library, s)
    F_py, H_py = prediction_matrices(s.Ts, s.N1, s.N2, s.Nu, s.tail)
    np.testing.assert_allclose(F, F_py, rtol=4 * s.N2 * EPS, atol=0)
    np.testing.assert_allclose(H, H_py, rtol=4 * s.N2 * EPS, atol=0)
    controller = FlMpcController(s)
    A = H_py.T @ H_py + s.lambda_ * np.eye(2 * s.Nu)
    bound = 4 * (H_py.shape[0] + H_py.shape[1]) * np.linalg.cond(A) * EPS
    for c, python in ((gain, controller._minimum_gain), (metric, controller._solver.metric)):
        assert np.max(np.abs(c - python)) <= bound * np.max(np.abs(python)), (np.max(np.abs(c - python)), bound)


def test_a_singular_gram_matrix_is_refused(setup_library):
    """lambda = 0 and fewer cost rows than moves: Gamma^T Gamma is singular (the Python refuses the settings)."""
    n, rows = 4, 2
    F, H = np.zeros((rows, 4)), np.zeros((rows, n))
    setup_library.prediction_matrices(0.01, 2, 2, 2, 0, F, H)
    assert setup_library.mpc_gain(rows, n, F, H, 0.0, np.zeros((n, rows + 4)), np.zeros((n, n)), np.zeros((n, n))) == 0
