"""The `twolink` command: build, validate and run the project's FMUs."""
from __future__ import annotations

import argparse
import math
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


def scenario_from(args, fmu_dir: Path):
    """The system of --system FILE.json, else the closed loop of the scenario options; then --param."""
    from orchestrator.scenario import closed_loop
    from orchestrator.system import SystemDescription

    if args.system:
        system = SystemDescription.from_json(Path(args.system))
    else:
        controller = {name: getattr(args, name) for name in CONTROLLER_OPTIONS if getattr(args, name) is not None}
        delay = {"auto": None, "on": True, "off": False}[args.delay_compensation]
        system = closed_loop(fmu_dir, reference=args.reference, master=args.master, step=args.step,
                             delay_compensation=delay, controller=controller)
    return system.with_parameters(parsed_assignments(system, args.param))


def parsed_assignments(system, assignments: list[str]) -> dict[str, dict]:
    """{instance: {name: value}} of --param's INSTANCE.NAME=VALUE, each value parsed for its variable."""
    parsed = {}
    for assignment in assignments:
        qualified, equals, text = assignment.partition("=")
        instance, _, name = qualified.partition(".")
        if not equals or not name:
            raise UserError(f"--param {assignment!r}: must be INSTANCE.NAME=VALUE, e.g. controller.lambda=1e-3")
        parsed.setdefault(instance, {})[name] = system.parse_value(instance, name, text)
    return parsed


def cmd_simulate(args) -> int:
    from orchestrator.closed_loop import run_closed_loop
    from orchestrator.csv_output import write_json, write_results
    from orchestrator.metrics import format_summary, summary

    from orchestrator.models import torque_limits

    system = scenario_from(args, Path(args.fmu_dir))
    frame = run_closed_loop(system, args.stop_time, progress=True)
    write_results(frame, Path(args.out))
    print(f"wrote {args.out}: {len(frame)} rows")
    if {"controller", "plant"} <= set(system.order):  # the metrics' instance names
        metrics = summary(frame, *torque_limits(system.component("controller").parameters))
        print(format_summary(metrics))
        if args.metrics:
            write_json(metrics, Path(args.metrics))
            print(f"wrote {args.metrics}")
    return 0


def cmd_compare(args) -> int:
    from orchestrator.compare import write_comparison

    for path in write_comparison(Path(args.fmu_dir), Path(args.out), args.stop_time, args.master):
        print(f"wrote {path}")
    return 0


def cmd_export_ssp(args) -> int:
    from orchestrator.closed_loop import check_sampling
    from orchestrator.ssp import write_ssp

    description = scenario_from(args, Path(args.fmu_dir))
    check_sampling(description)
    print(f"wrote {write_ssp(description, Path(args.out), stop_time=args.stop_time)}")
    return 0


def cmd_parameters(args) -> int:
    from orchestrator.models import MODELS, declared_parameters

    for model in args.models or MODELS:
        print(f"{model}:")
        for p in declared_parameters(model).values():
            allowed = p.declared.range_text()
            print(f"  {p.name} = {p.default!r}{' ' + p.unit if p.unit else ''}"
                  f"{'  [' + allowed + ']' if allowed else ''}  {p.description}")
    return 0


def cmd_host_env(args) -> int:
    from orchestrator.host_env import format_host_environment, host_environment

    print(format_host_environment(host_environment()))
    return 0


# Controller parameters with an option of their own (--NAME; lambda as --lambda); any other by --param.
CONTROLLER_OPTIONS = ("technique", "mapping", "solver", "backend", "tail", "lambda", "Ts", "N1", "N2", "Nu")


def declared_option(parameter):
    """argparse keywords for an option setting a declared parameter: parsed and checked by its declaration."""
    def parse(text):
        try:
            return parameter.parse(text)
        except ValueError as error:
            raise argparse.ArgumentTypeError(str(error)) from None

    unit = f" [{parameter.unit}]" if parameter.unit else ""
    allowed = parameter.declared.range_text()
    return dict(type=parse, default=None, dest=parameter.name, metavar=parameter.kind.__name__.upper(),
                help=f"{parameter.description}{unit}; {allowed + '; ' if allowed else ''}"
                     f"default {parameter.default!r} (the FMU's)")


def positive_number(text: str) -> float:
    """An argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r}: must be a finite number > 0")
    return value


def add_scenario_options(p):
    from controller_fmu.reference import REFERENCE_KINDS
    from orchestrator.master import MASTERS
    from orchestrator.models import declared_parameters

    p.add_argument("--fmu-dir", default=str(DEFAULT_FMU_DIR), help="folder of the built FMUs (default: fmus)")
    p.add_argument("--system", metavar="FILE.json", help="a system description (orchestrator/system.py) "
                   "instead of the scenario options below (--param and --stop-time still apply)")
    p.add_argument("--reference", choices=REFERENCE_KINDS, default="square",
                   help="built-in reference, at its documented default (default: square)")
    declared = declared_parameters("FLMPCController")
    for name in CONTROLLER_OPTIONS:
        p.add_argument(f"--{name}", **declared_option(declared[name]))
    p.add_argument("--master", choices=MASTERS, default="gauss-seidel")
    p.add_argument("--delay-compensation", choices=("auto", "on", "off"), default="auto",
                   help="auto: on for the jacobi master (default)")
    p.add_argument("--param", action="append", default=[], metavar="INSTANCE.NAME=VALUE",
                   help="set any FMU parameter, e.g. controller.lambda=1e-3 or plant.m2=6 (repeatable; "
                        "'twolink parameters' lists them)")
    p.add_argument("--step", type=positive_number, default=0.01, help="communication step, s (default 0.01)")
    p.add_argument("--stop-time", type=positive_number, default=10.0, help="s (default 10)")


class OneLineErrors(argparse.ArgumentParser):
    """An option error is one line (no usage block), exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from orchestrator.master import MASTERS

    parser = OneLineErrors(prog="twolink", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineErrors)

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

    p = sub.add_parser("simulate", help="run one closed loop through the FMUs, write the results, print metrics")
    add_scenario_options(p)
    p.add_argument("--out", default="closed_loop.csv", help="result file, .csv or .parquet")
    p.add_argument("--metrics", help="also write the metrics it prints to this JSON file")
    p.set_defaults(run=cmd_simulate)

    p = sub.add_parser("compare", help="the paper's comparison (Fig. 6, 7): metrics.csv and figures")
    p.add_argument("--fmu-dir", default=str(DEFAULT_FMU_DIR))
    p.add_argument("--out", default="results", help="folder for metrics.csv and the figures")
    p.add_argument("--stop-time", type=float, default=10.0)
    p.add_argument("--master", choices=MASTERS, default="gauss-seidel")
    p.set_defaults(run=cmd_compare)

    p = sub.add_parser("export-ssp", help="write the closed loop as an SSP 1.0 archive for other tools")
    add_scenario_options(p)
    p.set_defaults(master="jacobi")  # what SSP runners do: the archive says so
    p.add_argument("--out", required=True, help="the .ssp file")
    p.set_defaults(run=cmd_export_ssp)

    p = sub.add_parser("parameters", help="list every parameter of the project's FMUs: default, unit, range")
    p.add_argument("models", nargs="*", help="TwoLinkPlant, FLMPCController (default: both)")
    p.set_defaults(run=cmd_parameters)

    p = sub.add_parser("host-env", help="print the environment a non-Python host needs to load the FMUs")
    p.set_defaults(run=cmd_host_env)

    from orchestrator.bench import add_parser as add_bench_parser  # twolink bench: orchestrator/bench.py
    add_bench_parser(sub)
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
