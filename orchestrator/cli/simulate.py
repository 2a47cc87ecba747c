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


def cmd_simulate(args) -> int:
    from orchestrator.cosim.outputs import checked_output, write_json, write_results
    from orchestrator.registry import torque_limits
    from orchestrator.studies.metrics import format_summary, summary
    from orchestrator.studies.scenario import run_closed_loop

    checked_output(Path(args.out))
    if args.metrics:
        checked_output(Path(args.metrics), "metrics file")
    system = scenario_from(args, Path(args.fmu_dir))
    frame = run_closed_loop(system, args.stop_time, progress=True, record_every=args.record_every)
    if args.no_timing:
        frame[[c for c in frame.columns if c.endswith(".step_time_us")]] = 0.0
    write_results(frame, Path(args.out))
    print(f"wrote {args.out}: {len(frame)} rows")
    if {"controller", "plant"} <= set(system.order):  # the metrics' instance names
        metrics = summary(frame, *torque_limits(system.parameter_values("controller")))
        print(format_summary(metrics))
        if args.metrics:
            write_json(metrics, Path(args.metrics))
            print(f"wrote {args.metrics}")
    return 0


def cmd_simulate_plant(args) -> int:
    from orchestrator.cosim.outputs import checked_output, write_results
    from orchestrator.studies.plant_run import simulate_plant

    checked_output(Path(args.out))
    frame = simulate_plant(Path(args.fmu), args.stop_time, args.step, tuple(args.q_start),
                           tuple(args.tau), args.integrator)
    write_results(frame, Path(args.out))
    last = frame.iloc[-1]
    print(f"wrote {args.out}: {len(frame)} rows; at t = {last['time']:g} s "
          f"q = ({last['plant.q[1]']:.4f}, {last['plant.q[2]']:.4f}) rad, energy {last['plant.energy']:.6f} J")
    return 0


def add_parsers(sub) -> None:
    p = sub.add_parser("simulate-plant", help="run the plant FMU alone through FMPy, write a CSV")
    p.add_argument("--fmu", default=str(DEFAULT_FMU_DIR / "TwoLinkPlant.fmu"),
                   help="the plant FMU (default: fmus/TwoLinkPlant.fmu)")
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
    p.add_argument("--out", default="closed_loop.csv", help="result file, .csv or .parquet")
    p.add_argument("--metrics", help="also write the metrics it prints to this JSON file")
    p.add_argument("--no-timing", action="store_true",
                   help="write the wall-time column controller.step_time_us as 0, so that identical runs give "
                        "byte-identical files (the step-time metrics are then nan)")
    p.add_argument("--record-every", type=whole_number, default=1, metavar="N",
                   help="a row every N communication steps and at the stop time (default 1: every step); between "
                        "rows only the connected outputs are exchanged; the metrics come from the rows written")
    p.set_defaults(run=cmd_simulate)
