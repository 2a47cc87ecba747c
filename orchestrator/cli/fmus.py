"""Commands about the FMUs themselves: build, validate, parameters, host-env."""
from __future__ import annotations

from pathlib import Path

from orchestrator.cli.options import DEFAULT_FMU_DIR, model_name
from orchestrator.errors import UserError


def cmd_build(args) -> int:
    import warnings

    from orchestrator.build import NoCompilerWarning, build_fmus
    from orchestrator.standalone.build import StandaloneBuildError

    if args.no_sources and not args.standalone:
        raise UserError("twolink build --no-sources: only the standalone FMUs carry sources (add --standalone)")
    if args.fmi_version != 2 and not args.standalone:
        raise UserError(f"twolink build --fmi-version {args.fmi_version}: only the standalone FMUs are built for FMI 3.0 "
                        "(add --standalone)")
    notes: list[str] = []
    with warnings.catch_warnings(record=True) as caught:  # no compiler: said in one line, not as a warning
        warnings.simplefilter("always", NoCompilerWarning)
        try:
            built = build_fmus(Path(args.out), compiled=not args.python_steps, standalone=args.standalone,
                               notes=notes, fmi_version=args.fmi_version, sources=not args.no_sources)
        except StandaloneBuildError as error:
            raise UserError(f"twolink build --standalone: {error}") from None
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
    from orchestrator.cosim.files import file_problem, validation_problems
    from orchestrator.cosim.probe import probe_problems

    paths = [Path(p) for p in args.fmus] or sorted(DEFAULT_FMU_DIR.glob("*.fmu"))
    if not paths:
        raise UserError(f"no FMU given and none in {DEFAULT_FMU_DIR}/ (run 'twolink build' first?)")
    failed = 0
    for path in paths:
        unreadable = file_problem(path)  # a file that is no FMU is its one problem; the next one is checked
        problems = [unreadable] if unreadable else validation_problems(path) + probe_problems(path)
        print(f"{path}: {len(problems)} problem(s)")
        for problem in problems:
            print(f"  {problem}")
        failed += bool(problems)
    return 1 if failed else 0


def cmd_parameters(args) -> int:
    from orchestrator.registry import MODELS, declared_parameters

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


def add_parsers(sub) -> None:
    from orchestrator.registry import MODELS

    p = sub.add_parser("build", help="build every FMU of the project")
    p.add_argument("--out", default=str(DEFAULT_FMU_DIR), help="folder for the FMUs (default: fmus)")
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
    p.add_argument("fmus", nargs="*", help="FMU files (default: every fmus/*.fmu)")
    p.set_defaults(run=cmd_validate)

    p = sub.add_parser("parameters", help="list every parameter of the project's FMUs: default, unit, range")
    # not choices=: with nargs="*" Python 3.11's argparse refuses the empty list ("invalid choice: []")
    p.add_argument("models", nargs="*", type=model_name, help=f"{', '.join(MODELS)} (default: all)")
    p.set_defaults(run=cmd_parameters)

    p = sub.add_parser("host-env", help="print the environment a non-Python host needs to load the FMUs")
    p.set_defaults(run=cmd_host_env)
