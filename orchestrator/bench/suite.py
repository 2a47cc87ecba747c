"""`twolink bench`: the speed figures of the README, every target a ratio to a floor measured in the same run.

In one run, interleaved in rounds so that machine noise hits a figure and its floor alike:
- plant step (rk8, 10 ms): the compiled step and the Python step in-process, and inside the
  co-simulation loop (the plant FMU's fmi2DoStep timed; the Python step by TWOLINK_NATIVE=0);
- controller step (FL, mapping, QP) with ldp (compiled, as the FMUs run it, and in Python), daqp
  and cvxpy, replaying the states of closed loops on the default square and sine; the floor: the
  same step on DAQP called directly (numpy assembly + daqp.solve: solver daqp);
- the paper scenario (10 s, both FMUs, ldp and cvxpy) and the pythonfmu floor: two do-nothing
  pythonfmu FMUs with the same inputs and outputs, exchanged by a bare FMPy loop with the same
  seven FMI calls a step; both as the loop's marginal cost per step (instantiation excluded);
- start-up: `twolink simulate --stop-time 0.1` in a fresh process, beside `python -c pass`.
Times are the thread's CPU time (CLOCK), medians and p99 over every sample of every round;
start-up is wall time and the child's CPU time.
Other benchmarks (e.g. sweep throughput) register in EXTRA_BENCHMARKS: name -> function(context)
returning {"figures": {...}, "rows": [table rows]}; they run after these and land in the JSON.
"""
from __future__ import annotations

import contextlib
import itertools
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path

STOP_TIME = 10.0
STATE = ("plant.q[1]", "plant.qd[1]", "plant.q[2]", "plant.qd[2]")
VERSIONS = ("numpy", "pythonfmu", "fmpy", "cvxpy", "daqp", "pandas")

# Targets (issue 10): name -> (figure key, limit, what)
TARGETS = {
    "plant": ("plant.in_loop.ratio_compiled_python", 1 / 3, "compiled / Python plant step inside the loop <= 1/3"),
    "controller_median": ("controller.ratio_ldp_daqp_median", 1.5, "ldp / DAQP-direct step, median <= 1.5"),
    "controller_p99": ("controller.ratio_ldp_daqp_p99", 2.0, "ldp / DAQP-direct step, p99 <= 2"),
    # Set when ldp ran in Python; against the compiled ldp the ratio is printed beside it (no target).
    "cvxpy": ("controller.ratio_cvxpy_ldp_python_median", 10.0, "cvxpy / ldp (Python) step, median <= 10"),
    "cosim": ("cosim.ratio_ldp_floor", 2.5, "co-simulation / pythonfmu floor, per step <= 2.5"),
}

EXTRA_BENCHMARKS: dict = {}  # name -> function(BenchContext) -> {"figures": dict, "rows": list}
SWEEP_TARGET = 1.7  # issue 9: 2 local workers >= 1.7x the throughput of 1 on this 2-core machine

SWEEP_SPEC = """stop_time = {stop_time}
timeout = 300
[grid]
"controller.lambda" = {lambdas}
"controller.technique" = ["tech1", "variable"]
reference = [{{kind = "square"}}, {{kind = "sine"}}]
"""


def stats(times_us) -> dict:
    import numpy as np  # here and below: `twolink --help` and every other command stay free of it

    times = np.asarray(times_us, dtype=float)
    return {"median_us": float(np.median(times)), "p99_us": float(np.percentile(times, 99)), "samples": len(times)}


# Per-call and per-loop times are the thread's CPU time: on a shared machine, time spent descheduled
# (a 4 ms quantum under load) would otherwise make every p99. Everything timed runs in this thread.
CLOCK = time.thread_time


def sample(call, repeats: int, warmup: int = 20) -> list:
    """CPU times of `repeats` calls of `call()`, us."""
    for _ in range(warmup):
        call()
    clock, times = CLOCK, []
    for _ in range(repeats):
        start = clock()
        call()
        times.append((clock() - start) * 1e6)
    return times


def interleaved(calls: dict, repeats: int, rounds: int) -> dict:
    """Every call sampled in turn, `rounds` times."""
    samples = {name: [] for name in calls}
    for _ in range(rounds):
        for name, call in calls.items():
            samples[name] += sample(call, max(1, repeats // rounds))
    return samples


class BenchContext:
    """What the benchmarks share: the FMUs (compiled plant step), the floor FMUs, rounds, a scratch folder."""

    def __init__(self, scratch: Path, rounds: int, quick: bool):
        from orchestrator.build import build_fmus, compile_native_step

        self.scratch, self.rounds, self.quick = scratch, rounds, quick
        self.fmu_dir = scratch / "fmus"
        build_fmus(self.fmu_dir)
        self.native_library = compile_native_step(scratch)
        self.floor_dir = build_floor_fmus(self.fmu_dir, scratch / "floor")


# ---------------------------------------------------------------- plant

def bench_plant(ctx: BenchContext) -> dict:
    from plant_fmu import native
    from plant_fmu.plant import Plant, PlantSettings

    def stepper(compiled: bool):
        plant = Plant(settings=PlantSettings.from_state((0.5, 0.0, -0.3, 0.0)))
        if not compiled:
            plant.integrator = type(plant.integrator)(plant.integrator.qdd, "rk8", 1)
        elif ctx.native_library:
            plant.integrator = type(plant.integrator)(plant.integrator.qdd, "rk8", 1, plant.coefficients,
                                                      native.load(ctx.native_library))
        torques = itertools.cycle([(150.0 * math.sin(0.01 * k), -80.0 * math.cos(0.013 * k)) for k in range(1000)])
        return lambda: plant.step(*next(torques), 0.01)

    repeats = 4000 if ctx.quick else 20000
    hot = interleaved({"python": stepper(False), "compiled": stepper(True)}, repeats, ctx.rounds)
    in_loop = {"python": [], "compiled": []}
    for _ in range(ctx.rounds):
        for name in in_loop:
            in_loop[name] += timed_cosim(ctx.fmu_dir, {"solver": "ldp"}, STOP_TIME, native=name == "compiled",
                                         time_plant=True)["plant_step_us"]
    figures = {"in_process": {k: stats(v) for k, v in hot.items()},
               "in_loop": {k: stats(v) for k, v in in_loop.items()},
               "compiled_available": ctx.native_library is not None}
    for where in ("in_process", "in_loop"):
        figures[where]["ratio_compiled_python"] = (figures[where]["compiled"]["median_us"]
                                                   / figures[where]["python"]["median_us"])
    return figures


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
        inputs += [(tuple(x), reference.preview(t, settings.N2, settings.Ts))
                   for t, x in zip(frame["time"], frame[list(STATE)].to_numpy())]
    return inputs


def bench_controller(ctx: BenchContext) -> dict:
    from controller_fmu.core import ControllerSettings, FlMpcController
    from plant_fmu import native

    inputs = recorded_inputs()

    def stepper(solver: str, compiled: bool):
        lib = native.load(ctx.native_library) if compiled and ctx.native_library else None
        controller = FlMpcController(ControllerSettings(solver=solver), lib)
        cycle = itertools.cycle(inputs)

        def call():
            controller.step(*next(cycle))
        return call, controller

    calls, controllers = {}, {}
    for name, solver, compiled in (("ldp", "ldp", True), ("ldp_python", "ldp", False), ("daqp", "daqp", False),
                                   ("cvxpy", "cvxpy", False)):
        calls[name], controllers[name] = stepper(solver, compiled)
    samples = interleaved(calls, 3 * len(inputs) if ctx.quick else 10 * len(inputs), ctx.rounds)
    figures = {name: stats(times) for name, times in samples.items()}
    figures["ldp"]["compiled"] = controllers["ldp"].native
    figures["cvxpy"]["fast_path"] = bool(getattr(controllers["cvxpy"]._solver, "fast_path", False))
    figures["inputs"] = len(inputs)
    figures["ratio_ldp_daqp_median"] = figures["ldp"]["median_us"] / figures["daqp"]["median_us"]
    figures["ratio_ldp_daqp_p99"] = figures["ldp"]["p99_us"] / figures["daqp"]["p99_us"]
    figures["ratio_cvxpy_ldp_median"] = figures["cvxpy"]["median_us"] / figures["ldp"]["median_us"]
    figures["ratio_cvxpy_ldp_python_median"] = figures["cvxpy"]["median_us"] / figures["ldp_python"]["median_us"]
    return figures


# ---------------------------------------------------------------- co-simulation and its floor

FLOOR_SCRIPT = '''"""A do-nothing pythonfmu FMU with the interface of {model}: the floor of `twolink bench`."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

VARIABLES = {variables!r}


class {cls}(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.values = {{}}
        for name, kind, causality in VARIABLES:
            self.values[name] = 0 if kind == "Integer" else 0.0
            options = dict(causality=getattr(Fmi2Causality, causality),
                           getter=lambda n=name: self.values[n])
            if causality == "input":
                options.update(start=self.values[name], setter=lambda v, n=name: self.values.__setitem__(n, v))
            if kind == "Integer":
                options["variability"] = Fmi2Variability.discrete
            self.register_variable((Integer if kind == "Integer" else Real)(name, **options))

    def do_step(self, current_time, step_size):
        return True
'''


def build_floor_fmus(fmu_dir: Path, out_dir: Path) -> Path:
    """Two do-nothing pythonfmu FMUs with the inputs and outputs of the project's FMUs (unique module names)."""
    from fmpy import read_model_description
    from pythonfmu import FmuBuilder

    from orchestrator.registry import MODELS

    out_dir.mkdir(parents=True, exist_ok=True)
    for name in (m.fmu for m in MODELS.values()):
        model = read_model_description(str(fmu_dir / name))
        variables = [(v.name, v.type, v.causality) for v in model.modelVariables if v.causality in ("input", "output")]
        cls = model.modelName  # the model name the system checks; the module name is unique
        script = out_dir / f"bench_floor_{model.modelName.lower()}.py"
        script.write_text(FLOOR_SCRIPT.format(model=model.modelName, variables=variables, cls=cls))
        FmuBuilder.build_FMU(script, dest=out_dir / name)
    return out_dir


def floor_loop(floor_dir: Path, steps: int) -> float:
    """CPU seconds of `steps` exchanges of the floor FMUs: the master's seven FMI calls a step, nothing else."""
    from orchestrator.cosim.instance import FmuInstance
    from orchestrator.registry import CONTROLLER, PLANT
    from orchestrator.studies.scenario import CONNECTIONS

    step = 0.01
    with contextlib.ExitStack() as stack:
        fmus = {name: stack.enter_context(FmuInstance(floor_dir / file, name))
                for name, file in ((CONTROLLER.instance, CONTROLLER.fmu), (PLANT.instance, PLANT.fmu))}
        for fmu in fmus.values():
            fmu.initialize()
        blocks = {}
        for name, fmu in fmus.items():
            outputs = [v for v in fmu.description.modelVariables if v.causality == "output"]
            blocks[name] = [fmu.block([v.valueReference for v in outputs if v.type == kind], kind)
                            for kind in ("Real", "Integer") if any(v.type == kind for v in outputs)]
        inputs = {name: fmu.block([fmu.variable(target.partition(".")[2]).valueReference
                                   for _, target in CONNECTIONS if target.startswith(name + ".")])
                  for name, fmu in fmus.items()}
        controller, plant = fmus["controller"], fmus["plant"]
        state, tau = [0.0] * 4, [0.0, 0.0]
        start = CLOCK()
        for k in range(steps):
            t = k * step
            inputs["controller"].set(state)
            controller.do_step(t, step)
            tau = blocks["controller"][0].get()[:2]
            blocks["controller"][1].get()
            inputs["plant"].set(tau)
            plant.do_step(t, step)
            state = blocks["plant"][0].get()[:4]
        return CLOCK() - start


@contextlib.contextmanager
def native_setting(value: str):
    """TWOLINK_NATIVE = value (0 or 1) while the block runs: what the FMU slaves in this process read."""
    previous = os.environ.get("TWOLINK_NATIVE")
    os.environ["TWOLINK_NATIVE"] = value
    try:
        yield
    finally:
        if previous is None:
            os.environ.pop("TWOLINK_NATIVE", None)
        else:
            os.environ["TWOLINK_NATIVE"] = previous


def timed_cosim(fmu_dir: Path, controller: dict, stop_time: float, native: bool = True, time_plant: bool = False) -> dict:
    """The paper scenario through both FMUs: CPU seconds of setup and of the loop (run), the FMU's step_time_us (wall)."""
    from orchestrator.cosim.master import System
    from orchestrator.studies.scenario import check_sampling, closed_loop_system
    from plant_fmu.plant import Plant

    system = closed_loop_system(fmu_dir, reference="square", controller=controller)
    check_sampling(system)
    plant_step = Plant.step
    try:
        with native_setting("1" if native else "0"):
            start = CLOCK()
            with System(system) as running:
                setup = CLOCK() - start
                plant_times, compiled = [], set()
                if time_plant:  # Plant.step of the plant FMU, which runs this process's plant_fmu (no delay compensation)
                    clock = CLOCK

                    def timed_step(self, *args):
                        compiled.add(getattr(self.integrator, "native", False))
                        begin = clock()
                        result = plant_step(self, *args)
                        plant_times.append((clock() - begin) * 1e6)
                        return result
                    Plant.step = timed_step
                start = CLOCK()
                frame = running.run(stop_time)
                loop = CLOCK() - start
    finally:
        Plant.step = plant_step
    if time_plant and compiled != {native}:
        raise RuntimeError(f"the plant FMU ran {'no' if not compiled else 'another'} step than asked (native = {native})")
    return {"setup_s": setup, "loop_s": loop, "plant_step_us": plant_times,
            "step_time_us": frame["controller.step_time_us"].to_numpy()[1:].tolist()}


def bench_cosim(ctx: BenchContext) -> dict:
    import numpy as np

    steps = int(round(STOP_TIME / 0.01))
    per_step = {"ldp": [], "cvxpy": [], "floor": []}
    setup, step_time = {"ldp": [], "cvxpy": []}, {"ldp": [], "daqp": []}
    for _ in range(ctx.rounds):
        for solver in ("ldp", "cvxpy"):
            run = timed_cosim(ctx.fmu_dir, {"solver": solver}, STOP_TIME)
            per_step[solver].append(run["loop_s"] / steps * 1e6)
            setup[solver].append(run["setup_s"])
            if solver == "ldp":
                step_time["ldp"] += run["step_time_us"]
        per_step["floor"].append(floor_loop(ctx.floor_dir, steps) / steps * 1e6)
        step_time["daqp"] += timed_cosim(ctx.fmu_dir, {"solver": "daqp"}, STOP_TIME)["step_time_us"]
    figures = {name: {"per_step_us": float(np.median(v)), "rounds": v} for name, v in per_step.items()}
    for solver in ("ldp", "cvxpy"):
        figures[solver]["setup_s"] = float(np.median(setup[solver]))
        figures[solver]["real_time_factor"] = STOP_TIME / (figures[solver]["setup_s"]
                                                           + steps * figures[solver]["per_step_us"] * 1e-6)
    figures["ratio_ldp_floor"] = figures["ldp"]["per_step_us"] / figures["floor"]["per_step_us"]
    figures["ratio_cvxpy_floor"] = figures["cvxpy"]["per_step_us"] / figures["floor"]["per_step_us"]
    figures["fmu_step_time_us"] = {name: stats(v) for name, v in step_time.items()}
    return figures


# ---------------------------------------------------------------- start-up

def bench_startup(ctx: BenchContext) -> dict:
    import numpy as np

    out = ctx.scratch / "startup.csv"
    commands = {"python -c pass": [sys.executable, "-c", "pass"],
                "twolink simulate --stop-time 0.1": [sys.executable, "-m", "orchestrator.cli", "simulate",
                                                     "--fmu-dir", str(ctx.fmu_dir), "--stop-time", "0.1",
                                                     "--out", str(out)]}
    import resource

    seconds = {name: [] for name in commands}
    cpu = {name: [] for name in commands}
    for _ in range(ctx.rounds):
        for name, command in commands.items():
            before, start = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
            subprocess.run(command, capture_output=True, check=True, cwd=ctx.scratch)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            seconds[name].append(time.perf_counter() - start)
            cpu[name].append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
    return {name: {"median_s": float(np.median(v)), "cpu_s": float(np.median(cpu[name])), "rounds": v}
            for name, v in seconds.items()}


# ---------------------------------------------------------------- report

# ---------------------------------------------------------------- sweep

def sweep_throughput(fmu_dir: Path, scratch: Path, workers: int, points: int = 24, stop_time: float = 4.0) -> dict:
    """One `twolink sweep` of `points` closed loops (`stop_time` s each) with `workers` local runners, run as a
    user runs it: points/s over the whole command (runner start-up included); the start-up, from the
    command's start to its first point running (the first row's arrival less that point's wall time);
    the median per-point set-up and loop (wall time less set-up), and their ratio."""
    import shutil

    import numpy as np
    import pandas as pd

    spec = scratch / f"sweep-{workers}.toml"
    lambdas = [float(v) for v in np.geomspace(1e-6, 1e-2, points // 4)]
    spec.write_text(SWEEP_SPEC.format(stop_time=stop_time, lambdas=lambdas))
    out = scratch / f"sweep-{workers}"
    shutil.rmtree(out, ignore_errors=True)  # a fresh folder: a previous round's would be resumed
    results, first_row_at = out / "results.csv", None
    start = time.perf_counter()
    process = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "sweep", str(spec), "--out", str(out),
                                "--fmu-dir", str(fmu_dir), "--workers", str(workers)],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    while process.poll() is None:
        if first_row_at is None and results.exists() and results.read_bytes().count(b"\n") >= 2:
            first_row_at = time.perf_counter() - start
        time.sleep(0.01)
    total = time.perf_counter() - start
    if process.returncode != 0:
        raise RuntimeError(f"sweep benchmark: twolink sweep failed: {process.stderr.read().strip()}")
    frame = pd.read_csv(results)  # in the order the points finished
    if not (frame["status"] == "ok").all():
        raise RuntimeError(f"sweep benchmark: points failed: {sorted(set(frame['status']))}")
    loop = frame["wall_time_s"] - frame["setup_s"]
    return {"points": len(frame), "stop_time_s": stop_time, "wall_s": total, "points_per_s": len(frame) / total,
            "startup_s": (first_row_at or total) - float(frame["wall_time_s"].iloc[0]),
            "setup_median_ms": float(frame["setup_s"].median() * 1e3),
            "loop_median_ms": float(loop.median() * 1e3),
            "setup_share": float(frame["setup_s"].median() / loop.median()),
            "point_wall_median_ms": float(frame["wall_time_s"].median() * 1e3)}


def bench_sweep(ctx: BenchContext) -> dict:
    points, stop_time = (8, 2.0) if ctx.quick else (48, 10.0)
    runs = {workers: sweep_throughput(ctx.fmu_dir, ctx.scratch, workers, points, stop_time) for workers in (1, 2)}
    ratio = runs[2]["points_per_s"] / runs[1]["points_per_s"]
    figures = {"workers_1": runs[1], "workers_2": runs[2], "ratio_2_1": ratio}
    row = ("sweep throughput, 2 / 1 local workers (points of {:g} s, runner start-up included)".format(stop_time),
           f"{runs[2]['points_per_s']:.2f} / {runs[1]['points_per_s']:.2f} points/s; set-up per point "
           f"{runs[1]['setup_median_ms']:.0f} ms",
           f">= {SWEEP_TARGET}: {ratio:.2f}: {'met' if ratio >= SWEEP_TARGET else '**not met**'}")
    return {"figures": figures, "rows": [row]}


EXTRA_BENCHMARKS["sweep"] = bench_sweep


def figure(figures: dict, key: str):
    value = figures
    for part in key.split("."):
        value = value[part]
    return value


def verdicts(figures: dict) -> dict:
    return {name: {"value": figure(figures, key), "limit": limit, "met": bool(figure(figures, key) <= limit), "what": what}
            for name, (key, limit, what) in TARGETS.items()}


def table(figures: dict, targets: dict, extra_rows=()) -> str:
    """The README's speed table."""
    p, c, s, u = figures["plant"], figures["controller"], figures["cosim"], figures["startup"]
    f = s["fmu_step_time_us"]

    def met(name):
        t = targets[name]
        return f"{t['value']:.2f}: {'met' if t['met'] else '**not met**'}"

    rows = [
        ("plant step (rk8, 10 ms: `Plant.step` in the plant FMU) inside the co-simulation loop, compiled / Python",
         f"{p['in_loop']['compiled']['median_us']:.1f} / {p['in_loop']['python']['median_us']:.1f} us "
         f"(in-process: {p['in_process']['compiled']['median_us']:.1f} / {p['in_process']['python']['median_us']:.1f} us)",
         f"<= 1/3: {met('plant')}"),
        ("controller step `ldp` (compiled, as in the FMU) / DAQP-direct floor (median)",
         f"{c['ldp']['median_us']:.1f} / {c['daqp']['median_us']:.1f} us (`ldp` in Python: "
         f"{c['ldp_python']['median_us']:.1f} us)", f"<= 1.5: {met('controller_median')}"),
        ("controller step `ldp` (compiled) / DAQP-direct floor (p99)",
         f"{c['ldp']['p99_us']:.0f} / {c['daqp']['p99_us']:.0f} us (Python: {c['ldp_python']['p99_us']:.0f} us)",
         f"<= 2: {met('controller_p99')}"),
        ("controller step `cvxpy` (parametric fast path) / `ldp` in Python (median)",
         f"{c['cvxpy']['median_us']:.0f} us (p99 {c['cvxpy']['p99_us']:.0f}); {c['ratio_cvxpy_ldp_median']:.0f}x "
         "the compiled `ldp`", f"<= 10: {met('cvxpy')}"),
        ("controller step inside the loop (the FMU's `step_time_us`, wall), `ldp` / `daqp` (median; p99)",
         f"{f['ldp']['median_us']:.1f} / {f['daqp']['median_us']:.1f} us; {f['ldp']['p99_us']:.0f} / "
         f"{f['daqp']['p99_us']:.0f} us", f"{f['ldp']['median_us'] / f['daqp']['median_us']:.2f}; "
         f"{f['ldp']['p99_us'] / f['daqp']['p99_us']:.2f}"),
        ("paper scenario through both FMUs, `ldp`, per step / pythonfmu floor",
         f"{s['ldp']['per_step_us']:.0f} / {s['floor']['per_step_us']:.0f} us; "
         f"{s['ldp']['real_time_factor']:.0f}x real time with set-up", f"<= 2.5: {met('cosim')}"),
        ("same, `cvxpy`, per step / pythonfmu floor",
         f"{s['cvxpy']['per_step_us']:.0f} us ({s['ratio_cvxpy_floor']:.1f}x the floor)", "-"),
        ("start-up: `twolink simulate --stop-time 0.1` / `python -c pass`",
         f"{u['twolink simulate --stop-time 0.1']['median_s']:.2f} / {u['python -c pass']['median_s']:.2f} s wall "
         f"({u['twolink simulate --stop-time 0.1']['cpu_s']:.2f} / {u['python -c pass']['cpu_s']:.2f} s CPU)", "-"),
    ] + list(extra_rows)
    lines = ["| what | figure | target (ratio in the same run) |", "| --- | --- | --- |"]
    lines += [f"| {a} | {b} | {t} |" for a, b, t in rows]
    return "\n".join(lines)


def environment() -> dict:
    versions = {}
    for name in VERSIONS:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {"cpu_count": os.cpu_count(), "affinity": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
            "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
            "python": platform.python_version(), "platform": platform.platform(), "versions": versions}


BENCHMARKS = {"plant": bench_plant, "controller": bench_controller, "cosim": bench_cosim, "startup": bench_startup}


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
