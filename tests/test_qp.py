"""QP solvers of eq. (6) (controller_fmu/qp.py): ldp vs cvxpy vs the daqp package, statuses, settings."""
import sys
from pathlib import Path

import numpy as np
import pytest

from controller_fmu import qp
from controller_fmu.qp import QP_SOLVERS, make_qp_solver

sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
from qp_agreement import (MAX_CONSTRAINTS, Agreement, box_rows, mpc_b, mpc_gamma, problems,  # noqa: E402
                          reference_solve, relative_difference, torque_rows)

TOL = 1e-6


@pytest.fixture(scope="module")
def mpc():
    """Gamma of the MPC (lambda = 1e-4) and both solvers for it."""
    Gamma = mpc_gamma(1e-4)
    return Gamma, {name: make_qp_solver(name, Gamma, MAX_CONSTRAINTS) for name in QP_SOLVERS}


def assert_agree(Gamma, solvers, b, S, h, status="optimal"):
    v_ref, status_ref = reference_solve(Gamma, b, S, h)
    assert status_ref == status
    for name, solver in solvers.items():
        result = solver.solve(b, S, h)
        assert result.status == status, name
        if status == "optimal":
            assert relative_difference(result.v, v_ref) <= TOL, name
            assert (S @ result.v >= h - 1e-7 * (1 + abs(h))).all(), name
        else:
            np.testing.assert_allclose(result.v, np.linalg.lstsq(Gamma, b, rcond=None)[0], rtol=1e-9)
    return v_ref


def test_few_hundred_random_and_mpc_problems_agree():
    agreement = Agreement(qp.DEFAULT_CVXPY_BACKEND)
    for problem in problems(np.random.default_rng(5), 400, per_gamma=50):
        agreement.check(*problem)
    assert not agreement.failures
    assert set(agreement.counts) == {"random", "mpc", "mpc-inactive", "mpc-degenerate", "mpc-infeasible",
                                     "random-infeasible"}


@pytest.mark.parametrize("lam", [1e-6, 1e-1])
def test_mpc_torque_and_box_constraints_active(lam):
    Gamma = mpc_gamma(lam)
    solvers = {name: make_qp_solver(name, Gamma, 8) for name in QP_SOLVERS}
    rng = np.random.default_rng(11)
    active = 0
    for rows in [torque_rows] * 10 + [box_rows] * 5:
        S, h = rows(rng)
        b = mpc_b(rng, *Gamma.shape)
        v = assert_agree(Gamma, solvers, b, S, h)
        active += np.isclose(S @ v, h, rtol=1e-7, atol=1e-9).any()
    assert active >= 10


def test_unconstrained_minimum_returned_when_feasible(mpc):
    Gamma, solvers = mpc
    b = mpc_b(np.random.default_rng(2), *Gamma.shape)
    v0 = np.linalg.lstsq(Gamma, b, rcond=None)[0]
    S, h = np.eye(4), v0 - 1.0
    result = solvers["ldp"].solve(b, S, h)
    assert result.status == "optimal" and result.iterations == 0
    np.testing.assert_allclose(result.v, v0, rtol=1e-12)
    assert_agree(Gamma, solvers, b, S, h)


def test_no_constraints(mpc):
    Gamma, solvers = mpc
    b = mpc_b(np.random.default_rng(3), *Gamma.shape)
    assert_agree(Gamma, solvers, b, np.zeros((0, 4)), np.zeros(0))
    ldp = make_qp_solver("ldp", Gamma, 0)
    cvx = make_qp_solver("cvxpy", Gamma, 0)
    for solver in (ldp, cvx):
        assert solver.solve(b, np.zeros((0, 4)), np.zeros(0)).status == "optimal"


def test_active_bound_is_met_exactly(mpc):
    Gamma, solvers = mpc
    b = mpc_b(np.random.default_rng(4), *Gamma.shape)
    v0 = np.linalg.lstsq(Gamma, b, rcond=None)[0]
    S, h = np.array([[1.0, 0, 0, 0]]), np.array([v0[0] + 5.0])
    for solver in solvers.values():
        assert solver.solve(b, S, h).v[0] == pytest.approx(h[0], rel=1e-8)


@pytest.mark.parametrize("kind", ["duplicate", "parallel", "equality"])
def test_degenerate_rows(mpc, kind):
    Gamma, solvers = mpc
    rng = np.random.default_rng(6)
    for _ in range(5):
        S, h = torque_rows(rng)
        S, h = S[:4], h[:4]
        b = mpc_b(rng, *Gamma.shape)
        if kind == "duplicate":
            S, h = np.vstack([S, S]), np.concatenate([h, h])
        elif kind == "parallel":
            S, h = np.vstack([S, 3 * S]), np.concatenate([h, 3 * h - 1.0])
        else:                       # beta v >= h and -beta v >= -h: beta v = h
            S, h = np.vstack([S[:2], -S[:2]]), np.concatenate([h[:2], -h[:2]])
        assert_agree(Gamma, solvers, b, S, h)


def test_infeasible_detected_by_both(mpc):
    Gamma, solvers = mpc
    rng = np.random.default_rng(8)
    S = np.vstack([np.eye(4)[:1], -np.eye(4)[:1]])     # v1 >= 1 and -v1 >= 0
    assert_agree(Gamma, solvers, mpc_b(rng, *Gamma.shape), S, np.array([1.0, 0.0]), status="infeasible")
    S_t, h_t = torque_rows(rng)
    S, h = np.vstack([S_t[:4], S_t[0], -S_t[0]]), np.concatenate([h_t[:4], [0.0, 1.0]])
    assert_agree(Gamma, solvers, mpc_b(rng, *Gamma.shape), S, h, status="infeasible")


def test_bad_numbers_give_error_not_exception(mpc):
    Gamma, solvers = mpc
    b = np.full(Gamma.shape[0], np.nan)
    for solver in solvers.values():
        assert solver.solve(b, np.eye(4), np.zeros(4)).status == "error"
        assert solver.solve(np.zeros_like(b), np.eye(4), np.array([1.0, np.nan, 0, 0])).status == "error"


def test_nnls_iteration_cap_gives_error(monkeypatch):
    Gamma = mpc_gamma(1e-4)
    rng = np.random.default_rng(9)
    S, h = torque_rows(rng)
    b = 10 * mpc_b(rng, *Gamma.shape)
    assert make_qp_solver("ldp", Gamma, 8).solve(b, S, h).iterations > 0
    real = qp.nnls_gram
    monkeypatch.setattr(qp, "nnls_gram", lambda *args, **kwargs: real(*args, **kwargs, max_iter=0))
    result = make_qp_solver("ldp", Gamma, 8).solve(b, S, h)
    assert result.status == "error"
    np.testing.assert_allclose(result.v, np.linalg.lstsq(Gamma, b, rcond=None)[0], rtol=1e-9)


def test_warm_start_gives_the_same_solution():
    """The ldp solver starts its NNLS from the previous active set: a wrong guess must not matter."""
    Gamma = mpc_gamma(1e-4)
    rng = np.random.default_rng(10)
    warm = make_qp_solver("ldp", Gamma, 8)
    for _ in range(50):
        S, h = torque_rows(rng)
        b = mpc_b(rng, *Gamma.shape)
        cold = make_qp_solver("ldp", Gamma, 8).solve(b, S, h)
        result = warm.solve(b, S, h)
        assert result.status == cold.status
        assert relative_difference(result.v, cold.v) <= 1e-9


def test_too_many_rows_is_a_value_error(mpc):
    Gamma, _ = mpc
    solver = make_qp_solver("ldp", Gamma, 2)
    with pytest.raises(ValueError, match="max_constraints"):
        solver.solve(np.zeros(Gamma.shape[0]), np.eye(4), np.zeros(4))


def test_unknown_names_raise_value_error_naming_the_setting():
    Gamma = mpc_gamma(1e-2)
    with pytest.raises(ValueError, match="solver 'foo': must be one of ldp, cvxpy"):
        make_qp_solver("foo", Gamma, 8)
    with pytest.raises(ValueError, match="cvxpy backend 'GUROBI': must be one of .*DAQP"):
        make_qp_solver("cvxpy", Gamma, 8, backend="GUROBI")
    assert make_qp_solver("ldp", Gamma, 8, backend="DAQP").solve(np.zeros(len(Gamma)), np.eye(4), -np.ones(4)).status \
        == "optimal"


def as_moves(S, h):
    """(M, lower, upper) per move of rows [M; -M] v(k+j) >= [lower; -upper] (torque_rows' layout)."""
    return [(tuple(map(tuple, S[4 * j:4 * j + 2, 2 * j:2 * j + 2])), tuple(h[4 * j:4 * j + 2]),
             tuple(-h[4 * j + 2:4 * j + 4])) for j in range(len(h) // 4)]


@pytest.mark.parametrize("lam", [1e-6, 1e-4, 1e-1])
def test_solve_moves_equals_solve_given_the_unconstrained_minimum(lam):
    Gamma = mpc_gamma(lam)
    rng = np.random.default_rng(12)
    general, moves_entry = make_qp_solver("ldp", Gamma, 8), make_qp_solver("ldp", Gamma, 8)
    statuses = set()
    for trial in range(60):
        S, h = torque_rows(rng)
        if trial % 10 == 0:  # upper = lower - 1: infeasible
            h[2:4] = 1.0 - h[:2]
        rows = 4 * (trial % 3)  # 0, 4 or 8 rows
        S, h = S[:rows], h[:rows]
        b = 10 ** rng.uniform(-1, 1) * mpc_b(rng, *Gamma.shape)
        v0 = np.linalg.lstsq(Gamma, b, rcond=None)[0].tolist()
        expected, result = general.solve(b, S, h), moves_entry.solve_moves(v0, as_moves(S, h))
        assert result.status == expected.status and isinstance(result.v, list)
        assert relative_difference(np.array(result.v), expected.v) <= 1e-9
        statuses.add((result.status, result.iterations > 0))
    assert statuses == {("optimal", False), ("optimal", True), ("infeasible", True)}
