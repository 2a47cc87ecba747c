"""Speed of the loop inside FMPy's container FMU (`--master container`, orchestrator/cosim/container.py) with the
standalone FMUs, for `twolink bench`: each figure against a floor measured in the same run, interleaved in rounds.

- The C floor: loop_host.c (beside this file, compiled at bench time), a plain C host running the standalone FMI 2.0
  FMUs' closed loop with the scenario's parameters (Jacobi, delay compensation on, as the container runs it), both
  FMUs' whole work and a CSV row of every output (printf's `%.17g`, which reads back exactly) each step; its
  marginal CPU cost per step between a 20 s and a 200 s run (its process's CPU time). Beside it the same host
  printing every 10th row (the floor of `--record-every 10`: as the master, it reads every output for a printed
  row only, the wired ones between) and none (the FMUs' work and the exchange alone).
- `twolink simulate --master container` end to end with its CSV (a fresh process), the same marginal cost, every
  step recorded and with `--record-every 10`.
- A sweep of 240 points of 10 s through the container, 1 and then 2 local workers: the ratio over the whole
  command, and the per-point set-up against the point's loop.
- FMI 3.0 against FMI 2.0 standalone FMUs: the paper scenario's loop through the project's master, per step (the
  target), and inside the container (the FMUs called from C), per step.
"""
from __future__ import annotations

import shutil
import zipfile
from pathlib import Path
from typing import Any

from orchestrator.bench.timing import CLOCK, STOP_TIME

HOST_SOURCE = Path(__file__).with_name("loop_host.c")
STEP = 0.01
END_TO_END_TIMES = (20.0, 200.0)  # s
RECORD_EVERY = 10  # the --record-every runs: RECORD_EVERY times as long, as many rows as the runs recording each step
SWEEP_POINTS = 240


def compile_loop_host(out_dir: Path) -> Path:
    """loop_host.c compiled (-O2) against FMPy's FMI 2.0 headers into out_dir."""
    import fmpy

    from orchestrator.toolchain import find_compiler, run_compiler

    compiler = find_compiler()
    if compiler is None:
        raise RuntimeError("container benchmark: no C compiler for loop_host.c")
    target = out_dir / "loop_host"
    returncode, stderr = run_compiler([*compiler, "-O2", "-std=c99", "-Wall", "-Wextra", "-Werror",
                                       f"-I{Path(fmpy.__file__).parent / 'c-code'}", "-o", str(target),
                                       str(HOST_SOURCE), "-ldl"])
    if returncode != 0:
        raise RuntimeError(f"container benchmark: loop_host.c does not compile: {stderr.strip()}")
    return target


def _literal(value) -> str:
    """A parameter value as loop_host's assignments take it: 0/1, the text, the shortest exact float."""
    if isinstance(value, bool):
        return str(int(value))
    return value if isinstance(value, str) else repr(float(value))


def loop_host_arguments(fmu_dir: Path, scratch: Path) -> list[str]:
    """loop_host's FMU descriptions and parameter assignments for the scenario of `--master container` (square)."""
    from orchestrator.studies.scenario import closed_loop_system

    system = closed_loop_system(fmu_dir, reference="square", master="container")
    outputs = {name: [v for kind in ("Real", "Integer") for v in system.model(name).modelVariables
                      if v.causality == "output" and v.type == kind] for name in system.order or ()}
    reals = {name: [v for v in variables if v.type == "Real"] for name, variables in outputs.items()}
    specs, assignments = [], []
    for k, component in enumerate(system.components):
        folder = scratch / component.name
        shutil.rmtree(folder, ignore_errors=True)
        with zipfile.ZipFile(component.fmu) as archive:
            archive.extractall(folder)
        model = system.model(component.name)
        wires = [w for w in system.wires if w.target == component.name]
        refs = ["/".join(str(v.valueReference) for v in reals[component.name]),
                "/".join(str(v.valueReference) for v in outputs[component.name] if v.type == "Integer"),
                "/".join(str(w.input.valueReference) for w in wires),
                "/".join(str(reals[w.source].index(w.output)) for w in wires)]
        specs.append(",".join([str(folder), model.coSimulation.modelIdentifier, model.guid, *refs]))
        for name, value in component.parameters.items():
            kind = {"Real": "r", "Boolean": "b", "String": "s"}[system.variable(component.name, name).type]
            assignments.append(f"{kind}:{k}:{system.variable(component.name, name).valueReference}={_literal(value)}")
    return specs + assignments


def _marginal_us(cpu: dict[float, list[float]]) -> float:
    """us a step at the margin: the median CPU seconds of the long runs less the short ones', per step between."""
    import numpy as np

    short, long = sorted(cpu)
    return float((np.median(cpu[long]) - np.median(cpu[short])) / ((long - short) / STEP) * 1e6)


def _fmi_loop_us(fmu_dir: Path, container: bool) -> float:
    """CPU us a step of the paper scenario's loop (10 s): through the project's master (Gauss-Seidel), or inside the
    container (one doStep of every step: the FMUs called from C)."""
    from orchestrator.cosim.container import ContainerSystem
    from orchestrator.cosim.master import System
    from orchestrator.studies.scenario import closed_loop_system

    steps = int(round(STOP_TIME / STEP))
    system = closed_loop_system(fmu_dir, reference="square", master="container" if container else "gauss-seidel")
    with (ContainerSystem if container else System)(system) as running:
        start = CLOCK()
        if container:
            running.fmu.do_step(0.0, STOP_TIME)
        else:
            running.run_table(STOP_TIME)
        return (CLOCK() - start) / steps * 1e6


def bench_container(ctx) -> dict:
    """The figures (module docstring) and the README's rows."""
    import numpy as np

    from orchestrator.bench.commands import child_cpu, cpu_scaling, simulate_command, sweep_throughput
    from orchestrator.bench.targets import met, verdicts
    from orchestrator.build import build_fmus

    if ctx.standalone_dir is None:
        return {"figures": {"skipped": "no C compiler"}, "rows": []}
    scratch = ctx.scratch / "container-bench"
    scratch.mkdir(parents=True, exist_ok=True)
    host = compile_loop_host(scratch)
    host_arguments = loop_host_arguments(ctx.standalone_dir, scratch)
    fmi3_dir = scratch / "standalone3"
    build_fmus(fmi3_dir, standalone=True, fmi_version=3)
    times = (2.0, 20.0) if ctx.quick else END_TO_END_TIMES
    def floor(every: int):
        return lambda t: [str(host), "-r", str(every), str(int(round(t / STEP))), repr(STEP), *host_arguments]

    runs = {"floor": floor(1), "floor_10": floor(RECORD_EVERY), "floor_fmus": floor(0),
            "simulate": lambda t: simulate_command(ctx, t, scratch / "e2e.csv", ctx.standalone_dir)
            + ["--master", "container"],
            "simulate_10": lambda t: simulate_command(ctx, t, scratch / "e2e10.csv", ctx.standalone_dir)
            + ["--master", "container", "--record-every", str(RECORD_EVERY)]}
    # The --record-every runs over RECORD_EVERY times the span: at 20 s against 200 s their margin (about 0.2 s of
    # CPU) was as small as the start-up's scatter, and their ratio moved 1.1-2.0 between runs of the same code.
    spans = {name: tuple(t * RECORD_EVERY for t in times) if name.endswith("_10") else times for name in runs}
    cpu: dict[str, dict[float, list[float]]] = {name: {t: [] for t in spans[name]} for name in runs}
    fmi_loops: dict[str, list[float]] = {name: [] for name in ("master_2", "master_3", "container_2", "container_3")}
    sweeps: dict[int, list[dict]] = {1: [], 2: []}
    machine: list[dict] = []  # two spinning processes against one, beside each round's sweeps
    points, sweep_stop = (24, 2.0) if ctx.quick else (SWEEP_POINTS, 10.0)
    for _ in range(ctx.rounds):
        for name, command in runs.items():
            for t in spans[name]:
                cpu[name][t].append(child_cpu(command(t), scratch)[1])
        for version, folder in ((2, ctx.standalone_dir), (3, fmi3_dir)):
            fmi_loops[f"master_{version}"].append(_fmi_loop_us(folder, container=False))
            fmi_loops[f"container_{version}"].append(_fmi_loop_us(folder, container=True))
        machine.append(cpu_scaling())
        for workers in sweeps:
            sweeps[workers].append(sweep_throughput(ctx.standalone_dir, scratch, workers, points, sweep_stop,
                                                    master="container"))
    per_step = {name: _marginal_us(cpu[name]) for name in runs}
    loops = {name: float(np.median(v)) for name, v in fmi_loops.items()}
    sweep: dict[str, Any] = {"points": points, "stop_time_s": sweep_stop, "workers_1": sweeps[1], "workers_2": sweeps[2],
             "ratio_2_1": float(np.median([two["points_per_s"] / one["points_per_s"]
                                           for one, two in zip(sweeps[1], sweeps[2])])),
             "setup_share": float(np.median([run["setup_share"] for run in sweeps[1] + sweeps[2]])),
             "setup_median_ms": float(np.median([run["setup_median_ms"] for run in sweeps[1] + sweeps[2]])),
             "loop_median_ms": float(np.median([run["loop_median_ms"] for run in sweeps[1] + sweeps[2]])),
             "startup_s": float(np.median([run["startup_s"] for run in sweeps[1] + sweeps[2]])),
             "machine_ratio_2_1": float(np.median([m["ratio_2_1"] for m in machine])), "machine": machine,
             "load_averages": [run["load_average"] for run in sweeps[1] + sweeps[2]]}
    figures = {"per_step_us": per_step, "cpu_s": {name: {f"{t:g}": v for t, v in c.items()} for name, c in cpu.items()},
               "stop_times_s": list(times), "stop_times_10_s": list(spans["simulate_10"]),
               "ratio_simulate_floor": per_step["simulate"] / per_step["floor"],
               "ratio_simulate_10_floor": per_step["simulate_10"] / per_step["floor_10"],
               "ratio_simulate_floor_fmus": per_step["simulate"] / per_step["floor_fmus"],
               "fmi_loop_us": {**loops, "rounds": fmi_loops},
               "ratio_fmi3_fmi2": loops["master_3"] / loops["master_2"],
               "ratio_fmi3_fmi2_container": loops["container_3"] / loops["container_2"], "sweep": sweep}
    verdict = verdicts({"container": figures})
    one, two = (float(np.median([run["points_per_s"] for run in sweeps[w]])) for w in (1, 2))
    span = f"{times[1]:g} s against {times[0]:g} s"
    rows = [(f"`twolink simulate --master container --out r.csv` end to end through the standalone FMUs, per step "
             f"({span}, CPU) / C floor (`bench/loop_host.c`: their closed loop, a CSV row of every output a step, "
             "`%.17g`; without the rows: the FMUs' work alone)",
             f"{per_step['simulate']:.1f} / {per_step['floor']:.1f} us (FMUs alone {per_step['floor_fmus']:.1f} us: "
             f"{figures['ratio_simulate_floor_fmus']:.1f}x)", met(verdict["container_simulate"])),
            (f"same, `--record-every {RECORD_EVERY}` ({spans['simulate_10'][1]:g} s against {spans['simulate_10'][0]:g} s) "
             f"/ the C floor printing every {RECORD_EVERY}th row (between them reading the wired outputs only)",
             f"{per_step['simulate_10']:.1f} / {per_step['floor_10']:.1f} us", met(verdict["container_record_every_10"])),
            (f"sweep of {points} points of {sweep_stop:g} s through the container, 2 / 1 local workers (whole command; "
             "beside it two processes spinning / one, the machine's own 2 / 1 in the same rounds, and the load)",
             f"{two:.1f} / {one:.1f} points/s (machine {sweep['machine_ratio_2_1']:.2f}; load "
             f"{min(sweep['load_averages']):.1f}-{max(sweep['load_averages']):.1f})", met(verdict["container_sweep_scaling"])),
            (f"same, per-point set-up / loop (wall)",
             f"{sweep['setup_median_ms']:.2f} / {sweep['loop_median_ms']:.1f} ms", met(verdict["container_sweep_setup"])),
            ("standalone FMUs FMI 3.0 / FMI 2.0, the paper scenario's loop through the master, per step (inside the "
             "container, called from C)",
             f"{loops['master_3']:.1f} / {loops['master_2']:.1f} us ({loops['container_3']:.1f} / "
             f"{loops['container_2']:.1f} us: {figures['ratio_fmi3_fmi2_container']:.2f})", met(verdict["fmi3"]))]
    return {"figures": figures, "rows": rows}

