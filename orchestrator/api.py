"""The project from Python: build the FMUs, run the closed loop, compare, export SSP.

A thin layer over the modules behind the `twolink` command, with the same names: the
keyword arguments are the command's options (``reference``, ``master``, ``step``,
``stop_time``, ``delay_compensation``) and the parameter dicts take the FMUs' parameter
names (``{"lambda": 1e-3, "technique": "tech1"}`` for the controller, ``{"m2": 6.0}`` for the
plant; ``twolink parameters`` lists them). Values are checked against the declarations before
anything runs; a bad one raises :class:`~orchestrator.errors.UserError` naming
``component.parameter``.

Results are :class:`Result` pairs ``(frame, metrics)``: a pandas DataFrame with one row per
communication point, columns ``time``, ``plant.q[1]``, ``controller.tau[1]``, ... (as the
command writes them), and the metrics of ``twolink simulate`` as a dict.
"""
from __future__ import annotations

import ctypes
import functools
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

from orchestrator.build import build_fmus as _build_fmus
from orchestrator.cosim.description import SystemDescription
from orchestrator.cosim.table import RunTable
from orchestrator.errors import UserError
from orchestrator.registry import CONTROLLER, PLANT, checked_settings
from orchestrator.studies.checks import warn_about
from orchestrator.studies.metrics import summary
from orchestrator.studies.scenario import (
    check_sampling,
    closed_loop_system,
    loop_controller_parameters,
    loop_metrics,
    run_closed_loop_table,
)

if TYPE_CHECKING:  # pandas is imported where a frame is made: `twolink simulate` runs without it
    import pandas as pd

__all__ = ["Result", "build_fmus", "simulate", "simulate_in_process", "compare", "sweep", "export_ssp", "export_fmu"]

PathLike = str | Path
Parameters = Mapping[str, Any]


class Result:
    """One closed-loop run: the recorded signals and their metrics; unpacks as ``frame, metrics``.

    Parameters
    ----------
    rows : pandas.DataFrame or orchestrator.cosim.table.RunTable
        One row per communication point (s), time first; the columns are
        ``instance.variable`` (``plant.q[1]`` in rad, ``controller.tau[1]`` in N.m, ...).
        :func:`simulate` gives the master's table (numpy), and ``frame`` is made from it on
        first use: ``twolink simulate`` writes its file from the table and never imports pandas.
    metrics : dict of str to float
        ``iae_q1``, ``iae_q2`` (rad.s), ``max_abs_tau1``, ``max_abs_tau2`` (sent, N.m),
        ``max_abs_tau_mpc1``, ``max_abs_tau_mpc2`` (asked, N.m), ``max_violation`` (N.m
        beyond the limits), ``overshoot_q1``, ``overshoot_q2`` (%), ``step_time_us_median``,
        ``step_time_us_p99`` (us; NaN in process). Empty for a system that is not the loop.
    warnings : list of str, optional
        What the system's checks said of it (``orchestrator.studies.checks``: a model mismatch, an input
        nothing sets, an order that delays a signal), each also issued once as a
        :class:`~orchestrator.SystemWarning`. Default: none.
    """

    def __init__(self, rows: pd.DataFrame | RunTable, metrics: dict[str, float], warnings: list[str] | None = None):
        self.rows, self.metrics, self.warnings = rows, metrics, list(warnings or [])

    @functools.cached_property
    def frame(self) -> pd.DataFrame:
        """The rows as a pandas DataFrame."""
        return self.rows.to_frame() if isinstance(self.rows, RunTable) else self.rows

    def __iter__(self):
        return iter((self.frame, self.metrics))

    def __len__(self) -> int:
        return 2

    def __getitem__(self, index):
        return (self.frame, self.metrics)[index]

    def __repr__(self) -> str:
        return f"Result({len(self.rows)} rows, {len(self.metrics)} metrics)"

    def save(self, path: PathLike) -> Path:
        """Write the rows as ``twolink simulate --out`` does: CSV with a quoted header, or Parquet by suffix.

        Parameters
        ----------
        path : str or pathlib.Path
            The file (``.csv`` or ``.parquet``), written atomically; ``pandas.read_csv`` reads it back.

        Returns
        -------
        pathlib.Path
            The file written.
        """
        from orchestrator.cosim.outputs import write_results

        write_results(self.rows, Path(path))
        return Path(path)


def build_fmus(out_dir: PathLike = "fmus", compiled: bool = True, standalone: bool = False,
               fmi_version: int = 2, sources: bool = True) -> list[Path]:
    """Build both FMUs, ``TwoLinkPlant.fmu`` and ``FLMPCController.fmu``, as ``twolink build`` does.

    Parameters
    ----------
    out_dir : str or pathlib.Path, optional
        The folder for the FMUs (created if missing); default ``fmus``.
    compiled : bool, optional
        Bundle the compiled steps (default): without a C compiler they are left out with a
        ``NoCompilerWarning``; C that does not compile raises ``NativeBuildError``. False: the FMUs
        run the Python steps (``twolink build --python-steps``).
    standalone : bool, optional
        The C-only twins (``twolink build --standalone``): no Python inside; Linux binaries, and Windows ones
        where mingw-w64 is installed.
    fmi_version : {2, 3}, optional
        3: the standalone FMUs as FMI 3.0 co-simulation FMUs (``--fmi-version 3``; needs ``standalone=True``:
        the pythonfmu FMUs are FMI 2.0 only). Default 2.
    sources : bool, optional
        The standalone FMUs carry their C in ``sources/`` (source FMUs too; default); False: binaries only
        (``--no-sources``).

    Returns
    -------
    list of pathlib.Path
        The FMU files written.

    Examples
    --------
    >>> import tempfile
    >>> from orchestrator import build_fmus
    >>> sorted(path.name for path in build_fmus(tempfile.mkdtemp()))  # doctest: +SKIP
    ['FLMPCController.fmu', 'TwoLinkPlant.fmu']
    """
    return _build_fmus(Path(out_dir), compiled, standalone=standalone, fmi_version=fmi_version, sources=sources)


def _description(system: SystemDescription | PathLike | None, fmu_dir: PathLike, reference: str, master: str,
                 step: float, delay_compensation: bool | None, controller: Parameters | None,
                 plant: Parameters | None) -> SystemDescription:
    """The system given (or the one in its JSON file), else the closed loop of the other arguments."""
    if isinstance(system, SystemDescription):
        return system
    if system is not None:
        return SystemDescription.from_json(Path(system))
    return closed_loop_system(Path(fmu_dir), reference=reference, master=master, step=step,
                              delay_compensation=delay_compensation, controller=dict(controller or {}),
                              plant=dict(plant or {}))


def simulate(fmu_dir: PathLike = "fmus", *, reference: str = "square", master: str = "gauss-seidel",
             stop_time: float = 10.0, step: float = 0.01, delay_compensation: bool | None = None,
             controller: Parameters | None = None, plant: Parameters | None = None,
             system: SystemDescription | PathLike | None = None, progress: bool = False,
             record_every: int = 1, timing: bool = True, strict: bool = False) -> Result:
    """Run the closed loop (or any system) through the FMUs, as ``twolink simulate`` does.

    Parameters
    ----------
    fmu_dir : str or pathlib.Path, optional
        The folder of the built FMUs (:func:`build_fmus`); default ``fmus``.
    reference : {"square", "sine", "step"}, optional
        The controller's built-in reference at its documented default; its shape can be changed
        through ``controller`` (``reference_amplitude[1]`` rad, ``reference_period`` s, ...).
    master : {"gauss-seidel", "jacobi", "container"}, optional
        The co-simulation ordering; Jacobi delays the torque one step; ``container`` is Jacobi run inside
        FMPy's container FMU (the exchange in C, the same numbers).
    stop_time : float, optional
        Simulated time, s; a positive multiple of ``step``. Default 10.
    step : float, optional
        Communication step, s; it must divide the controller's ``Ts``. Default 0.01.
    delay_compensation : bool or None, optional
        The controller's ``delay_compensation``; None: on for the Jacobi master only.
    controller, plant : mapping of str to value, optional
        FMU parameter values by name, e.g. ``{"lambda": 1e-3}`` and ``{"m2": 6.0}`` (kg).
    system : SystemDescription, str or pathlib.Path, optional
        Run this system (or the JSON file of one, as ``--system``) instead of the loop built
        from the arguments above; ``stop_time`` and ``progress`` still apply.
    progress : bool, optional
        Show a progress bar.
    record_every : int, optional
        A row every N communication steps and at the stop time (default 1: every step); the
        metrics come from the rows recorded.
    timing : bool, optional
        False: the wall-time column ``controller.step_time_us`` is 0, so that identical runs give
        identical frames (the step-time metrics are then NaN).
    strict : bool, optional
        Refuse (UserError) what the system's checks would only warn of: plant and controller limits or arms
        that differ, an input nothing sets, a Gauss-Seidel order that delays the torque (``--strict``).

    Returns
    -------
    Result
        The recorded outputs and, when the system has instances ``controller`` and ``plant``,
        their metrics (plain floats); its ``warnings`` (each also issued as a ``SystemWarning``).

    Raises
    ------
    orchestrator.errors.UserError
        A missing FMU, an unknown parameter or a value out of its range, a step that does
        not divide ``Ts``, a bad system file: the message names it.
    orchestrator.cosim.instance.FmuStepRefused
        An FMU refused a step during the run.

    Examples
    --------
    >>> from orchestrator import simulate
    >>> frame, metrics = simulate("fmus", reference="sine", master="jacobi", stop_time=1.0,
    ...                           controller={"lambda": 1e-3}, plant={"m2": 6.0})  # doctest: +SKIP
    >>> round(metrics["max_violation"], 6)  # doctest: +SKIP
    0.0
    """
    description = _description(system, fmu_dir, reference, master, step, delay_compensation, controller, plant)
    found = warn_about(description, strict)
    table = run_closed_loop_table(description, stop_time, progress=progress, record_every=record_every)
    if not timing:
        for name in table.columns:
            if name.endswith(".step_time_us"):
                table[name][:] = 0.0
    return Result(table, loop_metrics(description, table), found)


def simulate_in_process(*, reference: str = "square", master: str = "gauss-seidel", stop_time: float = 10.0,
                        delay_compensation: bool | None = None, controller: Parameters | None = None,
                        plant: Parameters | None = None, preview: bool = True,
                        native: ctypes.CDLL | None = None) -> Result:
    """Run the same closed loop in plain Python, without FMI: the plant model and the controller core.

    Takes the arguments of :func:`simulate` (less the FMUs and the step: the loop steps at the
    controller's ``Ts``). Row k holds the state at t = k Ts and the controller's output computed
    from it; the reference is in ``controller.r_used[1]``, ``controller.r_used[2]`` as in :func:`simulate`
    (the old names ``reference.r[1]``, ``reference.r[2]`` still read them, with a DeprecationWarning).

    Parameters
    ----------
    reference : {"square", "sine", "step"}, optional
        The built-in reference at its documented default (shape through ``controller``).
    master : {"gauss-seidel", "jacobi"}, optional
        ``jacobi`` applies each torque one sample late, as a Jacobi master does.
    stop_time : float, optional
        Simulated time, s. Default 10.
    delay_compensation : bool or None, optional
        The controller's ``delay_compensation``; None: on for ``jacobi`` only.
    controller, plant : mapping of str to value, optional
        Parameter values by FMU parameter name, as for :func:`simulate`.
    preview : bool, optional
        Hand the controller the reference over its horizon (True, as the FMU's built-in
        reference does) or r(t) held.
    native : ctypes.CDLL or None, optional
        The project's compiled library (``plant_fmu.native.load`` of the file
        ``orchestrator.build.compile_native_step`` writes), which the plant and the controller
        then step with, as the FMUs do; None (the default): the Python steps.

    Returns
    -------
    Result
        The rows and the metrics (the step times are NaN: not measured here).

    Raises
    ------
    orchestrator.errors.UserError
        An unknown parameter or a value out of its range, naming it.

    Examples
    --------
    >>> from orchestrator import simulate_in_process
    >>> frame, metrics = simulate_in_process(reference="sine", stop_time=0.5, controller={"lambda": 1e-3})
    >>> len(frame), metrics["max_violation"] <= 1e-9
    (51, True)
    """
    from orchestrator.studies.inprocess import run_in_process

    settings, generator, plant_settings, arm = _loop_settings(reference, master, delay_compensation, controller,
                                                              plant)
    frame = run_in_process(settings, generator, stop_time, plant=plant_settings, arm=arm,
                           delay_steps=int(master == "jacobi"), preview=preview, native=native)
    as_recorded = frame.assign(**{"controller.step_time_us": float("nan")})
    return Result(frame, summary(as_recorded, settings.tau_min, settings.tau_max))


def _loop_settings(reference: str, master: str, delay_compensation: bool | None, controller: Parameters | None,
                   plant: Parameters | None) -> tuple:
    """(ControllerSettings, ReferenceGenerator, PlantSettings, ArmParameters) of the closed loop's parameters."""
    from controller_fmu.reference import ReferenceGenerator

    given = loop_controller_parameters(reference, master, delay_compensation, dict(controller or {}))
    settings, reference_settings = checked_settings(CONTROLLER.instance, CONTROLLER.name, given)
    arm, plant_settings = checked_settings(PLANT.instance, PLANT.name, dict(plant or {}))
    return settings, ReferenceGenerator(reference_settings), plant_settings, arm


class Comparison(list[Path]):
    """What :func:`compare` did in its folder: a list of the files it wrote, with the others it met named.

    Parameters
    ----------
    written : list of pathlib.Path
        The files written, in order: the list's items (and ``written``).
    removed : list of pathlib.Path
        A previous comparison's files (listed in the folder's ``.twolink-files``) this one did not
        write: deleted.
    refused : list of str
        Lines of ``.twolink-files`` that name no file a comparison writes in the folder: left alone.
    foreign : list of pathlib.Path
        Files that look like a comparison's (``metrics*.csv``, ``fig*.png``) but no comparison in the
        folder wrote: left as they were.
    """

    def __init__(self, written: list[Path], removed: list[Path], refused: list[str], foreign: list[Path]):
        super().__init__(written)
        self.removed, self.refused, self.foreign = removed, refused, foreign

    @property
    def written(self) -> list[Path]:
        """The files written, in order."""
        return list(self)


def compare(fmu_dir: PathLike = "fmus", out_dir: PathLike = "results", *, stop_time: float = 10.0,
            master: str = "gauss-seidel", controller: Parameters | None = None, plant: Parameters | None = None,
            param: Parameters | None = None, strict: bool = False) -> Comparison:
    """The paper's comparison (Fig. 6 and 7), as ``twolink compare`` writes it.

    Every technique and mapping on the square and the sine reference, with both prediction
    tails, through the FMUs.

    Parameters
    ----------
    fmu_dir : str or pathlib.Path, optional
        The folder of the built FMUs; default ``fmus``.
    out_dir : str or pathlib.Path, optional
        The folder for the tables and figures (created if missing); default ``results``.
    stop_time : float, optional
        Simulated time of each run, s. Default 10 (the paper's).
    master : {"gauss-seidel", "jacobi", "container"}, optional
        The co-simulation ordering (``container``: Jacobi inside FMPy's container FMU).
    controller, plant : mapping of str to value, optional
        The FMUs' parameters common to every run, by FMI name: a user's arm and limits (``{"m2": 7.5,
        "tau_max[1]": 150.0}`` for the plant, ``{"arm.m2": 7.5, "tau_min[1]": -150.0, "tau_max[1]": 150.0}``
        for the controller's model of it), or ``{"lambda": 1e-3}``. The figures' titles name the arm and limits.
    param : mapping of str to value, optional
        The same as ``INSTANCE.NAME`` keys, as ``twolink compare --param`` takes them (``{"plant.m2": 7.5}``);
        merged over ``controller`` and ``plant``.
    strict : bool, optional
        Refuse what the loop's checks would warn of (as for :func:`simulate`).

    Returns
    -------
    Comparison
        The list of the files written, ``metrics.csv``, ``fig6_square.png``, ``fig7_sine.png``
        and their ``_tail-hold`` twins; its ``removed``, ``refused`` and ``foreign`` name the
        other files of the folder (deleted or left alone).

    Raises
    ------
    orchestrator.errors.UserError
        A missing FMU, a bad parameter value or an output folder that cannot be written.

    Examples
    --------
    >>> from orchestrator import compare
    >>> [p.name for p in compare("fmus", "results", stop_time=1.0)][:2]  # doctest: +SKIP
    ['metrics.csv', 'fig6_square.png']
    """
    from orchestrator.studies.compare import foreign_files, write_comparison

    given = {CONTROLLER.instance: dict(controller or {}), PLANT.instance: dict(plant or {})}
    for qualified, value in (param or {}).items():
        instance, _, name = qualified.partition(".")
        if instance not in given or not name:
            raise UserError(f"param {qualified!r}: must be controller.NAME or plant.NAME")
        given[instance][name] = value
    output = write_comparison(Path(fmu_dir), Path(out_dir), stop_time, master, given[CONTROLLER.instance] or None,
                              strict=strict, plant=given[PLANT.instance] or None)
    return Comparison(output.written, output.removed, output.refused, foreign_files(output))


def sweep(spec: PathLike, out_dir: PathLike, fmu_dir: PathLike = "fmus", *, workers: int | None = None,
          scheduler: str | None = None, max_points: int | None = None, connect_timeout: float = 5.0,
          progress: bool = False) -> pd.DataFrame:
    """Run the points of a sweep SPEC (TOML) into ``out_dir``, as ``twolink sweep`` does; resumable.

    Parameters
    ----------
    spec : str or pathlib.Path
        The SPEC file (its format: ``orchestrator/studies/sweep/spec.py``; ``examples/sweep-small.toml``).
    out_dir : str or pathlib.Path
        The sweep's folder: ``results.csv``, ``results.parquet``, ``spec.toml``. The points already in it
        (of the same SPEC) are skipped; a folder of another SPEC is refused.
    fmu_dir : str or pathlib.Path, optional
        The folder of the built FMUs; default ``fmus``.
    workers : int, optional
        Local runner processes; default (and at most) one a core, as many as the memory holds.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a Dask scheduler: the points run on its cluster.
    max_points : int, optional
        Refuse a SPEC of more points; default 100,000.
    connect_timeout : float, optional
        Seconds for the scheduler to answer.
    progress : bool, optional
        Progress on stderr (a bar on a terminal, else a line every 10 % or 30 s); default off.

    Returns
    -------
    pandas.DataFrame
        The folder's result table, a row per point: ``point``, the settings, the metrics, ``status``
        (``"ok"`` or why the point failed: failed points are results too).

    Raises
    ------
    orchestrator.errors.UserError
        A bad SPEC, FMU or folder; or points a lost Dask cluster did not run (run again to run them).

    Examples
    --------
    >>> from orchestrator import sweep
    >>> sweep("examples/sweep-small.toml", "small")["status"].eq("ok").all()  # doctest: +SKIP
    True
    """
    from orchestrator.studies.sweep.driver import MAX_POINTS, run_sweep
    from orchestrator.studies.sweep.store import read_results

    counts = run_sweep(Path(spec), Path(out_dir), Path(fmu_dir), workers, scheduler, progress,
                       max_points or MAX_POINTS, connect_timeout)
    if counts["not_run"]:
        raise UserError(f"sweep {spec}: {counts['not_run']} points did not run ({counts['not_run_reason']}); "
                        "run it again to run them")
    return read_results(Path(out_dir))


def export_ssp(out: PathLike, fmu_dir: PathLike = "fmus", *, reference: str = "square", master: str = "jacobi",
               step: float = 0.01, delay_compensation: bool | None = None, controller: Parameters | None = None,
               plant: Parameters | None = None, system: SystemDescription | PathLike | None = None,
               stop_time: float | None = None, strict: bool = False) -> Path:
    """Write the closed loop (or any system) as an SSP 1.0 archive, as ``twolink export-ssp`` does.

    Parameters
    ----------
    out : str or pathlib.Path
        The ``.ssp`` file to write (atomically).
    fmu_dir, reference, step, delay_compensation, controller, plant, system
        As for :func:`simulate`.
    master : {"jacobi"}, optional
        SSP tools step Jacobi-fashion: the system's master must be ``jacobi``.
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
    from orchestrator.ssp.writer import write_ssp

    description = _description(system, fmu_dir, reference, master, step, delay_compensation, controller, plant)
    check_sampling(description)
    warn_about(description, strict)
    return write_ssp(description, Path(out), stop_time=stop_time)


def export_fmu(out: PathLike, fmu_dir: PathLike | None = None, *, reference: str = "square", master: str = "container",
               step: float = 0.01, delay_compensation: bool | None = None, controller: Parameters | None = None,
               plant: Parameters | None = None, system: SystemDescription | PathLike | None = None,
               stop_time: float | None = None) -> Path:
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
        The folder of the FMUs to put inside (``fmus`` for the pythonfmu ones of :func:`build_fmus`). None (the
        default): the standalone FMUs (C only, FMI 2.0), built now into a temporary folder as
        ``twolink build --standalone`` builds them.
    reference, step, delay_compensation, controller, plant, system
        As for :func:`simulate`.
    master : {"container", "jacobi"}, optional
        The container steps Jacobi-fashion: the system's master must be one of these (both the same numbers).
    stop_time : float or None, optional
        The FMU's default stop time, s; None: none.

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
    import tempfile

    from orchestrator.cosim.container import write_container_fmu

    with tempfile.TemporaryDirectory(prefix="twolink-export-") as scratch:
        if fmu_dir is None and system is None:
            fmu_dir = standalone_fmu_dir(Path(scratch))
        description = _description(system, fmu_dir or "fmus", reference, master, step, delay_compensation,
                                   controller, plant)
        check_sampling(description)
        return write_container_fmu(description, Path(out), stop_time=stop_time)


def standalone_fmu_dir(folder: Path) -> Path:
    """The standalone FMUs (FMI 2.0, C only) built into `folder`, as ``twolink build --standalone`` builds them."""
    _build_fmus(folder, standalone=True)
    return folder
