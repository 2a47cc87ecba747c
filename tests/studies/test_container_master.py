"""`--master container` in `twolink simulate`, `compare` and `sweep`: the loop runs inside FMPy's container FMU
(orchestrator/cosim/container.py), which steps Jacobi-fashion, so each command gives what it gives with
`--master jacobi` (delay compensation on in both). The container calls the same FMUs with the same inputs in the
same order as the Python master, so the numbers agree to the last bit; only the wall-time columns differ.
"""
from __future__ import annotations

from pathlib import Path

import pandas as pd
from helpers import twolink

import orchestrator
from orchestrator.studies.sweep.worker import TIMING_COLUMNS


def test_simulate_writes_what_the_jacobi_master_writes(standalone_dir, tmp_path):
    outputs = {}
    for master in ("container", "jacobi"):
        out = tmp_path / f"{master}.csv"
        run = twolink("simulate", "--fmu-dir", str(standalone_dir), "--master", master, "--reference", "sine",
                      "--record-every", "3", "--no-timing", "--out", str(out))
        assert run.returncode == 0, run.stderr
        outputs[master] = out.read_bytes(), run.stdout.replace(str(out), "OUT")
    assert outputs["container"] == outputs["jacobi"]
    assert len(outputs["jacobi"][0].splitlines()) == 1 + 1 + 334  # header, t = 0, every 3rd step and the end


def test_compare_gives_the_jacobi_master_s_metrics(standalone_dir, tmp_path):
    tables = {}
    for master in ("container", "jacobi"):
        orchestrator.compare(standalone_dir, tmp_path / master, stop_time=1.0, master=master)
        tables[master] = [pd.read_csv(tmp_path / master / name) for name in ("metrics.csv", "metrics_tail-hold.csv")]
    for container, jacobi in zip(tables["container"], tables["jacobi"]):
        timing = [c for c in jacobi.columns if "step_time" in c]
        assert len(jacobi) >= 12
        pd.testing.assert_frame_equal(container.drop(columns=timing), jacobi.drop(columns=timing))


def test_a_sweep_through_the_container_equals_the_jacobi_master_point_for_point(standalone_dir, tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text('stop_time = 2.0\nmaster = ["jacobi", "container"]\n[grid]\n'
                    '"controller.technique" = ["tech1", "variable"]\n"controller.lambda" = [1e-4, 1e-3]\n'
                    '"plant.m2" = {scale = [0.8, 1.2], also = ["I2"]}\nreference = [{kind = "sine"}]\n')
    frame = orchestrator.sweep(spec, tmp_path / "sweep", standalone_dir, workers=1)
    assert (frame["status"] == "ok").all() and len(frame) == 16
    settings = ["controller.technique", "controller.lambda", "plant.m2.scale"]
    results = [c for c in frame.columns if c not in (*TIMING_COLUMNS, "point", "master", *settings)
               and not c.startswith(("controller.", "plant.", "reference"))]
    by_master = {master: rows.set_index(settings).sort_index()[results] for master, rows in frame.groupby("master")}
    assert len(by_master["container"]) == 8 and "iae_q1" in results
    pd.testing.assert_frame_equal(by_master["container"], by_master["jacobi"])


def test_the_container_is_built_once_per_runner_and_reset_between_points(standalone_dir, monkeypatch):
    from orchestrator.cosim import container
    from orchestrator.studies.sweep.worker import PointRunner

    built = []
    write = container.write_container_fmu
    monkeypatch.setattr(container, "write_container_fmu", lambda *a, **k: built.append(a) or write(*a, **k))
    runner = PointRunner(Path(standalone_dir))
    try:
        rows = [runner.run({"controller": {"lambda": value}, "plant": {}, "master": "container", "stop_time": 0.5})
                for value in (1e-4, 1e-3, 1e-4)]
    finally:
        runner.close()
    assert [row["status"] for row in rows] == ["ok"] * 3 and len(built) == 1
    assert rows[0]["iae_q1"] == rows[2]["iae_q1"] != rows[1]["iae_q1"]  # nothing of the second point left over
