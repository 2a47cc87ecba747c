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
  says how many failed; a cell with no successful point is grey.
- `--table FILE.csv` also writes the cells (facets, x, y, value, points, failed).
"""
from __future__ import annotations

import textwrap
from collections.abc import Callable
from pathlib import Path

import numpy as np

from orchestrator.errors import UserError

AGGREGATES: dict[str, Callable] = {"median": np.median, "mean": np.mean, "max": np.max, "min": np.min,
                                   "gmean": lambda v: float(np.exp(np.mean(np.log(v))))}


def _assignment(text: str, option: str) -> tuple[str, str]:
    name, equals, value = text.partition("=")
    if not equals:
        raise UserError(f"{option} {text!r}: must be PARAM=VALUE")
    return name, value


def _matches(frame, name: str, text: str):
    if name not in frame.columns:
        raise UserError(f"no column {name!r} in the results (columns: {', '.join(frame.columns)})")
    from pandas.api.types import is_bool_dtype, is_numeric_dtype

    column = frame[name]
    if is_bool_dtype(column):
        return column == (text.strip().lower() in ("true", "1"))
    if is_numeric_dtype(column):
        return np.isclose(column, float(text), rtol=1e-12, atol=0)
    return column.astype(str) == text


def settings_columns(frame) -> list[str]:
    from orchestrator.studies.sweep.worker import METRIC_COLUMNS

    return [c for c in frame.columns if c not in METRIC_COLUMNS and c != "point"]


def metric_frame(frame, metric: str, where: list[str], baseline: str | None):
    """The points kept, with columns `value` (the metric or its ratio) and `ok`."""
    settings = settings_columns(frame)
    frame = frame.copy()
    if metric == "iae":
        frame["iae"] = frame["iae_q1"] + frame["iae_q2"]
    elif metric not in frame.columns:
        raise UserError(f"--metric {metric!r}: no such column (or 'iae')")
    frame["ok"] = frame["status"] == "ok"
    frame["value"] = frame[metric].where(frame["ok"])
    if baseline:
        name, text = _assignment(baseline, "--baseline")
        base = frame[_matches(frame, name, text)]
        if base.empty:
            raise UserError(f"--baseline {baseline}: no point has it")
        keys = [c for c in settings if c != name]
        base = base[keys + ["value", "ok"]].rename(columns={"value": "base_value", "ok": "base_ok"})
        frame = frame.merge(base, on=keys, how="inner")
        frame["ok"] = frame["ok"] & frame["base_ok"]
        frame["value"] = (frame["value"] / frame["base_value"]).where(frame["ok"])
    for item in where:
        frame = frame[_matches(frame, *_assignment(item, "--where"))]
    if frame.empty:
        raise UserError("no point left after --where")
    return frame


def cells(frame, x: str, y: str, facets: list[str], aggregate: str):
    """One row per (facets, x, y): value (aggregated over the successful points), points, failed."""
    import pandas as pd

    for name in [x, y, *facets]:
        if name not in frame.columns:
            raise UserError(f"no column {name!r} in the results")
    rows = []
    for keys, group in frame.groupby([*facets, x, y], sort=True, dropna=False):
        values = group["value"].dropna().to_numpy()
        values = values[values > 0] if aggregate == "gmean" else values
        rows.append({**dict(zip([*facets, x, y], keys)),
                     "value": float(AGGREGATES[aggregate](values)) if len(values) else np.nan,
                     "points": len(group), "failed": int((~group["ok"]).sum())})
    return pd.DataFrame(rows)


def _short(name: str) -> str:
    return name.removeprefix("controller.")


def plot(table, x: str, y: str, facets: list[str], title: str, ratio: bool):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.patches
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    from matplotlib import colors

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
        norm, cmap = colors.Normalize(vmin=finite.min(), vmax=finite.max()), "viridis"
    fig, axes = plt.subplots(len(rows), len(columns), figsize=(1.5 + max(2.6, 0.75 * len(xs)) * len(columns),
                                                              1.0 + max(2.0, 0.5 * len(ys)) * len(rows)),
                             squeeze=False, constrained_layout=True)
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
                label = "fail" if np.isnan(cell["value"]) else f"{cell['value']:.3g}"
                if cell["failed"] and not np.isnan(cell["value"]):
                    label += f"\n{cell['failed']} failed"
                ax.text(xi, yi, label, ha="center", va="center", fontsize=7)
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
    if ratio:
        bar.ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%.2f"))
        bar.ax.yaxis.set_minor_formatter(matplotlib.ticker.FormatStrFormatter("%.2f"))
    fig.suptitle(textwrap.fill(title, 110), fontsize=9)
    return fig


def plot_sweep(out_dir: Path, x: str, y: str, metric: str, facets=(), where=(), baseline=None,
               aggregate=None, out: Path | None = None, table_path: Path | None = None) -> Path:
    from orchestrator.cosim.outputs import atomic_output, checked_output
    from orchestrator.studies.compare import save_figure
    from orchestrator.studies.sweep.driver import read_results

    if len(facets) > 2:
        raise UserError("--facet: at most two (columns, rows)")
    out = checked_output(Path(out) if out else Path(out_dir) / f"plot-{metric}.png", "figure file")
    if table_path:
        checked_output(Path(table_path), "table file")
    aggregate = aggregate or ("gmean" if baseline else "median")
    frame = metric_frame(read_results(out_dir), metric, list(where), baseline)
    table = cells(frame, x, y, list(facets), aggregate)
    title = f"{metric}{' / ' + metric + ' at ' + baseline if baseline else ''}" \
            f"{' where ' + ', '.join(where) if where else ''}; {aggregate} over the other settings"
    with atomic_output(out) as tmp:  # no half-written figure
        save_figure(plot(table, x, y, list(facets), title, ratio=bool(baseline)), tmp)
    if table_path:
        with atomic_output(Path(table_path)) as tmp:
            table.to_csv(tmp, index=False, float_format="%.6g")
    return out
