"""The FMUs themselves and the files they travel in: build, validate, list their parameters, the host environment;
the closed loop written as an SSP archive or as one FMU, an SSP archive run; the speed figures."""
from __future__ import annotations

import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, NamedTuple

from orchestrator.api.options import Parameters, PathLike, system_of, takes_controller_options
from orchestrator.build import build_fmus as _build_fmus
from orchestrator.cosim.description import SystemDescription
from orchestrator.defaults import CONTAINER_MASTER, FMU_DIR, SSP_MASTER
from orchestrator.errors import UserError, did_you_mean
from orchestrator.studies.checks import warn_about
from orchestrator.studies.scenario import check_sampling

if TYPE_CHECKING:
    import pandas as pd

    from twolink_shared.declarations import Parameter


def build_fmus(out_dir: PathLike = FMU_DIR, compiled: bool = True, standalone: bool = False,
               fmi_version: int = 2, sources: bool = True, notes: list[str] | None = None) -> list[Path]:
    """Build both FMUs, ``TwoLinkPlant.fmu`` and ``FLMPCController.fmu``, as ``twolink build`` does.

    Parameters
    ----------
    out_dir : str or pathlib.Path, optional
        The folder for the FMUs (created if missing); default ``fmus`` (``--out``).
    compiled : bool, optional
        Bundle the compiled steps (default): without a C compiler they are left out with a
        ``NoCompilerWarning``; C that does not compile raises ``NativeBuildError``. False: the FMUs
        run the Python steps (``--python-steps``).
    standalone : bool, optional
        The C-only twins (``--standalone``): no Python inside; Linux binaries, and Windows ones
        where mingw-w64 is installed.
    fmi_version : {2, 3}, optional
        3: the standalone FMUs as FMI 3.0 co-simulation FMUs (``--fmi-version 3``; needs ``standalone=True``:
        the pythonfmu FMUs are FMI 2.0 only). Default 2.
    sources : bool, optional
        The standalone FMUs carry their C in ``sources/`` (source FMUs too; default); False: binaries only
        (``--no-sources``; needs ``standalone=True``).
    notes : list of str, optional
        A list the build appends what it left out to (a platform whose cross compiler is missing, ...).

    Returns
    -------
    list of pathlib.Path
        The FMU files written.

    Raises
    ------
    orchestrator.errors.UserError
        ``fmi_version=3`` or ``sources=False`` without ``standalone``, an output folder that cannot be written;
        ``StandaloneBuildError`` (no C compiler for the standalone FMUs) and ``NativeBuildError`` are UserErrors.

    Examples
    --------
    >>> import tempfile
    >>> from orchestrator import build_fmus
    >>> sorted(path.name for path in build_fmus(tempfile.mkdtemp()))  # doctest: +SKIP
    ['FLMPCController.fmu', 'TwoLinkPlant.fmu']
    """
    return _build_fmus(Path(out_dir), compiled, standalone=standalone, notes=notes, fmi_version=fmi_version,
                       sources=sources)


def validate(*fmus: PathLike) -> dict[Path, list[str]]:
    """Check FMUs as ``twolink validate`` does: FMPy's validation, then a probe that loads and steps each one.

    Parameters
    ----------
    *fmus : str or pathlib.Path
        The FMU files; none: every ``fmus/*.fmu``.

    Returns
    -------
    dict of pathlib.Path to list of str
        Each FMU's problems, one line each (a file that is no FMU: that one problem); empty lists: valid.

    Raises
    ------
    orchestrator.errors.UserError
        No FMU given and none in ``fmus/``.
    """
    from orchestrator.cosim.files import file_problem, validation_problems
    from orchestrator.cosim.probe import probe_problems

    paths = [Path(p) for p in fmus] or sorted(FMU_DIR.glob("*.fmu"))
    if not paths:
        raise UserError(f"no FMU given and none in {FMU_DIR}/ (run 'twolink build' first?)")
    found = {}
    for path in paths:
        unreadable = file_problem(path)  # a file that is no FMU is its one problem; the next one is checked
        found[path] = [unreadable] if unreadable else validation_problems(path) + probe_problems(path)
    return found


def parameters(*models: str) -> dict[str, dict[str, Parameter]]:
    """The declared parameters of the project's FMU models, as ``twolink parameters`` lists them.

    Parameters
    ----------
    *models : str
        ``TwoLinkPlant``, ``FLMPCController``; none: both.

    Returns
    -------
    dict
        model -> {FMI name -> declaration}: each with ``default``, ``unit``, ``description``, ``kind`` (its Python
        type), ``declared.range_text()`` and ``parse(text)`` (the value of a command line's text, checked).

    Raises
    ------
    orchestrator.errors.UserError
        A model that is not the project's (naming the closest).
    """
    from orchestrator.registry import MODELS, declared_parameters

    for model in models:
        if model not in MODELS:
            raise UserError(f"model {model!r}: not one of the project's ({', '.join(MODELS)}){did_you_mean(model, MODELS)}")
    return {model: declared_parameters(model) for model in models or MODELS}


def host_environment() -> str:
    """The environment a non-Python host needs to load the pythonfmu FMUs, as ``twolink host-env`` prints it.

    Returns
    -------
    str
        ``export NAME='value'`` lines for a POSIX shell: this interpreter's libpython, home and packages.
    """
    from orchestrator.host_env import format_host_environment, host_environment as variables

    return format_host_environment(variables())


@takes_controller_options()
def export_ssp(out: PathLike, fmu_dir: PathLike | None = None, *, reference: str | None = None,
               master: str | None = None, step: float | None = None, delay_compensation: bool | None = None,
               controller: Parameters | None = None, plant: Parameters | None = None, param: Parameters | None = None,
               system: SystemDescription | PathLike | None = None, stop_time: float | None = None,
               strict: bool = False, **options: Any) -> Path:
    """Write the closed loop (or any system) as an SSP 1.0 archive, as ``twolink export-ssp`` does.

    Parameters
    ----------
    out : str or pathlib.Path
        The ``.ssp`` file to write (atomically).
    fmu_dir, reference, step, delay_compensation, controller, plant, param, system
        As for :func:`simulate`.
    technique, mapping, solver, backend, tail, lambda_, Ts, N1, N2, Nu : optional
        The controller's parameters of those names, as for :func:`simulate`.
    master : {"jacobi"}, optional
        SSP tools step Jacobi-fashion: the system's master must be ``jacobi`` (the default here).
    stop_time : float or None, optional
        The archive's default stop time, s; None: none.
    strict : bool, optional
        Refuse what the system's checks would warn of (as for :func:`simulate`).

    Returns
    -------
    pathlib.Path
        The archive written.

    Raises
    ------
    orchestrator.errors.UserError
        A Gauss-Seidel system, a step that does not divide ``Ts``, a bad parameter value.

    Examples
    --------
    >>> from orchestrator import export_ssp
    >>> export_ssp("loop.ssp", "fmus", reference="sine").name  # doctest: +SKIP
    'loop.ssp'
    """
    from orchestrator.cosim.outputs import checked_output
    from orchestrator.ssp.writer import write_ssp

    checked_output(Path(out))
    described = system_of(system, param, fmu_dir=fmu_dir, reference=reference, master=master, step=step,
                          delay_compensation=delay_compensation, controller=controller, plant=plant, options=options,
                          default_master=SSP_MASTER)
    check_sampling(described)
    warn_about(described, strict)
    return write_ssp(described, Path(out), stop_time=stop_time)


class SspRun(NamedTuple):
    """What :func:`run_ssp` ran: the rows, and the step and stop time it ran them with.

    Parameters
    ----------
    frame : pandas.DataFrame
        ``time`` and every output connector, a row per communication point.
    step : float
        The communication step, s (given, or the archive's).
    stop_time : float
        The stop time, s (given, or the archive's).
    """
    frame: pd.DataFrame
    step: float
    stop_time: float


def run_ssp(file: PathLike, *, runner: str = "fmpy", step: float | None = None, stop_time: float | None = None,
            out: PathLike | None = None) -> SspRun:
    """Run an SSP archive (:func:`export_ssp`'s, or another tool's) in FMPy's or libcosim's runner, as
    ``twolink run-ssp`` does.

    Parameters
    ----------
    file : str or pathlib.Path
        The ``.ssp`` archive.
    runner : {"fmpy", "libcosim"}, optional
        FMPy's SSP runner (given the bindings and the step it ignores; default) or libcosim (``libcosimpy``).
    step, stop_time : float, optional
        Communication step and stop time, s; default: the archive's DefaultExperiment (a UserError if it has none).
    out : str or pathlib.Path, optional
        Also write the rows to this file (``.csv`` or ``.parquet``), checked before the run.

    Returns
    -------
    SspRun
        ``(frame, step, stop_time)``: ``time`` and every output connector at t = 0, step, ..., stop_time.

    Raises
    ------
    orchestrator.errors.UserError
        A file that is no SSP archive (or unpacks too big), a step or stop time it lacks or that is out of range, a
        runner that is not installed.
    """
    from orchestrator.cosim.outputs import checked_output, write_results
    from orchestrator.ssp.archive import check_archive, checked_steps
    from orchestrator.ssp.writer import experiment

    path = Path(file)
    check_archive(path)
    if out is not None:
        checked_output(Path(out))
    archive_step, archive_stop = experiment(path)
    chosen_step = _chosen(path, step, "step", archive_step, "baseStepSize")
    chosen_stop = _chosen(path, stop_time, "stop_time", archive_stop, "stopTime")
    checked_steps(path, chosen_step, chosen_stop)
    frame = _runner(runner)(path, chosen_stop[1], chosen_step[1])
    if out is not None:
        write_results(frame, Path(out))
    return SspRun(frame, chosen_step[1], chosen_stop[1])


def _chosen(path: Path, given: float | None, keyword: str, archived: float | None, attribute: str) -> tuple[str, float]:
    """(where it came from, value): the one given, else the archive's; a UserError if neither gives one."""
    option = f"--{keyword.replace('_', '-')}"
    if given is not None:
        return option, given
    if archived is None:
        raise UserError(f"SSP {path}: its DefaultExperiment gives no {keyword.replace('_', ' ')}: pass {option} "
                        f"({keyword}=)")
    return f"the archive's {attribute}", archived


def _runner(name: str) -> Callable:
    if name == "fmpy":
        from orchestrator.ssp.fmpy_runner import run_ssp_fmpy
        return run_ssp_fmpy
    if name == "libcosim":
        from orchestrator.ssp.libcosim_runner import run_ssp_libcosim
        return run_ssp_libcosim
    raise UserError(f"runner {name!r}: must be fmpy or libcosim")


@takes_controller_options()
def export_fmu(out: PathLike, fmu_dir: PathLike | None = None, *, pythonfmu: bool = False,
               reference: str | None = None, master: str | None = None, step: float | None = None,
               delay_compensation: bool | None = None, controller: Parameters | None = None,
               plant: Parameters | None = None, param: Parameters | None = None,
               system: SystemDescription | PathLike | None = None, stop_time: float | None = None,
               strict: bool = False, **options: Any) -> Path:
    """Write the closed loop (or any system) as one co-simulation FMU, as ``twolink export-fmu`` does.

    The FMU is FMPy's container FMU (FMI 2.0; ``orchestrator/cosim/container.py``) holding the components'
    FMUs: its outputs are every component's (``plant.q[1]``, ``controller.tau[1]``, ...), its parameters every
    component's under the component's name (``controller.lambda``, ``plant.m2``), their start values the system's.
    It steps Jacobi-fashion (every component from the same inputs, then the exchange), so its numbers are the
    ``jacobi`` master's, and the controller compensates the step of delay by default.

    Parameters
    ----------
    out : str or pathlib.Path
        The ``.fmu`` file to write (atomically).
    fmu_dir : str, pathlib.Path or None, optional
        The folder of the FMUs to put inside. None (the default): the standalone FMUs (C only, FMI 2.0), built
        now into a temporary folder as ``twolink build --standalone`` builds them; with ``pythonfmu``: ``fmus``.
    pythonfmu : bool, optional
        Put the pythonfmu FMUs of :func:`build_fmus` inside (from ``fmu_dir``, default ``fmus``;
        ``--pythonfmu``).
    reference, step, delay_compensation, controller, plant, param, system
        As for :func:`simulate`.
    technique, mapping, solver, backend, tail, lambda_, Ts, N1, N2, Nu : optional
        The controller's parameters of those names, as for :func:`simulate`.
    master : {"container", "jacobi"}, optional
        The container steps Jacobi-fashion: the system's master must be one of these (both the same numbers;
        default ``container``).
    stop_time : float or None, optional
        The FMU's default stop time, s; None: none.
    strict : bool, optional
        Refuse what the system's checks would warn of (as for :func:`simulate`).

    Returns
    -------
    pathlib.Path
        The FMU written.

    Raises
    ------
    orchestrator.errors.UserError
        A Gauss-Seidel system, a step that does not divide ``Ts``, a bad parameter value, no C compiler for
        the standalone FMUs.

    Examples
    --------
    >>> from orchestrator import export_fmu
    >>> export_fmu("loop.fmu", reference="sine", stop_time=10.0).name  # doctest: +SKIP
    'loop.fmu'
    """
    from orchestrator.cosim.container import write_container_fmu
    from orchestrator.cosim.outputs import checked_output

    checked_output(Path(out))
    if pythonfmu and system is not None:
        raise UserError("pythonfmu (--pythonfmu) with a system: the system names its FMUs itself")
    with tempfile.TemporaryDirectory(prefix="twolink-export-") as scratch:
        if fmu_dir is None and system is None and not pythonfmu:  # the standalone FMUs, built for this FMU
            fmu_dir = Path(scratch)
            _build_fmus(fmu_dir, standalone=True)
        described = system_of(system, param, fmu_dir=fmu_dir, reference=reference, master=master, step=step,
                              delay_compensation=delay_compensation, controller=controller, plant=plant,
                              options=options, default_master=CONTAINER_MASTER)
        check_sampling(described)
        warn_about(described, strict)
        return write_container_fmu(described, Path(out), stop_time=stop_time)


def benchmark(rounds: int = 5, quick: bool = False, progress: Callable[[str], Any] | None = None,
          json: PathLike | None = None) -> dict:
    """The speed figures with their floors, measured side by side in one run, as ``twolink bench`` prints them.

    Parameters
    ----------
    rounds : int, optional
        Interleaved rounds (default 5).
    quick : bool, optional
        Fewer samples per round.
    progress : callable, optional
        Called with a line of text as each measurement starts.
    json : str or pathlib.Path, optional
        Also write the report to this JSON file (checked before minutes of measuring).

    Returns
    -------
    dict
        ``environment`` (CPUs, load, versions), ``table`` (the README's speed table, text), ``targets`` (each
        target's verdict) and ``target_lines`` (a line each, met or not), and every figure with its rounds.
    """
    import json as json_module

    from orchestrator.bench.suite import run_bench
    from orchestrator.bench.targets import line
    from orchestrator.cosim.outputs import atomic_output, checked_output

    if json is not None:
        checked_output(Path(json), "JSON file")
    report = run_bench(rounds, quick, progress=progress or (lambda message: None))
    report["target_lines"] = [line(verdict) for verdict in report["targets"].values()]
    if json is not None:
        with atomic_output(Path(json)) as tmp:
            tmp.write_text(json_module.dumps(report, indent=1))
    return report
