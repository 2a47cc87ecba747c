"""Controller step benchmark: one FlMpcController.step (FL, mapping, QP), in-process (no FMI).

The `ldp`, `daqp` (DAQP called directly) and `cvxpy` solvers, measured in the same run, interleaved,
with the ratios ldp / daqp and cvxpy / ldp. No targets here: the speed targets are ratios to floors
measured in `twolink bench`. (Retired: "median <= 40 us", a time on one machine rather than a ratio;
"cvxpy / ldp >= 25", which became a measure of cvxpy once its parametric fast path made it 67 us.) The steps
replay the states and reference previews of closed loops of the default
controller on the default square and sine, so the constraints are active
about as often as in use (the fraction is printed).
Run: .venv/bin/python benchmarks/bench_controller.py   (about 30 s)
"""
import itertools

import numpy as np

from controller_fmu.core import ControllerSettings, FlMpcController
from controller_fmu.qp import DEFAULT_CVXPY_BACKEND
from controller_fmu.reference import ReferenceGenerator
from orchestrator.bench.timing import interleaved, report
from orchestrator.studies.inprocess import run_in_process

CVXPY_LABEL = f"cvxpy ({DEFAULT_CVXPY_BACKEND}, DPP)"
STATE = ["plant.q[1]", "plant.qd[1]", "plant.q[2]", "plant.qd[2]"]


def recorded_inputs(settings):
    """(x, preview) of every row of the default square and sine closed loops."""
    inputs = []
    for kind in ("square", "sine"):
        reference = ReferenceGenerator.default(kind)
        frame = run_in_process(settings, reference, 2 * reference.period)
        inputs += [(tuple(x), reference.sample_preview(k, settings.N2, settings.Ts))
                   for k, x in enumerate(frame[STATE].to_numpy())]
    return inputs


def stepper(settings, inputs):
    controller = FlMpcController(settings)
    cycle = itertools.cycle(inputs)

    def call():
        x, reference = next(cycle)
        controller.step(x, reference)
    return call


def active_fraction(settings, inputs):
    """How often the unconstrained minimum violates the constraints (the QP's active-set path runs)."""
    controller = FlMpcController(settings)
    solver, active = controller._solver, []
    original = solver.solve

    def counting(*problem):
        result = original(*problem)
        active.append(result.iterations > 0)
        return result
    solver.solve = counting
    for x, reference in inputs:
        controller.step(x, reference)
    return np.mean(active)


def main():
    ldp = ControllerSettings()
    inputs = recorded_inputs(ldp)
    calls = {"ldp (default: variable, exact)": stepper(ldp, inputs),
             "daqp (variable, exact)": stepper(ControllerSettings(solver="daqp"), inputs),
             CVXPY_LABEL: stepper(ControllerSettings(solver="cvxpy"), inputs)}
    samples = interleaved(calls, repeats=2000, rounds=5)
    samples.update(interleaved({"ldp, tech1 exact": stepper(ControllerSettings(technique="tech1"), inputs),
                                "ldp, tech2 box": stepper(ControllerSettings(technique="tech2", mapping="box"), inputs),
                                "ldp, unconstrained": stepper(ControllerSettings(technique="unconstrained"), inputs)},
                               repeats=10000))
    print(f"controller step, {len(inputs)} recorded inputs replayed; QP active set needed in "
          f"{100 * active_fraction(ldp, inputs):.0f} % of the default's steps:")
    report(samples)
    ldp_median = np.median(samples["ldp (default: variable, exact)"])
    ratio = np.median(samples[CVXPY_LABEL]) / ldp_median
    print(f"  ratio cvxpy / ldp (medians): {ratio:.1f}")
    for name, statistic in (("medians", np.median), ("p99", lambda t: np.percentile(t, 99))):
        ratio_daqp = statistic(samples["ldp (default: variable, exact)"]) / statistic(samples["daqp (variable, exact)"])
        print(f"  ratio ldp / daqp ({name}): {ratio_daqp:.2f}")


if __name__ == "__main__":
    main()
