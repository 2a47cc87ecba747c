"""The `twolink` command: build, validate and run the project's FMUs.

Each command lives in a module of this package with an `add_parsers(subparsers)` whose parsers end in
`set_defaults(run=...)`; this module assembles them and turns user errors and interrupts into one line.
"""
from __future__ import annotations

import contextlib
import io
import os
import sys
import warnings
from pathlib import Path

from orchestrator.api import interrupts  # light: the API's other names are imported on first use
from orchestrator.cli import bench, compare, export_fmu, fmus, simulate, ssp, sweep
from orchestrator.cli.options import OneLineErrors
from orchestrator.errors import EXIT_INTERRUPTED, FmuStepRefused, SystemWarning, UserError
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


def printable(text: str) -> str:
    """`text` with every character that is not printable escaped as Python writes it (a newline in a file name
    as \\n, a byte of a name that is not UTF-8 as \\udcff): a message stays one line, and prints anywhere."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


@contextlib.contextmanager
def one_line_warnings(command: list[str]):
    """A SystemWarning is one line on stderr, '<command>: warning: ...', once per message (command[0])."""
    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if not issubclass(category, SystemWarning):
            return shown(message, category, filename, lineno, file, line)
        print(f"{command[0]}: warning: {message}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.simplefilter("default", SystemWarning)
        warnings.showwarning = show
        yield


def main(argv=None) -> int:
    command = ["twolink"]  # the command's name, once parsed (a list: the warnings' hook reads it)
    if isinstance(sys.stdout, io.TextIOWrapper):
        sys.stdout.reconfigure(errors="backslashreplace")  # `wrote NAME` for a name that is not UTF-8
    written: list[Path] = []  # the files the command put in place (args.written), named if it is interrupted
    with interrupts.installed(), one_line_warnings(command):  # Ctrl-C, SIGTERM, SIGHUP: a flag beside the
        try:                                                   # KeyboardInterrupt, which may get lost
            with interrupts.deferred():  # the start-up's imports run to their end, the interrupt taken after
                parser = build_parser()
            args = parser.parse_args(argv)
            args.written = written
            command[0] = f"twolink {args.command}"
            problem = native.setting_problem()
            if problem:
                raise UserError(problem)
            status = args.run(args)
            if status != EXIT_INTERRUPTED:  # (a command that reported its interrupt)
                interrupts.check()  # an interrupt that C code swallowed on the way
            return status
        except (UserError, FmuStepRefused) as error:
            print(f"{command[0]}: error: {printable(str(error))}", file=sys.stderr)
            return 2
        except BrokenPipeError:  # stdout closed early (`twolink ... | head`): nothing more to say to anyone
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 1
        except KeyboardInterrupt as interrupt:  # FMI calls defer it (orchestrator.cosim.interrupts), files are atomic
            return _report_interrupt(command[0], interrupt, written)
        except Exception as error:
            if not interrupts.pending():
                raise
            return _report_interrupt(command[0], error, written)  # e.g. numpy's import turned it into ImportError


def _report_interrupt(command: str, interrupt: BaseException, written: list[Path]) -> int:
    """One line on stderr (if it is still there: a SIGHUP may have closed the terminal); 128 + the signal."""
    try:
        print(f"{command}: {interrupted_message(interrupt, written)}", file=sys.stderr)
    except OSError:
        pass
    return interrupts.exit_status()
