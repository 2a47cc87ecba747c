"""The targets of `twolink bench`: each a ratio to a floor measured in the same run, met or not.

Retired, and why:
- the compiled / Python plant step *inside the co-simulation loop*: timing `Plant.step` inside the
  plant FMU meant replacing it for the whole class; the in-process ratio times the same two steps.
- ldp / cvxpy >= 25 and the absolute times of `benchmarks/` (controller step <= 40 us, plant step
  <= 30 us, ldp <= 5 / 20 us): times on one machine rather than ratios to a floor, or, for cvxpy, a
  measure of cvxpy once its parametric fast path took it to tens of us.
"""
from __future__ import annotations

# name -> (figure key, limit, what); every figure is "at most" its limit.
TARGETS = {
    "plant": ("plant.in_process.ratio_compiled_python", 1 / 3, "compiled / Python plant step (rk8, 10 ms) <= 1/3"),
    "controller_median": ("controller.ratio_ldp_daqp_median", 1.5, "ldp / DAQP-direct step, median <= 1.5"),
    "controller_p99": ("controller.ratio_ldp_daqp_p99", 2.0, "ldp / DAQP-direct step, p99 <= 2"),
    # Set when ldp ran in Python; against the compiled ldp the ratio is printed beside it (no target).
    "cvxpy": ("controller.ratio_cvxpy_ldp_python_median", 10.0, "cvxpy / ldp (Python) step, median <= 10"),
    "cosim": ("cosim.ratio_ldp_floor", 2.5, "co-simulation loop / pythonfmu floor, per step <= 2.5"),
    "simulate_csv": ("end_to_end.csv.ratio_floor", 1.5,
                     "`twolink simulate --out r.csv` end to end / pythonfmu floor, per step <= 1.5"),
    "simulate_parquet": ("end_to_end.parquet.ratio_floor", 1.3,
                         "`twolink simulate --out r.parquet` end to end / pythonfmu floor, per step <= 1.3"),
    "csv_write": ("end_to_end.csv.write_share", 0.10, "writing the CSV / a 200 s `twolink simulate` <= 0.10"),
}


def figure(figures: dict, key: str):
    value = figures
    for part in key.split("."):
        value = value[part]
    return value


def verdicts(figures: dict) -> dict:
    """{name: {value, limit, met, what}} of every target whose figure was measured."""
    result = {}
    for name, (key, limit, what) in TARGETS.items():
        try:
            value = figure(figures, key)
        except KeyError:
            continue
        result[name] = {"value": value, "limit": limit, "met": bool(value <= limit), "what": what}
    return result


def met(verdict: dict) -> str:
    """'0.28: met' or '1.72: **not met**', for the table."""
    return f"{verdict['value']:.2f}: {'met' if verdict['met'] else '**not met**'}"
