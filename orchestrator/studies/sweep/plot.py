"""`twolink plot-sweep DIR --x PARAM --y PARAM --metric METRIC`: heat maps of a sweep's result table.

- METRIC: a result column (iae_q1, max_violation, ...) or `iae` (iae_q1 + iae_q2).
- `--where PARAM=VALUE` (repeatable) keeps only those points, e.g. controller.technique=variable.
- `--baseline PARAM=VALUE` plots a ratio: each point's metric over the metric of the point with the
  same settings but PARAM=VALUE, e.g. `--where controller.technique=variable --baseline
  controller.technique=tech1` is IAE(variable) / IAE(tech1); below 1 the point beats its baseline.
- `--facet PARAM` (up to two): one panel per value, the first across, the second down.
- A cell aggregates the points that fall in it (the settings not on an axis, a facet or in --where:
  references, mass scales, ...): `--aggregate`, by default the geometric mean for ratios and the median
  otherwise. A cell with a failed point (its own or its baseline's status not "ok") is hatched and
  says how many failed; a cell with no successful point is grey ("no result").
- A cell whose value is from fewer points than the fullest cell's (failed points, an unfinished sweep) says
  "n of N"; the figure's key says what grey, hatched and "n of N" mean.
- `--x`, `--y`, `--facet`, `--where`, `--baseline` take a settings column; a scaled arm parameter by its
  SPEC key too (`plant.m2` for the column `plant.m2.scale`). An unknown name lists the columns.
- `--table FILE.csv` also writes the cells (facets, x, y, value, points, used, failed).
"""
from __future__ import annotations

import textwrap
from collections.abc import Callable
from pathlib import Path

import numpy as np

from orchestrator.errors import UserError, did_you_mean

AGGREGATES: dict[str, Callable] = {"median": np.median, "mean": np.mean, "max": np.max, "min": np.min,
                                   "gmean": lambda v: float(np.exp(np.mean(np.log(v))))}


def _assignment(text: str, option: str) -> tuple[str, str]:
    name, equals, value = text.partition("=")
    if not equals:
        raise UserError(f"{option} {text!r}: must be PARAM=VALUE")
    return name, value


def column_name(frame, name: str, option: str) -> str:
    """The result column `name` names: itself, or for a scaled arm parameter the SPEC's key (`plant.m2` for
    the column `plant.m2.scale`); a UserError listing the settings columns otherwise."""
    for candidate in (name, f"{name}.scale"):
        if candidate in frame.columns:
            return candidate
    settings = settings_columns(frame)
    raise UserError(f"{option} {name}: no such column in the results{did_you_mean(name, settings)} "
                    f"(settings: {', '.join(settings)})")


def _matches(frame, name: str, text: str, option: str):
    from pandas.api.types import is_bool_dtype, is_numeric_dtype

    name = column_name(frame, name, option)
    column = frame[name]
    if is_bool_dtype(column):
        return column == (text.strip().lower() in ("true", "1"))
    if is_numeric_dtype(column):
        try:
            return np.isclose(column, float(text), rtol=1e-12, atol=0)
        except ValueError:
            raise UserError(f"{option} {name}={text}: {name} is a number") from None
    present = sorted(set(column.astype(str)))
    if text not in present:
        raise UserError(f"{option} {name}={text}: no point has it{did_you_mean(text, present)} "
                        f"(values: {', '.join(present)})")
    return column.astype(str) == text


def settings_columns(frame) -> list[str]:
    from orchestrator.studies.sweep.worker import METRIC_COLUMNS

    return [c for c in frame.columns if c not in METRIC_COLUMNS and c != "point"]


def metric_frame(frame, metric: str, where: list[str], baseline: str | None):
    """The points kept, with columns `value` (the metric or its ratio) and `ok`."""
    from pandas.api.types import is_numeric_dtype

    settings = settings_columns(frame)
    metrics = ["iae"] + [c for c in frame.columns if c not in settings and c != "point"
                         and is_numeric_dtype(frame[c])]
    frame = frame.copy()
    if metric == "iae":
        frame["iae"] = frame["iae_q1"] + frame["iae_q2"]
    elif metric not in metrics:
        raise UserError(f"--metric {metric!r}: not a metric of the results{did_you_mean(metric, metrics)} "
                        f"(metrics: {', '.join(metrics)})")
    frame["ok"] = frame["status"] == "ok"
    frame["value"] = frame[metric].where(frame["ok"])
    if baseline:
        name, text = _assignment(baseline, "--baseline")
        name = column_name(frame, name, "--baseline")
        base = frame[_matches(frame, name, text, "--baseline")]
        if base.empty:
            raise UserError(f"--baseline {baseline}: no point has it")
        keys = [c for c in settings if c != name]
        base = base[keys + ["value", "ok"]].rename(columns={"value": "base_value", "ok": "base_ok"})
        frame = frame.merge(base, on=keys, how="inner")
        frame["ok"] = frame["ok"] & frame["base_ok"]
        frame["value"] = (frame["value"] / frame["base_value"]).where(frame["ok"])
    for item in where:
        frame = frame[_matches(frame, *_assignment(item, "--where"), "--where")]
    if frame.empty:
        raise UserError("no point left after --where")
    return frame


def cells(frame, x: str, y: str, facets: list[str], aggregate: str):
    """One row per (facets, x, y): value (aggregated over the successful points), points, used (the points
    the value is from), failed."""
    import pandas as pd

    rows = []
    for keys, group in frame.groupby([*facets, x, y], sort=True, dropna=False):
        values = group["value"].dropna().to_numpy()
        values = values[values > 0] if aggregate == "gmean" else values
        rows.append({**dict(zip([*facets, x, y], keys)),
                     "value": float(AGGREGATES[aggregate](values)) if len(values) else np.nan,
                     "points": len(group), "used": len(values), "failed": int((~group["ok"]).sum())})
    return pd.DataFrame(rows)


def _short(name: str) -> str:
    return name.removeprefix("controller.")


def _cell_label(cell, full: int) -> str:
    """The value, and what makes the cell less than the others: failed points, fewer points used."""
    failed, used = int(cell["failed"]), int(cell["used"])  # (iterrows makes a row of numbers floats)
    lines = ["no result" if np.isnan(cell["value"]) else f"{cell['value']:.3g}"]
    if failed:
        lines.append(f"{failed} failed")
    if 0 < used < full:
        lines.append(f"{used} of {full}")
    return "\n".join(lines)


def _luminance(rgba) -> float:
    red, green, blue = rgba[:3]
    return 0.299 * red + 0.587 * green + 0.114 * blue


def _key(fig, table, full: int):
    """What grey, hatched and 'n of N' cells mean, under the panels."""
    import matplotlib.patches

    handles = [matplotlib.patches.Patch(facecolor="0.8", edgecolor="0.5", label="grey: no result"),
               matplotlib.patches.Patch(facecolor="white", edgecolor="k", hatch="xx",
                                        label="hatched: a point (or its baseline) failed")]
    if ((table["used"] > 0) & (table["used"] < full)).any():
        handles.append(matplotlib.patches.Patch(facecolor="none", edgecolor="none",
                                                label=f"'n of {full}': from n of the {full} points of a full cell"))
    fig.legend(handles=handles, loc="outside lower center", fontsize=7, ncol=1, frameon=False)


def plot(table, x: str, y: str, facets: list[str], title: str, metric: str, ratio: bool):
    """The heat maps of a `cells` table, on a Figure of its own with an Agg canvas: no pyplot state, the
    caller's backend untouched."""
    import matplotlib
    import matplotlib.patches
    import matplotlib.ticker
    from matplotlib import colors
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    columns = sorted(table[facets[0]].unique()) if facets else [None]
    rows = sorted(table[facets[1]].unique()) if len(facets) > 1 else [None]
    xs, ys = sorted(table[x].unique()), sorted(table[y].unique())
    finite = table["value"].dropna()
    if ratio:
        spread = float(np.nanmax(np.abs(np.log(finite[finite > 0])))) if len(finite) else 1.0
        spread = max(spread, np.log(1.05))
        norm: colors.Normalize = colors.LogNorm(vmin=np.exp(-spread), vmax=np.exp(spread))
        cmap = "RdBu_r"
    else:
        low, high = (finite.min(), finite.max()) if len(finite) else (0.0, 1.0)
        norm, cmap = colors.Normalize(vmin=low, vmax=high if high > low else low + 1), "viridis"
    full = int(table["points"].max())
    image_cmap = matplotlib.colormaps[cmap]
    width = 2.0 + max(3.0, 0.8 * len(xs)) * len(columns)
    fig = Figure(figsize=(width, 1.6 + max(2.2, 0.5 * len(ys)) * len(rows)), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(rows), len(columns), squeeze=False)
    image = None
    for i, row_value in enumerate(rows):
        for j, column_value in enumerate(columns):
            ax = axes[i][j]
            part = table
            if column_value is not None:
                part = part[part[facets[0]] == column_value]
            if row_value is not None:
                part = part[part[facets[1]] == row_value]
            grid = np.full((len(ys), len(xs)), np.nan)
            for _, cell in part.iterrows():
                yi, xi = ys.index(cell[y]), xs.index(cell[x])
                grid[yi, xi] = cell["value"]
                if cell["failed"]:
                    ax.add_patch(matplotlib.patches.Rectangle((xi - 0.5, yi - 0.5), 1, 1, fill=False,
                                                              hatch="xx", edgecolor="k", linewidth=0))
                dark = not np.isnan(cell["value"]) and _luminance(image_cmap(norm(cell["value"]))) < 0.45
                ax.text(xi, yi, _cell_label(cell, full), ha="center", va="center", fontsize=7,
                        color="white" if dark else "black",  # a box keeps the text readable over hatching
                        bbox=dict(facecolor="white", edgecolor="none", pad=1) if cell["failed"] else None)
            ax.set_facecolor("0.8")
            image = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap=cmap, norm=norm)
            ax.set_xticks(range(len(xs)), [f"{v:g}" if isinstance(v, float) else str(v) for v in xs], fontsize=7)
            ax.set_yticks(range(len(ys)), [f"{v:g}" if isinstance(v, float) else str(v) for v in ys], fontsize=7)
            ax.set_xlabel(_short(x), fontsize=8)
            ax.set_ylabel(_short(y), fontsize=8)
            parts = [f"{_short(f)}={v}" for f, v in zip(facets, (column_value, row_value)) if v is not None]
            ax.set_title(", ".join(parts), fontsize=8)
    assert image is not None  # a panel at least
    bar = fig.colorbar(image, ax=axes, shrink=0.8)
    bar.set_label(f"{metric} / {metric} of the baseline (< 1: better)" if ratio else metric, fontsize=8)
    if ratio:  # ticks across the whole range (a log axis over 0.85-1.18 had two: 0.90 and 1.00)
        bar.set_ticks(list(np.exp(np.linspace(-spread, spread, 7))))
        bar.ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%.3g"))
        bar.ax.yaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    bar.ax.tick_params(labelsize=7)
    _key(fig, table, full)
    fig.suptitle(textwrap.fill(title, int(width * 72 / (9 * 0.6))), fontsize=9)  # wrapped to the figure's width
    return fig


def plot_sweep(out_dir: Path, x: str, y: str, metric: str, facets=(), where=(), baseline=None,
               aggregate=None, out: Path | None = None, table_path: Path | None = None) -> Path:
    from orchestrator.cosim.outputs import atomic_output, checked_output
    from orchestrator.studies.compare import save_figure
    from orchestrator.studies.sweep.store import read_results

    if len(facets) > 2:
        raise UserError("--facet: at most two (columns, rows)")
    out = checked_output(Path(out) if out else Path(out_dir) / f"plot-{metric}.png", "figure file")
    if table_path:
        checked_output(Path(table_path), "table file")
    aggregate = aggregate or ("gmean" if baseline else "median")
    frame = read_results(out_dir)
    x, y = column_name(frame, x, "--x"), column_name(frame, y, "--y")
    facets = [column_name(frame, facet, "--facet") for facet in facets]
    frame = metric_frame(frame, metric, list(where), baseline)
    table = cells(frame, x, y, facets, aggregate)
    title = f"{metric}{' / ' + metric + ' at ' + baseline if baseline else ''}" \
            f"{' where ' + ', '.join(where) if where else ''}; {aggregate} over the other settings"
    with atomic_output(out) as tmp:  # no half-written figure
        save_figure(plot(table, x, y, facets, title, metric, ratio=bool(baseline)), tmp)
    if table_path:
        with atomic_output(Path(table_path)) as tmp:
            table.to_csv(tmp, index=False, float_format="%.6g")
    return out
