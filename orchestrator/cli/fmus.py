"""Commands about the FMUs themselves: build, validate, parameters, host-env."""
from __future__ import annotations

from orchestrator.defaults import FMU_DIR
from orchestrator.errors import NoCompilerWarning, StandaloneBuildError, UserError


def cmd_build(args) -> int:
    import warnings

    from orchestrator import api

    notes: list[str] = []
    with warnings.catch_warnings(record=True) as caught:  # no compiler: said in one line, not as a warning
        warnings.simplefilter("always", NoCompilerWarning)
        try:
            built = api.build_fmus(args.out, compiled=not args.python_steps, standalone=args.standalone,
                                   fmi_version=args.fmi_version, sources=not args.no_sources, notes=notes)
        except StandaloneBuildError as error:
            raise UserError(f"--standalone: {error}") from None
    for warning in caught:
        if issubclass(warning.category, NoCompilerWarning):
            print(f"twolink build: {warning.message}")
        else:
            warnings.showwarning(warning.message, warning.category, warning.filename, warning.lineno)
    for path in built:
        print(f"built {path}")
    for note in notes:
        print(note)
    return 0


def cmd_validate(args) -> int:
    from orchestrator import api

    found = api.validate(*args.fmus)
    for path, problems in found.items():
        print(f"{path}: {len(problems)} problem(s)")
        for problem in problems:
            print(f"  {problem}")
    return 1 if any(found.values()) else 0


def cmd_parameters(args) -> int:
    from orchestrator import api

    for model, declared in api.parameters(*args.models).items():
        print(f"{model}:")
        for p in declared.values():
            allowed = p.declared.range_text()
            print(f"  {p.name} = {p.default!r}{' ' + p.unit if p.unit else ''}"
                  f"{'  [' + allowed + ']' if allowed else ''}  {p.description}")
    return 0


def cmd_host_env(args) -> int:
    from orchestrator import api

    print(api.host_environment())
    return 0


def add_parsers(sub) -> None:
    from orchestrator import api

    p = sub.add_parser("build", help="build every FMU of the project")
    p.add_argument("--out", default=str(FMU_DIR), help=f"folder for the FMUs (default: {FMU_DIR})")
    p.add_argument("--python-steps", action="store_true",
                   help="leave the compiled steps out: the FMUs run the Python steps (else a C file that does not "
                        "compile is an error)")
    p.add_argument("--standalone", action="store_true",
                   help="the C-only twins (no Python inside; linux64, win64 with mingw-w64, FMI 3.0 aarch64-linux with "
                        "aarch64-linux-gnu-gcc; their C in sources/) instead of pythonfmu's")
    p.add_argument("--no-sources", action="store_true",
                   help="with --standalone: leave the C sources (sources/, the source FMU's part) out of the FMUs")
    p.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                   help="FMI version of the standalone FMUs: 2 (default) or 3 (FMI 3.0 co-simulation)")
    p.set_defaults(run=cmd_build)

    p = sub.add_parser("validate", help="validate FMUs with FMPy; non-zero exit on any problem")
    p.add_argument("fmus", nargs="*", help=f"FMU files (default: every {FMU_DIR}/*.fmu)")
    p.set_defaults(run=cmd_validate)

    models = list(api.parameters())
    p = sub.add_parser("parameters", help="list every parameter of the project's FMUs: default, unit, range")
    # not choices=: with nargs="*" Python 3.11's argparse refuses the empty list ("invalid choice: []")
    p.add_argument("models", nargs="*", type=one_of(models), help=f"{', '.join(models)} (default: all)")
    p.set_defaults(run=cmd_parameters)

    p = sub.add_parser("host-env", help="print the environment a non-Python host needs to load the FMUs")
    p.set_defaults(run=cmd_host_env)


def one_of(names: list[str]):
    """An argparse type: one of `names` (for nargs="*", which argparse's choices= refuses empty)."""
    import argparse

    def parse(text: str) -> str:
        if text not in names:
            raise argparse.ArgumentTypeError(f"invalid choice: {text!r} (choose from {', '.join(map(repr, names))})")
        return text
    return parse
