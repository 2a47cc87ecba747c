"""The targets of `twolink bench`: each a figure of one run (most of them a ratio to a floor measured in the same
run) against its limit, met or not.

Retired, and why:
- the compiled / Python plant step *inside the co-simulation loop*: timing `Plant.step` inside the
  plant FMU meant replacing it for the whole class; the in-process ratio times the same two steps.
- ldp / cvxpy >= 25 and the absolute times of `benchmarks/` (controller step <= 40 us, plant step
  <= 30 us, ldp <= 5 / 20 us): times on one machine rather than ratios to a floor, or, for cvxpy, a
  measure of cvxpy once its parametric fast path took it to tens of us.
- `twolink simulate` end to end through the pythonfmu FMUs / the pythonfmu floor <= 1.5 (CSV) and <= 1.3
  (Parquet), issue 20's: out of reach for pythonfmu FMUs whatever their Python does. Measured by parts
  (README "Speed", benchmarks/loop_apportion.py): the compiled steps alone cost 0.34 of the floor, the getters
  0.08 beyond the floor's own, the master 1.2x the bare FMPy loop, so the loop is at least (1 + 0.34 + 0.08) x
  1.2 = 1.7x the floor (PYTHONFMU_BOUND), measured 2.0-2.3x. The bench prints the ratios beside the bound; the
  fast path is the standalone FMUs (the `standalone` and `container_*` targets). The loop's 2.5x stays.
"""
from __future__ import annotations

import operator

PYTHONFMU_BOUND = 1.7  # the least `twolink simulate` through pythonfmu FMUs can cost / the pythonfmu floor (above)

# name -> (figure key, comparison, limit, what)
TARGETS = {
    "plant": ("plant.in_process.ratio_compiled_python", "<=", 1 / 3, "compiled / Python plant step (rk8, 10 ms)"),
    "controller_median": ("controller.ratio_ldp_daqp_median", "<=", 1.5, "ldp / DAQP-direct step, median"),
    "controller_p99": ("controller.ratio_ldp_daqp_p99", "<=", 2.0, "ldp / DAQP-direct step, p99"),
    # Set when ldp ran in Python; against the compiled ldp the ratio is printed beside it (no target).
    "cvxpy": ("controller.ratio_cvxpy_ldp_python_median", "<=", 10.0, "cvxpy / ldp (Python) step, median"),
    "cosim": ("cosim.ratio_ldp_floor", "<=", 2.5, "co-simulation loop / pythonfmu floor, per step"),
    "csv_write": ("end_to_end.csv.write_share", "<=", 0.10, "writing the CSV / a 200 s `twolink simulate`"),
    "sweep_startup": ("sweep.startup_s", "<=", 1.0, "sweep start-up, command start to the first point running, s"),
    "sweep_setup": ("sweep.setup_share", "<=", 0.10, "sweep per-point set-up / the point's loop (10 s points)"),
    "sweep_scaling": ("sweep.ratio_2_1", ">=", 1.8, "sweep of 24 points of 10 s, 2 workers / 1 worker, whole command"),
    "standalone": ("standalone.ratio_simulate_floor", "<=", 2.0,
                   "standalone FMUs: `simulate` end to end / the C floor, per step"),
    # Issue 32's: the loop inside FMPy's container FMU (orchestrator/bench/container.py), floor loop_host.c.
    "container_simulate": ("container.ratio_simulate_floor", "<=", 2.0,
                           "`twolink simulate --master container` end to end with its CSV / C floor, per step"),
    "container_record_every_10": ("container.ratio_simulate_10_floor", "<=", 1.3,
                                  "same, --record-every 10 / C floor printing every 10th row, per step"),
    "container_sweep_scaling": ("container.sweep.ratio_2_1", ">=", 1.85,
                                "sweep of 240 points of 10 s through the container, 2 / 1 workers, whole command"),
    "container_sweep_setup": ("container.sweep.setup_share", "<=", 0.05,
                              "same, per-point set-up / the point's loop"),
    "fmi3": ("container.ratio_fmi3_fmi2", "<=", 1.1, "standalone FMUs FMI 3.0 / FMI 2.0, the loop per step"),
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
