"""Reading a result file and plotting it like the paper's Fig. 6.

    python examples/plot_result.py [RESULT.csv]   # default: run a square of $TWOLINK_STOP_TIME s (8) first

A result file is what `twolink simulate --out run.csv` or `Result.save` writes: a header of
quoted names (`time`, `plant.q[1]`, `controller.tau_mpc[1]`, ...), one row per 10 ms.
Writes fig6_like.png into the current folder.
"""
import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from controller_fmu import ControllerSettings  # noqa: E402

if len(sys.argv) > 1:
    path = Path(sys.argv[1])
else:
    from orchestrator import build_fmus, simulate

    fmu_dir = Path(os.environ.get("TWOLINK_FMU_DIR", Path(__file__).resolve().parents[1] / "fmus"))
    if not (fmu_dir / "TwoLinkPlant.fmu").exists():
        build_fmus(fmu_dir)
    stop_time = float(os.environ.get("TWOLINK_STOP_TIME", 8.0))
    path = simulate(fmu_dir, reference="square", stop_time=stop_time).save("square.csv")

frame = pd.read_csv(path)
limits = ControllerSettings()  # the default torque limits, N.m
fig, axes = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
for j in (1, 2):
    ax = axes[j - 1]
    ax.plot(frame["time"], frame[f"plant.q[{j}]"], label="q")
    ax.plot(frame["time"], frame[f"controller.r_used[{j}]"], "k--", linewidth=1, label="reference")
    ax.set_ylabel(f"q{j} [rad]"), ax.set_title(f"({'ab'[j - 1]}) The angle of link{j}", fontsize=10)
    ax = axes[j + 1]
    ax.step(frame["time"], frame[f"controller.tau_mpc[{j}]"], where="post", label="asked")
    ax.step(frame["time"], frame[f"plant.tau_applied[{j}]"], where="post", label="applied")
    for limit in (limits.tau_min[j - 1], limits.tau_max[j - 1]):
        ax.axhline(limit, color="k", linestyle=":", linewidth=1)
    ax.set_ylabel(f"tau{j} [N.m]"), ax.set_title(f"({'cd'[j - 1]}) The torque of input{j}", fontsize=10)
axes[0].legend(fontsize=8), axes[2].legend(fontsize=8), axes[3].set_xlabel("time [s]")
fig.tight_layout()
fig.savefig("fig6_like.png", dpi=100)
print(f"read {path}: {len(frame)} rows; wrote fig6_like.png")
