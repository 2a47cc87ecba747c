"""Commands that run a system once: simulate (the closed loop or a --system file) and simulate-plant."""
from __future__ import annotations

from pathlib import Path

from orchestrator.cli.options import (
    DEFAULT_FMU_DIR,
    add_scenario_options,
    finite_number,
    positive_number,
    scenario_from,
    whole_number,
)
from orchestrator.errors import UserError

DEFAULT_OUT = "closed_loop.csv"


def cmd_simulate(args) -> int:
    from orchestrator.api import simulate
    from orchestrator.cosim.outputs import checked_output, write_json, write_results
    from orchestrator.studies.metrics import format_summary
    from orchestrator.studies.scenario import is_closed_loop

    out = args.out or (None if args.metrics else DEFAULT_OUT)
    for path, what in ((out, "output file"), (args.metrics, "metrics file")):
        if path:
            checked_output(Path(path), what)
    system = scenario_from(args)
    if args.metrics and not is_closed_loop(system):
        raise UserError(f"--metrics {args.metrics}: the system is not the closed loop (no instances controller "
                        "and plant), there are no metrics")
    result = simulate(system=system, stop_time=args.stop_time, progress=True,
                      record_every=args.record_every, timing=not args.no_timing, strict=args.strict)
    if out:
        write_results(result.rows, Path(out), args.written)  # from the master's table: no pandas
        print(f"wrote {out}: {len(result.rows)} rows")
    if not result.metrics:
        return 0
    print(format_summary(result.metrics))
    if args.metrics:
        write_json(result.metrics, Path(args.metrics), args.written)
        print(f"wrote {args.metrics}")
    return 0


def cmd_simulate_plant(args) -> int:
    from orchestrator.cosim.outputs import checked_output, write_results
    from orchestrator.studies.plant_run import simulate_plant

    checked_output(Path(args.out))
    frame = simulate_plant(Path(args.fmu), args.stop_time, args.step, tuple(args.q_start),
                           tuple(args.tau), args.integrator)
    write_results(frame, Path(args.out), args.written)
    last = frame.iloc[-1]
    print(f"wrote {args.out}: {len(frame)} rows; at t = {last['time']:g} s "
          f"q = ({last['plant.q[1]']:.4f}, {last['plant.q[2]']:.4f}) rad, energy {last['plant.energy']:.6f} J")
    return 0


def add_parsers(sub) -> None:
    from orchestrator.registry import PLANT

    p = sub.add_parser("simulate-plant", help="run the plant FMU alone through FMPy, write a CSV")
    p.add_argument("--fmu", default=str(DEFAULT_FMU_DIR / PLANT.fmu), help=f"the plant FMU (default: "
                   f"{DEFAULT_FMU_DIR / PLANT.fmu})")
    p.add_argument("--stop-time", type=positive_number, default=10.0, help="s (default 10)")
    p.add_argument("--step", type=positive_number, default=0.01, help="communication step, s (default 0.01)")
    p.add_argument("--q-start", type=finite_number, nargs=2, default=(0.5, -0.3), metavar=("Q1", "Q2"),
                   help="initial angles, rad (default 0.5 -0.3: a free swing)")
    p.add_argument("--tau", type=finite_number, nargs=2, default=(0.0, 0.0), metavar=("TAU1", "TAU2"),
                   help="constant torque input, N.m (default 0 0)")
    p.add_argument("--integrator", default="rk8", help="rk8 (default), rk4 or dop853")
    p.add_argument("--out", default="plant.csv", help="result CSV (default plant.csv)")
    p.set_defaults(run=cmd_simulate_plant)

    p = sub.add_parser("simulate", help="run one closed loop through the FMUs, write the results, print metrics")
    add_scenario_options(p)
    p.add_argument("--out", help=f"result file, .csv or .parquet (default: {DEFAULT_OUT}; none when only "
                                  "--metrics is given)")
    p.add_argument("--metrics", metavar="FILE.json", help="write the metrics it prints to this JSON file")
    p.add_argument("--no-timing", action="store_true",
                   help="write the wall-time column controller.step_time_us as 0, so that identical runs give "
                        "byte-identical files (the step-time metrics are then nan)")
    p.add_argument("--record-every", type=whole_number, default=1, metavar="N",
                   help="a row every N communication steps and at the stop time (default 1: every step); between "
                        "rows only the connected outputs are exchanged; the metrics come from the rows written")
    p.set_defaults(run=cmd_simulate)
