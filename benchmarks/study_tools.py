"""Closed-loop runs and their metrics for the studies (lambda_study.py, technique_study.py)."""
from __future__ import annotations

import numpy as np
import pandas as pd

from controller_fmu.core import ControllerSettings
from controller_fmu.reference import ReferenceGenerator
from orchestrator.studies.inprocess import run_in_process
from orchestrator.studies.metrics import overshoot

REFERENCES = {kind: ReferenceGenerator.default(kind) for kind in ("square", "sine")}
STOP_TIME = {"square": 8.0, "sine": 4.4}  # two periods of the square, four of the sine


def run(kind: str, **settings) -> pd.DataFrame:
    return run_in_process(ControllerSettings(**settings), REFERENCES[kind], STOP_TIME[kind])


def error(frame: pd.DataFrame, joint: int) -> np.ndarray:
    return (frame[f"controller.r_used[{joint}]"] - frame[f"plant.q[{joint}]"]).to_numpy()


def rms_error(frame: pd.DataFrame, joint: int, after: float = 0.0) -> float:
    """RMS of r - q over t >= after, rad."""
    return float(np.sqrt(np.mean(error(frame, joint)[frame["time"].to_numpy() >= after] ** 2)))


def settling_time(frame: pd.DataFrame, joint: int, band: float = 0.02, preview_steps: int = 20) -> float:
    """Mean time until |r - q| stays within band * |jump|, s, over the segments between the reference's jumps.

    The start counts as a jump from q(0); only segments that end at a jump
    (complete ones) count, without their last preview_steps rows, where the
    MPC already moves towards the next jump it sees coming; inf if q does
    not settle within a segment.
    """
    t, r, e = frame["time"].to_numpy(), frame[f"controller.r_used[{joint}]"].to_numpy(), np.abs(error(frame, joint))
    jumps = list(np.flatnonzero(np.abs(np.diff(r)) > 1e-12) + 1)
    times = []
    for start, end in zip([0] + jumps, [j - preview_steps for j in jumps]):
        jump = abs(r[start] - (r[start - 1] if start else frame[f"plant.q[{joint}]"].iloc[0]))
        outside = np.flatnonzero(e[start:end] > band * jump)
        if len(outside) == 0:
            times.append(0.0)
        elif outside[-1] == end - start - 1:
            times.append(np.inf)
        else:
            times.append(t[start + outside[-1] + 1] - t[start])
    return float(np.mean(times))


def overshoot_percent(frame: pd.DataFrame, joint: int) -> float:
    """orchestrator.studies.metrics.overshoot on this table's reference column."""
    return overshoot(frame, joint)


def saturated_fraction(frame: pd.DataFrame, joint: int, limit: float) -> float:
    return float(np.mean(np.abs(frame[f"controller.tau[{joint}]"].to_numpy()) >= limit - 1e-6))


def torque_variation(frame: pd.DataFrame, joint: int) -> float:
    """Mean |tau(k+1) - tau(k)| of the torque sent, N.m per step: chatter and spikes."""
    return float(np.mean(np.abs(np.diff(frame[f"controller.tau[{joint}]"].to_numpy()))))
