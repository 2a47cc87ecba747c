"""The paper's comparison (Fig. 6 and 7): techniques and mappings on a square and a sine reference."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from controller_fmu.reference import ReferenceSettings
from orchestrator.cosim import interrupts
from orchestrator.cosim.description import SystemDescription
from orchestrator.cosim.outputs import OutputSet
from orchestrator.defaults import STOP_TIME
from orchestrator.errors import Interrupted
from orchestrator.registry import CONTROLLER, PLANT, torque_limits
from orchestrator.studies.checks import value_of, warn_about
from orchestrator.studies.metrics import summary
from orchestrator.studies.models import checked
from orchestrator.studies.scenario import run_closed_loop
from plant_fmu.model import ArmParameters
from twolink_shared.declarations import parameters, values

REFERENCES = ("square", "sine")
# (technique, mapping): the unconstrained case, the paper's three techniques with its mapping
# (eq. 12, which the paper used in its simulations), the same with eq. (10), and ours.
CASES = (("unconstrained", "exact"),
         ("tech1", "decoupled"), ("tech2", "decoupled"), ("variable", "decoupled"),
         ("tech1", "box"), ("tech2", "box"), ("variable", "box"),
         ("variable", "exact"))
PLOTTED = CASES  # the figures draw every case of the table (those that coincide as one curve)
COLUMNS = ["reference", "technique", "mapping", "iae_q1", "iae_q2", "max_abs_tau1", "max_abs_tau2",
           "max_violation", "overshoot_q1", "overshoot_q2"]
# The table's max |tau| is the torque the MPC asked for: the torque sent is clipped to the limits in every case.
METRIC_OF_COLUMN = {"max_abs_tau1": "max_abs_tau_mpc1", "max_abs_tau2": "max_abs_tau_mpc2"}


def case_label(technique: str, mapping: str) -> str:
    return "unconstrained" if technique == "unconstrained" else f"{technique} + {mapping}"


def case_parameters(reference: str, technique: str, mapping: str, tail: str) -> dict:
    """The controller's parameters a case sets: its reference (of kind `reference`, at its documented shape),
    technique, mapping and tail."""
    return {**values(ReferenceSettings.default(reference)), "technique": technique, "mapping": mapping, "tail": tail}


def compared_parameters() -> set[str]:
    """``controller.NAME`` of every parameter the cases set: a value given for one would be lost."""
    return {f"{CONTROLLER.instance}.{name}" for name in case_parameters(REFERENCES[0], *CASES[0], "zero")}


def case_system(loop: SystemDescription, reference: str, technique: str, mapping: str, tail: str):
    """`loop` with its controller's case_parameters; the rest (the FMUs, the master, the arm, the limits) is the
    loop's."""
    return checked(loop.with_parameters({CONTROLLER.instance: case_parameters(reference, technique, mapping, tail)}))


def run_cases(loop: SystemDescription, tail: str, stop_time: float):
    """{(reference, technique, mapping): result frame} for every reference and case of `loop` (case_system)."""
    runs = {}
    for reference in REFERENCES:
        for technique, mapping in CASES:
            description = case_system(loop, reference, technique, mapping, tail)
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


# Curves closer than this (rad for q, N.m for the torques) over the whole run are drawn once and said to coincide.
COINCIDE_TOL = 1e-9
TORQUE_AXIS_LIMITS = 2.5  # the torque axes span 2.5 x the limits: the limits and the clipping stay readable
LIMIT_STYLE: dict[str, Any] = {"color": "0.35", "linestyle": "-.", "linewidth": 0.9}
UNCONSTRAINED = CASES[0]
# The unconstrained case is drawn wide and pale under the others: where a case follows it closely (the sine's box
# mapping) it stays visible as a band around that curve instead of hiding beneath it.
UNDERLAY: dict[str, Any] = {"linewidth": 4.0, "alpha": 0.4, "zorder": 1.5}
PLOTTED_SIGNALS = ("plant.q[1]", "plant.q[2]", "controller.tau_mpc[1]", "controller.tau_mpc[2]",
                   "plant.tau_applied[1]", "plant.tau_applied[2]")


def coinciding(runs: dict, reference: str, tol: float = COINCIDE_TOL) -> list[list[tuple[str, str]]]:
    """PLOTTED cases of `reference` in groups whose angles and torques (asked and applied) differ by at most
    `tol` at every row (each case joins the first group it matches), in PLOTTED's order."""
    groups: list[list[tuple[str, str]]] = []
    for case in PLOTTED:
        signals = runs[(reference, *case)][list(PLOTTED_SIGNALS)].to_numpy()
        for group in groups:
            first = runs[(reference, *group[0])][list(PLOTTED_SIGNALS)].to_numpy()
            if first.shape == signals.shape and abs(first - signals).max() <= tol:
                group.append(case)
                break
        else:
            groups.append([case])
    return groups


def group_label(group: list[tuple[str, str]]) -> str:
    """'tech1, tech2, variable + decoupled' for cases of one mapping, else their labels joined by ' = '."""
    mappings = {mapping for _, mapping in group}
    if len(group) > 1 and len(mappings) == 1 and all(t != "unconstrained" for t, _ in group):
        return f"{', '.join(t for t, _ in group)} + {group[0][1]}"
    return " = ".join(case_label(*case) for case in group)


def figure(runs: dict, reference: str, title: str, tau_min, tau_max) -> Figure:
    """Laid out like the paper's Fig. 6/7: (a), (b) the angles with the reference, (c), (d) the torques, asked
    by the MPC (dashed) and applied by the actuator (solid). Cases that coincide (COINCIDE_TOL) are one curve,
    said so on the figure; a torque axis that cuts off the torque asked says how far it went."""
    fig = Figure(figsize=(9, 12))
    FigureCanvasAgg(fig)
    axes = fig.subplots(4, 1, sharex=True)
    groups = coinciding(runs, reference)
    colors = [f"C{i}" for i in range(len(groups))]
    for group, color in zip(groups, colors):
        frame = runs[(reference, *group[0])]
        style = UNDERLAY if UNCONSTRAINED in group else {}
        for j, ax in zip((1, 2), axes[:2]):
            ax.plot(frame["time"], frame[f"plant.q[{j}]"], color=color, label=group_label(group),
                    **{"linewidth": 1.5, **style})
        for j, ax in zip((1, 2), axes[2:]):
            ax.step(frame["time"], frame[f"controller.tau_mpc[{j}]"], where="post", color=color, linestyle="--",
                    **{"linewidth": 0.9, **style})
            ax.step(frame["time"], frame[f"plant.tau_applied[{j}]"], where="post", color=color,
                    **{"linewidth": 1.1, **style})
    frame = runs[(reference, *PLOTTED[0])]
    for j, ax in zip((1, 2), axes[:2]):
        ax.plot(frame["time"], frame[f"controller.r_used[{j}]"], "k:", linewidth=1.2, label="reference")
        ax.set_ylabel(f"q{j} [rad]")
        ax.set_title(f"({'ab'[j - 1]}) The angle of link {j}", fontsize=10)
    for j, (ax, low, high) in enumerate(zip(axes[2:], tau_min, tau_max), start=1):
        _torque_axis(ax, j, low, high, [(group, runs[(reference, *group[0])]) for group in groups])
    handles, labels = axes[0].get_legend_handles_labels()
    styles = [Line2D([], [], color="grey", linestyle="--", linewidth=0.9),
              Line2D([], [], color="grey", linewidth=1.1), Line2D([], [], **LIMIT_STYLE)]
    fig.legend(handles + styles, labels + ["torque asked (MPC)", "torque applied (actuator)", "torque limit"],
               loc="upper center", ncol=3, fontsize=8, bbox_to_anchor=(0.5, 0.945))
    axes[3].set_xlabel("time [s]")
    fig.suptitle(title, y=0.995, fontsize=11)  # two lines: the run, and the arm and limits it is for
    fig.text(0.5, 0.005, _coincidence_note(runs, reference, groups), ha="center", va="bottom", fontsize=8, wrap=True)
    fig.tight_layout(rect=(0, 0.035, 1, 0.9))
    return fig


def _torque_axis(ax, joint: int, low: float, high: float, drawn: list):
    """Limits, range and the clipping note of the torque axis of `joint`; `drawn`: (group, frame) plotted."""
    for limit in (low, high):
        ax.axhline(limit, **LIMIT_STYLE)
    bottom, top = TORQUE_AXIS_LIMITS * low, TORQUE_AXIS_LIMITS * high
    ax.set_ylim(bottom, top)
    ax.set_ylabel(f"tau{joint} [N.m]")
    ax.set_title(f"({'cd'[joint - 1]}) The torque of input {joint}: asked (dashed), applied (solid)", fontsize=10)
    beyond = [(float(frame[f"controller.tau_mpc[{joint}]"].abs().max()), group) for group, frame in drawn]
    clipped = sorted(((peak, group) for peak, group in beyond if peak > min(-bottom, top)), key=lambda b: -b[0])
    if clipped:
        text = "\n".join(f"{group_label(group)} asked up to {peak:.0f} N.m" for peak, group in clipped)
        ax.text(0.01, 0.97, f"axis clipped at {bottom:.0f} / {top:.0f} N.m:\n{text}", transform=ax.transAxes,
                va="top", fontsize=7.5, bbox={"facecolor": "white", "edgecolor": "0.6", "alpha": 0.9})


def _coincidence_note(runs: dict, reference: str, groups: list) -> str:
    """What the figure draws as one curve, and the closest of the curves it draws apart."""
    shared = [group_label(group) for group in groups if len(group) > 1]
    text = (f"One curve for {'; '.join(shared)}: their angles and torques coincide (max |difference| <= "
            f"{COINCIDE_TOL:g} rad and N.m over the whole run)." if shared else
            f"No two cases coincide within {COINCIDE_TOL:g} rad and N.m.")
    q = ["plant.q[1]", "plant.q[2]"]
    apart = [(float(abs(runs[(reference, *a[0])][q].to_numpy() - runs[(reference, *b[0])][q].to_numpy()).max()),
              a, b) for i, a in enumerate(groups) for b in groups[i + 1:]]
    if apart:
        dq, a, b = min(apart, key=lambda pair: pair[0])
        text += f" Closest curves drawn apart: {group_label(a)} and {group_label(b)}, max |dq| = {dq:.2g} rad."
    return text


def save_figure(fig, path: Path):
    """Writes `fig` as PNG; a pyplot figure (one with a manager) is closed after."""
    try:
        fig.savefig(path, format="png", dpi=110)
    finally:
        if fig.canvas.manager is not None:
            import matplotlib.pyplot as plt
            plt.close(fig)


# What a previous version or a user may have left in the folder that looks like the comparison's output.
OUTPUT_PATTERNS = ("metrics*.csv", "fig*.png")


def arm_caption(system) -> str:
    """What arm and limits a comparison is for: the plant's arm parameters that differ from Table 1 (and the
    controller's model of them where it differs from the plant), and both actuators' limits."""
    changed = []
    for p in parameters(ArmParameters):
        in_plant = value_of(system, PLANT.instance, p.name)
        in_model = value_of(system, CONTROLLER.instance, f"arm.{p.name}")
        if in_plant != p.default or in_model != p.default:
            unit = f" {p.unit}" if p.unit else ""
            model = "" if in_model == in_plant else f" (the controller's model: {in_model:g}{unit})"
            changed.append(f"{p.name} = {in_plant:g}{unit}{model}")
    arm = "Table 1's arm" if not changed else f"arm: Table 1 but {', '.join(changed)}"
    limits = [f"|tau{i}| <= {value_of(system, PLANT.instance, f'tau_max[{i}]'):g}" for i in (1, 2)]
    return f"{arm}; actuator limits {', '.join(limits)} N.m"


def write_comparison(loop: SystemDescription, out_dir: Path, stop_time: float = STOP_TIME,
                     strict: bool = False) -> OutputSet:
    """Runs every case of the closed loop `loop` (case_system) with both prediction tails; the default tail gives
    metrics.csv and the figures. The loop's checks (studies/checks.py) warn once, after the output folder's, before
    the first run (strict: refuse).

    The whole set goes into `out_dir` only once every run and figure succeeded (cosim.outputs.OutputSet):
    then the files a previous comparison wrote there and this one did not are removed.
    Returns the set: `written`, `removed`.
    """
    from controller_fmu.core import TAILS, ControllerSettings

    default_tail = ControllerSettings().tail
    tau_min, tau_max = torque_limits(loop.parameter_values(CONTROLLER.instance))
    master = loop.master
    with OutputSet(out_dir, owned=OUTPUT_PATTERNS) as output:
        warn_about(loop, strict)
        caption = arm_caption(loop)
        for tail in sorted(TAILS, key=lambda t: t != default_tail):
            suffix = "" if tail == default_tail else f"_tail-{tail}"
            runs = run_cases(loop, tail, stop_time)
            table = metrics_table(runs, tau_min, tau_max)
            table.to_csv(output.path(f"metrics{suffix}.csv"), index=False, float_format="%.6g")
            for number, reference in zip((6, 7), REFERENCES):
                title = (f"Fig. {number} reproduced: {reference} reference, tail = {tail}"
                         f"{' (default)' if tail == default_tail else ''}, master = {master}\n{caption}")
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
