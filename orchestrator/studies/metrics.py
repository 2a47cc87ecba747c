"""Closed-loop metrics from a result table (columns 'time', 'plant.q[1]', 'controller.tau[1]', ...): a pandas
DataFrame or the master's RunTable (orchestrator.cosim.table), read column by column as numpy arrays."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from controller_fmu.mappings import torque_excess

if TYPE_CHECKING:
    from orchestrator.cosim.table import Table


def column(frame: Table, name: str) -> np.ndarray:
    return np.asarray(frame[name], dtype=float)


def iae(frame: Table, joint: int) -> float:
    """Integral of |r - q| over the run, rad.s (rectangle rule on the communication grid)."""
    error = np.abs(column(frame, f"controller.r_used[{joint}]") - column(frame, f"plant.q[{joint}]"))
    dt = np.diff(column(frame, "time"))
    return float(np.sum(error[:-1] * dt))


def overshoot(frame: Table, joint: int) -> float:
    """Largest overshoot, % of the reference change.

    Where the reference is piecewise constant (step, square), each jump is a
    step of its own: overshoot is how far q goes past the new value, relative to
    the jump. Where it varies (sine), it is how far q leaves the band the
    reference spans, relative to that band's width.
    """
    r = column(frame, f"controller.r_used[{joint}]")
    q = column(frame, f"plant.q[{joint}]")
    jumps = np.flatnonzero(np.abs(np.diff(r)) > 1e-12) + 1
    if len(jumps) == 0 or len(jumps) > len(r) // 4:  # constant, or continuously varying
        span = np.ptp(r)
        if span == 0:
            return 0.0
        beyond = max(np.max(q) - np.max(r), np.min(r) - np.min(q), 0.0)
        return float(100.0 * beyond / span)
    worst = 0.0
    bounds = list(jumps) + [len(r)]
    for start, end in zip(bounds[:-1], bounds[1:]):
        change = float(r[start] - r[start - 1])
        past = (q[start:end] - r[start]) * np.sign(change)
        worst = max(worst, float(np.max(past)) / abs(change))
    return 100.0 * worst


def summary(frame: Table, tau_min, tau_max) -> dict[str, float]:
    """The metrics of one closed-loop run whose controller had the torque limits tau_min, tau_max (N.m); plain
    floats."""
    result = {}
    for j in (1, 2):
        result[f"iae_q{j}"] = iae(frame, j)
    for j in (1, 2):
        result[f"max_abs_tau{j}"] = float(np.max(np.abs(column(frame, f"controller.tau[{j}]"))))
    for j in (1, 2):
        result[f"max_abs_tau_mpc{j}"] = float(np.max(np.abs(column(frame, f"controller.tau_mpc[{j}]"))))
    # The largest torque_excess over the rows: each of its terms is monotone in a torque, so each joint's extremes
    # give it (a row with a NaN torque counts for nothing, as in torque_excess).
    asked = [column(frame, f"controller.tau_mpc[{j}]") for j in (1, 2)]
    result["max_violation"] = float(max(torque_excess([np.nanmin(tau) for tau in asked], tau_min, tau_max),
                                        torque_excess([np.nanmax(tau) for tau in asked], tau_min, tau_max)))
    for j in (1, 2):
        result[f"overshoot_q{j}"] = overshoot(frame, j)
    times = column(frame, "controller.step_time_us")[1:]
    times = times[times > 0]  # rows between samples hold the last value; the first row has none
    result["step_time_us_median"] = float(np.median(times)) if len(times) else float("nan")
    result["step_time_us_p99"] = float(np.percentile(times, 99)) if len(times) else float("nan")
    return result


def format_summary(metrics: dict) -> str:
    return "\n".join([
        f"IAE q1, q2:                    {metrics['iae_q1']:.4f}, {metrics['iae_q2']:.4f} rad.s",
        f"max |tau| sent 1, 2:           {metrics['max_abs_tau1']:.1f}, {metrics['max_abs_tau2']:.1f} N.m",
        f"max |tau| asked 1, 2:          {metrics['max_abs_tau_mpc1']:.1f}, {metrics['max_abs_tau_mpc2']:.1f} N.m",
        f"max torque beyond the limits:  {metrics['max_violation']:.2f} N.m (before the final saturation)",
        f"overshoot q1, q2:              {metrics['overshoot_q1']:.1f}, {metrics['overshoot_q2']:.1f} %",
        f"controller step time:          median {metrics['step_time_us_median']:.1f} us, "
        f"p99 {metrics['step_time_us_p99']:.1f} us",
    ])
