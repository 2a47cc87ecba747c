"""A configured copy of an FMU: the same FMU whose defaults are a component's parameter values.

An SSP tool that ignores the SSD's parameter bindings (FMPy's plain `simulate_ssp`, a container
built by fmu-manipulation-toolbox's `fmucontainer`) runs each FMU at its defaults. So the SSP
writer puts, for every component with parameters, a copy of its FMU into the archive whose
defaults are that component's values, in both places a tool looks:

- the modelDescription's start values, rewritten (and a new GUID: the pythonfmu binary checks
  none, and tools that cache unpacked FMUs by GUID, as libcosim does, keep the copies apart);
- what the FMU itself uses when no one sets a value: the slave reads
  resources/twolink_configuration.json at instantiation (twolink_shared.slave.CONFIGURATION_FILE).

The bindings stay in the SSD, with the same values, for the tools that apply them.
"""
from __future__ import annotations

import json
import uuid
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from orchestrator.cosim.description import start_text
from twolink_shared.slave import CONFIGURATION_FILE

MODEL_DESCRIPTION = "modelDescription.xml"


def configured_guid(guid: str, values: dict) -> str:
    """The copy's GUID: a function of the original's and the values (the same copy, the same GUID)."""
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, guid + json.dumps(values, sort_keys=True))) + "}"


def configured_description(text: bytes, values: dict) -> bytes:
    """The modelDescription with the start values of `values` (by variable name) and a new GUID."""
    root = ET.fromstring(text)
    found = set()
    for variable in root.iterfind("ModelVariables/ScalarVariable"):
        name = variable.get("name")
        if name in values:
            typed = variable[0]
            typed.set("start", start_text(typed.tag, values[name]))
            found.add(name)
    missing = sorted(set(values) - found)
    if missing:
        raise ValueError(f"{missing[0]}: no such variable in {MODEL_DESCRIPTION}")
    root.set("guid", configured_guid(root.get("guid", ""), values))
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def write_configured_copy(fmu: Path, values: dict, archive: zipfile.ZipFile, name: str) -> None:
    """Writes into `archive`, as `name`, the FMU `fmu` configured with `values` (variable name -> value,
    validated against the FMU already)."""
    with zipfile.ZipFile(fmu) as original, archive.open(name, "w") as member:
        with zipfile.ZipFile(member, "w", zipfile.ZIP_DEFLATED) as copy:
            original_guid = ""
            for info in original.infolist():
                data = original.read(info)
                if info.filename == MODEL_DESCRIPTION:
                    original_guid = ET.fromstring(data).get("guid", "")
                    data = configured_description(data, values)
                if info.filename != f"resources/{CONFIGURATION_FILE}":
                    copy.writestr(info, data)
            copy.writestr(f"resources/{CONFIGURATION_FILE}",  # configured_from: the standalone FMUs check it
                          json.dumps({"parameters": values, "configured_from": original_guid}, indent=1,
                                     sort_keys=True))
