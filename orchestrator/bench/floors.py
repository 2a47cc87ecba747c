"""The floors of `twolink bench`: two do-nothing pythonfmu FMUs with the interface of the project's FMUs,
and the bare FMPy loop that exchanges their values with the closed loop's FMI calls."""
from __future__ import annotations

import contextlib
from pathlib import Path

from orchestrator.bench.timing import CLOCK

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
    for name in (model.fmu for model in MODELS.values()):
        model = read_model_description(str(fmu_dir / name))
        variables = [(v.name, v.type, v.causality) for v in model.modelVariables if v.causality in ("input", "output")]
        cls = model.modelName  # the model name the system checks; the module name is unique
        script = out_dir / f"bench_floor_{model.modelName.lower()}.py"
        script.write_text(FLOOR_SCRIPT.format(model=model.modelName, variables=variables, cls=cls))
        FmuBuilder.build_FMU(script, dest=out_dir / name)
    return out_dir


def floor_loop(floor_dir: Path, steps: int) -> float:
    """CPU seconds of `steps` exchanges of the floor FMUs: the master's FMI calls a recorded step (each
    component's inputs set, its step, each of its output blocks read: Real and Integer), nothing else."""
    from orchestrator.registry import CONTROLLER, PLANT
    from orchestrator.cosim.instance import FmuInstance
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
        (controller, controller_outputs), (plant, plant_outputs) = ((fmus[name], blocks[name])
                                                                    for name in ("controller", "plant"))
        state, tau = [0.0] * 4, [0.0, 0.0]
        start = CLOCK()
        for k in range(steps):
            t = k * step
            inputs["controller"].set(state)
            controller.do_step(t, step)
            tau = controller_outputs[0].get()[:2]
            for block in controller_outputs[1:]:
                block.fetch()
            inputs["plant"].set(tau)
            plant.do_step(t, step)
            state = plant_outputs[0].get()[:4]
            for block in plant_outputs[1:]:
                block.fetch()
        return CLOCK() - start
