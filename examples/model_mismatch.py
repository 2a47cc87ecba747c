"""Model mismatch: the plant's second link 20 % heavier than the controller's model of it.

    python examples/model_mismatch.py [STOP_TIME]   # s, default 8 (or $TWOLINK_STOP_TIME)

The plant FMU's `m2` and the controller FMU's `arm.m2` (its FL model) are separate parameters:
set one and not the other. Through the FMUs (built into $TWOLINK_FMU_DIR, default: the repository's fmus/,
if missing).
"""
import os
import sys
from pathlib import Path

import pandas as pd

from orchestrator import build_fmus, simulate
from plant_fmu import ArmParameters

stop_time = float(sys.argv[1] if len(sys.argv) > 1 else os.environ.get("TWOLINK_STOP_TIME", 8.0))
fmu_dir = Path(os.environ.get("TWOLINK_FMU_DIR", Path(__file__).resolve().parents[1] / "fmus"))
if not (fmu_dir / "TwoLinkPlant.fmu").exists():
    build_fmus(fmu_dir)

m2 = ArmParameters().m2  # 5 kg, Table 1: the controller's model keeps it
rows = {}
for label, plant in (("matched", {}), ("plant m2 x 1.2", {"m2": 1.2 * m2})):
    for reference in ("square", "sine"):
        rows[(label, reference)] = simulate(fmu_dir, reference=reference, stop_time=stop_time, plant=plant).metrics
table = pd.DataFrame(rows).T[["iae_q1", "iae_q2", "overshoot_q1", "overshoot_q2", "max_violation"]]
print(table.round(3).to_string())
