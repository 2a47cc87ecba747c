"""A SystemDescription (orchestrator.system) as an SSP 1.0 archive, and that archive run in FMPy and libcosim.

The archive holds SystemStructure.ssd and the FMUs under resources/. Every SSP tool
steps the components Jacobi-fashion (all read the outputs of time t, then all step),
so only systems with master "jacobi" are exported: a "gauss-seidel" system would
silently gain a step of delay between components.

The SSD carries, per component, a connector for every Real/Integer output, every
connected input and every parameter set, typed explicitly (libcosim requires it),
and the parameter values inline as an ssv:ParameterSet with names relative to the
component. The step size goes into the DefaultExperiment as the OSP annotation
libcosim reads; FMPy's SSP runner reads neither the step nor the parameter
bindings, so `run_ssp_fmpy` passes both in.
"""
from __future__ import annotations

import math
import zipfile
from contextlib import contextmanager
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pandas as pd

from orchestrator.csv_output import atomic_output
from orchestrator.errors import UserError
from orchestrator.master import communication_steps
from orchestrator.system import CONNECTED_TYPES, SystemDescription

SSD_NAME = "SystemStructure.ssd"
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}
for _prefix, _uri in NS.items():
    # libcosim matches these exact prefixes, and needs every xmlns on the root element
    ET.register_namespace(_prefix, _uri)


def _tag(qualified: str) -> str:
    prefix, _, name = qualified.partition(":")
    return f"{{{NS[prefix]}}}{name}"


def write_ssp(system: SystemDescription, path: Path, stop_time: float | None = None) -> Path:
    """Writes the system as an SSP 1.0 archive at `path` (atomically); returns the path."""
    if system.master != "jacobi":
        raise UserError(f"master {system.master!r}: SSP tools step Jacobi-fashion; export a system with master 'jacobi'")
    if stop_time is not None and not (math.isfinite(stop_time) and stop_time > 0):
        raise UserError(f"stop time {stop_time!r}: must be a number > 0")
    resources = _resource_names(system)
    ssd = _ssd(system, resources, stop_time)
    with atomic_output(path) as tmp:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as archive:
            ET.indent(ssd)
            archive.writestr(SSD_NAME, ET.tostring(ssd, encoding="UTF-8", xml_declaration=True))
            for fmu, resource in resources.items():
                archive.write(fmu, resource)
    return Path(path)


def _ssv_text(kind: str, value) -> str:
    """A validated parameter value as SSV text."""
    if kind == "Real":
        return repr(float(value))
    if kind == "Boolean":
        return "true" if value else "false"
    return str(value)


def _resource_names(system: SystemDescription) -> dict[Path, str]:
    """FMU file -> its path in the archive, resources/<file name>; one copy per file."""
    resources = {}
    for component in system.components:
        fmu = component.fmu.resolve()
        resource = f"resources/{fmu.name}"
        if resource in resources.values() and resources.get(fmu) != resource:
            raise UserError(f"FMU {component.fmu}: another FMU of the same file name is in the system")
        resources[fmu] = resource
    return resources


def _ssd(system: SystemDescription, resources, stop_time) -> ET.Element:
    root = ET.Element(_tag("ssd:SystemStructureDescription"), version="1.0", name="twolink")
    element = ET.SubElement(root, _tag("ssd:System"), name="twolink")
    elements = ET.SubElement(element, _tag("ssd:Elements"))
    for component in system.components:
        connected = {w.input.name for w in system.wires if w.target == component.name}
        elements.append(_component_element(system, component, connected, resources[component.fmu.resolve()]))
    if system.wires:
        connections = ET.SubElement(element, _tag("ssd:Connections"))
        for wire in system.wires:
            ET.SubElement(connections, _tag("ssd:Connection"), startElement=wire.source,
                          startConnector=wire.output.name, endElement=wire.target, endConnector=wire.input.name)
    root.append(_default_experiment(system.step, stop_time))
    return root


def _has_connector(v, connected_inputs: set, parameters: dict) -> bool:
    """Every Real/Integer output, connected input and parameter set; not an unconnected input,
    which FMPy's runner would set to 0.0 every step."""
    if v.causality == "output":
        return v.type in CONNECTED_TYPES
    if v.causality == "input":
        return v.name in connected_inputs
    return v.causality == "parameter" and v.name in parameters


def _component_element(system: SystemDescription, component, connected_inputs: set, source: str) -> ET.Element:
    element = ET.Element(_tag("ssd:Component"), name=component.name, type="application/x-fmu-sharedlibrary",
                         source=source)
    connectors = ET.SubElement(element, _tag("ssd:Connectors"))
    for v in system.model(component.name).modelVariables:
        if _has_connector(v, connected_inputs, component.parameters):
            connector = ET.SubElement(connectors, _tag("ssd:Connector"), name=v.name, kind=v.causality)
            ET.SubElement(connector, _tag(f"ssc:{v.type}"))
    if component.parameters:
        element.append(_parameter_binding(system, component))
    return element


def _parameter_binding(system: SystemDescription, component) -> ET.Element:
    bindings = ET.Element(_tag("ssd:ParameterBindings"))
    values = ET.SubElement(ET.SubElement(bindings, _tag("ssd:ParameterBinding")), _tag("ssd:ParameterValues"))
    parameter_set = ET.SubElement(values, _tag("ssv:ParameterSet"), version="1.0", name="default")
    parameters = ET.SubElement(parameter_set, _tag("ssv:Parameters"))
    for name, value in component.parameters.items():
        kind = system.variable(component.name, name).type
        parameter = ET.SubElement(parameters, _tag("ssv:Parameter"), name=name)
        ET.SubElement(parameter, _tag(f"ssv:{kind}"), value=_ssv_text(kind, value))
    return bindings


def _default_experiment(step: float, stop_time: float | None) -> ET.Element:
    experiment = ET.Element(_tag("ssd:DefaultExperiment"), startTime="0.0")
    if stop_time is not None:
        experiment.set("stopTime", repr(float(stop_time)))
    annotation = ET.SubElement(ET.SubElement(experiment, _tag("ssd:Annotations")), _tag("ssc:Annotation"),
                               type="com.opensimulationplatform")
    algorithm = ET.SubElement(annotation, _tag("osp:Algorithm"))
    ET.SubElement(algorithm, _tag("osp:FixedStepAlgorithm"), baseStepSize=repr(step))
    return experiment


def run_ssp_fmpy(path: Path, stop_time: float, step: float) -> pd.DataFrame:
    """The archive run in FMPy's SSP runner: "time" and every output connector at t = step, 2 step, .., stop_time.

    FMPy 0.3.32 starts every connector at 0.0, so in the first step a connected input
    sees 0.0 where libcosim and our master pass the output's value at t = 0.
    """
    from fmpy.ssp import simulation
    from fmpy.ssp.ssd import find_components

    steps = communication_steps(stop_time, step)
    outputs = _output_connectors(path)
    components = find_components(_fmpy_ssd(path).system)
    parameters = _fmpy_parameter_set(components)
    with _fmpy_sets_strings(simulation):
        # it steps while t < stop_time with t summed up: half a step short gives exactly `steps` steps
        result = simulation.simulate_ssp(str(path), stop_time=(steps - 0.5) * step, step_size=step,
                                         parameter_set=parameters)
    # its rows are stamped with the time a step started, not the time of the values
    frame = pd.DataFrame({column: result[column] for column, *_ in outputs})
    frame.insert(0, "time", step * np.arange(1, steps + 1))
    return frame


def run_ssp_libcosim(path: Path, stop_time: float, step: float) -> pd.DataFrame:
    """The archive run in libcosim: "time" and every output connector at t = step, 2 step, .., stop_time."""
    try:
        import libcosimpy  # noqa: F401  (an optional dependency)
    except ModuleNotFoundError:
        raise UserError("libcosim: libcosimpy is not installed (pip install libcosimpy==0.0.6)") from None
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import get_last_error_message

    steps = communication_steps(stop_time, step)
    outputs = _output_connectors(path)
    log_output_level(CosimLogLevel.WARNING)
    try:
        execution = CosimExecution.from_ssp_file(str(path), step_size=round(step * 1e9))  # time in ns
    except AssertionError:
        raise UserError(f"SSP {path}: libcosim cannot load it ({get_last_error_message()})") from None
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    groups = _libcosim_groups(execution, outputs)
    read = {"Real": observer.last_real_values, "Integer": observer.last_integer_values}
    rows = []
    for k in range(1, steps + 1):
        if not execution.step():
            raise RuntimeError(f"libcosim: step {k} of {path} failed ({get_last_error_message()})")
        rows.append([k * step] + [value for index, kind, refs, _ in groups for value in read[kind](index, refs)])
    return pd.DataFrame(rows, columns=["time"] + [column for *_, columns in groups for column in columns])


def _output_connectors(path: Path) -> list[tuple[str, str, str, str]]:
    """(column, component, variable, type) of every Real and Integer output connector of the archive's
    SSD, per component Real before Integer, as the master orders its columns."""
    try:
        with zipfile.ZipFile(path) as archive:
            root = ET.fromstring(archive.read(SSD_NAME))
    except (OSError, KeyError, zipfile.BadZipFile, ET.ParseError) as error:
        raise UserError(f"SSP {path}: no readable {SSD_NAME} ({error})") from None
    outputs = []
    for component in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
        connectors = []
        for connector in component.iterfind("ssd:Connectors/ssd:Connector[@kind='output']", NS):
            kind = connector[0].tag.rpartition("}")[2]
            name = (component.get("name"), connector.get("name"))
            if kind in CONNECTED_TYPES:
                connectors.append((".".join(name), *name, kind))
        outputs += sorted(connectors, key=lambda c: CONNECTED_TYPES.index(c[3]))
    return outputs


def _fmpy_ssd(path: Path):
    from fmpy.ssp.ssd import read_ssd

    try:
        return read_ssd(str(path))  # validates against the SSP 1.0 schema
    except Exception as error:
        raise UserError(f"SSP {path}: FMPy cannot read it ({str(error).splitlines()[0]})") from None


def _fmpy_parameter_set(components):
    """FMPy's runner ignores the SSD's parameter bindings; it applies one set of "component.variable"
    values, matched by name prefix, and sets a Boolean to `value != 0.0`: give it typed values."""
    from fmpy.ssp.ssd import Parameter, ParameterSet

    names = [c.name for c in components]
    for name in names:
        clash = [other for other in names if other != name and other.startswith(name)]
        if clash:
            raise UserError(f"component names {name!r} and {clash[0]!r}: FMPy's SSP runner would mix up "
                            f"their parameters (it matches them by name prefix); rename one")
    parameters = ParameterSet(name="default")
    for component in components:
        for binding in component.parameterBindings:
            for values in binding.parameterValues:
                for p in values.parameters:
                    parameters.parameters.append(Parameter(name=f"{component.name}.{p.name}", type=p.type,
                                                           value=_python_value(p.type, p.value)))
    return parameters


def _python_value(kind: str, text: str):
    if kind == "Real":
        return float(text)
    if kind == "Integer":
        return int(text)
    if kind == "Boolean":
        return text in ("true", "1")
    return text


@contextmanager
def _fmpy_sets_strings(simulation):
    """FMPy 0.3.32's SSP runner raises on String variables; while it runs, let it set String parameters."""
    original = simulation.set_value

    def set_value(component, name, value):
        variable = component.variables[name]
        if variable.type == "String":
            component.fmu.setString([variable.valueReference], [value])
        else:
            original(component, name, value)

    simulation.set_value = set_value
    try:
        yield
    finally:
        simulation.set_value = original


def _libcosim_groups(execution, outputs) -> list[tuple[int, str, list[int], list[str]]]:
    """(slave index, type, value references, columns) per component and type of the output connectors."""
    slaves = {info.name.decode(): info.index for info in execution.slave_infos()}
    references = {name: {v.name.decode(): v.reference for v in execution.slave_variables(index)}
                  for name, index in slaves.items()}
    groups = {}
    for column, component, variable, kind in outputs:
        refs, columns = groups.setdefault((slaves[component], kind), ([], []))
        refs.append(references[component][variable])
        columns.append(column)
    return [(index, kind, refs, columns) for (index, kind), (refs, columns) in groups.items()]
