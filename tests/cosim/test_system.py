"""The system description: validated once with named one-line errors, its JSON, and `twolink ... --system`."""
import json
import os
import re
import subprocess
import sys
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pandas as pd
import pytest

from orchestrator.cosim.description import SystemDescription
from orchestrator.errors import UserError
from orchestrator.ssp.writer import NS, SSD_NAME
from orchestrator.studies.scenario import closed_loop_system, run_closed_loop


def coupled(fmu_dir):
    """Two plants driving each other's torques, as JSON-shaped data."""
    plant = str(fmu_dir / "TwoLinkPlant.fmu")
    return {"components": [{"name": "a", "fmu": plant, "model": "TwoLinkPlant", "parameters": {"q_start[1]": 0.2}},
                           {"name": "b", "fmu": plant, "parameters": {"m2": 4.0}}],
            "connections": [["a.qd[1]", "b.tau[1]"], ["b.q[2]", "a.tau[2]"]], "step": 0.01, "master": "jacobi"}


def a(d):
    return d["components"][0]


def b(d):
    return d["components"][1]


def add_controller(d, fmu_dir):
    d["components"].append({"name": "c", "fmu": str(fmu_dir / "FLMPCController.fmu")})
    d["connections"].append(["c.status", "b.tau[2]"])


BAD = {
    "missing FMU": (lambda d: a(d).update(fmu="/nowhere/Missing.fmu"), r"FMU file /nowhere/Missing\.fmu: not found"),
    "other model": (lambda d: a(d).update(model="FLMPCController"), "model 'TwoLinkPlant', expected 'FLMPCController'"),
    "zero step": (lambda d: d.update(step=0), r"system step = 0: must be a number > 0"),
    "infinite step": (lambda d: d.update(step=float("inf")), r"system step = inf: must be a number > 0"),
    "unknown master": (lambda d: d.update(master="parallel"), r"master 'parallel': must be one of gauss-seidel, jacobi"),
    "no components": (lambda d: d.update(components=[], connections=[]), r"system: no components"),
    "empty name": (lambda d: a(d).update(name=""), r"component name '': must be non-empty and without '\.'"),
    "dotted name": (lambda d: a(d).update(name="a.1"), r"component name 'a\.1': must be non-empty"),
    "name twice": (lambda d: b(d).update(name="a"), r"component name 'a': used twice"),
    "unknown parameter": (lambda d: b(d)["parameters"].update(m9=1.0), r"\(b\): no variable named 'm9'"),
    "output as parameter": (lambda d: b(d)["parameters"].update({"q[1]": 1.0}),
                            r"b\.q\[1\] = 1\.0: q\[1\] is not a parameter or input \(causality output\)"),
    "connected input as parameter": (lambda d: b(d)["parameters"].update({"tau[1]": 1.0}),
                                     r"b\.tau\[1\] = 1\.0: tau\[1\] is an input set by the connection from a\.qd\[1\], "
                                     "not a parameter"),
    "tiny step": (lambda d: d.update(step=1e-300), r"system step = 1e-300: must be >= 1e-09 s \(a nanosecond\)"),
    "denormal step": (lambda d: d.update(step=5e-324), r"system step = 5e-324: must be >= 1e-09 s"),
    "fractional Integer": (lambda d: b(d)["parameters"].update(substeps=2.5), r"b\.substeps = 2\.5: not a valid Integer"),
    "Boolean as Integer": (lambda d: b(d)["parameters"].update(substeps=True), r"b\.substeps = True: not a valid Integer"),
    "non-finite Real": (lambda d: b(d)["parameters"].update(m1=float("nan")), r"b\.m1 = nan: not a valid Real value"),
    "text as Real": (lambda d: b(d)["parameters"].update(m1="5"), r"b\.m1 = '5': not a valid Real value"),
    "number as Boolean": (lambda d: b(d)["parameters"].update(saturate=1), r"b\.saturate = 1: not a valid Boolean"),
    "number as String": (lambda d: b(d)["parameters"].update(integrator=4), r"b\.integrator = 4: not a valid String"),
    "end without dot": (lambda d: d["connections"].append(["aq", "b.tau[2]"]), r"'aq' must be 'component\.variable'"),
    "unknown component": (lambda d: d["connections"].append(["c.q[1]", "b.tau[2]"]),
                          r"connection c\.q\[1\] -> b\.tau\[2\]: no component named 'c'"),
    "unknown variable": (lambda d: d["connections"].append(["a.q[3]", "b.tau[2]"]), r"\(a\): no variable named 'q\[3\]'"),
    "input as source": (lambda d: d["connections"].append(["a.tau[1]", "b.tau[2]"]),
                        r"a\.tau\[1\] is not a Real or Integer output"),
    "output as target": (lambda d: d["connections"].append(["a.q[1]", "b.q[2]"]),
                         r"b\.q\[2\] is not a Real or Integer input"),
    "input twice": (lambda d: d["connections"].append(["a.q[1]", "b.tau[1]"]), r"b\.tau\[1\] is already connected"),
    "order short": (lambda d: d.update(order=["a"]), r"order \['a'\]: must name each component once \(a, b\)"),
    "order twice": (lambda d: d.update(order=["a", "b", "a"]), r"order \['a', 'b', 'a'\]: must name each"),
}


@pytest.mark.parametrize("case", BAD)
def test_bad_systems_are_named_in_one_line(fmu_dir, case):
    change, message = BAD[case]
    data = coupled(fmu_dir)
    change(data)
    with pytest.raises(UserError, match=message) as error:
        SystemDescription.from_dict(data)
    assert "\n" not in str(error.value)


def test_types_of_a_connection_must_match(fmu_dir):
    data = coupled(fmu_dir)
    add_controller(data, fmu_dir)
    with pytest.raises(UserError, match=r"c\.status -> b\.tau\[2\]: Integer output to Real input"):
        SystemDescription.from_dict(data)


def test_validation_keeps_what_it_read(fmu_dir):
    system = SystemDescription.from_dict(coupled(fmu_dir))
    assert system.order == ("a", "b") and system.step == 0.01
    assert [(w.source, w.output.name, w.target, w.input.name) for w in system.wires] == [
        ("a", "qd[1]", "b", "tau[1]"), ("b", "q[2]", "a", "tau[2]")]
    assert system.variable("b", "substeps").type == "Integer" and system.model("a").modelName == "TwoLinkPlant"


def test_json_round_trip(fmu_dir, tmp_path):
    system = closed_loop_system(fmu_dir, reference="sine", master="jacobi", controller={"N2": 15})
    path = tmp_path / "loop.json"
    path.write_text(system.to_json())
    assert SystemDescription.from_json(path) == system


def test_fmu_paths_are_relative_to_the_json_file(fmu_dir, tmp_path):
    data = coupled(fmu_dir)
    for component in data["components"]:
        component["fmu"] = os.path.relpath(component["fmu"], tmp_path)
    (tmp_path / "s.json").write_text(json.dumps(data))
    system = SystemDescription.from_json(tmp_path / "s.json")
    assert system.components[0].fmu.resolve() == (fmu_dir / "TwoLinkPlant.fmu").resolve()


BAD_JSON = {
    "syntax": ('{"components": [', r": not JSON \(Expecting value, line 1 column 17\)"),
    "unknown key": ('{"components": [], "stepsize": 0.01}',
                    r": stepsize: unknown key \(did you mean step\?\) \(known: components, "),
    "unknown component key": ('{"components": [{"name": "a", "fmu": "x.fmu", "parmeters": {}}]}',
                              r": components\[0\]\.parmeters: unknown key"),
    "missing field": ('{"connections": []}', r": components: missing"),
    "missing component field": ('{"components": [{"name": "a"}]}', r": components\[0\]\.fmu: missing"),
    "key twice": ('{"components": [], "step": 0.01, "step": 0.02}', r": step: given twice"),
    "text as number": ('{"components": [], "step": "0.01"}', r": step = '0\.01': must be a JSON number"),
    "Boolean as number": ('{"components": [], "step": true}', r": step = True: must be a JSON number"),
    "array as object": ('{"components": [{"name": "a", "fmu": "x.fmu", "parameters": []}]}',
                        r": components\[0\]\.parameters = \[\]: must be a JSON object"),
    "short connection": ('{"components": [], "connections": [["a.q[1]"]]}', r": connections\[0\]: must be a pair"),
    "number in order": ('{"components": [], "order": [1]}', r": order\[0\]: must be a string"),
    "not an object": ('[]', r": the system: must be a JSON object"),
    "FMU not there": ('{"components": [{"name": "a", "fmu": "Missing.fmu"}]}', r": FMU file .*Missing\.fmu: not found"),
}


BAD_BYTES = {
    "not UTF-8": (b'{"components": [], "master": "gau\xdfss"}', r": not UTF-8 text \(byte 0xdf at offset 33\)"),
    "nested 100,000 deep": (b"[" * 100_000 + b"]" * 100_000, r": nested too deeply$"),
    "5000-digit step": (b'{"components": [], "step": 1' + b"0" * 5000 + b"}",
                        r": not JSON \(Exceeds the limit \(4300 digits\) for integer string conversion"),
}


@pytest.mark.parametrize("case", {**BAD_JSON, **BAD_BYTES})
def test_bad_json_names_the_file_and_the_key(tmp_path, case):
    text, message = {**BAD_JSON, **BAD_BYTES}[case]
    path = tmp_path / "bad.json"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.raises(UserError, match=rf"^system file {re.escape(str(path))}{message}") as error:
        SystemDescription.from_json(path)
    assert "\n" not in str(error.value)


def twolink(*args, cwd):
    return subprocess.run([sys.executable, "-m", "orchestrator.cli", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=600)


def two_pairs(fmu_dir, folder, master="gauss-seidel"):
    """plant1/controller1 on the square, plant2/controller2 on the sine, in one JSON file (FMU paths relative)."""
    components, connections = [], []
    for n, reference in ((1, "square"), (2, "sine")):
        loop = closed_loop_system(fmu_dir, reference=reference)
        components += [{"name": f"{c.name}{n}", "fmu": os.path.relpath(c.fmu, folder), "model": c.model,
                        "parameters": c.parameters} for c in loop.components]
        connections += [[end.replace(".", f"{n}.", 1) for end in connection] for connection in loop.connections]
    path = folder / "two.json"
    path.write_text(json.dumps({"components": components, "connections": connections, "master": master}))
    return path


def test_cli_simulate_runs_two_arms_and_two_controllers_from_json(fmu_dir, tmp_path):
    system, out = two_pairs(fmu_dir, tmp_path), tmp_path / "two.csv"
    (tmp_path / "elsewhere").mkdir()
    result = twolink("simulate", "--system", str(system), "--stop-time", "1", "--out", str(out),
                     cwd=tmp_path / "elsewhere")
    assert result.returncode == 0, result.stderr
    two = pd.read_csv(out)
    for n, reference in ((1, "square"), (2, "sine")):
        single = run_closed_loop(closed_loop_system(fmu_dir, reference=reference), 1.0)
        columns = [c for c in single.columns if c not in ("time", "controller.step_time_us")]
        pair = two[[c.replace(".", f"{n}.", 1) for c in columns]].to_numpy()
        assert np.array_equal(pair, single[columns].to_numpy())
    assert single["controller.tau[1]"].abs().max() > 0  # the loops move


def test_cli_simulate_of_the_closed_loop_from_json_prints_its_metrics(fmu_dir, tmp_path):
    path = tmp_path / "loop.json"
    path.write_text(closed_loop_system(fmu_dir).to_json())
    result = twolink("simulate", "--system", str(path), "--stop-time", "0.2", "--out", str(tmp_path / "x.csv"),
                     cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "IAE q1, q2" in result.stdout and len(pd.read_csv(tmp_path / "x.csv")) == 21



def test_cli_metrics_of_a_system_that_is_not_the_loop_is_one_line_before_the_run(fmu_dir, tmp_path):
    result = twolink("simulate", "--system", str(two_pairs(fmu_dir, tmp_path)), "--metrics", "m.json", cwd=tmp_path)
    assert result.returncode == 2 and "metrics file m.json (--metrics): the system is not the closed loop" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and sorted(p.name for p in tmp_path.iterdir()) == ["two.json"]
@pytest.mark.parametrize("text, message", [
    ('{"components": [}', "not JSON"), ('{"components": [], "master2": "jacobi"}', "master2: unknown key"),
    ('{"step": 0.01}', "components: missing"), ('{"components": {}}', "components = {}: must be a JSON array"),
])
def test_cli_bad_json_is_one_line(tmp_path, text, message):
    path = tmp_path / "bad.json"
    path.write_text(text)
    result = twolink("simulate", "--system", str(path), "--out", str(tmp_path / "x.csv"), cwd=tmp_path)
    assert result.returncode == 2 and f"system file {path}: " in result.stderr and message in result.stderr
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_cli_export_ssp_writes_the_system_of_a_json_file(fmu_dir, tmp_path):
    out = tmp_path / "two.ssp"
    result = twolink("export-ssp", "--system", str(two_pairs(fmu_dir, tmp_path, "jacobi")), "--out", str(out),
                     cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    with zipfile.ZipFile(out) as archive:
        system = ET.fromstring(archive.read(SSD_NAME)).find("ssd:System", NS)
    assert [c.get("name") for c in system.iterfind("ssd:Elements/ssd:Component", NS)] == [
        "controller1", "plant1", "controller2", "plant2"]
    assert len(system.findall("ssd:Connections/ssd:Connection", NS)) == 12
    result = twolink("export-ssp", "--system", str(two_pairs(fmu_dir, tmp_path)), "--out", str(out), cwd=tmp_path)
    assert result.returncode == 2 and "master 'gauss-seidel': SSP tools step Jacobi" in result.stderr


def simulate_with_controller_parameter(fmu_dir, tmp_path, name: str, value):
    """`twolink simulate --system` of the closed loop whose controller has `name` = `value` in its parameters."""
    data = json.loads(closed_loop_system(fmu_dir).to_json())
    next(c for c in data["components"] if c["name"] == "controller")["parameters"][name] = value
    path = tmp_path / "loop.json"
    path.write_text(json.dumps(data))
    return twolink("simulate", "--system", str(path), "--stop-time", "0.2", "--out", str(tmp_path / "x.csv"),
                   cwd=tmp_path)


def test_cli_an_input_set_as_a_parameter_is_refused_before_the_run(fmu_dir, tmp_path):
    result = simulate_with_controller_parameter(fmu_dir, tmp_path, "q[1]", 0.0)
    assert result.returncode == 2 and "controller.q[1] = 0.0: q[1] is an input set by the connection from plant.q[1]" \
        in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and not (tmp_path / "x.csv").exists()


def test_cli_an_unconnected_input_is_a_constant_and_the_metrics_follow(fmu_dir, tmp_path):
    result = simulate_with_controller_parameter(fmu_dir, tmp_path, "r[1]", 0.25)
    assert result.returncode == 0 and "IAE q1, q2" in result.stdout, result.stderr
