"""What several commands share: option types, the scenario options and their system description."""
from __future__ import annotations

import argparse
import math

from orchestrator.defaults import FMU_DIR, MASTER, MASTERS, REFERENCE, STEP, STOP_TIME
from orchestrator.errors import UserError, did_you_mean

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


def finite_number(text: str) -> float:
    """An argparse type: a finite number."""
    return _checked_number(text, lambda value: True, "a finite number")


def add_controller_options(p, taken_by=None):
    """--technique ... --Nu: the controller's parameters with a keyword of the API's (lambda as --lambda); only those
    the API function `taken_by` takes, if given."""
    import inspect

    from orchestrator import api

    declared = api.parameters(api.CONTROLLER_MODEL)[api.CONTROLLER_MODEL]
    offered = inspect.signature(taken_by).parameters if taken_by else api.CONTROLLER_KEYWORDS
    for keyword, name in api.CONTROLLER_KEYWORDS.items():
        if keyword in offered:
            p.add_argument(f"--{name}", **{**declared_option(declared[name]), "dest": keyword})


def controller_options_of(args) -> dict:
    """The API's controller keywords of the options given (None: not given)."""
    from orchestrator import api

    return {keyword: getattr(args, keyword) for keyword in api.CONTROLLER_KEYWORDS if hasattr(args, keyword)}


def add_system_options(p):
    p.add_argument("--fmu-dir", help=f"folder of the built FMUs (default: {FMU_DIR}); not with --system, whose file "
                                      "names its FMUs")
    p.add_argument("--system", metavar="FILE.json", help="a system description (orchestrator/cosim/description.py) "
                   "instead of the scenario options below (--param and --stop-time still apply)")
    p.add_argument("--param", action="append", default=[], metavar="INSTANCE.NAME=VALUE",
                   help="set any FMU parameter, e.g. controller.lambda=1e-3 or plant.m2=6 (repeatable; "
                        "'twolink parameters' lists them)")


def add_master_option(p, default: str = MASTER):
    p.add_argument("--master", choices=MASTERS, help=MASTER_HELP.replace("%(default)s", default))


def add_scenario_options(p, master: str = MASTER):
    from controller_fmu.reference import REFERENCE_KINDS

    add_system_options(p)
    p.add_argument("--reference", choices=REFERENCE_KINDS,
                   help=f"built-in reference, at its documented default (default: {REFERENCE})")
    add_controller_options(p)
    add_master_option(p, master)
    p.add_argument("--delay-compensation", choices=("auto", "on", "off"), default="auto",
                   help="auto: on for the jacobi and container masters (default)")
    p.add_argument("--step", type=positive_number, help=f"communication step, s (default {STEP:g})")
    p.add_argument("--stop-time", type=positive_number, default=STOP_TIME, help=f"s (default {STOP_TIME:g})")
    add_strict_option(p)


def add_strict_option(p):
    p.add_argument("--strict", action="store_true",
                   help="refuse what is otherwise a warning: plant and controller torque limits or arms that differ, "
                        "an input nothing sets, an order that delays the torque")


def system_keywords(args) -> dict:
    """The API's keywords of the system options: the --system file (then no --fmu-dir), or the scenario's
    options; and --param (INSTANCE.NAME=VALUE, its text parsed by the API)."""
    if args.system and args.fmu_dir is not None:
        raise UserError(f"--fmu-dir {args.fmu_dir} with --system {args.system}: the system file names its FMUs "
                        "(paths relative to the file); drop --fmu-dir or edit the file's \"fmu\" paths")
    keywords = dict(system=args.system, fmu_dir=args.fmu_dir, param=assignments(args.param),
                    master=getattr(args, "master", None), **controller_options_of(args))
    if hasattr(args, "reference"):
        keywords.update(reference=args.reference, step=args.step,
                        delay_compensation={"auto": None, "on": True, "off": False}[args.delay_compensation])
    return keywords


def assignments(given: list[str]) -> dict[str, str]:
    """{INSTANCE.NAME: text} of --param's INSTANCE.NAME=VALUE (the last of one name)."""
    parsed = {}
    for assignment in given:
        qualified, equals, text = assignment.partition("=")
        if not equals or not qualified.partition(".")[2]:
            raise UserError(f"--param {assignment!r}: must be INSTANCE.NAME=VALUE, e.g. controller.lambda=1e-3")
        parsed[qualified] = text
    return parsed
