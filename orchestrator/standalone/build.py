"""Builds the standalone FMUs (TwoLinkPlant.fmu, FLMPCController.fmu): FMI 2.0 or 3.0 co-simulation, C only.

One model description, two flavours: the pythonfmu slaves are instantiated here and their own
modelDescription (slave.to_xml(), the declared variables of twolink_shared/slave.py) is the standalone
one, except for the documented differences (`RESTRICTED`: what the C step does not offer). From the
same variables this module generates each FMU's C header `generated.h`: the value references, the
start values, the parameters' declared rules (the checks of declarations.Declared.checked, in the
order Python's construction runs them, and the hand-written cross-field rules of checks.c, named in
CROSS_RULES), the Runge-Kutta tableaus, and the GUIDs; the headers are committed in native/generated/ for
native/'s CMake build (REGENERATE rewrites them). The binaries: native/sources' glue list (fmi2_glue.c and
instance.c) + the model layer's, compiled for linux64 with the system compiler and for win64 with mingw-w64
when it is installed (orchestrator/toolchain.py); the sources in sources/ (a source FMU too). FMI 3.0
(fmi_version=3): the FMI 2.0 description translated element by element (fmi3_description: the same names, value
references, types, units, ranges, starts), fmi3_glue.c instead of fmi2_glue.c, the FMI 3.0 platforms (aarch64-linux
with aarch64-linux-gnu-gcc) and sources/buildDescription.xml.
"""
from __future__ import annotations

import argparse
import dataclasses
import hashlib
import inspect
import math
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement, tostring

from twolink_shared import declarations  # the one import of the declarations: parameters, Declared
from controller_fmu import core, native
from controller_fmu.core import ControllerSettings
from controller_fmu.native import MAX_MOVES
from controller_fmu.reference import REFERENCE_KINDS, ReferenceSettings
from orchestrator import toolchain
from orchestrator.errors import NativeBuildError, StandaloneBuildError
from orchestrator.registry import CONTROLLER, PLANT
from plant_fmu.integrators import FIXED_STEP_METHODS
from plant_fmu.model import ArmParameters
from plant_fmu.plant import PlantSettings

ROOT = toolchain.ROOT
SOURCE_DIR = toolchain.NATIVE_DIR  # the project's C tree
GENERATED_DIR = SOURCE_DIR / "generated"  # the committed headers, GENERATED_DIR / <model identifier> / generated.h
FMI_HEADERS_DIR = SOURCE_DIR / "fmi-headers"  # the FMI 2.0 and 3.0 headers (a copy of the standard's)
FLOOR_SOURCE = ROOT / "orchestrator" / "bench" / "floor_model.c"  # the bench's do-nothing model layer
GENERATION_TOOL = "twolink-flmpc standalone (C, the FMI {} glue of native/)"
MAX_N2 = 500  # the standalone controller's arrays are sized for N2 <= MAX_N2 (unless the declarations say less)
STRING_SIZE = 256  # bytes of a String variable's buffer, the terminating NUL included
REGENERATE = "python -m orchestrator.standalone.build --write-headers"  # rewrites GENERATED_DIR's headers


@dataclasses.dataclass(frozen=True)
class Platform:
    """A platform a binary is built for: its compiler (None: the system's), file suffix and extra flags."""

    compiler: str | None
    suffix: str
    flags: tuple
    install: str = ""  # the Debian package of its compiler


PLATFORMS = {"linux64": Platform(None, ".so", ("-fPIC",)),
             "win64": Platform(toolchain.WINDOWS_COMPILER, ".dll", ("-static-libgcc",), "gcc-mingw-w64-x86-64"),
             "aarch64": Platform(toolchain.AARCH64_COMPILER, ".so", ("-fPIC",), "gcc-aarch64-linux-gnu")}


@dataclasses.dataclass(frozen=True)
class Glue:
    """What an FMI version changes in a standalone FMU: native/sources' list of its glue, the folder under
    binaries/ of each platform it is built for (FMI 2.0 has no standard name for aarch64 Linux)."""

    sources: str
    platforms: dict


GLUES = {2: Glue("FMI2", {"linux64": "linux64", "win64": "win64"}),
         3: Glue("FMI3", {"linux64": "x86_64-linux", "win64": "x86_64-windows", "aarch64": "aarch64-linux"})}


def _restricted_declaration(name: str, declared: declarations.Declared) -> declarations.Declared:
    """The declaration the standalone FMU follows: the pythonfmu one, narrowed where the C step offers less
    (the documented differences: solver ldp only, integrator the fixed-step ones, Nu <= MAX_MOVES, N2 <= MAX_N2)."""
    if name == "solver":
        return dataclasses.replace(declared, choices=("ldp",))
    if name == "integrator":
        return dataclasses.replace(declared, choices=tuple(c for c in declared.choices or () if c in FIXED_STEP_METHODS))
    limits = {"Nu": MAX_MOVES, "N2": MAX_N2}
    if name in limits and (declared.maximum is None or declared.maximum > limits[name]):
        return dataclasses.replace(declared, maximum=limits[name])
    return declared


RESTRICTED = ("solver", "integrator", "Nu", "N2")  # the parameters _restricted_declaration may narrow

# Rules beyond the declared ranges (a class's __post_init__ after check(self)): the C function of checks.c that
# follows each, and the FMI names (without the class's prefix) of its arguments, in order.
CROSS_RULES = {
    ArmParameters: ("check_arm_lengths", ("lc1", "l1", "lc2", "l2")),
    ControllerSettings: ("check_controller_horizons",
                         ("N1", "N2", "Nu", "lambda", "tau_min[1]", "tau_min[2]", "tau_max[1]", "tau_max[2]",
                          "backend")),
}


@dataclasses.dataclass(frozen=True)
class StandaloneModel:
    """One standalone FMU: its pythonfmu twin and the model layer's C sources."""

    file_name: str
    settings: tuple  # the declared settings classes whose parameters the FMU has, in the slave's order
    layer: Path | None = None  # another model layer in place of native/sources' first file (the bench's floor)

    @property
    def identifier(self) -> str:
        return self.file_name[:-4]

    @property
    def sources(self) -> list[Path]:
        """The model layer's compile units: native/sources' list of its identifier."""
        files = toolchain.sources(self.identifier)
        return [self.layer, *files[1:]] if self.layer else files

    def slave(self):
        if self.settings[0] is ArmParameters:
            from plant_fmu.twolink_plant_slave import TwoLinkPlant as slave_class
        else:
            from controller_fmu.flmpc_controller_slave import FLMPCController as slave_class
        return slave_class(instance_name="standalone", resources=None)


MODELS = (StandaloneModel(PLANT.fmu, PLANT.settings), StandaloneModel(CONTROLLER.fmu, CONTROLLER.settings))
TYPES = {"Real": ("r", "TYPE_REAL"), "Integer": ("i", "TYPE_INTEGER"), "Boolean": ("b", "TYPE_BOOLEAN"),
         "String": ("s", "TYPE_STRING")}


# -- the variables -------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class CVariable:
    name: str
    vr: int
    type: str  # Real, Integer, Boolean, String
    causality: str  # parameter, input, output
    start: object

    @property
    def slot(self) -> str:
        """The C constant naming its index in its type's array, e.g. R_TAU_MAX_1 for tau_max[1]."""
        cleaned = "".join(c if c.isalnum() else "_" for c in self.name).strip("_").upper()
        return f"{TYPES[self.type][0].upper()}_{cleaned}"


def _variables(slave) -> list[CVariable]:
    """The slave's variables in value-reference order, their start values read from its getters (a fresh slave:
    parameters and inputs at their start, outputs at what they show before initialization)."""
    result = []
    for vr, var in sorted(slave.vars.items()):
        result.append(CVariable(var.name, vr, type(var).__name__, var.causality.name, var.getter()))
    if [v.vr for v in result] != list(range(len(result))):
        raise ValueError("the slave's value references are not 0, 1, ...: the C tables index by them")
    return result


def _model_description(slave, restricted: dict, descriptions: dict) -> Element:
    """The slave's modelDescription, with the restricted parameters' descriptions and ranges as the C checks them."""
    root = slave.to_xml()
    for attribute in ("generationDateAndTime", "guid"):
        root.attrib.pop(attribute, None)
    root.set("generationTool", GENERATION_TOOL.format("2.0"))
    root.find("CoSimulation").set("needsExecutionTool", "false")
    for element in root.find("ModelVariables"):
        declared = restricted.get(element.get("name"))
        if declared is None:
            continue
        text = descriptions[element.get("name")]
        allowed = declared.range_text()
        element.set("description", f"{text} ({allowed})" if allowed else text)
        if declared.maximum is not None:
            element[0].set("max", str(int(declared.maximum)) if declared.kind is int else repr(float(declared.maximum)))
    return root


FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
FMI3_CO_SIMULATION = {"canHandleVariableCommunicationStepSize": "canHandleVariableCommunicationStepSize",
                      "canGetAndSetFMUstate": "canGetAndSetFMUState", "canSerializeFMUstate": "canSerializeFMUState",
                      "canBeInstantiatedOnlyOncePerProcess": "canBeInstantiatedOnlyOncePerProcess",
                      "needsExecutionTool": "needsExecutionTool"}


def _fmi3_text(text: str) -> str:
    """A description's text for FMI 3.0: the calls it names (fmi2DoStep, fmi2Warning) under their FMI 3.0 names."""
    return text.replace("fmi2", "fmi3")


def _child(element: Element, path: str) -> Element:
    """element.find(path), or a ValueError naming the missing element."""
    found = element.find(path)
    if found is None:
        raise ValueError(f"FMI 2.0 description: no <{path}> in <{element.tag}>")
    return found


def _attribute(element: Element, name: str) -> str:
    """element.get(name), or a ValueError naming the missing attribute."""
    value = element.get(name)
    if value is None:
        raise ValueError(f"FMI 2.0 description: <{element.tag}> without {name}")
    return value


def fmi3_description(root: Element) -> Element:
    """The FMI 3.0 twin of an FMI 2.0 description (_model_description's): every ScalarVariable becomes a Float64,
    Int32, Boolean or String element with the same name, value reference, causality, variability, initial, start,
    unit, min, max and description; the same unit definitions, log categories and default experiment; the
    co-simulation capabilities under their FMI 3.0 names (no event mode, no intermediate update); Outputs and
    InitialUnknowns by value reference; and the independent variable time FMI 3.0 asks for (the next value
    reference: the C tables do not know it). Scalars only, so that a system description or SSP written for one
    version works with the other."""
    attributes = {k: _fmi3_text(v) for k, v in root.attrib.items() if k not in ("fmiVersion", "guid")}
    fmi3 = Element("fmiModelDescription", {"fmiVersion": "3.0", **attributes})
    fmi3.set("generationTool", GENERATION_TOOL.format("3.0"))
    co_simulation = _child(root, "CoSimulation")
    SubElement(fmi3, "CoSimulation", {"modelIdentifier": _attribute(co_simulation, "modelIdentifier"),
                                      **{new: co_simulation.attrib[old] for old, new in FMI3_CO_SIMULATION.items()
                                         if old in co_simulation.attrib},
                                      "hasEventMode": "false", "providesIntermediateUpdate": "false"})
    for name in ("UnitDefinitions", "LogCategories", "DefaultExperiment"):
        element = root.find(name)
        if element is not None:
            fmi3.append(element)
    for category in fmi3.iter("Category"):
        category.set("description", _fmi3_text(category.get("description", "")))
    variables = SubElement(fmi3, "ModelVariables")
    by_index: dict[str, str] = {}
    for index, scalar in enumerate(_child(root, "ModelVariables"), start=1):
        typed = scalar[0]
        attrib = {k: _fmi3_text(v) if k == "description" else v for k, v in scalar.attrib.items()}
        attrib.update({k: v for k, v in typed.attrib.items() if not (typed.tag == "String" and k == "start")})
        element = SubElement(variables, FMI3_TYPES[typed.tag], attrib)
        if typed.tag == "String" and "start" in typed.attrib:
            SubElement(element, "Start", {"value": typed.attrib["start"]})
        by_index[str(index)] = _attribute(scalar, "valueReference")
    SubElement(variables, "Float64", {"name": "time", "valueReference": str(len(by_index)), "causality": "independent",
                                      "variability": "continuous",
                                      "description": "Simulation time (FMI 3.0's independent variable: not get or set)"})
    structure = SubElement(fmi3, "ModelStructure")
    for group, tag in (("Outputs", "Output"), ("InitialUnknowns", "InitialUnknown")):
        for unknown in _child(root, "ModelStructure").iterfind(f"{group}/Unknown"):
            SubElement(structure, tag, {"valueReference": by_index[_attribute(unknown, "index")]})
    return fmi3


# -- C text --------------------------------------------------------------------------------------------------


def _c_string(text: str) -> str:
    escaped = text.encode("utf-8").decode("latin-1")
    return '"' + "".join(c if c.isprintable() and c not in '"\\' and ord(c) < 127 else f"\\{ord(c):03o}"
                         for c in escaped) + '"'


def _c_number(value) -> str:
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, int):
        return str(value)
    if math.isnan(value):
        return "NAN"
    if math.isinf(value):
        return "INFINITY" if value > 0 else "-INFINITY"
    return repr(float(value))


def _start(var: CVariable) -> str:
    return _c_string(str(var.start)) if var.type == "String" else _c_number(var.start)


def _field_check(p: declarations.Parameter, declared: declarations.Declared, var: CVariable, prefix: str) -> str:
    """A call of checks.c's check_<kind> for one parameter: Declared.checked in C. Its message names the parameter
    as check(instance) does, without the prefix of a nested class ("m2", not "arm.m2")."""
    value = f"v->{TYPES[var.type][0]}[{var.slot}]"
    name = p.name[len(prefix):]
    if var.type == "String":
        choices = "NULL" if declared.choices is None else \
            "(const char *const[]){" + ", ".join(_c_string(c) for c in declared.choices) + ", NULL}"
        return f"check_string(out, {_c_string(name)}, {value}, {choices}, {_c_string(declared.range_text())})"
    if var.type == "Boolean":
        return "0"
    bounds = (f"{int(declared.minimum is not None)}, {_c_number(declared.minimum or 0.0)}, "
              f"{int(declared.exclusive_minimum)}, {int(declared.maximum is not None)}, "
              f"{_c_number(declared.maximum or 0.0)}")
    kind = "real" if var.type == "Real" else "integer"
    return f"check_{kind}(out, {_c_string(name)}, {value}, {bounds}, {_c_string(declared.range_text())})"


def _cross_rule_of(cls):
    """checks.c's function for cls's rules beyond check(self), or None; a class with such rules and no
    entry in CROSS_RULES stops the build (its rules would go unchecked in C)."""
    body = inspect.getsource(cls.__post_init__).split("\n", 1)[1].strip() if hasattr(cls, "__post_init__") else ""
    if cls in CROSS_RULES:
        return CROSS_RULES[cls]
    if body not in ("", "check(self)"):
        raise ValueError(f"{cls.__name__}.__post_init__ has rules beyond check(self) and none in CROSS_RULES")
    return None


def _checks(cls, prefix: str, by_name: dict, restricted: dict) -> list[str]:
    """The checks of cls in the order its construction by declarations.build runs them: the nested classes' first,
    then its own fields' declared rules, then its cross rules."""
    calls = []
    for field in dataclasses.fields(cls):
        if "nested" in field.metadata:
            inner, inner_prefix, _ = field.metadata["nested"]
            calls += _checks(inner, prefix + inner_prefix, by_name, restricted)
    for p in declarations.parameters(cls, prefix):
        if len(p.path) == 1:
            calls.append(_field_check(p, restricted.get(p.name, p.declared), by_name[p.name], prefix))
    rule = _cross_rule_of(cls)
    if rule is not None:
        function, names = rule
        arguments = ", ".join(f"v->{TYPES[by_name[prefix + n].type][0]}[{by_name[prefix + n].slot}]" for n in names)
        calls.append(f"{function}(out, {arguments})")
    return calls


def _tableau(name: str, tableau) -> str:
    """A Runge-Kutta tableau as rk_native.c's method takes it (plant_fmu/native.py NativeStep.make, unscaled)."""
    starts, columns, coefficients, start = [], [], [], 0
    for row in tableau.rows:
        starts.append(start)
        for j, a in row:
            columns.append(str(j))
            coefficients.append(repr(a))
            start += 1
    starts.append(start)
    return (f"static const rk_tableau {name} = {{{len(tableau.rows)}, {{{', '.join(map(str, starts))}}},\n"
            f"    {{{', '.join(columns)}}},\n    {{{', '.join(coefficients)}}},\n"
            f"    {len(tableau.weights)}, {{{', '.join(str(j) for j, _ in tableau.weights)}}},\n"
            f"    {{{', '.join(repr(b) for _, b in tableau.weights)}}}}};\n")


def _names_by_code(codes: dict, name: str) -> list[str]:
    ordered = sorted(codes, key=lambda n: codes[n])
    if [codes[n] for n in ordered] != list(range(len(ordered))):
        raise ValueError(f"{name}: the codes are not 0, 1, ...")
    return [f"static const char *const {name}_NAMES[] = {{{', '.join(map(_c_string, ordered))}}};",
            f"#define N_{name}S {len(ordered)}"]


def _controller_constants() -> list[str]:
    """What controller_model.c takes from the Python: the compiled step's codes and failures (controller_fmu.native,
    core.COMPILED_FAILURES), the status codes, the delay compensation's predictor (PlantSettings' defaults)."""
    failures = core.COMPILED_FAILURES
    if sorted(failures) != list(range(-len(failures), 0)):
        raise ValueError("core.COMPILED_FAILURES: the codes are not -1, -2, ...")
    ordered = [failures[-k] for k in range(1, len(failures) + 1)]
    predictor = PlantSettings()
    return [*_names_by_code(native.TECHNIQUE_CODES, "TECHNIQUE"), *_names_by_code(native.MAPPING_CODES, "MAPPING"),
            *_names_by_code(native.REFERENCE_CODES, "REFERENCE"),
            "/* core.COMPILED_FAILURES: index -code (0 unused) */",
            f"static const int FAILURE_STATUS[] = {{0, {', '.join(str(int(s)) for s, _ in ordered)}}};",
            f"static const char *const FAILURE_REASON[] = {{\"\", {', '.join(_c_string(r) for _, r in ordered)}}};",
            f"#define PREDICTION_DIVERGED_STATUS {int(core.PREDICTION_DIVERGED[0])}",
            f"#define PREDICTION_DIVERGED_REASON {_c_string(core.PREDICTION_DIVERGED[1])}",
            *(f"#define {status.name}_STATUS {int(status)}" for status in core.Status),
            f"#define OUTPUTS_OF_STEP {native.OUTPUTS}", f"#define MAX_MOVES_DECLARED {MAX_MOVES}",
            f"#define PREDICTOR_INTEGRATOR {_c_string(predictor.integrator)}",
            f"#define PREDICTOR_SUBSTEPS {predictor.substeps}", ""]


def _reference_defaults(model: StandaloneModel, by_name: dict) -> list[str]:
    """ReferenceSettings.from_parameters' table: per built-in kind, the values a parameter not given takes."""
    rows = []
    if ReferenceSettings in model.settings:
        for kind in REFERENCE_KINDS:
            for name, value in declarations.values(ReferenceSettings.default(kind)).items():
                var = by_name[name]
                if var.type == "Real":
                    rows.append(f"    {{{_c_string(kind)}, {var.vr}, {var.slot}, {_c_number(value)}}},")
    return ["/* ReferenceSettings.from_parameters: a built-in kind's value for each parameter not given */",
            "typedef struct { const char *kind; int vr, slot; double value; } reference_default;",
            "static const reference_default REFERENCE_DEFAULTS[] = {", *(rows or ["    {\"\", 0, 0, 0.0},"]), "};",
            f"#define N_REFERENCE_DEFAULTS {len(rows)}", ""]


GUIDS = "@GUIDS@"  # where the header's GUIDs go (they are derived from the rest)


def _header_body(model: StandaloneModel, variables: list[CVariable], restricted: dict) -> str:
    """The generated header with GUIDS in place of the GUIDs."""
    by_type = {t: [v for v in variables if v.type == t] for t in TYPES}
    by_name = {v.name: v for v in variables}
    lines = [f"/* Generated for {model.file_name} by orchestrator/standalone/build.py from the declarations: do not "
             f"edit.", f"   After a change of the declarations: {REGENERATE} */",
             "#ifndef GENERATED_H", "#define GENERATED_H", "", "#include <math.h>", "",
             f"#define MODEL_IDENTIFIER {_c_string(model.identifier)}", GUIDS,
             f"#define STRING_SIZE {STRING_SIZE}",
             f"#define MAX_N2 {int(restricted['N2'].maximum) if 'N2' in restricted else MAX_N2}",
             f"#define N_VARIABLES {len(variables)}", ""]
    for t in TYPES:
        names = [v.slot for v in by_type[t]] + [f"N_{t.upper()}S"]
        lines.append(f"enum {{ {', '.join(names)} }};")
    lines += ["", "typedef struct {",
              "    double r[N_REALS + 1];          /* + 1: no array is empty */",
              "    int i[N_INTEGERS + 1];", "    int b[N_BOOLEANS + 1];", "    char s[N_STRINGS + 1][STRING_SIZE];",
              "    unsigned char given[N_VARIABLES];  /* by value reference: set by the host or the configuration */",
              "} values;", "", "static const variable_info VARIABLES[N_VARIABLES] = {"]
    for v in variables:
        lines.append(f"    {{{_c_string(v.name)}, {TYPES[v.type][1]}, {v.slot}, CAUSALITY_{v.causality.upper()}}},"
                     f"  /* vr {v.vr} */")
    lines += ["};", "", "static inline void start_values(values *v)", "{"]
    for v in variables:
        letter = TYPES[v.type][0]
        if v.type == "String":
            lines.append(f"    copy_string(v->s[{v.slot}], {_start(v)});")
        else:
            lines.append(f"    v->{letter}[{v.slot}] = {_start(v)};")
    lines += ["}", "", "/* The parameters' checks, in the order the Python construction runs them: 1 and the message",
              "   in out at the first that fails. */",
              "static inline int check_parameters(const values *v, message_buffer *out)", "{"]
    calls = [call for cls in model.settings for call in _checks(cls, "", by_name, restricted)]
    lines.append("    return " + "\n        || ".join(c for c in calls if c != "0") + ";")
    lines += ["}", ""]
    for name, method in FIXED_STEP_METHODS.items():
        lines.append(_tableau(f"TABLEAU_{name.upper()}", method))
    lines += _controller_constants() + _reference_defaults(model, by_name)
    lines += [f"static const char *const TABLEAU_NAMES[] = {{{', '.join(_c_string(n) for n in FIXED_STEP_METHODS)}}};",
              "static const rk_tableau *const TABLEAUS[] = "
              f"{{{', '.join(f'&TABLEAU_{n.upper()}' for n in FIXED_STEP_METHODS)}}};",
              f"#define N_TABLEAUS {len(FIXED_STEP_METHODS)}", "", "#endif", ""]
    return "\n".join(lines)


def _guid(root: Element, body: str) -> str:
    """A GUID from a model description (before its build's notes) and the header: stable from build to build, new
    when the variables or their C tables change."""
    digest = hashlib.sha256(tostring(root) + body.encode())
    return "{" + str(uuid.UUID(bytes=digest.digest()[:16], version=4)) + "}"


@dataclasses.dataclass
class Interface:
    """What a standalone FMU is from its declarations: each FMI version's model description and GUID, the
    generated header (both GUIDs in it: FMI_VERSION 3 picks the instantiation token)."""

    descriptions: dict  # FMI version -> Element, without the GUID
    guids: dict  # FMI version -> GUID
    header: str


def interface(model: StandaloneModel) -> Interface:
    slave = model.slave()
    variables = _variables(slave)
    restricted, texts = {}, {}
    for cls in model.settings:
        for p in declarations.parameters(cls):
            if p.name in RESTRICTED:
                restricted[p.name] = _restricted_declaration(p.name, p.declared)
                texts[p.name] = p.description
    descriptions = {2: _model_description(slave, restricted, texts)}
    descriptions[3] = fmi3_description(_model_description(slave, restricted, texts))
    body = _header_body(model, variables, restricted)
    guids = {version: _guid(root, body) for version, root in descriptions.items()}
    defines = ["/* The GUID: FMI 2.0's guid, or with FMI_VERSION 3 the FMI 3.0 instantiationToken */",
               "#if defined(FMI_VERSION) && FMI_VERSION == 3", f"#define MODEL_GUID {_c_string(guids[3])}", "#else",
               f"#define MODEL_GUID {_c_string(guids[2])}", "#endif"]
    return Interface(descriptions, guids, body.replace(GUIDS, "\n".join(defines)))


def generated_header(model: StandaloneModel) -> str:
    """The C header generated.h of a standalone FMU, as committed in GENERATED_DIR."""
    return interface(model).header


def write_headers(folder: Path = GENERATED_DIR) -> list[Path]:
    """Every standalone FMU's generated.h into folder / <model identifier> (REGENERATE)."""
    written = []
    for model in MODELS:
        path = folder / model.identifier / "generated.h"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(generated_header(model))
        written.append(path)
    return written


# -- building ------------------------------------------------------------------------------------------------


def _binaries(glue: Glue, windows: bool, notes: list[str]) -> dict:
    """platform -> (compiler, Platform) of the glue's platforms: linux64 always, the others where their cross
    compiler is installed (else a note)."""
    system = toolchain.find_compiler()
    if system is None:
        raise StandaloneBuildError("no C compiler (cc, gcc or $CC): the standalone FMUs cannot be built")
    binaries = {}
    for name, folder in glue.platforms.items():
        platform = PLATFORMS[name]
        if platform.compiler is None:
            binaries[name] = (system, platform)
        elif windows or name != "win64":
            compiler = toolchain.cross_compiler(platform.compiler)
            if compiler:
                binaries[name] = (compiler, platform)
            else:
                notes.append(f"{folder} not built: {platform.compiler} not found (Debian: apt-get install "
                             f"{platform.install})")
    return binaries


def source_files(model: StandaloneModel, glue: Glue) -> tuple[list[Path], list[Path]]:
    """(the compile units, every file of native/ they include, generated.h aside) of one FMU."""
    units = toolchain.sources(glue.sources) + model.sources
    graph = toolchain.include_graph()
    included, pending = [], [unit.name for unit in units]
    while pending:
        for name in graph.get(pending.pop(0), ()):
            if name not in included and (SOURCE_DIR / name).is_file():
                included.append(name)
                pending.append(name)
    return units, [SOURCE_DIR / name for name in sorted(included)]


def _build_description(model: StandaloneModel, units: list[Path]) -> str:
    """FMI 3.0's sources/buildDescription.xml: the compile units, C99, FMI_VERSION 3."""
    root = Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    configuration = SubElement(root, "BuildConfiguration", {"modelIdentifier": model.identifier})
    files = SubElement(configuration, "SourceFileSet", {"language": "C99"})
    for unit in units:
        SubElement(files, "SourceFile", {"name": unit.name})
    SubElement(files, "PreprocessorDefinition", {"name": "FMI_VERSION", "value": "3"})
    SubElement(configuration, "Library", {"name": "m"})
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="unicode")


def _write_fmu(fmu: Path, description: Element, binaries: dict, sources: dict) -> None:
    """The FMU archive, written whole or not at all: binaries and sources are archive name -> file or text."""
    partial = fmu.with_name(fmu.name + ".partial")
    try:
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("modelDescription.xml", '<?xml version="1.0" encoding="UTF-8"?>\n'
                             + tostring(description, encoding="unicode"))
            for name, path in binaries.items():
                archive.write(path, name)
            for name, content in sources.items():
                archive.writestr(name, content)
        partial.replace(fmu)
    finally:
        partial.unlink(missing_ok=True)


def build_model(model: StandaloneModel, out_dir: Path, notes: list[str], windows: bool = True,
                fmi_version: int = 2, sources: bool = True, extra_flags: tuple = ()) -> Path:
    """One standalone FMU of FMI version 2 or 3 into out_dir (written whole or not at all); sources: with its C
    in sources/ (a source FMU too: FMI 2.0 <SourceFiles>, FMI 3.0 sources/buildDescription.xml); extra_flags go to
    the linux64 compiler after the others (the tests' sanitized and state-layout builds)."""
    glue, made = GLUES[fmi_version], interface(model)
    binaries = _binaries(glue, windows, notes)
    root, guid_name = made.descriptions[fmi_version], "guid" if fmi_version == 2 else "instantiationToken"
    root.set(guid_name, made.guids[fmi_version])
    root.attrib = {k: root.attrib[k] for k in ("fmiVersion", "modelName", guid_name, *root.attrib) if k in root.attrib}
    root.set("description", f"{root.get('description')} Standalone build (C only, no Python): binaries for "
                            f"{', '.join(glue.platforms[p] for p in binaries)}"
                            f"{'; its C in sources/' if sources else ''}.")
    units, included = source_files(model, glue)
    if sources and fmi_version == 2:
        files = SubElement(_child(root, "CoSimulation"), "SourceFiles")
        for unit in units:
            SubElement(files, "File", {"name": unit.name})
    archived = {}
    if sources:
        archived = {f"sources/{path.name}": path.read_text() for path in units + included}
        archived["sources/generated.h"] = made.header
        if fmi_version == 3:
            archived["sources/buildDescription.xml"] = _build_description(model, units)
    with tempfile.TemporaryDirectory(prefix="twolink_standalone_") as scratch_name:
        scratch = Path(scratch_name)
        (scratch / "generated.h").write_text(made.header)
        built = {}
        for name, (compiler, platform) in binaries.items():
            target = scratch / name / (model.identifier + platform.suffix)
            target.parent.mkdir()
            includes = [f"-I{scratch}", f"-I{SOURCE_DIR}", f"-I{FMI_HEADERS_DIR}", f"-DFMI_VERSION={fmi_version}"]
            extra = extra_flags if name == "linux64" else ()
            toolchain.compile_library(compiler, units, target, [*platform.flags, *includes, *extra],
                                      lists=("FMU_FLAGS",))
            built[f"binaries/{glue.platforms[name]}/{target.name}"] = target
        _write_fmu(out_dir / model.file_name, root, built, archived)
    return out_dir / model.file_name


def build_standalone_fmus(out_dir: Path, fmi_version: int = 2, sources: bool = True) -> tuple[list[Path], list[str]]:
    """Both standalone FMUs of FMI version 2 or 3 into out_dir: (their paths, notes such as a platform not built)."""
    if fmi_version not in GLUES:
        raise StandaloneBuildError(f"FMI version {fmi_version}: the standalone FMUs are built for FMI "
                                   f"{' or '.join(map(str, GLUES))}")
    out_dir.mkdir(parents=True, exist_ok=True)
    notes: list[str] = []
    try:
        built = [build_model(model, out_dir, notes, fmi_version=fmi_version, sources=sources) for model in MODELS]
    except NativeBuildError as error:
        raise StandaloneBuildError(str(error)) from None
    return built, sorted(set(notes))


def build_floor_fmus(out_dir: Path) -> Path:
    """Two do-nothing C FMUs (floor_model.c) with the standalone FMUs' variables, linux64 only: the bench's floor."""
    out_dir.mkdir(parents=True, exist_ok=True)
    for model in MODELS:
        build_model(dataclasses.replace(model, layer=FLOOR_SOURCE), out_dir, [], windows=False, sources=False)
    return out_dir


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m orchestrator.standalone.build",
                                     description="Write the standalone FMUs' generated headers into native/generated/ "
                                                 "(commit them: native/CMakeLists.txt builds from them).")
    parser.add_argument("--write-headers", action="store_true", required=True)
    parser.parse_args(argv)
    for path in write_headers():
        print(f"wrote {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
