"""The co-simulation master on plant-only systems: orderings exactly as documented."""
import re

import numpy as np
import pandas as pd
import pytest

from orchestrator.cosim.description import Component, SystemDescription
from orchestrator.cosim.master import System
from orchestrator.errors import UserError
from orchestrator.studies.metrics import iae, overshoot
from plant_fmu.plant import Plant, PlantSettings

COUPLING = [["a.qd[1]", "b.tau[1]"], ["b.q[2]", "a.tau[2]"]]


def coupled(fmu_dir, master):
    plant = fmu_dir / "TwoLinkPlant.fmu"
    return SystemDescription(components=(Component("a", plant, parameters={"q_start[1]": 0.3, "tau[1]": 40.0}),
                                         Component("b", plant, parameters={"q_start[2]": 2.0})),
                             connections=COUPLING, step=0.01, master=master, order=("a", "b"))


def hand_loop(master, steps):
    """The same coupling stepped by hand with the plant model."""
    a, b = Plant(settings=PlantSettings.from_state((0.3, 0.0, 0.0, 0.0))), Plant(settings=PlantSettings.from_state((0.0, 0.0, 2.0, 0.0)))
    rows = [(a.x, b.x)]
    for _ in range(steps):
        if master == "jacobi":
            tau_b1, tau_a2 = a.x[1], b.x[2]
            a.step(40.0, tau_a2, 0.01)
            b.step(tau_b1, 0.0, 0.01)
        else:  # gauss-seidel, a first: b sees a's new velocity
            a.step(40.0, b.x[2], 0.01)
            b.step(a.x[1], 0.0, 0.01)
        rows.append((a.x, b.x))
    return rows


@pytest.mark.parametrize("master", ["jacobi", "gauss-seidel"])
def test_orderings_exchange_exactly_as_documented(fmu_dir, master):
    with System(coupled(fmu_dir, master)) as system:
        frame = system.run(0.5)
    expected = hand_loop(master, 50)
    assert len(frame) == 51
    for k in (1, 10, 50):
        assert frame.loc[k, "a.q[1]"] == expected[k][0][0]
        assert frame.loc[k, "b.qd[1]"] == expected[k][1][1]
        assert frame.loc[k, "a.q[2]"] == expected[k][0][2]


def test_the_two_orderings_differ(fmu_dir):
    with System(coupled(fmu_dir, "jacobi")) as system:
        jacobi = system.run(0.2)
    with System(coupled(fmu_dir, "gauss-seidel")) as system:
        seidel = system.run(0.2)
    assert np.max(np.abs(jacobi["b.q[1]"] - seidel["b.q[1]"])) > 1e-6


def test_stop_time_must_be_a_multiple_of_the_step(fmu_dir):
    with System(coupled(fmu_dir, "jacobi")) as system:
        with pytest.raises(UserError, match="multiple of the step"):
            system.run(0.015)


def frame_of(r, q):
    t = np.arange(len(r)) * 0.01
    return pd.DataFrame({"time": t, "controller.r_used[1]": r, "plant.q[1]": q})


def test_overshoot_of_a_square_is_relative_to_each_jump():
    r = np.r_[np.zeros(10), np.ones(40), -np.ones(40)]
    q = np.r_[np.zeros(10), np.full(40, 1.2), np.full(40, -1.5)]  # 20 % past +1, then 25 % past -1 (jump 2)
    assert overshoot(frame_of(r, q), 1) == pytest.approx(25.0)


def test_overshoot_of_a_sine_is_relative_to_its_band():
    t = np.arange(400) * 0.01
    r = np.sin(2 * np.pi * t)
    assert overshoot(frame_of(r, 1.1 * r), 1) == pytest.approx(5.0, rel=1e-3)
    assert overshoot(frame_of(r, 0.5 * r), 1) == 0.0


def test_iae_integrates_the_absolute_error():
    r = np.ones(101)
    assert iae(frame_of(r, np.zeros(101)), 1) == pytest.approx(1.0)


def test_a_result_too_large_for_memory_is_refused_before_any_fmu_loads(fmu_dir, monkeypatch):
    from orchestrator.cosim import master
    from orchestrator.studies.scenario import closed_loop_system, run_closed_loop

    def no_fmu(*args, **kwargs):
        raise AssertionError("an FMU was loaded")
    monkeypatch.setattr(master, "open_instance", no_fmu)
    for stop_time in (1e7, 1e9):
        with pytest.raises(UserError, match=rf"stop time {re.escape(f'{stop_time:g}')} s: the result would hold [\d,]+ rows x 24 "
                                            r"columns \(.* GiB\), more than half the memory available"):
            run_closed_loop(closed_loop_system(fmu_dir), stop_time)


def test_a_loaded_system_refuses_a_run_too_large_for_memory(fmu_dir):
    with System(coupled(fmu_dir, "jacobi")) as system:
        with pytest.raises(UserError, match="rows x 17 columns"):
            system.run(1e9)
        assert len(system.run(0.05)) == 6  # and runs on


def fmpy_loop(system, steps):
    """The closed loop stepped by FMPy's own calls (getReal/getInteger/setReal/doStep, lists in and out),
    Gauss-Seidel in the system's order: the rows System.run must give, bit for bit."""
    import contextlib

    from orchestrator.cosim.instance import FmuInstance

    with contextlib.ExitStack() as stack:
        fmus = {}
        for component in (system.component(name) for name in system.order):
            fmu = stack.enter_context(FmuInstance(component.fmu, component.name, system.model(component.name)))
            for name, value in component.parameters.items():
                fmu.set(name, value)
            fmus[component.name] = fmu
        for fmu in fmus.values():
            fmu.initialize()
        outputs = {name: [v for kind in ("Real", "Integer") for v in system.model(name).modelVariables
                          if v.causality == "output" and v.type == kind] for name in system.order}

        def read(name):
            slave = fmus[name].slave
            reals = [v.valueReference for v in outputs[name] if v.type == "Real"]
            integers = [v.valueReference for v in outputs[name] if v.type == "Integer"]
            return dict(zip([v.name for v in outputs[name]],
                            slave.getReal(reals) + (slave.getInteger(integers) if integers else [])))

        values = {name: read(name) for name in system.order}
        rows = [[0.0] + [values[n][v.name] for n in system.order for v in outputs[n]]]
        for k in range(steps):
            for name in system.order:
                wires = [w for w in system.wires if w.target == name]
                fmus[name].slave.setReal([w.input.valueReference for w in wires],
                                         [values[w.source][w.output.name] for w in wires])
                fmus[name].slave.doStep(k * system.step, system.step)
                values[name] = read(name)
            rows.append([(k + 1) * system.step] + [values[n][v.name] for n in system.order for v in outputs[n]])
    return rows


def test_the_closed_loop_frame_is_fmpys_own_loop_bit_for_bit(fmu_dir):
    from orchestrator.studies.scenario import closed_loop_system, run_closed_loop

    system = closed_loop_system(fmu_dir, reference="square", controller={"technique": "variable"})
    frame = run_closed_loop(system, 1.0)
    expected = pd.DataFrame(np.array(fmpy_loop(system, 100), dtype=float), columns=frame.columns)
    assert frame["controller.tau[1]"].abs().max() > 100  # the torque saturates: a loop that does something
    wall_time = ["controller.step_time_us"]
    pd.testing.assert_frame_equal(frame.drop(columns=wall_time), expected.drop(columns=wall_time), check_exact=True)
