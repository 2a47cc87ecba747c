"""SSP export: the archive, its SSD against the SSP 1.0 schema, FMPy's SSP runner and libcosim against our master."""
import subprocess
import sys
import zipfile
from dataclasses import replace
from xml.etree import ElementTree as ET

import numpy as np
import pytest

from orchestrator.cosim.description import Component, SystemDescription
from orchestrator.cosim.master import System
from orchestrator.errors import UserError
from orchestrator.ssp.fmpy_runner import run_ssp_fmpy
from orchestrator.ssp.libcosim_runner import run_ssp_libcosim
from orchestrator.ssp.writer import NS, SSD_NAME, write_ssp
from orchestrator.studies.scenario import closed_loop_system

STEP, STOP = 0.01, 1.5
CONTROLLER = "FLMPCController.fmu"


def plant(fmu_dir, name, **parameters):
    return Component(name, fmu_dir / "TwoLinkPlant.fmu", "TwoLinkPlant", parameters)


def single(fmu_dir):
    """One plant under constant torque (inputs set as parameters), with parameters of every type, each of
    which changes q by far more than 1e-9 rad: rk4 and 4 substeps instead of rk8 and 10 by about 3e-6 rad,
    saturate=False lets tau[1] exceed tau_max[1] = 200 N.m."""
    return SystemDescription((plant(fmu_dir, "plant", **{
        "tau[1]": 300.0, "tau[2]": -15.0, "q_start[1]": 0.3, "substeps": 4, "integrator": "rk4",
        "saturate": False}),), step=STEP, master="jacobi")


def coupled(fmu_dir, b_q2_start=0.0):
    """Two plants driving each other's torques; with b_q2_start != 0 a connected output starts non-zero."""
    return SystemDescription((plant(fmu_dir, "a", **{"q_start[1]": 0.2, "tau[1]": 5.0}),
                              plant(fmu_dir, "b", **{"m2": 4.0, "q_start[2]": b_q2_start})),
                             [["a.qd[1]", "b.tau[1]"], ["b.q[2]", "a.tau[2]"], ["a.q[2]", "b.tau[2]"]],
                             step=STEP, master="jacobi")


def master_run(description, stop_time=STOP):
    with System(description) as system:
        return system.run(stop_time)


def max_dq(frame, reference) -> float:
    """Largest |q difference| over the run; the SSP runners' frames start at t = step."""
    reference = reference.iloc[1:].reset_index(drop=True)
    assert list(frame.columns) == list(reference.columns)
    assert np.array_equal(frame["time"], reference["time"])
    q = [c for c in reference.columns if ".q[" in c]
    return float((frame[q] - reference[q]).abs().to_numpy().max())


def ssd_root(path):
    with zipfile.ZipFile(path) as archive:
        return ET.fromstring(archive.read(SSD_NAME))


def test_archive_holds_the_ssd_and_one_copy_of_each_fmu(fmu_dir, tmp_path):
    path = write_ssp(coupled(fmu_dir), tmp_path / "coupled.ssp", stop_time=STOP)
    with zipfile.ZipFile(path) as archive:
        assert archive.testzip() is None
        assert sorted(archive.namelist()) == [SSD_NAME, "resources/TwoLinkPlant.fmu"]
        assert archive.read("resources/TwoLinkPlant.fmu") == (fmu_dir / "TwoLinkPlant.fmu").read_bytes()
    components = ssd_root(path).findall("ssd:System/ssd:Elements/ssd:Component", NS)
    assert [(c.get("name"), c.get("source"), c.get("type")) for c in components] == [
        ("a", "resources/TwoLinkPlant.fmu", "application/x-fmu-sharedlibrary"),
        ("b", "resources/TwoLinkPlant.fmu", "application/x-fmu-sharedlibrary")]
    assert [tmp_path / "coupled.ssp"] == list(tmp_path.iterdir())


@pytest.mark.parametrize("system", [single, coupled])
def test_ssd_validates_against_the_ssp_1_0_schema(fmu_dir, tmp_path, system):
    from fmpy.ssp.ssd import validate_tree  # the SSP 1.0 schema FMPy ships
    from lxml import etree

    with zipfile.ZipFile(write_ssp(system(fmu_dir), tmp_path / "s.ssp")) as archive:
        validate_tree(etree.fromstring(archive.read(SSD_NAME)), "SystemStructureDescription.xsd")


def test_ssd_types_connectors_and_parameters_and_gives_the_step(fmu_dir, tmp_path):
    root = ssd_root(write_ssp(single(fmu_dir), tmp_path / "single.ssp", stop_time=STOP))
    component = root.find("ssd:System/ssd:Elements/ssd:Component", NS)
    connectors = {c.get("name"): (c.get("kind"), c[0].tag.rpartition("}")[2])
                  for c in component.iterfind("ssd:Connectors/ssd:Connector", NS)}
    assert connectors["saturate"] == ("parameter", "Boolean")
    assert connectors["integrator"] == ("parameter", "String")
    assert connectors["substeps"] == ("parameter", "Integer")
    assert connectors["q[1]"] == connectors["energy"] == ("output", "Real")
    assert "tau[1]" not in connectors  # an unconnected input: FMPy would zero it every step
    values = {p.get("name"): (p[0].tag.rpartition("}")[2], p[0].get("value")) for p in component.iterfind(
        "ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/ssv:ParameterSet/ssv:Parameters/"
        "ssv:Parameter", NS)}
    assert values == {"tau[1]": ("Real", "300.0"), "tau[2]": ("Real", "-15.0"), "q_start[1]": ("Real", "0.3"),
                      "substeps": ("Integer", "4"), "integrator": ("String", "rk4"),
                      "saturate": ("Boolean", "false")}
    experiment = root.find("ssd:DefaultExperiment", NS)
    assert experiment.get("stopTime") == "1.5"
    algorithm = experiment.find("ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm", NS)
    assert algorithm.get("baseStepSize") == "0.01"


@pytest.mark.parametrize("runner", [run_ssp_fmpy, run_ssp_libcosim])
@pytest.mark.parametrize("system", [single, coupled])
def test_runners_give_the_q_of_the_jacobi_master(fmu_dir, tmp_path, system, runner):
    description = system(fmu_dir)
    frame = runner(write_ssp(description, tmp_path / "s.ssp"), STOP, STEP)
    assert len(frame) == round(STOP / STEP)
    assert max_dq(frame, master_run(description)) <= 1e-9


@pytest.mark.parametrize("runner", [run_ssp_fmpy, run_ssp_libcosim])
def test_runners_apply_a_boolean_parameter(fmu_dir, tmp_path, runner):
    frame = runner(write_ssp(single(fmu_dir), tmp_path / "s.ssp"), 0.1, STEP)
    assert (frame["plant.tau_applied[1]"] == 300.0).all()  # saturate=False, not FMPy's "false" != 0.0


def test_libcosim_passes_outputs_of_t0_in_the_first_step(fmu_dir, tmp_path):
    description = coupled(fmu_dir, b_q2_start=0.5)
    frame = run_ssp_libcosim(write_ssp(description, tmp_path / "s.ssp"), STOP, STEP)
    assert max_dq(frame, master_run(description)) <= 1e-9


def test_fmpy_passes_zero_in_the_first_step(fmu_dir, tmp_path):
    """FMPy 0.3.32 starts connectors at 0.0: an input connected to a non-zero output sees 0 at first."""
    description = coupled(fmu_dir, b_q2_start=0.5)
    frame = run_ssp_fmpy(write_ssp(description, tmp_path / "s.ssp"), 0.05, STEP)
    reference = master_run(description, 0.05)
    assert reference.loc[1, "a.tau_applied[2]"] == 0.5
    assert frame.loc[0, "a.tau_applied[2]"] == 0.0
    assert frame.loc[1, "a.tau_applied[2]"] == reference.loc[2, "a.tau_applied[2]"]


def test_libcosim_takes_the_step_from_the_osp_annotation(fmu_dir, tmp_path):
    from libcosimpy.CosimExecution import CosimExecution

    execution = CosimExecution.from_ssp_file(str(write_ssp(single(fmu_dir), tmp_path / "s.ssp")))
    assert execution.step(3)
    assert execution.status().current_time == 30_000_000  # ns


@pytest.mark.parametrize("runner", [run_ssp_fmpy, run_ssp_libcosim])
def test_closed_loop_runs_like_the_jacobi_master(fmu_dir, tmp_path, runner):
    if not (fmu_dir / CONTROLLER).exists():
        pytest.skip(f"{CONTROLLER} is not among the built FMUs yet (orchestrator/build.py)")
    description = closed_loop_system(fmu_dir, reference="sine", master="jacobi")  # what export-ssp writes
    frame = runner(write_ssp(description, tmp_path / "loop.ssp"), 1.0, STEP)
    assert max_dq(frame, master_run(description, 1.0)) <= 1e-9
    assert frame["controller.tau[1]"].abs().max() == 200.0  # the loop is driven hard, not at rest


def test_cli_export_ssp_writes_the_closed_loop(fmu_dir, tmp_path):
    out = tmp_path / "loop.ssp"
    result = subprocess.run([sys.executable, "-m", "orchestrator.cli", "export-ssp", "--fmu-dir", str(fmu_dir),
                             "--technique", "tech1", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    with zipfile.ZipFile(out) as archive:
        ssd = archive.read("SystemStructure.ssd").decode()
        assert {"resources/FLMPCController.fmu", "resources/TwoLinkPlant.fmu"} <= set(archive.namelist())
    assert 'name="technique"' in ssd and "tech1" in ssd and 'baseStepSize="0.01"' in ssd


BAD = {
    "gauss-seidel": (lambda s: replace(s, master="gauss-seidel"), {}, r"master 'gauss-seidel': SSP tools step Jacobi"),
    "stop time": (lambda s: s, {"stop_time": 0.0}, r"stop time 0\.0: must be a number > 0"),
}


@pytest.mark.parametrize("case", BAD)
def test_bad_input_is_named_and_leaves_no_file(fmu_dir, tmp_path, case):
    change, options, message = BAD[case]
    with pytest.raises(UserError, match=message):
        write_ssp(change(coupled(fmu_dir)), tmp_path / "bad.ssp", **options)
    assert list(tmp_path.iterdir()) == []


def test_failed_export_keeps_an_existing_archive(fmu_dir, tmp_path):
    target = tmp_path / "system.ssp"
    target.write_bytes(b"previous")
    with pytest.raises(UserError):
        write_ssp(replace(coupled(fmu_dir), master="gauss-seidel"), target)
    assert target.read_bytes() == b"previous" and list(tmp_path.iterdir()) == [target]


@pytest.mark.parametrize("runner", [run_ssp_fmpy, run_ssp_libcosim])
def test_runners_name_a_file_that_is_no_ssp(tmp_path, runner):
    path = tmp_path / "not.ssp"
    path.write_text("not a zip")
    with pytest.raises(UserError, match=r"not\.ssp"):
        runner(path, STOP, STEP)
