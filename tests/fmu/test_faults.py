"""Faults inside the controller and hostile inputs: the torque sent stays finite and within the limits.

Fault injection replaces the controller's QP solver by one that raises, returns NaN, returns a point
outside its constraints, or runs past the step's time budget; the controller must send the safe torque,
say why, and recover when the fault stops. The property-based test drives every technique, mapping, tail
and solver with states far from the reference, high speeds and tunings at the edges of their ranges.
"""
import functools
import math
import time
import warnings

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from controller_fmu.core import MAPPINGS, TAILS, TECHNIQUES, ControllerSettings, FlMpcController, Status
from controller_fmu.mappings import torque_excess
from controller_fmu.qp import QpResult
from orchestrator.cosim.instance import FmuInstance
from orchestrator.errors import FmuStepRefused
from orchestrator.registry import CONTROLLER, PLANT

X, FAR = (0.3, 0.0, -0.2, 0.0), (1.5, -1.0)  # a reference far enough to need the constraints


class FaultySolver:
    """Stands in for the controller's solver: the fault while `faulty`, the real answer otherwise."""

    def __init__(self, solver, fault):
        self.solver, self.fault, self.faulty = solver, fault, True

    def solve(self, v0, moves):
        result = self.solver.solve(v0, moves)
        if not self.faulty:
            return result
        return self.fault(result, moves)

    def state(self):
        return self.solver.state()


def raises(result, moves):
    raise RuntimeError("solver bug")


def returns_nan(result, moves):
    return QpResult([math.nan] * len(result.v), "optimal", 1)


def violates(result, moves):
    return QpResult([1e6] * len(result.v), "optimal", 1)  # far outside any torque polytope


# The time budget (wall time): 0.1 s, so that the recovered step, about 20 us of work, cannot overrun it when the
# process is descheduled on a loaded machine (1 ms did, under a load of 11 on 2 cores).
BUDGET_US = 1e5


def is_slow(result, moves):
    time.sleep(BUDGET_US * 2e-6)  # twice the budget
    return result


FAULTS = {"raises": (raises, Status.FALLBACK, "raised RuntimeError: solver bug"),
          "nan": (returns_nan, Status.FALLBACK, "non-finite move"),
          "violates": (violates, Status.FALLBACK, "move 1 violates its constraints"),
          "slow": (is_slow, Status.OVERTIME, f"longer than max_step_time_us = {BUDGET_US:g}")}


@pytest.mark.parametrize("fault", FAULTS)
def test_a_faulty_solver_gives_the_safe_torque_and_the_controller_recovers(fault):
    inject, status, reason = FAULTS[fault]
    controller = FlMpcController(ControllerSettings(max_step_time_us=BUDGET_US))
    reference = FlMpcController(ControllerSettings())  # the same controller, no fault
    controller._solver = FaultySolver(controller._solver, inject)
    out = controller.step(X, FAR)
    assert out.status == status and reason in out.reason
    safe_alpha = reference._linearize(X)[1]
    assert out.tau == pytest.approx(tuple(min(max(a, lo), hi) for a, lo, hi in
                                          zip(safe_alpha, (-200, -100), (200, 100))), abs=1e-12)
    controller._solver.faulty = False
    recovered = controller.step(X, FAR)
    assert recovered.status == Status.OK and recovered.reason == ""
    assert recovered.tau == pytest.approx(reference.step(X, FAR).tau, abs=1e-9)


def test_the_controller_fmu_logs_a_fault_once_and_its_end_once(fmu_dir):
    """Through the FMU: a NaN state for 5 samples, then a good one: one warning, one recovery line."""
    with FmuInstance(fmu_dir / CONTROLLER.fmu, "controller") as fmu:
        fmu.set("r[1]", 1.0)
        fmu.initialize()
        for k in range(8):
            fmu.set("q[1]", math.nan if 1 <= k <= 5 else 0.1)
            fmu.do_step(k * 0.01, 0.01)
            assert abs(fmu.get("tau[1]")) <= 200 and abs(fmu.get("tau[2]")) <= 100
            assert fmu.get("status") == (Status.BAD_INPUT if 1 <= k <= 5 else Status.OK)
        logged = [m for _, status, m in fmu.log.messages if "safe torque sent" in m or "recovered" in m]
    assert len(logged) == 2, logged
    assert "t = 0.01 s: safe torque sent (status 3): non-finite state" in logged[0]
    assert "t = 0.06 s: recovered" in logged[1]


# -- the plant FMU's bad steps --------------------------------------------------------------------

@pytest.mark.parametrize("h, text", [(-0.01, "-0.01"), (0.0, "0.0"), (math.nan, "nan"), (math.inf, "inf")])
def test_plant_refuses_a_step_that_is_not_a_finite_positive_size(fmu_dir, h, text):
    with FmuInstance(fmu_dir / PLANT.fmu, "plant") as fmu:
        fmu.set("q_start[1]", 0.4)
        fmu.initialize()
        with pytest.raises(FmuStepRefused, match=f"communication step size {text} must be a finite number > 0"):
            fmu.do_step(0.0, h)
        assert fmu.get("q[1]") == 0.4 and fmu.get("status") == 1


def test_plant_blow_up_says_what_diverged(fmu_dir):
    with FmuInstance(fmu_dir / PLANT.fmu, "plant") as fmu:
        fmu.set("saturate", False)
        fmu.initialize()
        fmu.set("tau[1]", 1e308)
        with pytest.raises(FmuStepRefused, match=r"the arm's state diverged over the step .*saturate is false"):
            fmu.do_step(0.0, 0.01)
        assert fmu.get("q[1]") == 0.0


def test_invalid_parameters_show_in_the_status_output(fmu_dir):
    """FMPy's simulate_fmu does not raise on a failed initialization (pythonfmu returns fmi2OK from
    fmi2ExitInitializationMode): the `status` outputs say -1."""
    from fmpy import simulate_fmu
    for name, parameters in ((PLANT.fmu, {"m1": -1.0}), (CONTROLLER.fmu, {"N2": 1})):
        result = simulate_fmu(str(fmu_dir / name), start_values=parameters, stop_time=0.05, output_interval=0.01)
        assert list(result["status"]) == [-1] * len(result)


# -- property-based: hostile states and edge tunings ----------------------------------------------

TUNINGS = (dict(), dict(lambda_=1e-9), dict(lambda_=10.0), dict(N1=1, N2=2, Nu=1), dict(N2=60, Nu=10),
           dict(Ts=0.001), dict(Ts=0.1), dict(tau_min=(-1.0, -0.5), tau_max=(1.0, 0.5)),
           dict(delay_compensation=True))
SOLVERS = ("ldp", "ldp compiled", "daqp", "cvxpy")  # ldp compiled: native/step_native.c, as the FMU runs


@functools.lru_cache(maxsize=None)
def controller_for(technique, mapping, tail, solver, tuning, library):
    """library: the compiled one for "ldp compiled" (None without a C compiler: then the Python step)."""
    compiled = solver == "ldp compiled" and library is not None
    controller = FlMpcController(ControllerSettings(technique=technique, mapping=mapping, tail=tail,
                                                    solver=solver.split()[0], **TUNINGS[tuning]),
                                 native=library if compiled else None)
    assert controller.native == compiled
    return controller


angle = st.floats(-1e3, 1e3, allow_nan=False)
speed = st.one_of(st.floats(-1e3, 1e3, allow_nan=False), st.sampled_from([1e6, -1e8, 1e150]))


@settings(max_examples=int(__import__("os").environ.get("FAULT_EXAMPLES", 10_000)), deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(technique=st.sampled_from(TECHNIQUES), mapping=st.sampled_from(MAPPINGS), tail=st.sampled_from(TAILS),
       solver=st.sampled_from(SOLVERS), tuning=st.integers(0, len(TUNINGS) - 1),
       x=st.tuples(angle, speed, angle, speed), reference=st.tuples(angle, angle), steps=st.integers(1, 3))
def test_torque_sent_is_finite_and_within_the_limits_whatever_the_state(library_or_none, technique, mapping, tail,
                                                                         solver, tuning, x, reference, steps):
    controller = controller_for(technique, mapping, tail, solver if tuning != 6 or solver != "cvxpy" else "ldp",
                                tuning, library_or_none)
    controller.reset()
    s = controller.settings
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy RuntimeWarning may escape either
        for _ in range(steps):
            out = controller.step(x, reference)
    assert all(map(math.isfinite, out.tau))
    assert all(lo <= t <= hi for t, lo, hi in zip(out.tau, s.tau_min, s.tau_max)), out
    if mapping == "exact" and technique != "unconstrained":
        assert torque_excess(out.tau_mpc, s.tau_min, s.tau_max) <= 1e-9, out


# -- property-based: any sequence of FMI calls, FMU states (saved, serialized, corrupted) and hostile inputs -----

HOSTILE_VALUES = (math.nan, math.inf, -math.inf, 1e308, -1e308, 2 ** 70, "1.0", True, None, [], {})
CONTROLLER_SETUPS = tuple(dict(technique=t, mapping=m, tail=tail, solver=solver)
                          for t, m, tail, solver in (("variable", "exact", "zero", "ldp"), ("tech1", "box", "hold", "ldp"),
                                                     ("variable", "decoupled", "hold", "daqp"),
                                                     ("unconstrained", "exact", "zero", "ldp")))


@functools.lru_cache(maxsize=None)
def controller_slave(setup: int):
    """An initialized controller slave (the Python object pythonfmu's C++ calls) and its start state."""
    from controller_fmu.flmpc_controller_slave import FLMPCController
    slave = FLMPCController(instance_name="hostile", resources="/tmp", visible=False)
    slave.parameters.update(CONTROLLER_SETUPS[setup])
    slave.exit_initialization_mode()
    assert slave.initialization_error is None
    return slave, slave._get_fmu_state()


def leaves(tree, path=()):
    """The paths to every scalar of a state's JSON."""
    if isinstance(tree, dict):
        return [p for key, value in tree.items() for p in leaves(value, path + (key,))]
    if isinstance(tree, list):
        return [p for i, value in enumerate(tree) for p in leaves(value, path + (i,))]
    return [path]


def with_leaf(tree, path, value):
    import copy
    tree = copy.deepcopy(tree)
    inner = tree
    for key in path[:-1]:
        inner = inner[key]
    inner[path[-1]] = value
    return tree


number = st.one_of(st.floats(-1e3, 1e3), st.sampled_from([math.nan, math.inf, -math.inf, 1e150, -1e300]))
action = st.one_of(
    st.tuples(st.just("input"), st.sampled_from(["q[1]", "qd[1]", "q[2]", "qd[2]", "r[1]", "r[2]"]), number),
    st.tuples(st.just("step"), st.integers(1, 3)),
    st.tuples(st.just("lost sensor"), st.sampled_from([math.nan, math.inf])),  # the safe torque's last-torque path
    st.tuples(st.just("get")), st.tuples(st.just("bytes")),
    st.tuples(st.just("set"), st.integers(0, 10)),
    st.tuples(st.just("corrupt"), st.integers(0, 10), st.integers(0, 10 ** 6), st.integers(0, 10 ** 6),
              st.sampled_from(HOSTILE_VALUES)),
    st.tuples(st.just("garbage"), st.binary(max_size=40)))


@settings(max_examples=int(__import__("os").environ.get("STATE_EXAMPLES", 400)), deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(setup=st.integers(0, len(CONTROLLER_SETUPS) - 1), actions=st.lists(action, min_size=1, max_size=25))
def test_torque_sent_is_finite_and_within_the_limits_after_any_sequence_of_fmi_calls(setup, actions):
    """The controller slave through the methods pythonfmu calls (set_real, do_step, _get/_set_fmu_state,
    _fmu_state_to/from_bytes): after every call the torque output is finite and within the limits; a state the
    FMU saved is always accepted back, from the object or its bytes."""
    slave, start = controller_slave(setup)
    slave.log_queue.clear()  # pythonfmu's C++ side empties it after each call
    slave._set_fmu_state(start)
    refs = {v.name: v.value_reference for v in slave.vars.values()}
    tau_refs = [refs["tau[1]"], refs["tau[2]"]]
    limits = list(zip(slave.controller.settings.tau_min, slave.controller.settings.tau_max))
    saved, t = [(start, 0.0)], 0.0  # each state with its time: a host restores both
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for kind, *args in actions:
            if kind == "input":
                slave.set_real([refs[args[0]]], [args[1]])
            elif kind == "step":
                for _ in range(args[0]):
                    slave.do_step(t, 0.01)
                    t += 0.01
            elif kind == "lost sensor":  # a non-finite measured state, one step
                slave.set_real([refs[name] for name in ("q[1]", "qd[1]", "q[2]", "qd[2]")], [args[0]] * 4)
                slave.do_step(t, 0.01)
                t += 0.01
            elif kind == "get":
                saved.append((slave._get_fmu_state(), t))
            elif kind == "bytes":
                state, at = saved[-1]
                saved.append((slave._fmu_state_from_bytes(slave._fmu_state_to_bytes(state)), at))
            elif kind == "set":
                state, t = saved[args[0] % len(saved)]
                slave._set_fmu_state(state)
                assert slave.state_error is None, slave.state_error  # its own states are always accepted
            elif kind == "corrupt":  # a field of one container (inputs, outputs, last_tau, parameters, ...)
                state, t = saved[args[0] % len(saved)]
                containers = sorted({path[:-1] for path in leaves(state)}, key=str)
                paths = [path for path in leaves(state) if path[:-1] == containers[args[1] % len(containers)]]
                slave._set_fmu_state(with_leaf(state, paths[args[2] % len(paths)], args[3]))
            else:
                slave._set_fmu_state(slave._fmu_state_from_bytes(args[0]))
            tau = slave.get_real(tau_refs)
            assert all(math.isfinite(v) and lo <= v <= hi for v, (lo, hi) in zip(tau, limits)), (kind, tau)
            assert slave.get_integer([refs["status"]])[0] in range(-2, 5)
