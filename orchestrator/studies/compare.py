"""The paper's comparison (Fig. 6 and 7): techniques and mappings on a square and a sine reference."""
from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from orchestrator.cosim import interrupts
from orchestrator.cosim.outputs import OutputSet
from orchestrator.errors import Interrupted
from orchestrator.registry import torque_limits
from orchestrator.studies.metrics import summary
from orchestrator.studies.scenario import closed_loop_system, run_closed_loop

REFERENCES = ("square", "sine")
# (technique, mapping): the unconstrained case, the paper's three techniques with its mapping
# (eq. 12, which the paper used in its simulations), the same with eq. (10), and ours.
CASES = (("unconstrained", "exact"),
         ("tech1", "decoupled"), ("tech2", "decoupled"), ("variable", "decoupled"),
         ("tech1", "box"), ("tech2", "box"), ("variable", "box"),
         ("variable", "exact"))
PLOTTED = (("unconstrained", "exact"), ("tech1", "decoupled"), ("tech2", "decoupled"),
           ("variable", "decoupled"), ("variable", "exact"))
COLUMNS = ["reference", "technique", "mapping", "iae_q1", "iae_q2", "max_abs_tau1", "max_abs_tau2",
           "max_violation", "overshoot_q1", "overshoot_q2"]
# The table's max |tau| is the torque the MPC asked for: the torque sent is clipped to the limits in every case.
METRIC_OF_COLUMN = {"max_abs_tau1": "max_abs_tau_mpc1", "max_abs_tau2": "max_abs_tau_mpc2"}


def case_label(technique: str, mapping: str) -> str:
    return "unconstrained" if technique == "unconstrained" else f"{technique} + {mapping}"


def run_cases(fmu_dir: Path, tail: str, stop_time: float, master: str, controller: dict | None = None):
    """{(reference, technique, mapping): result frame} for every reference and case."""
    runs = {}
    for reference in REFERENCES:
        for technique, mapping in CASES:
            parameters = {"technique": technique, "mapping": mapping, "tail": tail, **(controller or {})}
            description = closed_loop_system(fmu_dir, reference=reference, master=master, controller=parameters)
            try:
                runs[(reference, technique, mapping)] = run_closed_loop(description, stop_time)
            except Interrupted as interrupt:
                interrupt.where = f"{reference}, {case_label(technique, mapping)}, tail {tail}"
                raise
    return runs


def metrics_table(runs: dict, tau_min, tau_max) -> pd.DataFrame:
    rows = []
    for (reference, technique, mapping), frame in runs.items():
        m = summary(frame, tau_min, tau_max)
        rows.append({"reference": reference, "technique": technique,
                     "mapping": "-" if technique == "unconstrained" else mapping,
                     **{column: m[METRIC_OF_COLUMN.get(column, column)] for column in COLUMNS[3:]}})
    return pd.DataFrame(rows, columns=COLUMNS)


def figure(runs: dict, reference: str, title: str, tau_min, tau_max) -> Figure:
    """Laid out like the paper's Fig. 6/7: (a), (b) the angles with the reference, (c), (d) the torques.

    A Figure of its own, outside pyplot: the caller's backend and current figure stay as they were."""
    fig = Figure(figsize=(8, 11))
    axes = fig.subplots(4, 1, sharex=True)
    for technique, mapping in PLOTTED:
        frame = runs[(reference, technique, mapping)]
        for j, ax in zip((1, 2), axes[:2]):
            ax.plot(frame["time"], frame[f"plant.q[{j}]"], label=case_label(technique, mapping))
        for j, ax in zip((1, 2), axes[2:]):
            ax.step(frame["time"], frame[f"controller.tau_mpc[{j}]"], where="post", linewidth=0.9)
    frame = runs[(reference, *PLOTTED[0])]
    for j, ax in zip((1, 2), axes[:2]):
        ax.plot(frame["time"], frame[f"controller.r_used[{j}]"], "k--", linewidth=1, label="reference")
        ax.set_ylabel(f"q{j} [rad]")
        ax.set_title(f"({'ab'[j - 1]}) The angle of link{j}", fontsize=10)
    for j, (ax, low, high) in enumerate(zip(axes[2:], tau_min, tau_max), start=1):
        ax.axhline(high, color="k", linestyle=":", linewidth=1)
        ax.axhline(low, color="k", linestyle=":", linewidth=1, label="limit (the actuator clips)")
        ax.set_ylim(2.5 * low, 2.5 * high)
        ax.set_ylabel(f"tau{j} asked [N.m]")
        ax.set_title(f"({'cd'[j - 1]}) The torque of input{j}, as the MPC asked it", fontsize=10)
    axes[0].legend(fontsize=8, ncol=2)
    axes[3].legend(fontsize=8, loc="lower right")
    axes[3].set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def save_figure(fig: Figure, path: Path):
    fig.savefig(path, format="png", dpi=110)


# What a previous version or a user may have left in the folder that looks like the comparison's output.
OUTPUT_PATTERNS = ("metrics*.csv", "fig*.png")


def write_comparison(fmu_dir: Path, out_dir: Path, stop_time: float = 10.0, master: str = "gauss-seidel",
                     controller: dict | None = None) -> OutputSet:
    """Runs every case with both prediction tails; the default tail gives metrics.csv and the figures.

    The whole set goes into `out_dir` only once every run and figure succeeded (cosim/outputs.py's OutputSet):
    then the files a previous comparison wrote there and this one did not are removed.
    Returns the set: `written`, `removed`.
    """
    from controller_fmu.core import TAILS, ControllerSettings

    default_tail = ControllerSettings().tail
    tau_min, tau_max = torque_limits(controller or {})
    with OutputSet(out_dir) as output:
        for tail in sorted(TAILS, key=lambda t: t != default_tail):
            suffix = "" if tail == default_tail else f"_tail-{tail}"
            runs = run_cases(fmu_dir, tail, stop_time, master, controller)
            table = metrics_table(runs, tau_min, tau_max)
            table.to_csv(output.path(f"metrics{suffix}.csv"), index=False, float_format="%.6g")
            for number, reference in zip((6, 7), REFERENCES):
                title = (f"Fig. {number} reproduced: {reference} reference, tail = {tail}"
                         f"{' (default)' if tail == default_tail else ''}, master = {master}")
                # matplotlib imports parts of itself while drawing: a KeyboardInterrupt in the middle of an
                # import leaves a half-imported module (seen: ImportError, exit 1). Ctrl-C waits for the figure.
                with interrupts.deferred():
                    save_figure(figure(runs, reference, title, tau_min, tau_max),
                                output.path(f"fig{number}_{reference}{suffix}.png"))
        output.commit()
    return output


def foreign_files(output: OutputSet) -> list[Path]:
    """Files in the output folder that look like the comparison's but no comparison there wrote (left as they are)."""
    ours = set(output.written) | set(output.removed)
    return sorted(p for pattern in OUTPUT_PATTERNS for p in output.folder.glob(pattern) if p not in ours)
