"""The `twolink` command: build, validate and run the project's FMUs.

Each command lives in a module of this package with an `add_parsers(subparsers)` whose parsers end in
`set_defaults(run=...)`; this module assembles them and turns user errors and interrupts into one line.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

from orchestrator.cli import bench, compare, export_fmu, fmus, simulate, ssp, sweep
from orchestrator.cli.options import OneLineErrors
from orchestrator.cosim import interrupts
from orchestrator.errors import EXIT_INTERRUPTED, FmuStepRefused, UserError
from plant_fmu import native

COMMAND_MODULES = (fmus, simulate, compare, ssp, export_fmu, sweep, bench)  # in the order `twolink --help` lists them


def build_parser() -> OneLineErrors:
    parser = OneLineErrors(prog="twolink", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineErrors)
    for module in COMMAND_MODULES:
        module.add_parsers(sub)
    return parser


def interrupted_message(interrupt: BaseException, written: list) -> str:
    """'interrupted [by SIGTERM] at t = ... s (where); wrote ... / nothing written'."""
    time, where = getattr(interrupt, "time", None), getattr(interrupt, "where", "")
    at = f"interrupted{interrupts.signal_name()}" + (f" at t = {time:g} s" if time is not None else "")
    files = f"wrote {', '.join(map(str, written))}" if written else "nothing written"
    return f"{at}{f' ({where})' if where else ''}; {files}"


def main(argv=None) -> int:
    command = "twolink"
    written: list[Path] = []  # the files the command put in place (args.written), named if it is interrupted
    with interrupts.installed():  # Ctrl-C, SIGTERM, SIGHUP: a flag beside the KeyboardInterrupt, which may get lost
        try:
            with interrupts.deferred():  # the start-up's imports run to their end, the interrupt taken after
                parser = build_parser()
            args = parser.parse_args(argv)
            args.written = written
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
        except KeyboardInterrupt as interrupt:  # FMI calls defer it (orchestrator.cosim.interrupts), files are atomic
            return _report_interrupt(command, interrupt, written)
        except Exception as error:
            if not interrupts.pending():
                raise
            return _report_interrupt(command, error, written)  # e.g. numpy's import turned it into ImportError


def _report_interrupt(command: str, interrupt: BaseException, written: list[Path]) -> int:
    """One line on stderr (if it is still there: a SIGHUP may have closed the terminal); 128 + the signal."""
    try:
        print(f"{command}: {interrupted_message(interrupt, written)}", file=sys.stderr)
    except OSError:
        pass
    return interrupts.exit_status()
