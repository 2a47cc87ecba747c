"""`twolink bench`: the speed figures of the README, every target a ratio to a floor measured in the same run.

In one run, interleaved in rounds so that machine noise hits a figure and its floor alike:
- plant step (rk8, 10 ms): the compiled step and the Python step, in-process;
- controller step (FL, mapping, QP) with ldp (compiled, as the FMUs run it, and in Python), daqp
  and cvxpy, replaying the states of closed loops on the default square and sine; the floor: the
  same step on DAQP called directly (numpy assembly + daqp.solve: solver daqp);
- the paper scenario's loop (10 s, both FMUs, ldp and cvxpy) and the pythonfmu floor (orchestrator.bench.floors),
  as the loop's marginal cost per step (instantiation excluded);
- `twolink simulate` end to end (a fresh process writing its CSV or Parquet file): the marginal cost
  per step between a 20 s and a 200 s run, against the same floor; the share of writing the CSV in a
  200 s run;
- start-up: `twolink simulate --stop-time 0.1` in a fresh process, beside `python -c pass` and the
  imports it cannot do without (numpy, FMPy, pyarrow's CSV writer);
- `twolink sweep` (24 points of 10 s, 1 and 2 local workers): its start-up, per-point set-up share and scaling;
- the standalone FMUs (orchestrator.bench.standalone), with a C compiler.
Times are the thread's CPU time (orchestrator.bench.timing), medians and p99 over every sample of every
round; processes are timed by their CPU time (and start-up by wall time too). Targets:
orchestrator.bench.targets. Other benchmarks (the sweep, the standalone FMUs) register in EXTRA_BENCHMARKS:
name -> function(context) returning {"figures": {...}, "rows": [table rows]}; they run after these and
land in the JSON.
"""
from __future__ import annotations

import itertools
import math
import os
import platform
import sys
import tempfile
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

from orchestrator.bench.commands import child_cpu, simulate_command, sweep_throughput
from orchestrator.bench.floors import build_floor_fmus, floor_loop
from orchestrator.bench.targets import PYTHONFMU_BOUND, met, verdicts
from orchestrator.bench.timing import CLOCK, STOP_TIME, interleaved, stats, timed_cosim

END_TO_END_TIMES = (20.0, 200.0)  # s: the marginal cost per step is their difference
# `twolink simulate`'s start-up beside the interpreter's and the imports it cannot do without
STARTUP_COMMANDS = ("twolink simulate --stop-time 0.1", "python -c pass", "python -c 'import numpy, fmpy, pyarrow.csv'")
STATE = ("plant.q[1]", "plant.qd[1]", "plant.q[2]", "plant.qd[2]")
VERSIONS = ("numpy", "pythonfmu", "fmpy", "cvxpy", "daqp", "pandas")

# name -> function(ctx) -> {"figures": dict, "rows": list}
EXTRA_BENCHMARKS: dict[str, Callable[[BenchContext], dict]] = {}



class BenchContext:
    """What the benchmarks share: the FMUs (compiled plant step), the floor FMUs, rounds, a scratch folder."""

    def __init__(self, scratch: Path, rounds: int, quick: bool):
        from orchestrator.build import build_fmus, compile_native_step
        from orchestrator.errors import StandaloneBuildError

        self.scratch, self.rounds, self.quick = scratch, rounds, quick
        self.fmu_dir = scratch / "fmus"
        build_fmus(self.fmu_dir)
        self.native_library = compile_native_step(scratch)
        self.floor_dir = build_floor_fmus(self.fmu_dir, scratch / "floor")
        self.standalone_dir: Path | None = scratch / "standalone"
        try:  # the C-only twins, for their own rows and `twolink simulate` through them
            build_fmus(self.standalone_dir, standalone=True)
        except StandaloneBuildError:
            self.standalone_dir = None


# ---------------------------------------------------------------- plant

def bench_plant(ctx: BenchContext) -> dict:
    from plant_fmu import native
    from plant_fmu.plant import Plant, PlantSettings

    def stepper(compiled: bool):
        lib = native.load(ctx.native_library) if compiled and ctx.native_library else None
        plant = Plant(settings=PlantSettings.from_state((0.5, 0.0, -0.3, 0.0)), native=lib)
        torques = itertools.cycle([(150.0 * math.sin(0.01 * k), -80.0 * math.cos(0.013 * k)) for k in range(1000)])
        return lambda: plant.step(*next(torques), 0.01), plant.integrator.native

    (python, _), (compiled, available) = stepper(False), stepper(True)
    repeats = 4000 if ctx.quick else 20000
    hot = {name: stats(times) for name, times in interleaved({"python": python, "compiled": compiled}, repeats,
                                                              ctx.rounds).items()}
    ratio = hot["compiled"]["median_us"] / hot["python"]["median_us"]
    return {"in_process": {**hot, "ratio_compiled_python": ratio}, "compiled_available": available}


# ---------------------------------------------------------------- controller

def recorded_inputs(stop_periods: float = 2.0) -> list:
    """(x, preview) of every sample of closed loops of the default controller on the default square and sine."""
    from controller_fmu.core import ControllerSettings
    from controller_fmu.reference import ReferenceGenerator
    from orchestrator.studies.inprocess import run_in_process

    settings, inputs = ControllerSettings(), []
    for kind in ("square", "sine"):
        reference = ReferenceGenerator.default(kind)
        frame = run_in_process(settings, reference, stop_periods * reference.period)
        inputs += [(tuple(x), reference.sample_preview(k, settings.N2, settings.Ts))
                   for k, x in enumerate(frame[list(STATE)].to_numpy())]
    return inputs


def bench_controller(ctx: BenchContext) -> dict:
    from controller_fmu.core import ControllerSettings, FlMpcController
    from plant_fmu import native

    inputs = recorded_inputs()

    def stepper(solver: str, compiled: bool):
        lib = native.load(ctx.native_library) if compiled and ctx.native_library else None
        controller = FlMpcController(ControllerSettings(solver=solver), native=lib)
        cycle = itertools.cycle(inputs)

        def call():
            controller.step(*next(cycle))
        return call, controller

    calls, controllers = {}, {}
    for name, solver, compiled in (("ldp", "ldp", True), ("ldp_python", "ldp", False), ("daqp", "daqp", False),
                                   ("cvxpy", "cvxpy", False)):
        calls[name], controllers[name] = stepper(solver, compiled)
    samples = interleaved(calls, 3 * len(inputs) if ctx.quick else 10 * len(inputs), ctx.rounds)
    steps = {name: stats(times) for name, times in samples.items()}
    ldp, ldp_python, daqp, cvxpy = (steps[name] for name in ("ldp", "ldp_python", "daqp", "cvxpy"))
    return {"ldp": {**ldp, "compiled": controllers["ldp"].native}, "ldp_python": ldp_python, "daqp": daqp,
            "cvxpy": {**cvxpy, "fast_path": bool(getattr(controllers["cvxpy"]._solver, "fast_path", False))},
            "inputs": len(inputs),
            "ratio_ldp_daqp_median": ldp["median_us"] / daqp["median_us"],
            "ratio_ldp_daqp_p99": ldp["p99_us"] / daqp["p99_us"],
            "ratio_cvxpy_ldp_median": cvxpy["median_us"] / ldp["median_us"],
            "ratio_cvxpy_ldp_python_median": cvxpy["median_us"] / ldp_python["median_us"]}


# ---------------------------------------------------------------- co-simulation and its floor

def bench_cosim(ctx: BenchContext) -> dict:
    import numpy as np

    steps = int(round(STOP_TIME / 0.01))
    per_step: dict[str, list[float]] = {"ldp": [], "cvxpy": [], "floor": []}
    setup: dict[str, list[float]] = {"ldp": [], "cvxpy": []}
    step_time: dict[str, list[float]] = {"ldp": [], "daqp": []}
    for _ in range(ctx.rounds):
        for solver in ("ldp", "cvxpy"):
            run = timed_cosim(ctx.fmu_dir, {"solver": solver}, STOP_TIME)
            per_step[solver].append(run["loop_s"] / steps * 1e6)
            setup[solver].append(run["setup_s"])
            if solver == "ldp":
                step_time["ldp"] += run["step_time_us"]
        per_step["floor"].append(floor_loop(ctx.floor_dir, steps) / steps * 1e6)
        step_time["daqp"] += timed_cosim(ctx.fmu_dir, {"solver": "daqp"}, STOP_TIME)["step_time_us"]
    per_step_us = {name: float(np.median(v)) for name, v in per_step.items()}
    loops: dict[str, dict[str, object]] = {name: {"per_step_us": per_step_us[name], "rounds": v}
                                           for name, v in per_step.items()}
    for solver, seconds in setup.items():
        setup_s = float(np.median(seconds))
        loops[solver].update(setup_s=setup_s,
                             real_time_factor=STOP_TIME / (setup_s + steps * per_step_us[solver] * 1e-6))
    return {**loops, "ratio_ldp_floor": per_step_us["ldp"] / per_step_us["floor"],
            "ratio_cvxpy_floor": per_step_us["cvxpy"] / per_step_us["floor"],
            "fmu_step_time_us": {name: stats(v) for name, v in step_time.items()}}


# ---------------------------------------------------------------- twolink simulate, end to end

def write_share(ctx: BenchContext, stop_time: float) -> dict[str, float]:
    """CPU seconds of a `stop_time` closed loop in this process (set-up and loop) and of writing its rows, as
    `twolink simulate` does (from the master's table)."""
    from orchestrator.cosim.outputs import write_results
    from orchestrator.studies.scenario import closed_loop_system, run_closed_loop_table

    start = CLOCK()
    frame = run_closed_loop_table(closed_loop_system(ctx.fmu_dir, reference="square"), stop_time)
    figures = {"run_s": CLOCK() - start}
    for suffix in ("csv", "parquet"):
        start = CLOCK()
        write_results(frame, ctx.scratch / f"write.{suffix}")
        figures[f"{suffix}_s"] = CLOCK() - start
    return figures


def bench_end_to_end(ctx: BenchContext) -> dict:
    """`twolink simulate` as a user runs it: the marginal CPU cost per step of a longer run, by result format,
    through the pythonfmu FMUs (the targets) and, with a C compiler, through the standalone FMUs (CSV)."""
    import numpy as np

    short, long = (2.0, 20.0) if ctx.quick else END_TO_END_TIMES
    steps = int(round((long - short) / 0.01))
    runs = {"csv": (ctx.fmu_dir, "csv"), "parquet": (ctx.fmu_dir, "parquet")}
    if ctx.standalone_dir is not None:
        runs["standalone_csv"] = (ctx.standalone_dir, "csv")
    cpu: dict[tuple[str, float], list[float]] = {(name, t): [] for name in runs for t in (short, long)}
    floor: list[float] = []
    shares: list[dict[str, float]] = []
    for _ in range(ctx.rounds):
        for name, t in cpu:
            fmu_dir, suffix = runs[name]
            command = simulate_command(ctx, t, ctx.scratch / f"e2e.{suffix}", fmu_dir)
            cpu[name, t].append(child_cpu(command, ctx.scratch)[1])
        floor.append(floor_loop(ctx.floor_dir, 1000) / 1000 * 1e6)
        shares.append(write_share(ctx, long))
    floor_us = float(np.median(floor))
    figures: dict[str, object] = {"floor_per_step_us": floor_us, "stop_times_s": [short, long]}
    for name in runs:
        per_step = (np.median(cpu[name, long]) - np.median(cpu[name, short])) / steps * 1e6
        figures[name] = {"per_step_us": float(per_step), "ratio_floor": float(per_step / floor_us),
                         "cpu_s": {f"{t:g}": cpu[name, t] for t in (short, long)}}
    for suffix in ("csv", "parquet"):
        written = [share[f"{suffix}_s"] / (share["run_s"] + share[f"{suffix}_s"]) for share in shares]
        figures[suffix].update(write_s=float(np.median([share[f"{suffix}_s"] for share in shares])),  # type: ignore[attr-defined]
                               write_share=float(np.median(written)))
    return figures


# ---------------------------------------------------------------- start-up

def bench_startup(ctx: BenchContext) -> dict:
    import numpy as np

    commands = dict(zip(STARTUP_COMMANDS, (simulate_command(ctx, 0.1, ctx.scratch / "startup.csv"),
                                           [sys.executable, "-c", "pass"],
                                           [sys.executable, "-c", "import numpy, fmpy, pyarrow.csv"])))
    wall: dict[str, list[float]] = {name: [] for name in commands}
    cpu: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(ctx.rounds):
        for name, command in commands.items():
            seconds, cpu_seconds = child_cpu(command, ctx.scratch)
            wall[name].append(seconds)
            cpu[name].append(cpu_seconds)
    return {name: {"median_s": float(np.median(v)), "cpu_s": float(np.median(cpu[name])), "rounds": v}
            for name, v in wall.items()}


# ---------------------------------------------------------------- sweep

def bench_sweep(ctx: BenchContext) -> dict:
    """`twolink sweep` of 24 points of 10 s (the issue's), 1 and then 2 local workers a round: medians over the
    rounds of the start-up, the per-point set-up share and the throughput ratio (whole command, as a user
    sees it; and after the start-up, which two workers pay in parallel but cannot share)."""
    import numpy as np

    points, stop_time = (8, 2.0) if ctx.quick else (24, 10.0)
    runs: dict[int, list[dict]] = {1: [], 2: []}
    for _ in range(ctx.rounds):
        for workers in runs:
            runs[workers].append(sweep_throughput(ctx.fmu_dir, ctx.scratch, workers, points, stop_time))
    after = [(one["wall_s"] - one["startup_s"]) / (two["wall_s"] - two["startup_s"]) for one, two in zip(runs[1], runs[2])]
    figures = {"workers_1": runs[1], "workers_2": runs[2], "points": points, "stop_time_s": stop_time,
               "ratio_2_1": float(np.median([two["points_per_s"] / one["points_per_s"]
                                             for one, two in zip(runs[1], runs[2])])),
               "ratio_2_1_after_startup": float(np.median(after)),
               "startup_s": float(np.median([run["startup_s"] for run in runs[1] + runs[2]])),
               "setup_share": float(np.median([run["setup_share"] for run in runs[1] + runs[2]])),
               "setup_median_ms": float(np.median([run["setup_median_ms"] for run in runs[1] + runs[2]])),
               "loop_median_ms": float(np.median([run["loop_median_ms"] for run in runs[1] + runs[2]]))}
    verdict = verdicts({"sweep": figures})
    one, two = (float(np.median([run["points_per_s"] for run in runs[w]])) for w in (1, 2))
    rows = [(f"sweep start-up: command start to the first point running (wall, median of {2 * ctx.rounds})",
             f"{figures['startup_s']:.2f} s", met(verdict["sweep_startup"])),
            (f"sweep per-point set-up / loop ({stop_time:g} s points, wall)",
             f"{figures['setup_median_ms']:.1f} / {figures['loop_median_ms']:.0f} ms", met(verdict["sweep_setup"])),
            (f"sweep of {points} points of {stop_time:g} s, 2 / 1 local workers (whole command; after the start-up)",
             f"{two:.2f} / {one:.2f} points/s; {figures['ratio_2_1_after_startup']:.2f}x after the start-up",
             met(verdict["sweep_scaling"]))]
    return {"figures": figures, "rows": rows}


EXTRA_BENCHMARKS["sweep"] = bench_sweep


def bench_standalone_fmus(ctx: BenchContext) -> dict:
    from orchestrator.bench.standalone import bench_standalone

    if ctx.standalone_dir is None:
        return {"figures": {"skipped": "no C compiler"}, "rows": []}
    figures = bench_standalone(ctx.standalone_dir, ctx.rounds, ctx.scratch / "standalone-bench")
    verdict, step = verdicts({"standalone": figures})["standalone"], figures["controller_step"]
    rows = [("standalone FMUs: the paper scenario's loop / C floor (two do-nothing C FMUs, same glue), per step",
             f"{figures['loop']['per_step_us']:.1f} / {figures['floor']['per_step_us']:.1f} us",
             f"{figures['ratio_loop_floor']:.2f}"),
            ("standalone FMUs: `simulate` end to end with its CSV (the API, in-process; 200 s against 20 s) / C floor, per step",
             f"{figures['simulate']['per_step_us']:.0f} / {figures['floor']['per_step_us']:.1f} us", met(verdict)),
            ("standalone FMUs under libcosim (SSP, Jacobi), wall", f"{figures['libcosim']['real_time_factor']:.0f}x "
             "real time", "-"),
            ("standalone controller's step (its step_time_us: FL, mapping, QP in C), wall: median / p99 / worst",
             f"{step['median_us']:.1f} / {step['p99_us']:.1f} / {step['max_us']:.1f} us", "-")]
    return {"figures": figures, "rows": rows}


EXTRA_BENCHMARKS["standalone"] = bench_standalone_fmus


def bench_container_loop(ctx: BenchContext) -> dict:
    from orchestrator.bench.container import bench_container

    return bench_container(ctx)


EXTRA_BENCHMARKS["container"] = bench_container_loop


def table(figures: dict, targets: dict, extra_rows=()) -> str:
    """The README's speed table."""
    p, c, s, e, u = (figures[name] for name in ("plant", "controller", "cosim", "end_to_end", "startup"))
    f = s["fmu_step_time_us"]
    simulate, python, imports = (u[name] for name in STARTUP_COMMANDS)
    rows = [
        ("plant step (rk8, 10 ms: `Plant.step`, in-process), compiled / Python",
         f"{p['in_process']['compiled']['median_us']:.1f} / {p['in_process']['python']['median_us']:.1f} us",
         f"{met(targets['plant'])}"),
        ("controller step `ldp` (compiled, as in the FMU) / DAQP-direct floor (median)",
         f"{c['ldp']['median_us']:.1f} / {c['daqp']['median_us']:.1f} us (`ldp` in Python: "
         f"{c['ldp_python']['median_us']:.1f} us)", f"{met(targets['controller_median'])}"),
        ("controller step `ldp` (compiled) / DAQP-direct floor (p99)",
         f"{c['ldp']['p99_us']:.0f} / {c['daqp']['p99_us']:.0f} us (Python: {c['ldp_python']['p99_us']:.0f} us)",
         f"{met(targets['controller_p99'])}"),
        ("controller step `cvxpy` (parametric fast path) / `ldp` in Python (median)",
         f"{c['cvxpy']['median_us']:.0f} us (p99 {c['cvxpy']['p99_us']:.0f}); {c['ratio_cvxpy_ldp_median']:.0f}x "
         "the compiled `ldp`", f"{met(targets['cvxpy'])}"),
        ("controller step inside the loop (the FMU's `step_time_us`, wall), `ldp` / `daqp` (median; p99)",
         f"{f['ldp']['median_us']:.1f} / {f['daqp']['median_us']:.1f} us; {f['ldp']['p99_us']:.0f} / "
         f"{f['daqp']['p99_us']:.0f} us", f"{f['ldp']['median_us'] / f['daqp']['median_us']:.2f}; "
         f"{f['ldp']['p99_us'] / f['daqp']['p99_us']:.2f}"),
        ("paper scenario's loop through both FMUs, `ldp`, per step / pythonfmu floor",
         f"{s['ldp']['per_step_us']:.0f} / {s['floor']['per_step_us']:.0f} us; "
         f"{s['ldp']['real_time_factor']:.0f}x real time with set-up", f"{met(targets['cosim'])}"),
        ("same, `cvxpy`, per step / pythonfmu floor",
         f"{s['cvxpy']['per_step_us']:.0f} us ({s['ratio_cvxpy_floor']:.1f}x the floor)", "-"),
        (f"`twolink simulate --out r.csv` end to end, per step ({e['stop_times_s'][1]:g} s against "
         f"{e['stop_times_s'][0]:g} s, CPU) / pythonfmu floor",
         f"{e['csv']['per_step_us']:.0f} / {e['floor_per_step_us']:.0f} us", f"{e['csv']['ratio_floor']:.2f} "
         f"(target 1.5 retired: bound {PYTHONFMU_BOUND:g}, see targets.py)"),
        ("same, `--out r.parquet`", f"{e['parquet']['per_step_us']:.0f} / {e['floor_per_step_us']:.0f} us",
         f"{e['parquet']['ratio_floor']:.2f} (target 1.3 retired: bound {PYTHONFMU_BOUND:g})"),
        *([("same, `--out r.csv`, through the standalone FMUs (`twolink build --standalone`) / the same pythonfmu floor",
            f"{e['standalone_csv']['per_step_us']:.0f} / {e['floor_per_step_us']:.0f} us",
            f"{e['standalone_csv']['ratio_floor']:.2f} (no target)")] if "standalone_csv" in e else []),
        (f"writing the result of a {e['stop_times_s'][1]:g} s run / the run (CPU), CSV; Parquet",
         f"{e['csv']['write_s']:.2f} s; {e['parquet']['write_s']:.2f} s",
         f"{met(targets['csv_write'])}; {e['parquet']['write_share']:.2f}"),
        ("start-up: " + " / ".join(f"`{name}`" for name in STARTUP_COMMANDS),
         f"{simulate['median_s']:.2f} / {python['median_s']:.2f} / {imports['median_s']:.2f} s wall "
         f"({simulate['cpu_s']:.2f} / {python['cpu_s']:.2f} / {imports['cpu_s']:.2f} s CPU)", "-"),
    ] + list(extra_rows)
    lines = ["| what | figure | target (ratio in the same run) |", "| --- | --- | --- |"]
    lines += [f"| {a} | {b} | {t} |" for a, b, t in rows]
    return "\n".join(lines)


def environment() -> dict:
    versions: dict[str, str | None] = {}
    for name in VERSIONS:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {"cpu_count": os.cpu_count(), "affinity": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
            "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
            "python": platform.python_version(), "platform": platform.platform(), "versions": versions}


BENCHMARKS = {"plant": bench_plant, "controller": bench_controller, "cosim": bench_cosim,
              "end_to_end": bench_end_to_end, "startup": bench_startup}


def run_bench(rounds: int = 5, quick: bool = False, progress=print) -> dict:
    with tempfile.TemporaryDirectory(prefix="twolink_bench_") as scratch:
        progress("building the FMUs and the floor FMUs ...")
        ctx = BenchContext(Path(scratch), rounds, quick)
        figures, extra_rows = {}, []
        for name, bench in {**BENCHMARKS, **EXTRA_BENCHMARKS}.items():
            progress(f"{name} ...")
            result = bench(ctx)
            if name in EXTRA_BENCHMARKS:
                extra_rows += result.get("rows", [])
                result = result.get("figures", result)
            figures[name] = result
    targets = verdicts(figures)
    return {"environment": environment(), "rounds": rounds, "figures": figures, "targets": targets,
            "table": table(figures, targets, extra_rows)}
