"""A SystemDescription (orchestrator.cosim.description) as an SSP 1.0 archive (run by fmpy_runner.py, libcosim_runner.py).

The archive holds SystemStructure.ssd and the FMUs under resources/. Every SSP tool
steps the components Jacobi-fashion (all read the outputs of time t, then all step),
so only systems with master "jacobi" are exported: a "gauss-seidel" system would
silently gain a step of delay between components.

Every component with parameters gets its own configured copy of its FMU in the archive
(orchestrator.ssp.configured): its defaults are the component's values, so that a tool that
ignores the parameter bindings (FMPy's plain `simulate_ssp`, fmucontainer) still runs the
scenario. The SSD carries, per component, a connector for every Real/Integer output, every
connected input and every parameter set, typed explicitly (libcosim requires it),
and the parameter values inline as an ssv:ParameterSet with names relative to the
component. The step size goes into the DefaultExperiment as the OSP annotation
libcosim reads; FMPy's SSP runner reads neither the step nor the parameter
bindings, so `fmpy_runner.run_ssp_fmpy` passes both in (with the configured
copies, its plain `simulate_ssp` gives the same result).
"""
from __future__ import annotations

import math
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from orchestrator.cosim.description import CONNECTED_TYPES, SystemDescription
from orchestrator.cosim.outputs import atomic_output
from orchestrator.errors import UserError
from orchestrator.cosim.description import start_text
from orchestrator.ssp.configured import write_configured_copy

SSD_NAME = "SystemStructure.ssd"
MAX_SSD = 1 << 24  # bytes of an SSD read (ours: about 7 kB)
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
    _check_fmi2_only(system)
    resources = _resource_names(system)
    ssd = _ssd(system, resources, stop_time)
    # Opened here write-only: given a path, zipfile first tries read-write, which a FIFO accepts and then refuses
    # (not seekable), and that open and close can hand the FIFO's reader an end of file before any byte.
    with atomic_output(path) as tmp, open(tmp, "wb") as stream:
        with zipfile.ZipFile(stream, "w", zipfile.ZIP_DEFLATED) as archive:
            ET.indent(ssd)
            archive.writestr(SSD_NAME, ET.tostring(ssd, encoding="UTF-8", xml_declaration=True))
            for component in system.components:
                resource = resources[component.name]
                if component.parameters:
                    write_configured_copy(component.fmu, component.parameters, archive, resource)
                elif resource not in archive.namelist():
                    archive.write(component.fmu, resource)
    return Path(path)


def _check_fmi2_only(system: SystemDescription):
    """An SSP of FMI 3.0 components is refused: neither SSP runner at hand runs them (checked with FMPy 0.3.32 and
    libcosimpy 0.0.6; docs/other_tools.md)."""
    for component in system.components:
        if system.model(component.name).fmiVersion.startswith("3"):
            raise UserError(f"component {component.name} ({component.fmu}): an FMI 3.0 FMU; SSP export takes FMI 2.0 "
                            "FMUs only: FMPy's SSP runner loads every FMU as FMI 2.0 and libcosim 0.0.6 crashes "
                            "loading an FMI 3.0 one (use the FMI 2.0 build for SSP tools)")


def _resource_names(system: SystemDescription) -> dict[str, str]:
    """Component name -> its FMU's path in the archive: resources/<component>_<file name> for a configured
    copy (a component with parameters), else resources/<file name>, one per file."""
    resources: dict[str, str] = {}
    files: dict[str, Path] = {}
    for component in system.components:
        fmu = component.fmu.resolve()
        if component.parameters:
            resources[component.name] = f"resources/{component.name}_{fmu.name}"
            continue
        resource = f"resources/{fmu.name}"
        if files.setdefault(resource, fmu) != fmu:
            raise UserError(f"FMU {component.fmu}: another FMU of the same file name is in the system")
        resources[component.name] = resource
    configured = [resources[c.name] for c in system.components if c.parameters]
    shared = [r for r in configured if list(resources.values()).count(r) > 1]
    if shared:
        raise UserError(f"SSP: two components would share the archive's {shared[0]}")
    return resources


def _ssd(system: SystemDescription, resources, stop_time) -> ET.Element:
    root = ET.Element(_tag("ssd:SystemStructureDescription"), version="1.0", name="twolink")
    element = ET.SubElement(root, _tag("ssd:System"), name="twolink")
    elements = ET.SubElement(element, _tag("ssd:Elements"))
    for component in system.components:
        connected = {w.input.name for w in system.wires if w.target == component.name}
        elements.append(_component_element(system, component, connected, resources[component.name]))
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
        ET.SubElement(parameter, _tag(f"ssv:{kind}"), value=start_text(kind, value))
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


def read_ssd(path: Path) -> ET.Element:
    """The archive's SSD (at most MAX_SSD bytes), parsed; a one-line UserError if it has none that can be read."""
    try:
        with zipfile.ZipFile(path) as archive:
            size = archive.getinfo(SSD_NAME).file_size
            if size > MAX_SSD:
                raise UserError(f"SSP {path}: its {SSD_NAME} holds {size:,} bytes, more than {MAX_SSD:,}")
            return ET.fromstring(archive.read(SSD_NAME))
    except (OSError, EOFError, KeyError, zipfile.BadZipFile, ET.ParseError) as error:
        raise UserError(f"SSP {path}: no readable {SSD_NAME} ({error})") from None


def experiment(path: Path) -> tuple[float | None, float | None]:
    """(communication step, stop time) of the archive's DefaultExperiment, each None if it gives none."""
    found = read_ssd(path).find("ssd:DefaultExperiment", NS)
    if found is None:
        return None, None
    algorithm = found.find("ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm", NS)
    try:
        step_text = algorithm.get("baseStepSize") if algorithm is not None else None
        stop_text = found.get("stopTime")
        step = float(step_text) if step_text is not None else None
        stop = float(stop_text) if stop_text is not None else None
    except ValueError as error:
        raise UserError(f"SSP {path}: DefaultExperiment: {error}") from None
    return step, stop


def output_connectors(path: Path) -> list[tuple[str, str, str, str]]:
    """(column, component, variable, type) of every Real and Integer output connector of the archive's
    SSD, per component Real before Integer, as the master orders its columns."""
    root = read_ssd(path)
    outputs = []
    for component in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
        connectors = []
        for connector in component.iterfind("ssd:Connectors/ssd:Connector[@kind='output']", NS):
            kind = connector[0].tag.rpartition("}")[2]
            name = (component.get("name", ""), connector.get("name", ""))
            if kind in CONNECTED_TYPES:
                connectors.append((".".join(name), *name, kind))
        outputs += sorted(connectors, key=lambda c: CONNECTED_TYPES.index(c[3]))
    return outputs
