"""plot-sweep's heat maps say what they show: colour bar, its range, the key, cells from fewer points."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd

from orchestrator.studies.sweep.store import RESULTS_CSV
from orchestrator.studies.sweep.plot import cells, metric_frame, plot
from orchestrator.studies.sweep.worker import METRIC_COLUMNS


def frame(ratios: dict, missing=(), failed=()) -> pd.DataFrame:
    """Points on (controller.lambda x controller.Nu) x 3 references, technique tech1 (1) or variable (ratio)."""
    rows = []
    for (lam, nu), ratio in ratios.items():
        for reference in ("a", "b", "c"):
            for technique, value in (("tech1", 1.0), ("variable", ratio)):
                if (lam, nu, reference) in missing and technique == "variable":
                    continue
                status = "timeout" if (lam, nu, reference) in failed and technique == "variable" else "ok"
                rows.append({"point": f"{lam}{nu}{reference}{technique}", "controller.lambda": lam,
                             "controller.Nu": nu, "reference": reference, "controller.technique": technique,
                             "iae_q1": value, "iae_q2": 0.0, "status": status})
    return pd.DataFrame(rows)


def test_a_ratio_map_labels_its_colour_bar_spans_the_data_and_keys_its_cells():
    data = frame({(1e-4, 2): 0.85, (1e-4, 3): 1.18, (1e-3, 2): 0.97, (1e-3, 3): 1.0},
                 missing={(1e-3, 2, "c")}, failed={(1e-3, 3, "a"), (1e-3, 3, "b"), (1e-3, 3, "c")})
    kept = metric_frame(data, "iae", ["controller.technique=variable"], "controller.technique=tech1")
    table = cells(kept, "controller.lambda", "controller.Nu", [], "gmean")
    by = table.set_index(["controller.lambda", "controller.Nu"])
    assert by.loc[(1e-3, 2), "used"] == 2 and by.loc[(1e-4, 2), "used"] == 3 and np.isnan(by.loc[(1e-3, 3), "value"])
    fig = plot(table, "controller.lambda", "controller.Nu", [], "t", "iae", ratio=True)
    heat, bar = fig.axes[0], fig.axes[1]
    assert bar.get_ylabel() == "iae / iae of the baseline (< 1: better)"
    ticks = [t for t in bar.get_yticks() if bar.get_ylim()[0] <= t <= bar.get_ylim()[1]]
    assert len(ticks) >= 5 and min(ticks) <= 0.85 + 1e-9 and max(ticks) >= 1.18 - 1e-9  # was: 0.90 and 1.00
    texts = [t.get_text() for t in heat.texts]
    assert "2 of 3" in "\n".join(texts) and any(t.startswith("no result\n3 failed") for t in texts)
    key = [t.get_text() for t in fig.legends[0].get_texts()]
    assert key[0].startswith("grey: no result") and key[1].startswith("hatched:") and "'n of 3'" in key[2]


CALLER = """
import sys
import matplotlib
matplotlib.use("svg")  # a notebook's or a script's own backend
from orchestrator.studies.sweep.plot import plot_sweep
written = plot_sweep(sys.argv[1], "controller.lambda", "controller.Nu", "iae", baseline="controller.technique=tech1")
print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules, written.name)
"""


def test_plot_sweep_keeps_the_caller_s_backend_and_pyplot_untouched(tmp_path):
    data = frame({(1e-4, 2): 0.85, (1e-4, 3): 1.18, (1e-3, 2): 0.97, (1e-3, 3): 1.0})
    for column in METRIC_COLUMNS:
        data[column] = data.get(column, 0.0)
    data.assign(worker="local").to_csv(tmp_path / RESULTS_CSV, index=False)
    out = subprocess.run([sys.executable, "-c", CALLER, str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["svg", "False", "plot-iae.png"]
