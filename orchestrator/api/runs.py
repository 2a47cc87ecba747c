"""Runs of the closed loop (or any system) through the FMUs, in process and of the plant alone; the paper's
comparison; sweeps and their plots: one function for each of `twolink`'s commands that runs something."""
from __future__ import annotations

import ctypes
import functools
from pathlib import Path
from typing import TYPE_CHECKING, Any

from orchestrator.api.options import Parameters, PathLike, controller_parameters, system_of, takes_controller_options
from orchestrator.cosim.description import SystemDescription
from orchestrator.cosim.outputs import OutputSet
from orchestrator.cosim.table import RunTable
from orchestrator.defaults import CONNECT_TIMEOUT, FMU_DIR, MASTER, MAX_POINTS, REFERENCE, RESULTS_DIR, STEP, \
    STOP_TIME
from orchestrator.errors import SweepIncomplete, UserError
from orchestrator.registry import CONTROLLER, PLANT, checked_settings
from orchestrator.studies.checks import warn_about
from orchestrator.studies.metrics import summary
from orchestrator.studies.scenario import is_closed_loop, loop_controller_parameters, loop_metrics, \
    run_closed_loop_table

if TYPE_CHECKING:  # pandas is imported where a frame is made: `twolink simulate` runs without it
    import pandas as pd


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

    Attributes
    ----------
    written : list of pathlib.Path
        The files :func:`simulate` wrote of it (its ``out`` and ``metrics``), in order.
    """

    def __init__(self, rows: pd.DataFrame | RunTable, metrics: dict[str, float], warnings: list[str] | None = None):
        self.rows, self.metrics, self.warnings = rows, metrics, list(warnings or [])
        self.written: list[Path] = []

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

    def summary(self) -> str:
        """The metrics as ``twolink simulate`` prints them, a line each with its unit ("" without metrics)."""
        from orchestrator.studies.metrics import format_summary

        return format_summary(self.metrics) if self.metrics else ""

    def save_metrics(self, path: PathLike) -> Path:
        """Write the metrics as ``twolink simulate --metrics`` does: a JSON object, atomically.

        Parameters
        ----------
        path : str or pathlib.Path
            The JSON file.

        Returns
        -------
        pathlib.Path
            The file written.
        """
        from orchestrator.cosim.outputs import write_json

        write_json(self.metrics, Path(path))
        return Path(path)


@takes_controller_options()
def simulate(fmu_dir: PathLike | None = None, *, reference: str | None = None, master: str | None = None,
             stop_time: float = STOP_TIME, step: float | None = None, delay_compensation: bool | None = None,
             controller: Parameters | None = None, plant: Parameters | None = None, param: Parameters | None = None,
             system: SystemDescription | PathLike | None = None, progress: bool = False, record_every: int = 1,
             timing: bool = True, strict: bool = False, out: PathLike | None = None, metrics: PathLike | None = None,
             **options: Any) -> Result:
    """Run the closed loop (or any system) through the FMUs, as ``twolink simulate`` does.

    The keywords are the command's options (``--lambda`` is ``lambda_``); None takes the command's default
    (``orchestrator/defaults.py``).

    Parameters
    ----------
    fmu_dir : str or pathlib.Path, optional
        The folder of the built FMUs (:func:`build_fmus`); default ``fmus``.
    reference : {"square", "sine", "step"}, optional
        The controller's built-in reference at its documented default (default ``square``); its shape can be
        changed through ``controller`` or ``param`` (``reference_amplitude[1]`` rad, ``reference_period`` s, ...).
    master : {"gauss-seidel", "jacobi", "container"}, optional
        The co-simulation ordering (default ``gauss-seidel``); Jacobi delays the torque one step; ``container`` is
        Jacobi run inside FMPy's container FMU (the exchange in C, the same numbers).
    stop_time : float, optional
        Simulated time, s; a positive multiple of ``step``. Default 10.
    step : float, optional
        Communication step, s; it must divide the controller's ``Ts``. Default 0.01.
    delay_compensation : bool or None, optional
        The controller's ``delay_compensation``; None: on for the Jacobi masters only.
    technique, mapping, solver, backend, tail, lambda_, Ts, N1, N2, Nu : optional
        The controller's parameters of those names (``lambda_`` is ``lambda``), as ``--technique`` ... ``--Nu``
        set them: ``technique="tech1"``, ``lambda_=1e-3``. None: the FMU's default.
    controller, plant : mapping of str to value, optional
        Any FMU parameter values by name, e.g. ``{"reference_period": 4.0}`` and ``{"m2": 6.0}`` (kg).
    param : mapping of str to value, optional
        Values by ``INSTANCE.NAME``, as ``--param`` sets them (``{"plant.m2": 7.5}``; a text value is parsed by
        the parameter's declaration, ``"7.5"``); over the system, also one given by ``system``.
    system : SystemDescription, str or pathlib.Path, optional
        Run this system (or the JSON file of one, as ``--system``) instead of the loop of the keywords above
        (giving one of those beside it is a UserError); ``param``, ``stop_time`` and ``progress`` still apply.
    progress : bool, optional
        Show a progress bar.
    record_every : int, optional
        A row every N communication steps and at the stop time (default 1: every step); the
        metrics come from the rows recorded.
    timing : bool, optional
        False: the wall-time column ``controller.step_time_us`` is 0, so that identical runs give
        identical frames (the step-time metrics are then NaN; ``--no-timing``).
    strict : bool, optional
        Refuse (UserError) what the system's checks would only warn of: plant and controller limits or arms
        that differ, an input nothing sets, a Gauss-Seidel order that delays the torque (``--strict``).
    out : str or pathlib.Path, optional
        Also write the rows to this file (``.csv`` or ``.parquet``, as :meth:`Result.save`), checked before the run.
    metrics : str or pathlib.Path, optional
        Also write the metrics to this JSON file (as :meth:`Result.save_metrics`), checked before the run; the
        system must be the closed loop.

    Returns
    -------
    Result
        The recorded outputs and, when the system has instances ``controller`` and ``plant``,
        their metrics (plain floats); its ``warnings`` (each also issued as a ``SystemWarning``) and ``written``
        (the files of ``out`` and ``metrics``).

    Raises
    ------
    orchestrator.errors.UserError
        A missing FMU, an unknown parameter or a value out of its range, a step that does
        not divide ``Ts``, a bad system file, an output file that cannot be written: the message names it.
    orchestrator.errors.FmuStepRefused
        An FMU refused a step during the run.

    Examples
    --------
    >>> from orchestrator import simulate
    >>> frame, metrics = simulate("fmus", reference="sine", master="jacobi", stop_time=1.0,
    ...                           lambda_=1e-3, plant={"m2": 6.0})  # doctest: +SKIP
    >>> round(metrics["max_violation"], 6)  # doctest: +SKIP
    0.0
    """
    from orchestrator.cosim.outputs import checked_output

    for path, what in ((out, "output file"), (metrics, "metrics file")):
        if path is not None:
            checked_output(Path(path), what)
    described = system_of(system, param, fmu_dir=fmu_dir, reference=reference, master=master, step=step,
                          delay_compensation=delay_compensation, controller=controller, plant=plant, options=options)
    if metrics is not None and not is_closed_loop(described):
        raise UserError(f"metrics file {metrics} (--metrics): the system is not the closed loop (no instances controller and "
                        "plant), there are no metrics")
    found = warn_about(described, strict)
    table = run_closed_loop_table(described, stop_time, progress=progress, record_every=record_every)
    if not timing:
        for name in table.columns:
            if name.endswith(".step_time_us"):
                table[name][:] = 0.0
    result = Result(table, loop_metrics(described, table), found)
    if out is not None:
        result.written.append(result.save(out))  # from the master's table: no pandas
    if metrics is not None:
        result.written.append(result.save_metrics(metrics))
    return result


def simulate_plant(fmu: PathLike | None = None, *, stop_time: float = STOP_TIME, step: float = STEP,
                   q_start: tuple[float, float] = (0.5, -0.3), tau: tuple[float, float] = (0.0, 0.0),
                   integrator: str = "rk8", out: PathLike | None = None) -> pd.DataFrame:
    """Run the plant FMU alone (free or under a constant torque), as ``twolink simulate-plant`` does.

    Parameters
    ----------
    fmu : str or pathlib.Path, optional
        The plant FMU; default ``fmus/TwoLinkPlant.fmu``.
    stop_time, step : float, optional
        Simulated time and communication step, s (defaults 10 and 0.01).
    q_start : (float, float), optional
        Initial angles, rad (default 0.5, -0.3: a free swing).
    tau : (float, float), optional
        Constant torque input, N.m (default 0, 0).
    integrator : {"rk8", "rk4", "dop853"}, optional
        The plant's integrator (default ``rk8``).
    out : str or pathlib.Path, optional
        Also write the rows to this file (``.csv`` or ``.parquet``), checked before the run.

    Returns
    -------
    pandas.DataFrame
        ``time`` and the plant's outputs (``plant.q[1]`` rad, ``plant.energy`` J, ...), a row per step.

    Raises
    ------
    orchestrator.errors.UserError
        A missing FMU, a value out of its range, an output file that cannot be written.
    """
    from orchestrator.cosim.outputs import checked_output, write_results
    from orchestrator.studies.plant_run import simulate_plant as run_plant

    if out is not None:
        checked_output(Path(out))
    frame = run_plant(Path(fmu) if fmu is not None else FMU_DIR / PLANT.fmu, stop_time, step, tuple(q_start),
                      tuple(tau), integrator)
    if out is not None:
        write_results(frame, Path(out))
    return frame


@takes_controller_options()
def simulate_in_process(*, reference: str = REFERENCE, master: str = MASTER, stop_time: float = STOP_TIME,
                        delay_compensation: bool | None = None, controller: Parameters | None = None,
                        plant: Parameters | None = None, preview: bool = True,
                        native: ctypes.CDLL | None = None, **options: Any) -> Result:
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
    technique, mapping, solver, backend, tail, lambda_, Ts, N1, N2, Nu : optional
        The controller's parameters of those names, as for :func:`simulate`.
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

    settings, generator, plant_settings, arm = _loop_settings(reference, master, delay_compensation,
                                                              controller_parameters(controller, options), plant)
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

    MANIFEST = OutputSet.MANIFEST  # the folder's list of the files a comparison wrote there

    def __init__(self, written: list[Path], removed: list[Path], refused: list[str], foreign: list[Path]):
        super().__init__(written)
        self.removed, self.refused, self.foreign = removed, refused, foreign

    @property
    def written(self) -> list[Path]:
        """The files written, in order."""
        return list(self)


@takes_controller_options(exclude=("technique", "mapping", "tail"))  # the cases' (studies.compare.case_parameters)
def compare(fmu_dir: PathLike | None = None, out_dir: PathLike = RESULTS_DIR, *, stop_time: float = STOP_TIME,
            master: str | None = None, controller: Parameters | None = None, plant: Parameters | None = None,
            param: Parameters | None = None, system: SystemDescription | PathLike | None = None,
            strict: bool = False, **options: Any) -> Comparison:
    """The paper's comparison (Fig. 6 and 7), as ``twolink compare`` writes it, for any arm.

    Every technique and mapping on the square and the sine reference (at their documented shapes), with both
    prediction tails, through the FMUs: of the paper's arm, or of the one the keywords or ``system`` describe.

    Parameters
    ----------
    fmu_dir : str or pathlib.Path, optional
        The folder of the built FMUs; default ``fmus``.
    out_dir : str or pathlib.Path, optional
        The folder for the tables and figures (created if missing); default ``results``.
    stop_time : float, optional
        Simulated time of each run, s. Default 10 (the paper's).
    master : {"gauss-seidel", "jacobi", "container"}, optional
        The co-simulation ordering (default ``gauss-seidel``; ``container``: Jacobi inside FMPy's container FMU).
    solver, backend, lambda_, Ts, N1, N2, Nu : optional
        The controller's parameters of those names, as for :func:`simulate` (the comparison sets ``technique``,
        ``mapping`` and ``tail`` itself).
    controller, plant : mapping of str to value, optional
        The FMUs' parameters common to every run, by FMI name: a user's arm and limits (``{"m2": 7.5,
        "tau_max[1]": 150.0}`` for the plant, ``{"arm.m2": 7.5, "tau_min[1]": -150.0, "tau_max[1]": 150.0}``
        for the controller's model of it). The figures' titles name the arm and limits.
    param : mapping of str to value, optional
        The same as ``INSTANCE.NAME`` keys, as ``twolink compare --param`` takes them (``{"plant.m2": 7.5}``).
    system : SystemDescription, str or pathlib.Path, optional
        The closed loop to compare on (or its JSON file, as ``--system``): its FMUs, master and parameters,
        instead of the keywords above (beside it a UserError); its controller's reference, technique, mapping and
        tail are the comparison's.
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
        A missing FMU, a bad parameter value, a value for what the comparison sets itself (the reference, the
        technique, the mapping, the tail), a system that is not the closed loop, an output folder that cannot be
        written.

    Examples
    --------
    >>> from orchestrator import compare
    >>> [p.name for p in compare("fmus", "results", stop_time=1.0)][:2]  # doctest: +SKIP
    ['metrics.csv', 'fig6_square.png']
    """
    from orchestrator.cosim.outputs import checked_output_folder
    from orchestrator.studies.compare import compared_parameters, foreign_files, write_comparison

    checked_output_folder(Path(out_dir))  # before any FMU is read
    named = [f"{CONTROLLER.instance}.{name}" for name in controller or {}] + [str(name) for name in param or {}]
    given = [name for name in named if name in compared_parameters()]
    if given:
        raise UserError(f"{', '.join(given)}: the comparison runs every technique, mapping and tail on the paper's "
                        "square and sine references; it sets them itself")
    loop = system_of(system, param, fmu_dir=fmu_dir, master=master, controller=controller, plant=plant,
                     options=options)
    if not is_closed_loop(loop):
        raise UserError(f"system {system}: the comparison runs the closed loop (instances {CONTROLLER.instance} and "
                        f"{PLANT.instance})")
    output = write_comparison(loop, Path(out_dir), stop_time, strict=strict)
    return Comparison(output.written, output.removed, output.refused, foreign_files(output))


def sweep(spec: PathLike, out_dir: PathLike, fmu_dir: PathLike | None = None, *, workers: int | None = None,
          scheduler: str | None = None, max_points: int = MAX_POINTS, connect_timeout: float = CONNECT_TIMEOUT,
          progress: bool | None = False, read: bool = True) -> pd.DataFrame | dict:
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
        Seconds for the scheduler to answer (default 5).
    progress : bool or None, optional
        Progress on stderr: True a bar, None (the command's) a bar on a terminal and else a line every 10 % or
        30 s; default False: none.
    read : bool, optional
        Return the folder's result table (default); False: only this run's counts (what the command prints: it
        runs without pandas).

    Returns
    -------
    pandas.DataFrame or dict
        The folder's result table, a row per point: ``point``, the settings, the metrics, ``status``
        (``"ok"`` or why the point failed: failed points are results too); its ``attrs["counts"]`` are this run's
        counts. With ``read=False`` the counts alone: ``points``, ``skipped`` (already done), ``ok``, ``failed``
        and ``results_csv`` (the table's file).

    Raises
    ------
    orchestrator.errors.SweepIncomplete
        Points a lost Dask cluster did not run (run it again to run them); its ``counts`` say how many.
    orchestrator.errors.UserError
        A bad SPEC, FMU or folder.

    Examples
    --------
    >>> from orchestrator import sweep
    >>> sweep("examples/sweep-small.toml", "small")["status"].eq("ok").all()  # doctest: +SKIP
    True
    """
    from orchestrator.studies.sweep.driver import run_sweep
    from orchestrator.studies.sweep.store import RESULTS_CSV, read_results

    counts = run_sweep(Path(spec), Path(out_dir), Path(FMU_DIR if fmu_dir is None else fmu_dir), workers, scheduler,
                       progress, max_points, connect_timeout)
    if counts["not_run"]:  # the cluster's failure, not the points': a rerun runs them
        raise SweepIncomplete(f"{counts['not_run']} points did not run ({counts['not_run_reason']}); rerun the same "
                              "command (or sweep call) to run them", counts)
    counts["results_csv"] = Path(out_dir) / RESULTS_CSV
    if not read:
        return counts
    frame = read_results(Path(out_dir))
    frame.attrs["counts"] = counts
    return frame


def plot_sweep(folder: PathLike, x: str, y: str, metric: str, *, facet: tuple[str, ...] = (),
               where: tuple[str, ...] = (), baseline: str | None = None, aggregate: str | None = None,
               out: PathLike | None = None, table: PathLike | None = None) -> Path:
    """Heat maps of a sweep's results, failures marked, as ``twolink plot-sweep`` draws them.

    Parameters
    ----------
    folder : str or pathlib.Path
        The sweep's folder (:func:`sweep`'s ``out_dir``).
    x, y : str
        The settings columns on the axes (a scaled arm parameter by its SPEC key too: ``plant.m2``).
    metric : str
        A result column, or ``iae`` (``iae_q1 + iae_q2``).
    facet : sequence of str, optional
        One panel per value of each (first: columns, second: rows); at most two.
    where : sequence of str, optional
        ``PARAM=VALUE``: keep only these points.
    baseline : str, optional
        ``PARAM=VALUE``: plot metric / metric of the same point with PARAM=VALUE (``controller.technique=tech1``).
    aggregate : {"median", "mean", "gmean", "max", "min"}, optional
        Over the other settings in a cell; default gmean with ``baseline``, else median.
    out : str or pathlib.Path, optional
        The PNG; default ``FOLDER/plot-METRIC.png``.
    table : str or pathlib.Path, optional
        Also write the cells as CSV.

    Returns
    -------
    pathlib.Path
        The figure written.

    Raises
    ------
    orchestrator.errors.UserError
        A folder without results, a column it has not (naming the closest), an output that cannot be written.
    """
    from orchestrator.studies.sweep.plot import plot_sweep as draw

    return draw(Path(folder), x, y, metric, list(facet), list(where), baseline, aggregate,
                None if out is None else Path(out), None if table is None else Path(table))
