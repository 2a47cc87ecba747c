"""The weight lambda of eq. (5), which the paper does not give: a small closed-loop study.

For each tail and lambda: the poles of the unconstrained linear loop (the
MPC's gain on the double integrators, dominant pole radius and its time
constant), and closed-loop runs of the default controller (variable + exact)
on the default square and sine (controller_fmu.reference): settling time to
2 % of each jump and overshoot on the square, RMS error on the sine after
its first period, and the torque the unconstrained MPC would ask for.
Run: .venv/bin/python benchmarks/lambda_study.py   (about 30 s)
"""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from study_tools import REFERENCES, overshoot_percent, rms_error, run, settling_time  # noqa: E402

from controller_fmu.core import ControllerSettings  # noqa: E402
from controller_fmu.prediction import TAILS, discrete_double_integrator, prediction_matrices  # noqa: E402

LAMBDAS = (1e-7, 1e-6, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3)


def linear_loop(tail: str, lam: float):
    """(dominant pole radius, its time constant in s) of z(k+1) = (Ad - Bd K F) z(k), v(k) = K (r - F z)."""
    s = ControllerSettings(lambda_=lam, tail=tail)
    Ad, Bd, _ = discrete_double_integrator(s.Ts)
    F, H = prediction_matrices(s.Ts, s.N1, s.N2, s.Nu, tail)
    K = np.linalg.solve(H.T @ H + lam * np.eye(2 * s.Nu), H.T)[:2]
    radius = max(abs(np.linalg.eigvals(Ad - Bd @ K @ F)))
    return radius, (-s.Ts / np.log(radius) if radius > 0 else 0.0)


def main():
    period = REFERENCES["sine"].period
    print("tail  lambda  | pole radius  tau_dom s | square: settle q1 q2 s  overshoot q1 q2 %  "
          "max|tau_mpc| unconstr. | sine: rms q1 q2 rad")
    for tail in TAILS:
        for lam in LAMBDAS:
            radius, time_constant = linear_loop(tail, lam)
            square = run("square", tail=tail, lambda_=lam)
            sine = run("sine", tail=tail, lambda_=lam)
            demand = run("square", tail=tail, lambda_=lam, technique="unconstrained")
            print(f"{tail:<5} {lam:7.0e} | {radius:11.3f} {time_constant:9.3f} |"
                  f" {settling_time(square, 1):7.2f} {settling_time(square, 2):5.2f}"
                  f"   {overshoot_percent(square, 1):8.1f} {overshoot_percent(square, 2):6.1f}"
                  f"   {np.abs(demand['controller.tau_mpc[1]']).max():8.0f} {np.abs(demand['controller.tau_mpc[2]']).max():6.0f}"
                  f"  | {rms_error(sine, 1, period):7.3f} {rms_error(sine, 2, period):6.3f}")


if __name__ == "__main__":
    main()
