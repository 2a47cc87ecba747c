"""How far the paper's mappings (box, eq. 10; decoupled, eq. 12) are from the exact torque set.

At each state the exact set of moves is the parallelogram
{v : tau_lb <= beta v + alpha <= tau_ub}. "box" and "decoupled" admit a box
of v instead; the torque beta v + alpha a v of that box needs can lie beyond
the limits. Measured over random states (q1, q2 uniform, velocities
uniform in +-5 rad/s):
- worst: the largest torque excess over the box (at one of its corners,
  the torque being linear in v), N.m;
- typical: the mean excess over v uniform in the box, N.m, and the
  fraction of the box that is inadmissible;
- missed: the fraction of the exact set the box leaves out (conservatism).
Then the same at rest versus q1 - q2, where the coupling H12 cos(q1 - q2)
sets the parallelogram's skew, and the torque the MPC asks for in closed loop.
Run: .venv/bin/python benchmarks/mapping_study.py   (about 20 s)
"""
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from study_tools import run  # noqa: E402

from controller_fmu.mappings import MAPPING_FUNCTIONS, inverse_input_map  # noqa: E402
from plant_fmu.model import ArmParameters, linearizing_terms  # noqa: E402

C = ArmParameters().coefficients()
TAU_LB, TAU_UB = np.array([-200.0, -100.0]), np.array([200.0, 100.0])
RNG = np.random.default_rng(1)
SAMPLES = 400


def excess(tau: np.ndarray) -> np.ndarray:
    """Max over joints of the torque beyond the limits, per row of tau (n, 2)."""
    return np.maximum(np.maximum(TAU_LB - tau, tau - TAU_UB), 0.0).max(axis=1)


def measure(name: str, x) -> dict:
    beta, alpha = linearizing_terms(C, x)
    constraints = MAPPING_FUNCTIONS[name](beta, alpha, tuple(TAU_LB), tuple(TAU_UB))
    lower, upper = np.array(constraints.lower), np.array(constraints.upper)
    B, a = np.array(beta), np.array(alpha)
    corners = np.array([[v1, v2] for v1 in (lower[0], upper[0]) for v2 in (lower[1], upper[1])])
    inside_box = lower + RNG.random((SAMPLES, 2)) * (upper - lower)
    box_excess = excess(inside_box @ B.T + a)
    beta_bar, alpha_bar = inverse_input_map(beta, alpha)
    exact_set = (TAU_LB + RNG.random((SAMPLES, 2)) * (TAU_UB - TAU_LB)) @ np.array(beta_bar).T + alpha_bar
    missed = np.any((exact_set < lower - 1e-9) | (exact_set > upper + 1e-9), axis=1)
    return {"worst": excess(corners @ B.T + a).max(), "mean": box_excess.mean(),
            "inadmissible": np.mean(box_excess > 1e-9), "missed": missed.mean()}


def random_states(n: int) -> np.ndarray:
    return RNG.uniform([-math.pi, -5, -math.pi, -5], [math.pi, 5, math.pi, 5], (n, 4))


def main():
    states = random_states(2000)
    print(f"over {len(states)} random states (torque excess in N.m; fractions of the box or of the exact set):")
    print("mapping     worst: max  median | typical: mean excess  inadmissible part | missed part of exact")
    for name in ("box", "decoupled"):
        rows = [measure(name, x) for x in states]
        worst = np.array([r["worst"] for r in rows])
        print(f"{name:<10} {worst.max():10.0f} {np.median(worst):7.0f} |"
              f" {np.median([r['mean'] for r in rows]):14.0f} {np.median([r['inadmissible'] for r in rows]):17.0%}"
              f"  | {np.median([r['missed'] for r in rows]):10.0%}   (medians over states)")
    print("exact: none beyond the limits, none missed, by construction (tests/core/test_mappings.py)")
    print("\nat rest, versus q1 - q2 (worst excess N.m / inadmissible part / missed part):")
    for d in (0.0, math.pi / 6, math.pi / 3, math.pi / 2, 2 * math.pi / 3, math.pi):
        x = (0.3 + d, 0.0, 0.3, 0.0)
        cells = [measure(name, x) for name in ("box", "decoupled")]
        print(f"  q1 - q2 = {math.degrees(d):5.0f} deg   box {cells[0]['worst']:5.0f} / {cells[0]['inadmissible']:4.0%}"
              f" / {cells[0]['missed']:4.0%}   decoupled {cells[1]['worst']:5.0f} / {cells[1]['inadmissible']:4.0%}"
              f" / {cells[1]['missed']:4.0%}")
    print("\nclosed loop, default controller with each mapping: max torque asked beyond the limits (N.m), "
          "and of the steps, those asking beyond:")
    for kind in ("square", "sine"):
        cells = []
        for name in ("box", "decoupled", "exact"):
            frame = run(kind, mapping=name)
            tau_mpc = frame[["controller.tau_mpc[1]", "controller.tau_mpc[2]"]].to_numpy()
            beyond = excess(tau_mpc)
            cells.append(f"{name} {beyond.max():6.1f} ({np.mean(beyond > 1e-6):4.0%})")
        print(f"  {kind:<7} " + "   ".join(cells))


if __name__ == "__main__":
    main()
