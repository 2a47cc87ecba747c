"""FMI 3.0 co-simulation FMUs in the orchestrator (cosim/fmi3.py): the master runs the FMI 3.0 standalone FMUs to
the pythonfmu FMUs' numbers, alone or mixed with FMI 2.0 components; states through FMI 3.0 calls resume bit for
bit; the CLI takes them (validate, simulate, sweep); what is not supported is one line (Model Exchange or
Scheduled Execution only, SSP export).
"""
from __future__ import annotations

import dataclasses
import zipfile
from pathlib import Path

import numpy as np
import pytest

import test_fmu_state
import test_standalone
from helpers import twolink
from orchestrator.registry import CONTROLLER, PLANT
from orchestrator.cosim.files import checked_fmu
from orchestrator.cosim.fmi3 import Fmu3Instance, open_instance
from orchestrator.errors import FmuStepRefused, UserError
from orchestrator.ssp.writer import write_ssp
from orchestrator.studies.scenario import closed_loop_system, run_closed_loop

TOLERANCES = (("plant.q[1]", 1e-9), ("plant.q[2]", 1e-9), ("controller.tau[1]", 1e-6), ("controller.tau[2]", 1e-6))


def test_closed_loops_through_the_fmi3_fmus_equal_the_pythonfmu_ones(fmu_dir, standalone3_dir):
    """The compare matrix (every technique x mapping x tail x reference, Nu = 5, a heavier link 2 in the
    controller's model, 10 s) and the Jacobi master with delay compensation: test_standalone's test, FMI 3.0."""
    test_standalone.test_closed_loops_equal_the_pythonfmu_ones(fmu_dir, standalone3_dir)


def mixed(system, plant_dir: Path, controller_dir: Path):
    files = {"plant": plant_dir / PLANT.fmu, "controller": controller_dir / CONTROLLER.fmu}
    components = [dataclasses.replace(c, fmu=files[c.name]) for c in system.components]
    return dataclasses.replace(system, components=components)


def test_mixed_fmi2_and_fmi3_loops_give_the_same_numbers(fmu_dir, standalone3_dir):
    """A pythonfmu (FMI 2.0) plant with the FMI 3.0 controller, and the FMI 3.0 plant with the pythonfmu controller,
    against the pythonfmu loop: the variable technique with the held tail (the three techniques differ there), the
    Jacobi master with delay compensation (the Gauss-Seidel one: the CLI test's mixed --system file)."""
    system = closed_loop_system(fmu_dir, reference="sine", master="jacobi", controller={"tail": "hold", "Nu": 3})
    reference = run_closed_loop(system, 10.0)
    for plant_dir, controller_dir in ((fmu_dir, standalone3_dir), (standalone3_dir, fmu_dir)):
        frame = run_closed_loop(mixed(system, plant_dir, controller_dir), 10.0)
        for column, tolerance in TOLERANCES:
            difference = np.max(np.abs(frame[column].to_numpy() - reference[column].to_numpy()))
            assert difference <= tolerance, (plant_dir.name, column, difference)
        assert (frame["controller.status"] == reference["controller.status"]).all()


@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_the_master_restores_fmi3_states_bit_identically(standalone3_dir, master):
    test_fmu_state.test_closed_loop_restores_bit_identically_through_the_master(standalone3_dir, master)


def test_the_adapter_speaks_fmi3_behind_the_fmi2_interface(standalone3_dir):
    with open_instance(standalone3_dir / CONTROLLER.fmu, "controller") as controller:
        assert isinstance(controller, Fmu3Instance) and controller.vars["q[1]"].type == "Real"
        controller.set("Nu", 4)
        controller.set("technique", "tech1")
        controller.set("delay_compensation", True)
        controller.initialize()
        block = controller.block([controller.vars[n].valueReference for n in ("q[1]", "qd[1]")])
        block.set([0.3, -0.1])
        controller.do_step(0.0, 0.01)
        assert block.get() == [0.3, -0.1] and controller.get("technique") == "tech1"
        assert controller.get("status") == 0 and abs(controller.get("tau[1]")) > 0
        with pytest.raises(FmuStepRefused, match="^controller: t = 0.01 s: step refused, state kept: communication "
                                                 "step 0.003 s does not divide"):
            controller.do_step(0.01, 0.003)
        controller.do_step(0.01, 0.01)  # the state kept: it goes on


@pytest.mark.parametrize("flag, what", [(0, "asks for event handling"), (1, "asks to terminate the simulation"),
                                        (2, "returned early at t = 0.01 s")])
def test_a_step_that_signals_what_the_master_does_not_handle_is_refused(standalone3_dir, flag, what):
    with open_instance(standalone3_dir / PLANT.fmu, "plant") as plant:
        plant.initialize()
        step = plant._do_step

        def signalling(*arguments):  # the FMU's step, then one of fmi3DoStep's flags set
            status = step(*arguments)
            plant._flags[flag].value = True
            return status

        plant._do_step = signalling
        with pytest.raises(FmuStepRefused, match=f"^plant: fmi3DoStep at t = 0.0 s {what}"):
            plant.do_step(0.0, 0.01)


def only_kind(tmp_path: Path, fmu: Path, element: str) -> Path:
    """The FMU with its CoSimulation element renamed to `element` (Model Exchange or Scheduled Execution only)."""
    target = tmp_path / f"{element}.fmu"
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(target, "w") as out:
        for name in source.namelist():
            data = source.read(name)
            if name == "modelDescription.xml":
                data = data.replace(b"<CoSimulation ", f"<{element} ".encode())
            out.writestr(name, data)
    return target


@pytest.mark.parametrize("element, kind", [("ModelExchange", "Model Exchange"),
                                           ("ScheduledExecution", "Scheduled Execution")])
def test_model_exchange_or_scheduled_execution_only_is_one_line(standalone3_dir, tmp_path, element, kind):
    fmu = only_kind(tmp_path, standalone3_dir / CONTROLLER.fmu, element)
    with pytest.raises(UserError, match=f"^FMU file .*: a {kind} FMU \\(FMI 3.0\\): the master runs co-simulation "
                                        "FMUs only$"):
        checked_fmu(fmu)
    result = twolink("simulate-plant", "--fmu", str(only_kind(tmp_path, standalone3_dir / PLANT.fmu, element)))
    assert result.returncode != 0 and "Traceback" not in result.stderr
    assert f"a {kind} FMU (FMI 3.0)" in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_ssp_export_of_fmi3_components_is_refused_in_one_line(fmu_dir, standalone3_dir, tmp_path):
    system = mixed(closed_loop_system(fmu_dir, reference="sine", master="jacobi"), fmu_dir, standalone3_dir)
    with pytest.raises(UserError, match="component controller .*: an FMI 3.0 FMU; SSP export takes FMI 2.0 FMUs "
                                        "only: FMPy's SSP runner .* libcosim 0.0.6 crashes"):
        write_ssp(system, tmp_path / "loop.ssp")
    assert not (tmp_path / "loop.ssp").exists()


def test_the_cli_validates_simulates_and_sweeps_them(fmu_dir, standalone3_dir, tmp_path):
    validate = twolink("validate", str(standalone3_dir / PLANT.fmu), str(standalone3_dir / CONTROLLER.fmu))
    assert validate.returncode == 0 and validate.stdout.count(": 0 problem(s)") == 2, validate.stdout
    system = mixed(closed_loop_system(fmu_dir, reference="square"), fmu_dir, standalone3_dir)
    (tmp_path / "mixed.json").write_text(system.to_json())
    runs = {name: twolink("simulate", *args, "--stop-time", "1", "--out", str(tmp_path / f"{name}.csv"))
            for name, args in (("fmi3", ("--fmu-dir", str(standalone3_dir))),
                               ("mixed", ("--system", str(tmp_path / "mixed.json"))),
                               ("fmi2", ("--fmu-dir", str(fmu_dir))))}
    assert all(r.returncode == 0 for r in runs.values()), {n: r.stderr for n, r in runs.items()}
    frames = {name: np.genfromtxt(tmp_path / f"{name}.csv", delimiter=",", names=True) for name in runs}
    for name in ("fmi3", "mixed"):
        assert np.max(np.abs(frames[name]["plantq1"] - frames["fmi2"]["plantq1"])) <= 1e-9, name
    sweep = twolink("sweep", str(Path(__file__).parents[2] / "examples" / "sweep-small.toml"), "--fmu-dir",
                    str(standalone3_dir), "--out", str(tmp_path / "sweep"), "--workers", "1")
    assert sweep.returncode == 0, sweep.stderr
    assert (tmp_path / "sweep" / "results.csv").read_text().count("\n") == 9  # the header and 8 points
