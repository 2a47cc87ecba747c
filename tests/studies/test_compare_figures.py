"""compare's Fig. 6/7 say what they show: both torques, a clipped torque axis marked with the peak, and
the cases that coincide (within COINCIDE_TOL) named; drawn on a Figure without pyplot."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from orchestrator.studies.compare import CASES, COINCIDE_TOL, PLOTTED, coinciding, figure

LIMITS = ((-200.0, -100.0), (200.0, 100.0))
UNCONSTRAINED, EXACT = ("unconstrained", "exact"), ("variable", "exact")
DECOUPLED = [case for case in PLOTTED if case[1] == "decoupled"]
BOX = [case for case in PLOTTED if case[1] == "box"]


def run(scale: float, peak: float = 300.0) -> pd.DataFrame:
    """A made-up result: angles `scale` sin t, torques asked up to `peak` N.m at joint 1, applied clipped."""
    t = np.linspace(0.0, 2.0, 201)
    asked1, asked2 = peak * np.sin(3 * t), 80.0 * np.sin(3 * t)
    return pd.DataFrame({"time": t, "plant.q[1]": scale * np.sin(t), "plant.q[2]": -scale * np.sin(t),
                         "controller.tau_mpc[1]": asked1, "controller.tau_mpc[2]": asked2,
                         "plant.tau_applied[1]": np.clip(asked1, -200, 200), "plant.tau_applied[2]": asked2,
                         "controller.r_used[1]": np.sin(t), "controller.r_used[2]": -np.sin(t)})


def runs(scales: dict, peak: float = 300.0) -> dict:
    """Every PLOTTED case of the square reference, scale 1.0 unless given."""
    return {("square", *case): run(scales.get(case, 1.0), peak) for case in PLOTTED}


def texts(fig) -> str:
    return " | ".join(t.get_text() for t in fig.texts + [t for ax in fig.axes for t in ax.texts])


def test_every_case_of_the_table_is_drawn():
    assert set(PLOTTED) == set(CASES) and {UNCONSTRAINED, EXACT} | set(DECOUPLED) | set(BOX) == set(CASES)


def test_cases_within_the_tolerance_coincide_and_no_others():
    apart = 2 * COINCIDE_TOL  # in q, on top of sin t
    given = runs({UNCONSTRAINED: 0.9, EXACT: 1.0 + apart})
    assert coinciding(given, "square") == [[UNCONSTRAINED], DECOUPLED + BOX, [EXACT]]
    given = runs({UNCONSTRAINED: 0.9, EXACT: 1.0 + COINCIDE_TOL / 2})
    assert coinciding(given, "square") == [[UNCONSTRAINED], DECOUPLED + BOX + [EXACT]]


def test_figure_names_the_coinciding_cases_and_draws_each_once():
    fig = figure(runs({UNCONSTRAINED: 0.9, EXACT: 1.1, **{case: 1.05 for case in BOX}}), "square", "t", *LIMITS)
    note = texts(fig)
    assert "One curve for tech1, tech2, variable + decoupled; tech1, tech2, variable + box" in note
    assert f"<= {COINCIDE_TOL:g}" in note
    assert [line.get_label() for line in fig.axes[0].lines] == [
        "unconstrained", "tech1, tech2, variable + decoupled", "tech1, tech2, variable + box", "variable + exact",
        "reference"]


def test_the_unconstrained_curve_lies_wide_under_the_others():
    """On the sine the box mapping follows the unconstrained case within a hair: it must not hide it (issue 31)."""
    fig = figure(runs({UNCONSTRAINED: 1.0 + 2 * COINCIDE_TOL}), "square", "t", *LIMITS)
    for ax in fig.axes:
        curves = [line for line in ax.lines if len(line.get_ydata()) > 2 and line.get_label() != "reference"]
        unconstrained = [line for line in curves if line.get_color() == "C0"]  # the first group's colour
        others = [line for line in curves if line.get_color() != "C0"]
        assert len(unconstrained) in (1, 2) and others
        assert min(line.get_linewidth() for line in unconstrained) > 2 * max(line.get_linewidth() for line in others)
        assert max(line.get_zorder() for line in unconstrained) < min(line.get_zorder() for line in others)


def test_torque_axes_draw_asked_dashed_and_applied_solid():
    fig = figure(runs({}), "square", "t", *LIMITS)  # the cases coincide: one curve of each
    for ax, limit in zip(fig.axes[2:], (200.0, 100.0)):
        curves = {line.get_linestyle(): np.asarray(line.get_ydata()) for line in ax.lines if len(line.get_ydata()) > 2}
        assert sorted(curves) == ["-", "--"]
        assert np.abs(curves["-"]).max() <= limit  # applied
    asked = fig.axes[2].lines[0] if fig.axes[2].lines[0].get_linestyle() == "--" else fig.axes[2].lines[1]
    assert np.abs(np.asarray(asked.get_ydata())).max() == pytest.approx(300.0, rel=1e-3)


@pytest.mark.parametrize("peak, clipped", [(1113.0, True), (450.0, False)])
def test_clipped_torque_axis_says_how_far_the_torque_asked_went(peak, clipped):
    fig = figure(runs({}, peak=peak), "square", "t", *LIMITS)
    notes = [t.get_text() for t in fig.axes[2].texts]
    assert fig.axes[2].get_ylim() == (-500.0, 500.0)
    if clipped:
        assert len(notes) == 1 and notes[0].startswith("axis clipped at -500 / 500 N.m:\n")
        assert notes[0].endswith(" asked up to 1113 N.m")
    else:
        assert notes == []


def test_drawing_imports_no_pyplot(tmp_path):
    code = (f"import sys\nsys.path.insert(0, {str(Path(__file__).parent)!r})\nimport test_compare_figures as t\n"
            "from orchestrator.studies.compare import figure, save_figure\nfrom pathlib import Path\n"
            f"save_figure(figure(t.runs({{}}), 'square', 't', *t.LIMITS), Path({str(tmp_path)!r}) / 'f.png')\n"
            "print('matplotlib.pyplot' in sys.modules)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.stdout.strip() == "False", result.stderr
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
