"""Commands that run a system once: simulate (the closed loop or a --system file) and simulate-plant."""
from __future__ import annotations

from orchestrator.cli.options import add_scenario_options, finite_number, positive_number, system_keywords, \
    whole_number
from orchestrator.defaults import FMU_DIR, STEP, STOP_TIME

DEFAULT_OUT = "closed_loop.csv"


def cmd_simulate(args) -> int:
    from orchestrator import api

    out = args.out or (None if args.metrics else DEFAULT_OUT)
    result = api.simulate(**system_keywords(args), stop_time=args.stop_time, progress=True,
                          record_every=args.record_every, timing=not args.no_timing, strict=args.strict,
                          out=out, metrics=args.metrics)
    args.written.extend(result.written)
    if out:
        print(f"wrote {out}: {len(result.rows)} rows")
    if result.metrics:
        print(result.summary())
    if args.metrics:
        print(f"wrote {args.metrics}")
    return 0


def cmd_simulate_plant(args) -> int:
    from orchestrator import api

    frame = api.simulate_plant(args.fmu, stop_time=args.stop_time, step=args.step, q_start=tuple(args.q_start),
                               tau=tuple(args.tau), integrator=args.integrator, out=args.out)
    args.written.append(args.out)
    last = frame.iloc[-1]
    print(f"wrote {args.out}: {len(frame)} rows; at t = {last['time']:g} s "
          f"q = ({last['plant.q[1]']:.4f}, {last['plant.q[2]']:.4f}) rad, energy {last['plant.energy']:.6f} J")
    return 0


def add_parsers(sub) -> None:
    p = sub.add_parser("simulate-plant", help="run the plant FMU alone through FMPy, write a CSV")
    p.add_argument("--fmu", help=f"the plant FMU (default: the one in {FMU_DIR}/)")
    p.add_argument("--stop-time", type=positive_number, default=STOP_TIME, help=f"s (default {STOP_TIME:g})")
    p.add_argument("--step", type=positive_number, default=STEP, help=f"communication step, s (default {STEP:g})")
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
