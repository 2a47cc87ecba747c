"""The QP contract of eq. (6) (controller_fmu/qp.py): every registered solver on the same QPs vs the daqp package."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from controller_fmu import qp
from controller_fmu.core import ControllerSettings
from controller_fmu.mappings import IDENTITY, MoveConstraints
from controller_fmu.qp import QP_SOLVERS, make_qp_solver, move_rows

sys.path.insert(0, str(Path(__file__).parents[2] / "benchmarks"))
from qp_agreement import (  # noqa: E402
    Agreement,
    box_moves,
    feasible,
    mpc_gamma,
    mpc_v0,
    problems,
    recorded_problems,
    reference_solve,
    relative_difference,
    solvers_for,
    torque_moves,
)
from record_qps import gamma, record, save  # noqa: E402

from controller_fmu.reference import ReferenceGenerator  # noqa: E402

TOL = 1e-6


@pytest.fixture(scope="module")
def mpc():
    """Gamma of the MPC (lambda = 1e-4) and every registered solver for it."""
    Gamma = mpc_gamma(1e-4)
    return Gamma, solvers_for(Gamma)


def assert_agree(Gamma, solvers, v0, moves, status="optimal"):
    v_ref, status_ref = reference_solve(Gamma, v0, moves)
    assert status_ref == status
    for name, solver in solvers.items():
        result = solver.solve(v0, moves)
        assert result.status == status and isinstance(result.v, list), name
        if status == "optimal":
            assert relative_difference(result.v, v_ref) <= TOL, name
            assert feasible(result.v, moves), name
        else:
            assert result.v == v0, name
    return v_ref


def test_the_registry_holds_every_solver_and_the_settings_check_it():
    assert set(QP_SOLVERS) == {"ldp", "cvxpy", "daqp"}
    for name in QP_SOLVERS:
        assert ControllerSettings(solver=name).solver == name
    with pytest.raises(ValueError, match="^solver = 'foo': must be one of ldp, cvxpy, daqp$"):
        ControllerSettings(solver="foo")


def test_few_hundred_random_and_mpc_problems_agree():
    agreement = Agreement(qp.DEFAULT_CVXPY_BACKEND)
    for problem in problems(np.random.default_rng(5), 400, per_gamma=50):
        agreement.check(*problem)
    assert not agreement.failures
    assert set(agreement.counts) == {"random", "mpc", "mpc-inactive", "mpc-degenerate", "mpc-infeasible",
                                     "random-infeasible"}
    assert {statuses[-1] for statuses in agreement.statuses} == {"optimal", "infeasible"}


def test_qps_recorded_from_closed_loops_agree(tmp_path):
    log = []
    for technique in ("variable", "tech1"):
        record(ControllerSettings(technique=technique), ReferenceGenerator.default("square"), 0.5, log)
    path = tmp_path / "qps.npz"
    save(path, gamma(ControllerSettings()), log)
    recorded = list(recorded_problems(path))
    assert [(v0, moves) for _, _, v0, moves in recorded] == log  # the file keeps the contract's data
    agreement = Agreement(qp.DEFAULT_CVXPY_BACKEND)
    ldp = make_qp_solver("ldp", recorded[0][1])
    active = 0
    for problem in recorded:
        agreement.check(*problem)
        active += ldp.solve(*problem[2:]).iterations > 0
    assert not agreement.failures and active >= 10


@pytest.mark.parametrize("lam", [1e-6, 1e-1])
def test_mpc_torque_and_box_constraints_active(lam):
    Gamma = mpc_gamma(lam)
    solvers = solvers_for(Gamma)
    rng = np.random.default_rng(11)
    active = 0
    for constraints in [torque_moves] * 10 + [box_moves] * 5:
        moves = constraints(rng)
        v = assert_agree(Gamma, solvers, mpc_v0(rng, Gamma), moves)
        A, lower, upper = move_rows(moves, 4)
        active += np.isclose(A @ v, lower, rtol=1e-7, atol=1e-9).any() or np.isclose(A @ v, upper, rtol=1e-7).any()
    assert active >= 10


def test_move_rows_places_each_move_on_its_own_rows_and_columns():
    moves = [MoveConstraints(((1.0, 2.0), (3.0, 4.0)), (-1.0, -2.0), (1.0, 2.0)),
             MoveConstraints(((5.0, 6.0), (7.0, 8.0)), (-3.0, -4.0), (3.0, 4.0))]
    A, lower, upper = move_rows(moves, 6)
    expected = np.zeros((4, 6))
    expected[:2, :2], expected[2:, 2:4] = [[1, 2], [3, 4]], [[5, 6], [7, 8]]
    assert np.array_equal(A, expected) and lower == [-1, -2, -3, -4] and upper == [1, 2, 3, 4]


def test_unconstrained_minimum_returned_when_feasible(mpc):
    Gamma, solvers = mpc
    v0 = mpc_v0(np.random.default_rng(2), Gamma)
    moves = [MoveConstraints(IDENTITY, (v0[i] - 1, v0[i + 1] - 1), (v0[i] + 1, v0[i + 1] + 1)) for i in (0, 2)]
    result = solvers["ldp"].solve(v0, moves)
    assert result == (v0, "optimal", 0)
    assert_agree(Gamma, solvers, v0, moves)


def test_no_constraints(mpc):
    Gamma, solvers = mpc
    v0 = mpc_v0(np.random.default_rng(3), Gamma)
    for solver in solvers.values():
        result = solver.solve(v0, [])
        assert result.status == "optimal" and result.v == pytest.approx(v0, rel=1e-9)


def test_active_bound_is_met_exactly(mpc):
    Gamma, solvers = mpc
    v0 = mpc_v0(np.random.default_rng(4), Gamma)
    moves = [MoveConstraints(IDENTITY, (v0[0] + 5.0, v0[1] - 1e3), (v0[0] + 1e3, v0[1] + 1e3))]
    for solver in solvers.values():
        assert solver.solve(v0, moves).v[0] == pytest.approx(v0[0] + 5.0, rel=1e-8)


@pytest.mark.parametrize("kind", ["duplicate", "parallel", "equality"])
def test_degenerate_rows(mpc, kind):
    Gamma, solvers = mpc
    rng = np.random.default_rng(6)
    for _ in range(5):
        (M, lower, upper), second = torque_moves(rng)
        if kind == "duplicate":
            first = MoveConstraints((M[0], M[0]), (lower[0],) * 2, (upper[0],) * 2)
        elif kind == "parallel":   # 3 M[0] v with a tighter upper bound
            first = MoveConstraints((M[0], tuple(3 * m for m in M[0])), (lower[0], 3 * lower[0]),
                                    (upper[0], 3 * upper[0] - 10.0))
        else:                      # M[0] v = lower[0]
            first = MoveConstraints(M, lower, (lower[0], upper[1]))
        assert_agree(Gamma, solvers, mpc_v0(rng, Gamma), [first, second])


def test_infeasible_detected_by_all(mpc):
    Gamma, solvers = mpc
    rng = np.random.default_rng(8)
    empty = [MoveConstraints(IDENTITY, (1.0, -1.0), (0.0, 1.0))]                       # 1 <= v1 <= 0
    assert_agree(Gamma, solvers, mpc_v0(rng, Gamma), empty, status="infeasible")
    (M, lower, upper), second = torque_moves(rng)
    disjoint = MoveConstraints((M[0], tuple(2 * m for m in M[0])), (lower[0], 2 * upper[0] + 2.0),
                               (upper[0], 2 * upper[0] + 4.0))                            # M[0] v <= u and >= u + 1
    assert_agree(Gamma, solvers, mpc_v0(rng, Gamma), [second, disjoint], status="infeasible")


def test_bad_numbers_give_error_not_exception(mpc):
    Gamma, solvers = mpc
    box = MoveConstraints(IDENTITY, (-1.0, -1.0), (1.0, 1.0))
    for name, solver in solvers.items():
        assert solver.solve([math.nan] * 4, [box]).status == "error", name
        assert solver.solve([5.0] * 4, [box._replace(lower=(-1.0, math.nan))]).status == "error", name


def test_nnls_iteration_cap_gives_error(monkeypatch):
    Gamma = mpc_gamma(1e-4)
    rng = np.random.default_rng(9)
    moves = torque_moves(rng)
    v0 = (10 * np.array(mpc_v0(rng, Gamma))).tolist()
    assert make_qp_solver("ldp", Gamma).solve(v0, moves).iterations > 0
    real = qp.nnls_gram
    monkeypatch.setattr(qp, "nnls_gram", lambda *args, **kwargs: real(*args, **kwargs, max_iter=0))
    assert make_qp_solver("ldp", Gamma).solve(v0, moves) == (v0, "error", 0)


def test_warm_start_gives_the_same_solution():
    """The ldp solver starts its NNLS from the previous active set: a wrong guess must not matter."""
    Gamma = mpc_gamma(1e-4)
    rng = np.random.default_rng(10)
    warm = make_qp_solver("ldp", Gamma)
    for _ in range(50):
        moves, v0 = torque_moves(rng), mpc_v0(rng, Gamma)
        cold = make_qp_solver("ldp", Gamma).solve(v0, moves)
        result = warm.solve(v0, moves)
        assert result.status == cold.status
        assert relative_difference(result.v, cold.v) <= 1e-9


def test_resolving_an_identical_qp_takes_one_passive_set_solve():
    """The warm start is used: the previous active set is the answer, so the NNLS solves once and stops."""
    Gamma = mpc_gamma(1e-4)
    rng = np.random.default_rng(13)
    solver = make_qp_solver("ldp", Gamma)
    first = None
    while first is None or first.iterations < 2:
        moves, v0 = torque_moves(rng), (10 * np.array(mpc_v0(rng, Gamma))).tolist()
        first = make_qp_solver("ldp", Gamma).solve(v0, moves)
    solver.solve(v0, moves)
    again = solver.solve(v0, moves)
    assert again.iterations == 1 and again.status == first.status == "optimal"
    assert relative_difference(again.v, first.v) <= 1e-12


def test_bad_shapes_are_value_errors_naming_the_argument(mpc):
    _, solvers = mpc
    box = MoveConstraints(IDENTITY, (-1.0, -1.0), (1.0, 1.0))
    for solver in solvers.values():
        with pytest.raises(ValueError, match="^moves: 3, more than the n / 2 = 2 moves of v$"):
            solver.solve([0.0] * 4, [box] * 3)
        with pytest.raises(ValueError, match="^v0: 3 entries, must be n = 4$"):
            solver.solve([0.0] * 3, [box])
    with pytest.raises(ValueError, match="^Gamma: 3 columns, must be two per move$"):
        make_qp_solver("ldp", np.eye(3))


def test_unknown_names_and_backends_raise_value_error_naming_the_setting():
    Gamma = mpc_gamma(1e-2)
    with pytest.raises(ValueError, match="^solver = 'foo': must be one of ldp, cvxpy, daqp$"):
        make_qp_solver("foo", Gamma)
    with pytest.raises(ValueError, match="^backend = 'GUROBI': must be one of the installed cvxpy backends .*DAQP"):
        make_qp_solver("cvxpy", Gamma, backend="GUROBI")
    for name in ("ldp", "daqp"):
        with pytest.raises(ValueError, match=f"^backend = 'DAQP': only the cvxpy solver has a backend, not {name}$"):
            make_qp_solver(name, Gamma, backend="DAQP")


@pytest.mark.parametrize("backend", ["DAQP", "OSQP"])
def test_cvxpy_fast_path_equals_plain_solve_and_ldp(backend):
    """The parametric-program path (DAQP called directly; OSQP through its cvxpy interface) against
    problem.solve() and ldp, on MPC problems with active, inactive and infeasible constraints."""
    Gamma = mpc_gamma(1e-4)
    fast = qp.CvxpySolver(Gamma, backend)
    slow = qp.CvxpySolver(Gamma, backend, fast_path=False)
    ldp = make_qp_solver("ldp", Gamma)
    assert fast.fast_path and fast.fallback_reason is None and not slow.fast_path
    seen = set()
    for category, G, v0, moves in problems(np.random.default_rng(7), 200, per_gamma=200, lambdas=(1e-4,)):
        if not category.startswith("mpc"):
            continue
        a, b, c = fast.solve(v0, moves), slow.solve(v0, moves), ldp.solve(v0, moves)
        assert a.status == b.status == c.status, category
        seen.add(a.status)
        if a.status == "optimal":
            assert relative_difference(a.v, c.v) <= TOL and relative_difference(a.v, b.v) <= TOL
        else:
            assert a.v == v0
    assert seen == {"optimal", "infeasible"}


def test_cvxpy_without_a_fast_path_says_so_once_and_solves(mpc):
    Gamma, _ = mpc
    messages = []
    solver = qp.CvxpySolver(Gamma, "CLARABEL", logger=messages.append)  # a conic backend: no QP data
    assert not solver.fast_path and len(messages) == 1 and "fast path unavailable" in messages[0]
    v0 = mpc_v0(np.random.default_rng(3), Gamma)
    assert_agree(Gamma, {"cvxpy": solver}, v0, torque_moves(np.random.default_rng(4)))
    assert len(messages) == 1
