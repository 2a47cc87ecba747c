"""The `twolink` command: build, validate and run the project's FMUs."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from orchestrator.errors import UserError
from orchestrator.fmu_instance import FmuStepRefused

DEFAULT_FMU_DIR = Path("fmus")


def cmd_build(args) -> int:
    from orchestrator.build import build_fmus

    for path in build_fmus(Path(args.out)):
        print(f"built {path}")
    return 0


def cmd_validate(args) -> int:
    from orchestrator.fmu_files import validation_problems

    paths = [Path(p) for p in args.fmus] or sorted(DEFAULT_FMU_DIR.glob("*.fmu"))
    if not paths:
        raise UserError(f"no FMU given and none in {DEFAULT_FMU_DIR}/ (run 'twolink build' first?)")
    failed = 0
    for path in paths:
        problems = validation_problems(path)
        print(f"{path}: {len(problems)} problem(s)")
        for problem in problems:
            print(f"  {problem}")
        failed += bool(problems)
    return 1 if failed else 0


def cmd_simulate_plant(args) -> int:
    from orchestrator.plant_run import simulate_plant
    from orchestrator.csv_output import write_results

    frame = simulate_plant(Path(args.fmu), args.stop_time, args.step, tuple(args.q_start),
                           tuple(args.tau), args.integrator)
    write_results(frame, Path(args.out))
    last = frame.iloc[-1]
    print(f"wrote {args.out}: {len(frame)} rows; at t = {last['time']:g} s "
          f"q = ({last['plant.q[1]']:.4f}, {last['plant.q[2]']:.4f}) rad, energy {last['plant.energy']:.6f} J")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="twolink", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("build", help="build every FMU of the project")
    p.add_argument("--out", default=str(DEFAULT_FMU_DIR), help="folder for the FMUs (default: fmus)")
    p.set_defaults(run=cmd_build)

    p = sub.add_parser("validate", help="validate FMUs with FMPy; non-zero exit on any problem")
    p.add_argument("fmus", nargs="*", help="FMU files (default: every fmus/*.fmu)")
    p.set_defaults(run=cmd_validate)

    p = sub.add_parser("simulate-plant", help="run the plant FMU alone through FMPy, write a CSV")
    p.add_argument("--fmu", default=str(DEFAULT_FMU_DIR / "TwoLinkPlant.fmu"))
    p.add_argument("--stop-time", type=float, default=10.0, help="s (default 10)")
    p.add_argument("--step", type=float, default=0.01, help="communication step, s (default 0.01)")
    p.add_argument("--q-start", type=float, nargs=2, default=(0.5, -0.3), metavar=("Q1", "Q2"),
                   help="initial angles, rad (default 0.5 -0.3: a free swing)")
    p.add_argument("--tau", type=float, nargs=2, default=(0.0, 0.0), metavar=("TAU1", "TAU2"),
                   help="constant torque input, N.m (default 0 0)")
    p.add_argument("--integrator", default="rk8", help="rk8 (default), rk4 or dop853")
    p.add_argument("--out", default="plant.csv", help="result CSV (default plant.csv)")
    p.set_defaults(run=cmd_simulate_plant)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (UserError, FmuStepRefused) as error:
        print(f"twolink {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
