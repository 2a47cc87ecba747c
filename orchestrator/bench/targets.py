"""The targets of `twolink bench`: each a figure of one run (most of them a ratio to a floor measured in the same
run) against its limit, met or not.

Retired, and why:
- the compiled / Python plant step *inside the co-simulation loop*: timing `Plant.step` inside the
  plant FMU meant replacing it for the whole class; the in-process ratio times the same two steps.
- ldp / cvxpy >= 25 and the absolute times of `benchmarks/` (controller step <= 40 us, plant step
  <= 30 us, ldp <= 5 / 20 us): times on one machine rather than ratios to a floor, or, for cvxpy, a
  measure of cvxpy once its parametric fast path took it to tens of us.
"""
from __future__ import annotations

import operator

# name -> (figure key, comparison, limit, what)
TARGETS = {
    "plant": ("plant.in_process.ratio_compiled_python", "<=", 1 / 3, "compiled / Python plant step (rk8, 10 ms)"),
    "controller_median": ("controller.ratio_ldp_daqp_median", "<=", 1.5, "ldp / DAQP-direct step, median"),
    "controller_p99": ("controller.ratio_ldp_daqp_p99", "<=", 2.0, "ldp / DAQP-direct step, p99"),
    # Set when ldp ran in Python; against the compiled ldp the ratio is printed beside it (no target).
    "cvxpy": ("controller.ratio_cvxpy_ldp_python_median", "<=", 10.0, "cvxpy / ldp (Python) step, median"),
    "cosim": ("cosim.ratio_ldp_floor", "<=", 2.5, "co-simulation loop / pythonfmu floor, per step"),
    "simulate_csv": ("end_to_end.csv.ratio_floor", "<=", 1.5,
                     "`twolink simulate --out r.csv` end to end / pythonfmu floor, per step"),
    "simulate_parquet": ("end_to_end.parquet.ratio_floor", "<=", 1.3,
                         "`twolink simulate --out r.parquet` end to end / pythonfmu floor, per step"),
    "csv_write": ("end_to_end.csv.write_share", "<=", 0.10, "writing the CSV / a 200 s `twolink simulate`"),
    "sweep_startup": ("sweep.startup_s", "<=", 1.0, "sweep start-up, command start to the first point running, s"),
    "sweep_setup": ("sweep.setup_share", "<=", 0.10, "sweep per-point set-up / the point's loop (10 s points)"),
    "sweep_scaling": ("sweep.ratio_2_1", ">=", 1.8, "sweep of 24 points of 10 s, 2 workers / 1 worker, whole command"),
    "standalone": ("standalone.ratio_simulate_floor", "<=", 2.0,
                   "standalone FMUs: `simulate` end to end / the C floor, per step"),
}
COMPARE = {"<=": operator.le, ">=": operator.ge}


def figure(figures: dict, key: str):
    value = figures
    for part in key.split("."):
        value = value[part]
    return value


def verdicts(figures: dict) -> dict:
    """{name: {value, comparison, limit, met, what}} of every target whose figure was measured."""
    result = {}
    for name, (key, comparison, limit, what) in TARGETS.items():
        try:
            value = figure(figures, key)
        except KeyError:
            continue
        result[name] = {"value": value, "comparison": comparison, "limit": limit,
                        "met": bool(COMPARE[comparison](value, limit)), "what": what}
    return result


def met(verdict: dict) -> str:
    """'<= 0.333: 0.28: met' or '>= 1.8: 1.52: **not met**', for the table."""
    return (f"{verdict['comparison']} {verdict['limit']:.3g}: {verdict['value']:.2f}: "
            f"{'met' if verdict['met'] else '**not met**'}")


def line(verdict: dict) -> str:
    """The command's line for a target: 'target WHAT <= 1.5: 2.95 NOT met'."""
    return (f"target {verdict['what']} {verdict['comparison']} {verdict['limit']:.3g}: {verdict['value']:.2f} "
            f"{'met' if verdict['met'] else 'NOT met'}")
