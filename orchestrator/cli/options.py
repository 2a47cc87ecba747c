"""What several commands share: option types, the scenario options and their system description."""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from orchestrator.errors import UserError

DEFAULT_FMU_DIR = Path("fmus")

# Controller parameters with an option of their own (--NAME; lambda as --lambda); any other by --param.
CONTROLLER_OPTIONS = ("technique", "mapping", "solver", "backend", "tail", "lambda", "Ts", "N1", "N2", "Nu")
MASTER_HELP = ("the co-simulation ordering: gauss-seidel steps the controller, then the plant with the new torque "
               "(no delay); jacobi steps both, then exchanges, as SSP tools do (the torque one step late); "
               "container: jacobi inside FMPy's container FMU (the exchange in C, the same numbers); "
               "default: %(default)s")


class OneLineErrors(argparse.ArgumentParser):
    """An option error is one line (no usage block), exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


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
    from orchestrator.registry import MODELS

    if text not in MODELS:
        raise argparse.ArgumentTypeError(f"invalid choice: {text!r} (choose from {', '.join(map(repr, MODELS))})")
    return text


def finite_number(text: str) -> float:
    """An argparse type: a finite number."""
    return _checked_number(text, lambda value: True, "a finite number")


def add_scenario_options(p):
    from controller_fmu.reference import REFERENCE_KINDS
    from orchestrator.cosim.master import MASTERS
    from orchestrator.registry import CONTROLLER, declared_parameters

    p.add_argument("--fmu-dir", default=str(DEFAULT_FMU_DIR), help="folder of the built FMUs (default: fmus)")
    p.add_argument("--system", metavar="FILE.json", help="a system description (orchestrator/cosim/description.py) "
                   "instead of the scenario options below (--param and --stop-time still apply)")
    p.add_argument("--reference", choices=REFERENCE_KINDS, default="square",
                   help="built-in reference, at its documented default (default: square)")
    declared = declared_parameters(CONTROLLER.name)
    for name in CONTROLLER_OPTIONS:
        p.add_argument(f"--{name}", **declared_option(declared[name]))
    p.add_argument("--master", choices=MASTERS, default="gauss-seidel", help=MASTER_HELP)
    p.add_argument("--delay-compensation", choices=("auto", "on", "off"), default="auto",
                   help="auto: on for the jacobi and container masters (default)")
    p.add_argument("--param", action="append", default=[], metavar="INSTANCE.NAME=VALUE",
                   help="set any FMU parameter, e.g. controller.lambda=1e-3 or plant.m2=6 (repeatable; "
                        "'twolink parameters' lists them)")
    p.add_argument("--step", type=positive_number, default=0.01, help="communication step, s (default 0.01)")
    p.add_argument("--stop-time", type=positive_number, default=10.0, help="s (default 10)")


def scenario_from(args, fmu_dir: Path):
    """The system of --system FILE.json, else the closed loop of the scenario options; then --param."""
    from orchestrator.cosim.description import SystemDescription
    from orchestrator.studies.scenario import closed_loop_system

    if args.system:
        system = SystemDescription.from_json(Path(args.system))
    else:
        controller = {name: getattr(args, name) for name in CONTROLLER_OPTIONS if getattr(args, name) is not None}
        delay = {"auto": None, "on": True, "off": False}[args.delay_compensation]
        system = closed_loop_system(fmu_dir, reference=args.reference, master=args.master, step=args.step,
                             delay_compensation=delay, controller=controller)
    return system.with_parameters(parsed_assignments(system, args.param))


def parsed_assignments(system, assignments: list[str]) -> dict[str, dict]:
    """{instance: {name: value}} of --param's INSTANCE.NAME=VALUE, each value parsed for its variable."""
    parsed: dict[str, dict] = {}
    for assignment in assignments:
        qualified, equals, text = assignment.partition("=")
        instance, _, name = qualified.partition(".")
        if not equals or not name:
            raise UserError(f"--param {assignment!r}: must be INSTANCE.NAME=VALUE, e.g. controller.lambda=1e-3")
        parsed.setdefault(instance, {})[name] = system.parse_value(instance, name, text)
    return parsed
