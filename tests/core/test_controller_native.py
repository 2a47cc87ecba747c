"""The controller's compiled step (native/step_native.c) against the pure-Python step, the reference.

How far apart the two may be (Bound). They do the same floating-point operations in the same order, except the
products numpy hands to BLAS (v0 = [K, -K F] [r; z], W A^T, A W A^T) and the libm functions: BLAS sums in
another order, with fused multiply-adds, chosen per CPU (OpenBLAS's DYNAMIC_ARCH). A sum of n products in any
order is within n eps sum_j |a_j b_j| of the exact sum (Higham, Accuracy and Stability, eq. (3.5)), so the two
v0 differ by at most 2 n eps s, s = max_i sum_j |[K, -K F]_ij| |[r; z]_j|: where the prediction's terms cancel
(small lambda, short horizons) s is much larger than |v0|. The LDP then projects v0 onto the moves' constraints
in the metric Gamma^T Gamma, a non-expansive map in that metric, which amplifies a difference by at most
cond(Gamma) in the plain norm; its correction v - v0 = W S^T mu is itself a sum of products of scale
|v - v0|. Hence, per step,

    |v_python - v_compiled| <= 2 n eps cond(Gamma) (s + |v - v0|_inf),   n = max(2 (N2 - N1 + 1) + 4, 4 Nu),

the torques within ||beta||_inf = max(H11, H22) + |H12| times that (tau = beta v + alpha), the first move's
bounds within it plus 4 eps |bound| (libm's hypot, sin, cos against Python's). On the default settings
(cond(Gamma) = 1.2, s ~ 300 |v|) this is ~6e-12 relative, where 2e-14 is seen; at N1 = 1, N2 = 12,
lam = 1e-6 (cond 3.3, s ~ 1500 |v|) ~1e-10, where 3e-12 is seen on an AMD EPYC (the 1e-12 tolerance read off
an Intel CPU failed there). The LDP's part of the bound is an estimate (the NNLS on the same Gram matrix up to
that round-off), not a theorem; status and n_dropped must agree exactly.
"""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import controller_fmu.native as controller_native
from controller_fmu.core import ControllerSettings, FlMpcController, Status
from controller_fmu.qp import FEASIBILITY_TOL
from controller_fmu.reference import ReferenceGenerator
from orchestrator import toolchain
from orchestrator.build import NATIVE_SOURCES
from plant_fmu import native
from plant_fmu.model import ArmParameters, linearizing_law
from plant_fmu.plant import Plant

from helpers import EPS, Bound

# r(t) of the built-in reference: the same formula, numpy's sin (SIMD kernels per CPU) against libm's, each
# within a few ulps: 8 eps relative to 1 + |r|.
REFERENCE_TOL = 8 * EPS
FIELDS = ("tau", "tau_mpc", "v", "v_lb", "v_ub")


def controller(settings, lib):
    """A controller on the compiled step of `lib` (None: the Python step)."""
    return FlMpcController(settings, native=lib)


def pair(settings, lib):
    python, compiled = controller(settings, None), controller(settings, lib)
    assert compiled.native and not python.native
    return python, compiled


def assert_same_output(a, b, bound):
    """a (the Python step's output) and b (the compiled step's) agree: status, n_dropped and reason exactly,
    the numbers within `bound` (Bound, of the Python controller that made a). The safe torque is the same
    Python code (FlMpcController._safe_output) on the same state in both: identical."""
    assert (a.status, a.n_dropped, a.reason) == (b.status, b.n_dropped, b.reason)
    if a.status >= Status.FALLBACK:
        assert a == b
        return
    moves = bound.moves()
    for field in FIELDS:
        for p, q in zip(getattr(a, field), getattr(b, field)):
            assert p == q or abs(p - q) <= bound.of(field, p, moves), (field, p, q, bound.of(field, p, moves))
    assert abs(a.violation - b.violation) <= bound.of("tau", max(map(abs, a.tau_mpc)), moves)


def closed_loop(python, compiled, kind, steps=300, with_rows=False):
    """The Python step drives the arm; the compiled step sees the same states. Returns the Python outputs."""
    generator, plant, Ts, outs = ReferenceGenerator.default(kind), Plant(), python.settings.Ts, []
    bound = Bound(python)
    for k in range(steps):
        if with_rows:
            rows = generator.sample_preview(k, python.settings.N2, Ts)
            a, b = python.step(plant.x, rows), compiled.step(plant.x, rows)
        else:
            (a, r_a), (b, r_b) = (c.step_at(plant.x, k, generator) for c in (python, compiled))
            assert r_a == pytest.approx(r_b, rel=REFERENCE_TOL, abs=REFERENCE_TOL)
        assert_same_output(a, b, bound)
        outs.append(a)
        plant.step(*a.tau, Ts)
    return outs


@pytest.mark.parametrize("mapping", ["box", "decoupled", "exact"])
@pytest.mark.parametrize("technique", ["unconstrained", "tech1", "tech2", "variable"])
@pytest.mark.parametrize("kind", ["square", "sine"])
def test_compiled_step_agrees_with_the_python_step_over_closed_loops(lib, technique, mapping, kind):
    outs = closed_loop(*pair(ControllerSettings(technique=technique, mapping=mapping), lib), kind)
    limited = sum(abs(out.tau_mpc[0]) >= 199.999 for out in outs)
    assert limited > 10  # the constraints bind: the LDP/NNLS ran, not only the feasibility test


@pytest.mark.parametrize("changes", [{"tail": "hold"}, {"Nu": 5, "technique": "tech1"}, {"Nu": 10},
                                     {"Nu": 16, "tail": "hold"}, {"N1": 1, "N2": 12, "lambda_": 1e-6},
                                     {"delay_compensation": True},
                                     {"tau_min": (-50.0, -20.0), "tau_max": (80.0, 20.0), "mapping": "decoupled"},
                                     {"arm": ArmParameters(I2=10.0), "mapping": "decoupled"}])  # H22 > H11
def test_compiled_step_agrees_over_other_settings(lib, changes):
    closed_loop(*pair(ControllerSettings(**changes), lib), "sine")


def test_compiled_step_agrees_on_a_preview_and_a_held_reference(lib):
    python, compiled = pair(ControllerSettings(), lib)
    closed_loop(python, compiled, "square", steps=200, with_rows=True)
    assert_same_output(python.step((0.1, 3.0, -0.2, -4.0), (2.0, -1.0)),
                       compiled.step((0.1, 3.0, -0.2, -4.0), (2.0, -1.0)), Bound(python))


def random_states(rng, decades, count):
    for _ in range(count):
        scale = 10.0 ** rng.uniform(*decades)
        yield tuple(float(v) for v in rng.uniform(-scale, scale, 4)), tuple(float(v) for v in rng.uniform(-5, 5, 2))


@pytest.mark.parametrize("technique", ["tech1", "variable"])
def test_compiled_step_agrees_on_random_states_from_the_same_memory(lib, technique):
    """Angles and speeds up to 100 (rad, rad/s), the previous moves of a step at a nearby state: the difference
    grows with the bounds' size (alpha ~ qd^2), through the LDP's correction |v - v0| of the bound."""
    python, compiled = pair(ControllerSettings(technique=technique), lib)
    bound = Bound(python)
    for x, r in random_states(np.random.default_rng(11), (-2, 2), 400):
        python.step(x, r)
        compiled.restore(python.state())
        nearby = tuple(value * (1 + 1e-3) for value in x)
        assert_same_output(python.step(nearby, r), compiled.step(nearby, r), bound)


def test_far_beyond_the_arms_speeds_both_steps_stay_within_the_limits(lib):
    """Speeds of 1e2-1e6 rad/s: the second move's bounds reach 1e12 N.m and both LDPs are at their numerical limit
    (costs of 1e24 and more, a valid answer from one, "infeasible" from the other: the variable technique's status
    may differ in a few % of such steps). The torque sent stays within the limits, and no step fails."""
    python, compiled = pair(ControllerSettings(), lib)
    statuses = []
    for x, r in random_states(np.random.default_rng(12), (2, 6), 300):
        python.step(x, r)
        compiled.restore(python.state())
        outs = python.step(x, r), compiled.step(x, r)
        for out in outs:
            assert out.status in (Status.OK, Status.RELAXED)
            assert -200.0 <= out.tau[0] <= 200.0 and -100.0 <= out.tau[1] <= 100.0
        statuses.append(tuple(out.status for out in outs))
    relaxed = [sum(status[i] == Status.RELAXED for status in statuses) for i in (0, 1)]
    assert min(relaxed) > 30  # both drop the second move's constraints, in about a third of these steps
    assert sum(a == b for a, b in statuses) >= 0.9 * len(statuses)


def robustly_relaxed_states(python, rng, count, perturbation=1e-8):
    """(x, r, memory) of `count` random states, at 10-100 rad/s and up to 100 rad, whose QP (from the memory of a
    step at the same state) the Python step solves only by dropping the last moves' constraints, with the same
    n_dropped when x moves by `perturbation` relative either way: a decision far from the LDP's tolerances
    (INFEASIBILITY_TOL, SOLUTION_TOL), which the two steps' round-off (~1e-13 relative) cannot flip."""
    found = []
    while len(found) < count:
        (x, r), = random_states(rng, (1, 2), 1)
        python.step(x, r)
        memory = python.state()
        dropped = set()
        for factor in (1.0, 1.0 + perturbation, 1.0 - perturbation):
            python.restore(memory)
            dropped.add(python.step(tuple(value * factor for value in x), r).n_dropped)
        if len(dropped) == 1 and dropped.pop() > 0:
            found.append((x, r, memory))
    return found


@pytest.mark.parametrize("changes", [{"Nu": 16}, {"Nu": 10, "tau_min": (-5.0, -1.0), "tau_max": (1.0, 3.0)}])
def test_both_steps_drop_the_same_last_moves_constraints(lib, changes):
    """Issue 19: the variable technique with the exact mapping, the held tail and many moves, at states far from
    the reference, where the QP is infeasible (to the LDP's tolerances) until the constraints of the last moves
    are dropped: the compiled step drops as many (status RELAXED, n_dropped) and finds the same moves."""
    python, compiled = pair(ControllerSettings(technique="variable", mapping="exact", tail="hold", **changes), lib)
    bound = Bound(python)
    dropped = []
    for x, r, memory in robustly_relaxed_states(python, np.random.default_rng(19), 10):
        python.restore(memory)
        compiled.restore(memory)
        a, b = python.step(x, r), compiled.step(x, r)
        assert a.status == Status.RELAXED and a.n_dropped > 0
        assert_same_output(a, b, bound)
        dropped.append(a.n_dropped)
    assert len(set(dropped)) > 2  # not only the last move's constraints dropped


@pytest.mark.parametrize("times_tol", [0.75, 1.5])
def test_both_steps_accept_the_unconstrained_minimum_within_the_same_tolerance(lib, times_tol):
    """A torque limit set so that v0 lies beyond it by times_tol x qp.FEASIBILITY_TOL (relative to 1 + |h|): at 0.75
    both steps keep v0, at 1.5 both solve the LDP (v moves by ~1e-9 relative, far beyond the round-off bound)."""
    x, r = (0.3, 1.5, -0.6, -2.0), (2.0, 1.0)
    unconstrained = FlMpcController(ControllerSettings(technique="unconstrained")).step(x, r)
    asked = unconstrained.tau_mpc  # beta v0 + alpha
    alpha = linearizing_law(ControllerSettings().arm.coefficients())(x)[1]
    upper = asked[0] - times_tol * FEASIBILITY_TOL * (1.0 + abs(asked[0] - alpha[0]))  # h = -(upper - alpha)
    settings = ControllerSettings(technique="tech2", tau_min=(-1e4, -1e4), tau_max=(upper, 1e4))
    python, compiled = pair(settings, lib)
    a, b = python.step(x, r), compiled.step(x, r)
    assert (a.v == unconstrained.v) == (times_tol < 1)  # kept v0 below the tolerance, solved beyond it
    assert_same_output(a, b, Bound(python))


@pytest.mark.parametrize("x, reference, status", [
    ((math.nan, 0.0, 0.0, 0.0), (0.5, 1.0), Status.BAD_INPUT),
    ((0.0, math.inf, 0.0, 0.0), (0.5, 1.0), Status.BAD_INPUT),
    ((0.0, 0.0, 0.0, 0.0), (math.nan, 1.0), Status.BAD_INPUT),
    ((0.0, 1e151, 0.0, 0.0), (0.5, 1.0), Status.FALLBACK),
    ((0.0, 0.0, 0.0, 0.0), (1e151, 1.0), Status.FALLBACK),
])
def test_bad_input_gives_the_same_safe_torque(lib, x, reference, status):
    python, compiled = pair(ControllerSettings(), lib)
    for c in (python, compiled):
        c.step((0.2, 0.0, 0.1, 0.0), (0.5, 1.0))
    a, b = python.step(x, reference), compiled.step(x, reference)
    assert a.status == status
    assert_same_output(a, b, Bound(python))
    assert compiled.state()["previous_moves"] == python.state()["previous_moves"] == [[0.0, 0.0]] * 2


def test_a_state_moves_between_the_two_steps(lib):
    python, compiled = pair(ControllerSettings(), lib)
    generator, plant = ReferenceGenerator.default("square"), Plant()
    for k in range(120):
        out, _ = compiled.step_at(plant.x, k, generator)
        plant.step(*out.tau, 0.01)
    state = json.loads(json.dumps(compiled.state()))
    assert state["solver"] and any(any(move) for move in state["previous_moves"])  # something to carry over
    python.restore(state)
    assert python.state() == state
    bound = Bound(python)
    for k in range(120, 240):
        a, _ = python.step_at(plant.x, k, generator)
        b, _ = compiled.step_at(plant.x, k, generator)
        assert_same_output(a, b, bound)
        plant.step(*a.tau, 0.01)
    compiled.restore(python.state())
    assert compiled.state() == python.state()
    compiled.reset()
    assert compiled.state()["previous_moves"] == [[0.0, 0.0]] * 2 and compiled.state()["last_tau"] == [0.0, 0.0]


@pytest.mark.parametrize("active", [[8], [-1], [2, 2]])
def test_restore_refuses_an_active_set_that_is_not_one(lib, active):
    compiled = controller(ControllerSettings(), lib)
    state = compiled.state()
    with pytest.raises(ValueError, match="active set"):
        compiled.restore({**state, "solver": active})
    assert compiled.state() == state


def test_overtime_on_the_compiled_step_sends_the_safe_torque_and_forgets_the_moves(lib):
    compiled = controller(ControllerSettings(max_step_time_us=1e-3), lib)
    out = compiled.step((0.3, 1.5, -0.6, -2.0), (2.0, 1.0))
    assert out.status == Status.OVERTIME and "max_step_time_us" in out.reason
    assert compiled.state()["previous_moves"] == [[0.0, 0.0]] * 2


def test_what_the_compiled_step_does_not_cover_runs_the_python_step(lib):
    assert not controller(ControllerSettings(solver="daqp"), lib).native
    with pytest.raises(ValueError, match=f"Nu = {controller_native.MAX_MOVES + 1}: must be >= 1 and <= "
                                         f"{controller_native.MAX_MOVES}$"):  # its buffers bound Nu everywhere
        ControllerSettings(Nu=controller_native.MAX_MOVES + 1)


def test_a_library_without_the_controller_step_means_the_python_step(tmp_path, compiler):
    target = tmp_path / native.LIBRARY_NAME
    toolchain.compile_library(compiler, [NATIVE_SOURCES[0]], target, ["-fPIC"])
    plant_only = native.load(target)
    assert plant_only is not None and not controller(ControllerSettings(), plant_only).native


def test_the_controller_fmu_runs_the_compiled_step(fmu_dir, lib):
    """In a fresh process, as a host loads the FMU: the controller it instantiates runs the C step."""
    code = ("import gc\n"
            "from orchestrator.cosim.instance import FmuInstance\n"
            f"fmu = FmuInstance({str(fmu_dir / 'FLMPCController.fmu')!r}, 'controller').initialize()\n"
            "from controller_fmu.core import FlMpcController\n"
            "print([c.native for c in gc.get_objects() if isinstance(c, FlMpcController)])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "[True]", out.stderr


def test_a_library_of_another_interface_version_means_the_python_step(lib, monkeypatch):
    """E.g. FMUs built by another version of the project, run in this one's twolink process."""
    monkeypatch.setattr(controller_native, "INTERFACE_VERSION", controller_native.INTERFACE_VERSION + 1)
    assert not controller(ControllerSettings(), lib).native


CLOSED_LOOP = """
import gc, json, sys
from pathlib import Path
from controller_fmu.core import FlMpcController
from orchestrator.cosim.master import System
from orchestrator.studies.scenario import closed_loop_system
with System(closed_loop_system(Path(sys.argv[1]), reference="sine")) as running:
    frame = running.run(2.0)
    native = [c.native for c in gc.get_objects() if isinstance(c, FlMpcController)]
print(json.dumps({"native": native, "q": frame[["plant.q[1]", "plant.q[2]"]].to_numpy().tolist()}))
"""


def test_fmus_built_without_a_compiler_run_the_python_steps_to_the_same_trajectory(fmu_dir, lib, tmp_path):
    from orchestrator.build import build_fmus

    plain = tmp_path / "fmus"
    build_fmus(plain, compiled=False)
    runs = {}
    for name, folder in (("compiled", fmu_dir), ("plain", plain)):
        out = subprocess.run([sys.executable, "-c", CLOSED_LOOP, str(folder)], capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        runs[name] = json.loads(out.stdout)
    assert runs["compiled"]["native"] == [True] and runs["plain"]["native"] == [False]
    difference = np.max(np.abs(np.subtract(runs["compiled"]["q"], runs["plain"]["q"])))
    assert difference <= 1e-10  # 1.5e-15 rad measured
