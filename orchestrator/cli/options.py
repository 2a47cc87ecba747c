"""What several commands share: option types, the scenario options and their system description."""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from orchestrator.errors import UserError, did_you_mean

DEFAULT_FMU_DIR = Path("fmus")

# Controller parameters with an option of their own (--NAME; lambda as --lambda); any other by --param.
CONTROLLER_OPTIONS = ("technique", "mapping", "solver", "backend", "tail", "lambda", "Ts", "N1", "N2", "Nu")
MASTER_HELP = ("the co-simulation ordering: gauss-seidel steps the controller, then the plant with the new torque "
               "(no delay); jacobi steps both, then exchanges, as SSP tools do (the torque one step late); "
               "container: jacobi inside FMPy's container FMU (the exchange in C, the same numbers); "
               "default: %(default)s")


class OneLineErrors(argparse.ArgumentParser):
    """An option error is one line (no usage block), exit status 2; an unknown option is reported by its command
    (`twolink simulate: error: ... (see twolink simulate --help)`), with the closest options it has."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def parse_args(self, args=None, namespace=None):
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            command = self._command_parser(parsed)
            options = [o for action in command._actions for o in action.option_strings]
            unknown = next((e for e in extras if e.startswith("-")), extras[0])
            command.error(f"unrecognized arguments: {' '.join(extras)}"
                          f"{did_you_mean(unknown.partition('=')[0], options)}")
        return parsed

    def _command_parser(self, parsed) -> argparse.ArgumentParser:
        """The subcommand's parser that parsed `parsed` (this one if there is none)."""
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction) and getattr(parsed, action.dest, None):
                return action.choices[getattr(parsed, action.dest)]
        return self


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

    p.add_argument("--fmu-dir", help="folder of the built FMUs (default: fmus); not with --system, whose file "
                                      "names its FMUs")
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
    add_strict_option(p)


def add_strict_option(p):
    p.add_argument("--strict", action="store_true",
                   help="refuse what is otherwise a warning: plant and controller torque limits or arms that differ, "
                        "an input nothing sets, an order that delays the torque")


def fmu_dir_of(args) -> Path:
    """--fmu-dir, else the default folder; UserError beside --system (its file names the FMUs: a folder given
    too would be ignored, and a user would believe they ran its FMUs)."""
    if args.system and args.fmu_dir is not None:
        raise UserError(f"--fmu-dir {args.fmu_dir} with --system {args.system}: the system file names its FMUs "
                        "(paths relative to the file); drop --fmu-dir or edit the file's \"fmu\" paths")
    return Path(args.fmu_dir or DEFAULT_FMU_DIR)


def scenario_from(args, fmu_dir: Path | None = None):
    """The system of --system FILE.json, else the closed loop of the scenario options (its FMUs in `fmu_dir`, default
    fmu_dir_of(args)); then --param."""
    from orchestrator.cosim.description import SystemDescription
    from orchestrator.studies.scenario import closed_loop_system

    fmu_dir = fmu_dir_of(args) if fmu_dir is None or args.system else fmu_dir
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
