"""The paper's claim, checked: does the variable technique (15)-(16) track faster than tech1 (13) and
tech2 (14), without their overshoot and torque spikes?

Closed loops of every technique, with the paper's box mapping (10) and the
exact polytope, on the default square and sine, for both prediction tails
(the zero tail is the paper's printed H; with Nu = 2 its second move acts for
one sample only, so the techniques can only differ through it), the held
tail also at the lambda that suits it best.
Columns: square settling time to 2 % and overshoot (joint 1, 2), mean
|tau(k+1) - tau(k)| (chatter and spikes, N.m per step), sine RMS error
after the first period.
Run: .venv/bin/python benchmarks/technique_study.py   (about 20 s)
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from study_tools import REFERENCES, overshoot_percent, rms_error, run, settling_time, torque_variation  # noqa: E402

from controller_fmu.core import TECHNIQUES, ControllerSettings  # noqa: E402

# (tail, lambda): the default, and the held tail at the default and at its own best lambda (lambda_study.py)
CASES = (("zero", ControllerSettings().lambda_), ("hold", ControllerSettings().lambda_), ("hold", 1e-6))


def main():
    period = REFERENCES["sine"].period
    print("tail  lambda technique      mapping | square: settle q1 q2 s  overshoot q1 q2 %  dtau q1 q2 N.m"
          " | sine: rms q1 q2 rad  dtau q1 q2")
    for tail, lam in CASES:
        for technique in TECHNIQUES:
            for mapping in (("exact",) if technique == "unconstrained" else ("box", "exact")):
                square = run("square", tail=tail, lambda_=lam, technique=technique, mapping=mapping)
                sine = run("sine", tail=tail, lambda_=lam, technique=technique, mapping=mapping)
                print(f"{tail:<5} {lam:6.0e} {technique:<14} {mapping:<7} |"
                      f" {settling_time(square, 1):7.2f} {settling_time(square, 2):5.2f}"
                      f"   {overshoot_percent(square, 1):8.1f} {overshoot_percent(square, 2):6.1f}"
                      f"   {torque_variation(square, 1):6.1f} {torque_variation(square, 2):5.1f}"
                      f" | {rms_error(sine, 1, period):8.3f} {rms_error(sine, 2, period):6.3f}"
                      f"  {torque_variation(sine, 1):6.1f} {torque_variation(sine, 2):5.1f}")


if __name__ == "__main__":
    main()
