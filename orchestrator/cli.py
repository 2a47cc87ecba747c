"""The `twolink` command: build, validate and run the project's FMUs."""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from orchestrator import interrupts
from orchestrator.errors import EXIT_INTERRUPTED, FmuStepRefused, UserError
from plant_fmu import native

DEFAULT_FMU_DIR = Path("fmus")


def cmd_build(args) -> int:
    from fmu_support.standalone.build import StandaloneBuildError
    from orchestrator.build import build_fmus

    notes: list[str] = []
    try:
        built = build_fmus(Path(args.out), standalone=args.standalone, notes=notes)
    except StandaloneBuildError as error:
        raise UserError(f"twolink build --standalone: {error}") from None
    for path in built:
        print(f"built {path}")
    for note in notes:
        print(note)
    return 0


def cmd_validate(args) -> int:
    from orchestrator.fmu_files import validation_problems
    from orchestrator.fmu_probe import probe_problems

    paths = [Path(p) for p in args.fmus] or sorted(DEFAULT_FMU_DIR.glob("*.fmu"))
    if not paths:
        raise UserError(f"no FMU given and none in {DEFAULT_FMU_DIR}/ (run 'twolink build' first?)")
    failed = 0
    for path in paths:
        problems = validation_problems(path) + probe_problems(path)
        print(f"{path}: {len(problems)} problem(s)")
        for problem in problems:
            print(f"  {problem}")
        failed += bool(problems)
    return 1 if failed else 0


def cmd_simulate_plant(args) -> int:
    from orchestrator.plant_run import simulate_plant
    from orchestrator.csv_output import checked_output, write_results

    checked_output(Path(args.out))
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
    from orchestrator.csv_output import checked_output, write_json, write_results
    from orchestrator.metrics import format_summary, summary

    from orchestrator.models import torque_limits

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
        metrics = summary(frame, *torque_limits(system.component("controller").parameters))
        print(format_summary(metrics))
        if args.metrics:
            write_json(metrics, Path(args.metrics))
            print(f"wrote {args.metrics}")
    return 0


def cmd_compare(args) -> int:
    from orchestrator.compare import foreign_files, write_comparison
    from orchestrator.csv_output import checked_output_folder

    checked_output_folder(Path(args.out))
    output = write_comparison(Path(args.fmu_dir), Path(args.out), args.stop_time, args.master)
    for path in output.written:
        print(f"wrote {path}")
    for path in output.removed:
        print(f"removed {path} (a previous comparison's, not produced by this one)")
    for path in foreign_files(output):
        print(f"left {path} as it was: not written by a comparison here")
    return 0


def cmd_export_ssp(args) -> int:
    from orchestrator.closed_loop import check_sampling
    from orchestrator.csv_output import checked_output
    from orchestrator.ssp import write_ssp

    checked_output(Path(args.out))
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


def _checked_number(text: str, fits, requirement: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and fits(value)):
        raise argparse.ArgumentTypeError(f"{text!r}: must be {requirement}")
    return value


def positive_number(text: str) -> float:
    """An argparse type: a finite number > 0."""
    return _checked_number(text, lambda value: value > 0, "a finite number > 0")


def whole_number(text: str) -> int:
    """An argparse type: a whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be a whole number >= 1") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: must be a whole number >= 1")
    return value


def model_name(text: str) -> str:
    from orchestrator.models import MODELS

    if text not in MODELS:
        raise argparse.ArgumentTypeError(f"invalid choice: {text!r} (choose from {', '.join(map(repr, MODELS))})")
    return text


def finite_number(text: str) -> float:
    """An argparse type: a finite number."""
    return _checked_number(text, lambda value: True, "a finite number")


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
    from orchestrator.models import MODELS

    parser = OneLineErrors(prog="twolink", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineErrors)

    p = sub.add_parser("build", help="build every FMU of the project")
    p.add_argument("--out", default=str(DEFAULT_FMU_DIR), help="folder for the FMUs (default: fmus)")
    p.add_argument("--standalone", action="store_true",
                   help="the C-only twins (no Python inside; linux64, and win64 with mingw-w64) instead of pythonfmu's")
    p.set_defaults(run=cmd_build)

    p = sub.add_parser("validate", help="validate FMUs with FMPy; non-zero exit on any problem")
    p.add_argument("fmus", nargs="*", help="FMU files (default: every fmus/*.fmu)")
    p.set_defaults(run=cmd_validate)

    p = sub.add_parser("simulate-plant", help="run the plant FMU alone through FMPy, write a CSV")
    p.add_argument("--fmu", default=str(DEFAULT_FMU_DIR / "TwoLinkPlant.fmu"))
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

    p = sub.add_parser("compare", help="the paper's comparison (Fig. 6, 7): metrics.csv and figures",
                       description="The paper's comparison. The files go into --out together once every run and "
                                   "figure succeeded (nothing on an error or Ctrl-C); the files a previous "
                                   "comparison wrote there (listed in OUT/.twolink-files) and this one does not "
                                   "are removed; other files are left and named.")
    p.add_argument("--fmu-dir", default=str(DEFAULT_FMU_DIR))
    p.add_argument("--out", default="results", help="folder for metrics.csv and the figures (created if missing; "
                                                     "its parent must exist)")
    p.add_argument("--stop-time", type=positive_number, default=10.0)
    p.add_argument("--master", choices=MASTERS, default="gauss-seidel")
    p.set_defaults(run=cmd_compare)

    p = sub.add_parser("export-ssp", help="write the closed loop as an SSP 1.0 archive for other tools")
    add_scenario_options(p)
    p.set_defaults(master="jacobi")  # what SSP runners do: the archive says so
    p.add_argument("--out", required=True, help="the .ssp file")
    p.set_defaults(run=cmd_export_ssp)

    p = sub.add_parser("parameters", help="list every parameter of the project's FMUs: default, unit, range")
    # not choices=: with nargs="*" Python 3.11's argparse refuses the empty list ("invalid choice: []")
    p.add_argument("models", nargs="*", type=model_name, help="TwoLinkPlant, FLMPCController (default: both)")
    p.set_defaults(run=cmd_parameters)

    p = sub.add_parser("host-env", help="print the environment a non-Python host needs to load the FMUs")
    p.set_defaults(run=cmd_host_env)

    # Parameter studies (orchestrator/sweep.py, sweep_spec.py, plot_sweep.py)
    from orchestrator.plot_sweep import cmd_plot_sweep
    from orchestrator.sweep import cmd_sweep

    p = sub.add_parser("sweep", help="run the points of a SPEC (TOML) locally or on a Dask cluster; resumable")
    p.add_argument("spec", help="the SPEC file (orchestrator/sweep_spec.py; examples/sweep-small.toml)")
    p.add_argument("--out", required=True, help="folder for results.csv, results.parquet and spec.toml")
    p.add_argument("--fmu-dir", default=str(DEFAULT_FMU_DIR), help="folder of the built FMUs (default: fmus)")
    p.add_argument("--workers", type=whole_number, default=None,
                   help="local runner processes, >= 1 (default: the CPU count)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask cluster at ADDRESS (tcp://host:8786)")
    p.set_defaults(run=cmd_sweep)

    p = sub.add_parser("plot-sweep", help="heat maps of a sweep's results (failures marked)")
    p.add_argument("dir", help="the sweep's --out folder")
    p.add_argument("--x", required=True, metavar="PARAM", help="settings column on the x axis")
    p.add_argument("--y", required=True, metavar="PARAM", help="settings column on the y axis")
    p.add_argument("--metric", required=True, help="a result column, or iae (iae_q1 + iae_q2)")
    p.add_argument("--facet", action="append", default=[], metavar="PARAM",
                   help="one panel per value (first: columns, second: rows)")
    p.add_argument("--where", action="append", default=[], metavar="PARAM=VALUE", help="keep only these points")
    p.add_argument("--baseline", metavar="PARAM=VALUE",
                   help="plot metric / metric of the same point with PARAM=VALUE (e.g. controller.technique=tech1)")
    p.add_argument("--aggregate", choices=("median", "mean", "gmean", "max", "min"), default=None,
                   help="over the other settings in a cell (default: gmean with --baseline, else median)")
    p.add_argument("--out", help="the PNG (default DIR/plot-METRIC.png)")
    p.add_argument("--table", help="also write the cells as CSV")
    p.set_defaults(run=cmd_plot_sweep)

    from orchestrator.bench import add_parser as add_bench_parser  # twolink bench: orchestrator/bench.py
    add_bench_parser(sub)
    return parser


def interrupted_message(interrupt: BaseException, written: list) -> str:
    """'interrupted at t = ... s (where); wrote ... / nothing written'."""
    time, where = getattr(interrupt, "time", None), getattr(interrupt, "where", "")
    at = f"interrupted at t = {time:g} s" if time is not None else "interrupted"
    files = f"wrote {', '.join(map(str, written))}" if written else "nothing written"
    return f"{at}{f' ({where})' if where else ''}; {files}"


def main(argv=None) -> int:
    command = "twolink"
    with interrupts.installed():  # Ctrl-C: a flag beside the KeyboardInterrupt, which may get lost
        try:
            with interrupts.deferred():  # the start-up's imports run to their end, the interrupt taken after
                parser = build_parser()
            args = parser.parse_args(argv)
            command = f"twolink {args.command}"
            problem = native.setting_problem()
            if problem:
                raise UserError(problem)
            status = args.run(args)
            if status != EXIT_INTERRUPTED:  # (a command that reported its interrupt)
                interrupts.check()  # an interrupt that C code swallowed on the way
            return status
        except (UserError, FmuStepRefused) as error:
            print(f"{command}: error: {error}", file=sys.stderr)
            return 2
        except BrokenPipeError:  # stdout closed early (`twolink ... | head`): nothing more to say to anyone
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 1
        except KeyboardInterrupt as interrupt:  # FMI calls defer it (orchestrator.interrupts), files are atomic
            return _report_interrupt(command, interrupt)
        except Exception as error:
            if not interrupts.pending():
                raise
            return _report_interrupt(command, error)  # e.g. numpy's import turned the interrupt into ImportError


def _report_interrupt(command: str, interrupt: BaseException) -> int:
    output = sys.modules.get("orchestrator.csv_output")  # not imported yet: nothing written
    print(f"{command}: {interrupted_message(interrupt, output.WRITTEN if output else [])}", file=sys.stderr)
    return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
