"""The controller in your own loop: FlMpcController around the Plant, no FMI, plotted.

    python examples/in_process_loop.py [STOP_TIME]     # s, default 8 (or $TWOLINK_STOP_TIME)

Writes in_process_loop.png into the current folder.
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from controller_fmu import ControllerSettings, FlMpcController, ReferenceGenerator  # noqa: E402
from plant_fmu import Plant  # noqa: E402

stop_time = float(sys.argv[1] if len(sys.argv) > 1 else os.environ.get("TWOLINK_STOP_TIME", 8.0))

# The loop: one controller step per sample Ts, the torque held over the sample.
settings = ControllerSettings(technique="variable", mapping="exact")
controller, plant = FlMpcController(settings), Plant()
reference = ReferenceGenerator.default("square")  # +-0.5 rad and +-1.0 rad, period 4 s
rows = []
for k in range(round(stop_time / settings.Ts)):
    t = k * settings.Ts
    out = controller.step(plant.x, reference.sample_preview(k, settings.N2, settings.Ts))  # exact preview
    rows.append((t, plant.x, out.tau, reference.value(t)))
    plant.step(*out.tau, settings.Ts)
times, states, torques, targets = zip(*rows)

fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
for j, name in ((0, "q1"), (1, "q2")):
    axes[0].plot(times, [x[2 * j] for x in states], label=name)
    axes[0].plot(times, [r[j] for r in targets], "--", color="gray")
    axes[1].step(times, [tau[j] for tau in torques], where="post", label=f"tau{j + 1}")
axes[0].set_ylabel("angle [rad]"), axes[1].set_ylabel("torque [N.m]"), axes[1].set_xlabel("time [s]")
axes[0].legend(), axes[1].legend()
fig.savefig("in_process_loop.png", dpi=100)
print(f"q at {times[-1]:.2f} s: ({states[-1][0]:.3f}, {states[-1][2]:.3f}) rad; wrote in_process_loop.png")
