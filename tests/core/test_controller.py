"""FlMpcController: settings validation, the techniques' constraints (13)-(16), relaxation, safe torque."""
import math
from dataclasses import replace

import numpy as np
import pytest

from controller_fmu.core import ControllerSettings, FlMpcController, Status
from controller_fmu.mappings import MAPPING_FUNCTIONS, torque
from controller_fmu.prediction import discrete_double_integrator, prediction_matrices
from controller_fmu.qp import QpResult
from plant_fmu.model import ArmParameters, linearizing_terms
from plant_fmu.plant import Plant, PlantSettings

X = (0.3, 1.5, -0.6, -2.0)
FAR = (2.0, 1.0)  # a reference far away: the MPC wants more than the limits give
C = ArmParameters().coefficients()
LB, UB = (-200.0, -100.0), (200.0, 100.0)


class RecordingSolver:
    """Wraps the controller's QP solver: records (v0, moves); optionally reports some problems infeasible."""

    def __init__(self, solver, infeasible_above_moves=None, status=None):
        self.solver, self.calls = solver, []
        self.infeasible_above_moves, self.status = infeasible_above_moves, status

    def solve(self, v0, moves):
        self.calls.append((list(v0), list(moves)))
        if self.status is not None:
            return QpResult([0.0] * len(v0), self.status, 0)
        if self.infeasible_above_moves is not None and len(moves) > self.infeasible_above_moves:
            return QpResult([0.0] * len(v0), "infeasible", 0)
        return self.solver.solve(v0, moves)


def recording(settings=ControllerSettings(), **options):
    controller = FlMpcController(settings)
    controller._solver = RecordingSolver(controller._solver, **options)
    return controller, controller._solver


def assert_move_at(move, x, mapping="exact"):
    """The move's constraints are the mapping's at state x (eq. 10, 12 or the exact polytope)."""
    expected = MAPPING_FUNCTIONS[mapping](*linearizing_terms(C, x), LB, UB)
    for got, want in zip(move, expected):
        assert np.allclose(got, want, rtol=1e-12)


# -- settings --------------------------------------------------------------------------------------

@pytest.mark.parametrize("changes, message", [
    ({"N1": 0}, "N1 = 0: must be >= 1"),
    ({"N1": 5, "N2": 4}, "N2 = 4: must be >= N1 = 5"),
    ({"Nu": 0}, "Nu = 0: must be >= 1"),
    ({"Nu": 12, "N2": 10}, "Nu = 12: must be <= N2 = 10"),
    ({"N2": 2.5}, "N2 = 2.5: must be an integer"),
    ({"lambda_": -1e-3}, "lambda = -0.001: must be >= 0"),
    ({"lambda_": math.nan}, "lambda = nan: must be a finite number"),
    ({"Ts": 0.0}, "Ts = 0.0: must be >= 0.0001 and <= 1"),
    ({"Ts": -0.01}, "Ts = -0.01: must be >= 0.0001 and <= 1"),
    ({"Ts": math.inf}, "Ts = inf: must be a finite number"),
    ({"tau_min": (-200.0, 100.0)}, r"tau_min\[2\] = 100.0: must be < tau_max\[2\] = 100.0"),
    ({"tau_max": (-300.0, 100.0)}, r"tau_min\[1\] = -200.0: must be < tau_max\[1\] = -300.0"),
    ({"tau_max": (200.0, math.inf)}, r"tau_max\[2\] = inf: must be a finite number"),
    ({"tau_min": (-200.0,)}, "tau_min = .*: must be two values"),
    ({"technique": "foo"}, "technique = 'foo': must be one of unconstrained, tech1, tech2, variable"),
    ({"mapping": "foo"}, "mapping = 'foo': must be one of box, decoupled, exact"),
    ({"solver": "foo"}, "solver = 'foo': must be one of ldp, cvxpy, daqp"),
    ({"tail": "foo"}, "tail = 'foo': must be one of zero, hold"),
    ({"arm": "Table 1"}, "arm = 'Table 1': must be an ArmParameters"),
    ({"delay_compensation": 1}, "delay_compensation = 1: must be true or false"),
    ({"lambda_": 0.0, "N1": 20, "N2": 20}, "lambda = 0: needs N2 - N1 \\+ 1 >= Nu"),
])
def test_invalid_settings_are_refused_naming_the_setting(changes, message):
    with pytest.raises(ValueError, match=f"^{message}"):
        ControllerSettings(**changes)


def test_defaults_are_the_documented_ones():
    s = ControllerSettings()
    assert (s.Ts, s.N1, s.N2, s.Nu, s.lambda_, s.tail) == (0.01, 2, 20, 2, 1e-4, "zero")
    assert (s.technique, s.mapping, s.solver, s.delay_compensation) == ("variable", "exact", "ldp", False)


def test_bad_backend_is_refused_when_the_controller_is_built():
    with pytest.raises(ValueError, match="backend"):
        FlMpcController(ControllerSettings(backend="CLARABEL"))  # ldp has no backend


# -- the techniques' constraints ---------------------------------------------------------------------

def test_tech2_constrains_only_the_first_move():
    controller, solver = recording(ControllerSettings(technique="tech2"))
    controller.step(X, FAR)
    v0, moves = solver.calls[0]
    assert len(v0) == 4 and len(moves) == 1
    assert_move_at(moves[0], X)


def test_tech1_holds_the_first_moves_constraints_over_the_control_horizon():
    controller, solver = recording(ControllerSettings(technique="tech1", Nu=3))
    controller.step(X, FAR)
    v0, moves = solver.calls[0]
    assert len(v0) == 6 and len(moves) == 3
    for move in moves:
        assert_move_at(move, X)


@pytest.mark.parametrize("mapping", ["exact", "box"])
def test_variable_constrains_move_j_at_the_state_predicted_with_the_previous_moves(mapping):
    s = ControllerSettings(technique="variable", Nu=3, mapping=mapping)
    controller, solver = recording(s)
    controller.step(X, FAR)
    previous = np.reshape(solver.solver.solve(*solver.calls[0]).v, (3, 2))  # v(k-1|k-1), v(k|k-1), v(k+1|k-1)
    x = (0.35, 1.2, -0.65, -1.0)
    controller.step(x, FAR)
    _, moves = solver.calls[1]
    Ad, Bd, _ = discrete_double_integrator(s.Ts)
    z = np.array([x[0], x[2], x[1], x[3]])  # eq. (19)
    for j in range(3):  # eq. (15): z(k+j|k) = Ad z(k+j-1|k) + Bd v(k+j-1|k-1); eq. (16): x = Ts^-1(z)
        assert_move_at(moves[j], (z[0], z[2], z[1], z[3]), mapping)
        if j < 2:
            z = Ad @ z + Bd @ previous[j + 1]
    assert not np.allclose(moves[1].lower, MAPPING_FUNCTIONS[mapping](*linearizing_terms(C, x), LB, UB).lower)


def test_the_qp_gets_the_unconstrained_minimum_of_eq_6():
    """v0 = argmin ||Gamma v - b||, b = [r - F z; 0], computed here by least squares from the prediction matrices."""
    s = ControllerSettings(tail="hold")
    controller, solver = recording(s)
    controller.step(X, FAR)
    F, H = prediction_matrices(s.Ts, s.N1, s.N2, s.Nu, s.tail)
    Gamma = np.vstack([H, math.sqrt(s.lambda_) * np.eye(4)])
    z = np.array([X[0], X[2], X[1], X[3]])
    b = np.concatenate([np.tile(FAR, s.N2 - s.N1 + 1) - F @ z, np.zeros(4)])
    assert np.allclose(solver.calls[0][0], np.linalg.lstsq(Gamma, b, rcond=None)[0], rtol=1e-9)


def test_unconstrained_has_no_constraints_and_saturates():
    controller, solver = recording(ControllerSettings(technique="unconstrained"))
    out = controller.step(X, FAR)
    assert solver.calls[0][1] == []
    assert out.v_lb == (-math.inf, -math.inf) and out.v_ub == (math.inf, math.inf)
    assert out.violation > 0 and out.violation == max(
        max(lo - t, t - hi) for t, lo, hi in zip(out.tau_mpc, LB, UB))
    assert out.tau == tuple(min(max(t, lo), hi) for t, lo, hi in zip(out.tau_mpc, LB, UB))


@pytest.mark.parametrize("technique", ["tech1", "tech2", "variable"])
def test_exact_mapping_keeps_the_asked_torque_within_the_limits(technique):
    out = FlMpcController(ControllerSettings(technique=technique)).step(X, FAR)
    assert out.status == Status.OK and out.violation < 1e-6
    assert out.tau == pytest.approx(out.tau_mpc, abs=1e-6)
    assert any(math.isclose(abs(t), hi, rel_tol=1e-9) for t, hi in zip(out.tau, UB))  # pushed to a limit
    beta, alpha = linearizing_terms(C, X)
    assert out.tau_mpc == pytest.approx(torque(beta, alpha, out.v), abs=1e-9)
    assert all(lo - 1e-9 <= v <= hi + 1e-9 for v, lo, hi in zip(out.v, out.v_lb, out.v_ub))


# -- relaxation and failures -------------------------------------------------------------------------

def test_infeasible_drops_the_last_moves_constraints_first():
    controller, solver = recording(ControllerSettings(Nu=3), infeasible_above_moves=1)
    out = controller.step(X, FAR)
    assert [len(moves) for _, moves in solver.calls] == [3, 2, 1]
    assert solver.calls[2][1] == solver.calls[0][1][:1]  # the first move's constraints kept
    assert out.status == Status.RELAXED and out.n_dropped == 2 and out.violation < 1e-6


def test_the_first_moves_constraints_are_never_dropped_infeasible_alone_is_the_safe_torque():
    controller, solver = recording(ControllerSettings(), infeasible_above_moves=0)
    out = controller.step(X, FAR)
    assert [len(moves) for _, moves in solver.calls] == [2, 1]
    assert out.status == Status.FALLBACK and "only the first move constrained" in out.reason
    assert out.v_lb == (-math.inf, -math.inf) and out.tau == pytest.approx(safe_torque(X), abs=1e-12)


def safe_torque(x):
    alpha = linearizing_terms(C, x)[1]
    return tuple(min(max(a, lo), hi) for a, lo, hi in zip(alpha, LB, UB))


@pytest.mark.parametrize("status", ["error", "infeasible"])
def test_qp_failure_sends_the_safe_torque(status):
    controller, _ = recording(status=status)
    x = (1.2, 6.0, -0.5, 9.0)  # Coriolis large enough that the clip matters
    out = controller.step(x, FAR)
    assert out.status == Status.FALLBACK and out.tau == safe_torque(x) == out.tau_mpc
    assert out.v == (0.0, 0.0) and out.violation == 0.0


@pytest.mark.parametrize("x, reference", [
    ((math.nan, 0.0, 0.0, 0.0), FAR), ((0.0, math.inf, 0.0, 0.0), FAR), ((0.0, 0.0, 0.0, -math.inf), FAR),
    (X, (math.nan, 0.0)), (X, (0.0, math.inf)), (X, np.vstack([np.zeros((19, 2)), [[0.0, math.nan]]])),
])
def test_bad_input_sends_a_safe_torque_without_raising(x, reference):
    controller = FlMpcController()
    first = controller.step(X, FAR)
    out = controller.step(x, reference)
    assert out.status == Status.BAD_INPUT
    assert all(lo <= t <= hi and math.isfinite(t) for t, lo, hi in zip(out.tau, LB, UB))
    finite_state = all(math.isfinite(v) for v in x)
    assert out.tau == (safe_torque(x) if finite_state else first.tau)  # else: the last torque sent
    assert controller.step(X, FAR).status == Status.OK  # and it goes on


def test_bad_input_before_any_step_sends_zero_torque():
    assert FlMpcController().step((math.nan,) * 4, FAR).tau == (0.0, 0.0)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_huge_state_is_numerical_trouble_not_an_exception():
    out = FlMpcController().step((0.1, 1e200, 0.2, 1e200), FAR)
    assert out.status in (Status.FALLBACK, Status.BAD_INPUT)
    assert all(lo <= t <= hi for t, lo, hi in zip(out.tau, LB, UB))


def test_reference_of_the_wrong_shape_is_a_usage_error():
    with pytest.raises(ValueError, match=r"reference of shape \(3,\)"):
        FlMpcController().step(X, (1.0, 2.0, 3.0))


# -- reference, delay compensation, reset, solvers -------------------------------------------------------

def test_held_reference_equals_a_constant_preview():
    held = FlMpcController().step(X, FAR)
    previewed = FlMpcController().step(X, np.tile(FAR, (20, 1)))
    assert held == previewed


def test_preview_rows_before_N1_are_not_used():
    preview = np.tile(FAR, (20, 1))
    changed = preview.copy()
    changed[0] = (-5.0, 5.0)  # r(k+1): N1 = 2, so not in the cost
    assert FlMpcController().step(X, preview) == FlMpcController().step(X, changed)


def test_delay_compensation_controls_the_state_predicted_from_the_torque_sent():
    s = ControllerSettings(delay_compensation=True)
    compensated = FlMpcController(s)
    first = compensated.step(X, FAR)  # predicts from tau = 0 (nothing sent yet)
    x1 = (0.31, 1.4, -0.62, -1.9)
    out = compensated.step(x1, FAR)
    plant = Plant(s.arm, PlantSettings.from_state(x1, saturate=False))
    predicted = plant.step(*first.tau, s.Ts)
    plain = FlMpcController(replace(s, delay_compensation=False))
    plain.step(Plant(s.arm, PlantSettings.from_state(X, saturate=False)).step(0.0, 0.0, s.Ts), FAR)  # the same previous moves
    assert out == plain.step(predicted, FAR)


def test_reset_forgets_the_previous_moves_and_torque():
    controller = FlMpcController()
    first = controller.step(X, FAR)
    controller.step((0.5, 0.0, 0.1, 0.0), (0.0, 0.0))
    controller.reset()
    assert controller.step(X, FAR) == first


def test_outputs_are_immutable():
    out = FlMpcController().step(X, FAR)
    with pytest.raises(AttributeError):
        out.tau = (0.0, 0.0)
    result = FlMpcController()._solver.solve([0.0] * 4, [])
    with pytest.raises(AttributeError):
        result.status = "error"


def test_cvxpy_solver_gives_the_same_step_as_ldp():
    ldp = FlMpcController(ControllerSettings()).step(X, FAR)
    cvx = FlMpcController(ControllerSettings(solver="cvxpy")).step(X, FAR)
    assert cvx.status == ldp.status == Status.OK
    assert cvx.tau == pytest.approx(ldp.tau, abs=1e-4) and cvx.v == pytest.approx(ldp.v, abs=1e-5)


@pytest.mark.parametrize("settings", [ControllerSettings(), ControllerSettings(technique="tech1", mapping="box"),
                                      ControllerSettings(Nu=3, tail="hold"),
                                      ControllerSettings(delay_compensation=True)])
def test_daqp_solver_gives_the_same_closed_loop_as_ldp(settings):
    """The ldp solver (SVD + LDP/NNLS) against DAQP through the same contract, over a closed loop."""
    ldp, daqp = FlMpcController(settings), FlMpcController(replace(settings, solver="daqp"))
    plant = Plant(settings.arm, PlantSettings.from_state(X))
    for k in range(150):
        reference = FAR if k < 100 else (-0.5, 0.3)
        out, expected = ldp.step(plant.x, reference), daqp.step(plant.x, reference)
        assert (out.status, out.n_dropped) == (expected.status, expected.n_dropped)
        for name in ("tau", "tau_mpc", "v", "v_lb", "v_ub"):
            assert getattr(out, name) == pytest.approx(getattr(expected, name), rel=1e-7, abs=1e-7), name
        plant.step(*out.tau, settings.Ts)
