"""SSP export: the archive, its SSD against the SSP 1.0 schema, FMPy's SSP runner and libcosim against our master."""
import json
import subprocess
import sys
import zipfile
from dataclasses import replace
from xml.etree import ElementTree as ET

import numpy as np
import pandas as pd
import pytest

from helpers import twolink

from orchestrator.cosim.description import Component, SystemDescription
from orchestrator.cosim.master import System
from orchestrator.errors import FmuStepRefused, UserError
from orchestrator.ssp.fmpy_runner import run_ssp_fmpy
from orchestrator.ssp.libcosim_runner import run_ssp_libcosim
from orchestrator.ssp.writer import NS, SSD_NAME, write_ssp
from orchestrator.studies.scenario import closed_loop_system
from twolink_shared.slave import CONFIGURATION_FILE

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
    """Largest |q difference| over the run: the runners' frames start at t = 0 as the master's (the result files'
    convention), FMPy's plain simulate_ssp's at t = step (it records no row at t = 0)."""
    reference = reference.iloc[len(reference) - len(frame):].reset_index(drop=True)
    assert list(frame.columns) == list(reference.columns)
    assert np.array_equal(frame["time"], reference["time"])
    q = [c for c in reference.columns if ".q[" in c]
    return float((frame[q] - reference[q]).abs().to_numpy().max())


def ssd_root(path):
    with zipfile.ZipFile(path) as archive:
        return ET.fromstring(archive.read(SSD_NAME))


def test_archive_holds_the_ssd_and_a_configured_copy_per_component_with_parameters(fmu_dir, tmp_path):
    system = replace(coupled(fmu_dir), components=coupled(fmu_dir).components + (plant(fmu_dir, "c"),),
                     order=("a", "b", "c"))
    path = write_ssp(system, tmp_path / "coupled.ssp", stop_time=STOP)
    with zipfile.ZipFile(path) as archive:
        assert archive.testzip() is None
        assert sorted(archive.namelist()) == [SSD_NAME, "resources/TwoLinkPlant.fmu", "resources/a_TwoLinkPlant.fmu",
                                              "resources/b_TwoLinkPlant.fmu"]
        assert archive.read("resources/TwoLinkPlant.fmu") == (fmu_dir / "TwoLinkPlant.fmu").read_bytes()
    components = ssd_root(path).findall("ssd:System/ssd:Elements/ssd:Component", NS)
    assert [(c.get("name"), c.get("source"), c.get("type")) for c in components] == [
        ("a", "resources/a_TwoLinkPlant.fmu", "application/x-fmu-sharedlibrary"),
        ("b", "resources/b_TwoLinkPlant.fmu", "application/x-fmu-sharedlibrary"),
        ("c", "resources/TwoLinkPlant.fmu", "application/x-fmu-sharedlibrary")]
    assert [tmp_path / "coupled.ssp"] == list(tmp_path.iterdir())


def configured_copy(ssp, component, tmp_path):
    """The configured copy of `component` in the archive `ssp`, extracted as an .fmu file."""
    root = ssd_root(ssp)
    source = root.find(f"ssd:System/ssd:Elements/ssd:Component[@name='{component}']", NS).get("source")
    copy = tmp_path / f"{component}.fmu"
    with zipfile.ZipFile(ssp) as archive:
        copy.write_bytes(archive.read(source))
    return copy


def test_configured_copy_has_the_values_as_start_values_and_in_its_resources(fmu_dir, tmp_path):
    from fmpy import read_model_description

    description = single(fmu_dir)
    copy = configured_copy(write_ssp(description, tmp_path / "s.ssp"), "plant", tmp_path)
    original, configured = (read_model_description(str(f)) for f in (fmu_dir / "TwoLinkPlant.fmu", copy))
    starts = {v.name: v.start for v in configured.modelVariables}
    assert starts["tau[1]"] == "300.0" and starts["integrator"] == "rk4" and starts["saturate"] == "false"
    assert starts["substeps"] == "4" and starts["q_start[1]"] == "0.3"
    assert starts["m2"] == {v.name: v.start for v in original.modelVariables}["m2"]  # not set: unchanged
    assert configured.guid != original.guid
    with zipfile.ZipFile(copy) as archive:
        assert json.loads(archive.read(f"resources/{CONFIGURATION_FILE}")) == {
            "parameters": description.components[0].parameters, "configured_from": original.guid}


def plain_fmpy(path):
    """What an FMPy user runs first: simulate_ssp with nothing but the file (1 s at 10 ms, FMPy's defaults, no
    parameter set), as a frame like the runners' (FMPy stamps a row with the time its step started, summed up)."""
    from fmpy.ssp.simulation import simulate_ssp

    result = simulate_ssp(str(path))
    frame = pd.DataFrame({name: result[name] for name in result.dtype.names if name != "time"})
    assert np.allclose(result["time"], STEP * np.arange(len(frame)), rtol=0, atol=1e-12)
    frame.insert(0, "time", STEP * np.arange(1, len(frame) + 1))
    return frame


@pytest.mark.parametrize("system", [single, coupled])
def test_plain_fmpy_simulate_ssp_runs_the_parameters(fmu_dir, tmp_path, system):
    """With the configured copies, FMPy's simulate_ssp, which applies no binding, runs the system as set up."""
    description = system(fmu_dir)
    path = write_ssp(description, tmp_path / "s.ssp")
    frame, ours = plain_fmpy(path), run_ssp_fmpy(path, 1.0, STEP)
    q = [c for c in ours.columns if ".q[" in c]
    assert len(frame) + 1 == len(ours) == 101 and ours["time"].iloc[0] == 0.0  # ours from t = 0, FMPy's from h
    assert np.allclose(frame[q], ours[q].iloc[1:].reset_index(drop=True), rtol=0, atol=1e-12)  # the same FMPy loop


def test_plain_fmpy_simulate_ssp_runs_the_closed_loop(fmu_dir, tmp_path):
    description = closed_loop_system(fmu_dir, reference="sine", master="jacobi")  # what export-ssp writes
    path = write_ssp(description, tmp_path / "loop.ssp")
    frame = plain_fmpy(path)
    ours = run_ssp_fmpy(path, 1.0, STEP)
    assert max_dq(frame[list(ours.columns)], master_run(description, 1.0)) <= 1e-9
    assert frame["controller.tau[1]"].abs().max() == 200.0 and frame["plant.q[1]"].abs().max() > 0.1  # it moves
def test_plain_fmpy_simulate_ssp_of_the_exported_square_equals_twolink_simulate(fmu_dir, tmp_path):
    """A user's two commands: `twolink export-ssp --reference square`, run by FMPy's plain simulate_ssp over 10 s,
    against `twolink simulate --master jacobi`. FMPy adds up its time (t += h: 3.8199999999999625 after 382
    steps), and the controller samples at k Ts whatever the float: the square's edges at 2, 4, 6 and 8 s fall
    inside the 0.2 s preview where a sum would put them on the other side (0.075 rad before)."""
    from fmpy.ssp.simulation import simulate_ssp

    ssp, csv_file = tmp_path / "square.ssp", tmp_path / "jacobi.csv"
    common = ["--fmu-dir", str(fmu_dir), "--reference", "square", "--stop-time", "10"]
    for command in (["export-ssp", *common, "--out", str(ssp)],
                    ["simulate", *common, "--master", "jacobi", "--no-timing", "--out", str(csv_file)]):
        result = twolink(*command)
        assert result.returncode == 0, result.stderr
    master = pd.read_csv(csv_file).iloc[1:].reset_index(drop=True)  # FMPy's rows: from t = h on
    result = simulate_ssp(str(ssp), stop_time=10.0, step_size=STEP)
    assert len(result) >= len(master) == 1000  # it steps while its sum is below the stop time
    for column in ("plant.q[1]", "plant.q[2]"):
        error = float(np.abs(result[column][:len(master)] - master[column].to_numpy()).max())
        assert error <= 1e-9, f"{column}: {error:.3g} rad from the Jacobi master"
    assert np.abs(result["controller.tau[1]"]).max() == 200.0  # driven into the limits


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
    frame, master = runner(write_ssp(description, tmp_path / "s.ssp"), STOP, STEP), master_run(description)
    assert len(frame) == round(STOP / STEP) + 1 == len(master)  # t = 0 .. STOP, as the master's rows
    assert np.array_equal(frame["time"], master["time"])
    assert max_dq(frame, master) <= 1e-9


@pytest.mark.parametrize("runner", [run_ssp_fmpy, run_ssp_libcosim])
def test_runners_apply_a_boolean_parameter(fmu_dir, tmp_path, runner):
    frame = runner(write_ssp(single(fmu_dir), tmp_path / "s.ssp"), 0.1, STEP)
    assert (frame["plant.tau_applied[1]"].iloc[1:] == 300.0).all()  # saturate=False, not FMPy's "false" != 0.0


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
    assert frame.loc[1, "a.tau_applied[2]"] == 0.0  # the row of t = step: what the first step applied
    assert frame.loc[2, "a.tau_applied[2]"] == reference.loc[2, "a.tau_applied[2]"]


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
        assert {"resources/controller_FLMPCController.fmu", "resources/TwoLinkPlant.fmu"} <= set(archive.namelist())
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


@pytest.mark.parametrize("runner, run", [("fmpy", run_ssp_fmpy), ("libcosim", run_ssp_libcosim)])
def test_cli_run_ssp_writes_the_runners_result(fmu_dir, tmp_path, runner, run):
    path = write_ssp(coupled(fmu_dir), tmp_path / "s.ssp", stop_time=0.2)  # the archive's stop time and step
    out = tmp_path / "out.csv"
    result = twolink("run-ssp", str(path), "--runner", runner, "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert np.allclose(pd.read_csv(out), run(path, 0.2, STEP), rtol=0, atol=1e-15)


def test_cli_run_ssp_names_what_is_missing(fmu_dir, tmp_path):
    path = write_ssp(coupled(fmu_dir), tmp_path / "s.ssp")  # no stop time in it
    result = twolink("run-ssp", str(path), "--out", str(tmp_path / "out.csv"))
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert "gives no stop time: pass --stop-time" in result.stderr and not (tmp_path / "out.csv").exists()
    result = twolink("run-ssp", str(tmp_path / "none.ssp"), "--stop-time", "1", "--out", str(tmp_path / "out.csv"))
    assert result.returncode == 2 and "none.ssp: not found" in result.stderr


def test_configured_copy_with_an_unknown_name_fails_initialization_naming_it(fmu_dir, tmp_path):
    copy = configured_copy(write_ssp(single(fmu_dir), tmp_path / "s.ssp"), "plant", tmp_path)
    broken = tmp_path / "broken.fmu"
    with zipfile.ZipFile(copy) as source, zipfile.ZipFile(broken, "w") as target:
        for info in source.infolist():
            data = source.read(info)
            if info.filename == f"resources/{CONFIGURATION_FILE}":
                data = json.dumps({"parameters": {"m7": 1.0}}).encode()
            target.writestr(info, data)
    description = SystemDescription((Component("plant", broken, "TwoLinkPlant", {}),), step=STEP, master="jacobi")
    with pytest.raises(FmuStepRefused, match=rf"initialization failed: {CONFIGURATION_FILE}: m7: no such parameter"):
        master_run(description, 0.05)


@pytest.mark.parametrize("runner", ["fmpy", "libcosim"])
def test_cli_run_ssp_reports_a_refused_step_in_one_line(fmu_dir, tmp_path, runner):
    path = write_ssp(closed_loop_system(fmu_dir, master="jacobi"), tmp_path / "loop.ssp")
    out = tmp_path / "out.csv"
    result = twolink("run-ssp", str(path), "--runner", runner, "--step", "0.004", "--stop-time", "0.04",
                     "--out", str(out))  # 4 ms does not divide the controller's Ts = 10 ms
    assert result.returncode == 2 and result.stderr.startswith(f"twolink run-ssp: error: SSP {path}: "), result.stderr
    assert "Traceback" not in result.stderr and not out.exists()


def test_an_archive_into_a_fifo_opens_it_write_only(fmu_dir, tmp_path, monkeypatch):
    """Given the FIFO's path, zipfile opened it read-write first, which a FIFO accepts and then refuses (not
    seekable): that open and close handed a reader already waiting an end of file before any byte, and the
    write-only open that followed then waited for a reader forever (a hang seen under load). The archive's file
    is opened write-only, once, by the writer: no read-write open of the FIFO at all."""
    import io
    import os
    import threading

    fifo = tmp_path / "loop.ssp"
    os.mkfifo(fifo)
    modes, real_open = [], io.open
    monkeypatch.setattr(io, "open", lambda file, mode="r", *a, **k: (modes.append((str(file), mode)),
                                                                     real_open(file, mode, *a, **k))[1])
    received: list = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()), daemon=True)
    reader.start()
    write_ssp(closed_loop_system(fmu_dir, master="jacobi"), fifo)
    reader.join(timeout=60)
    assert not [mode for file, mode in modes if file == str(fifo) and "+" in mode], modes
    assert SSD_NAME in zipfile.ZipFile(io.BytesIO(received[0])).namelist()


@pytest.mark.parametrize("runner", ["fmpy", "libcosim"])
def test_run_ssp_writes_the_rows_simulate_writes(fmu_dir, tmp_path, runner):
    """One result-file convention (issue 31): `run-ssp` and `simulate` both write t = 0, 0.01, .., the stop time."""
    ssp, ours, master = tmp_path / "loop.ssp", tmp_path / "ssp.csv", tmp_path / "master.csv"
    common = ["--fmu-dir", str(fmu_dir), "--stop-time", "0.1"]
    for command in (["export-ssp", *common, "--out", str(ssp)],
                    ["simulate", *common, "--master", "jacobi", "--no-timing", "--out", str(master)],
                    ["run-ssp", str(ssp), "--runner", runner, "--out", str(ours)]):
        result = twolink(*command)
        assert result.returncode == 0, result.stderr
    from_ssp, simulated = pd.read_csv(ours), pd.read_csv(master)
    assert np.array_equal(from_ssp["time"], simulated["time"]) and len(from_ssp) == 11
    q = [c for c in from_ssp.columns if ".q[" in c]
    assert np.allclose(from_ssp[q], simulated[q], rtol=0, atol=1e-9)
