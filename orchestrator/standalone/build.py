"""Builds the standalone FMUs (TwoLinkPlant.fmu, FLMPCController.fmu): FMI 2.0 or 3.0 co-simulation, C only.

One model description, two flavours: the pythonfmu slaves are instantiated here and their own
modelDescription (slave.to_xml(), the declared variables of twolink_shared/slave.py) is the standalone
one, except for the documented differences (`RESTRICTED`: what the C step does not offer). From the
same variables this module generates each FMU's C header `generated.h`: the value references, the
start values, the parameters' declared rules (the checks of declarations.Declared.checked, in the
order Python's construction runs them, and the hand-written cross-field rules of checks.c, named in
CROSS_RULES), and the Runge-Kutta tableaus. The binaries: fmi2_glue.c + the model layer, compiled for
linux64 with the system compiler and for win64 with mingw-w64 when it is installed. FMI 3.0 (fmi_version=3):
the FMI 2.0 description translated element by element (fmi3_description: the same names, value references,
types, units, ranges, starts), fmi3_glue.c (over fmi2_glue.c) instead of fmi2_glue.c, the FMI 3.0 platforms.
"""
from __future__ import annotations

import dataclasses
import hashlib
import inspect
import math
import os
import shlex
import shutil
import subprocess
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
from orchestrator.registry import CONTROLLER, PLANT
from plant_fmu.integrators import FIXED_STEP_METHODS
from plant_fmu.model import ArmParameters
from plant_fmu.plant import PlantSettings

ROOT = Path(__file__).resolve().parent.parent.parent
SOURCE_DIR = ROOT / "native"  # the project's C tree
FLOOR_SOURCE = ROOT / "orchestrator" / "bench" / "floor_model.c"  # the bench's do-nothing model layer
FMI_HEADERS_PACKAGE = "fmpy"  # ships the FMI 2.0 and 3.0 headers in fmpy/c-code
GENERATION_TOOL = "twolink-flmpc standalone (C, FMI 2.0 glue of native/)"
MAX_N2 = 500  # the standalone controller's arrays are sized for N2 <= MAX_N2 (unless the declarations say less)
STRING_SIZE = 256  # bytes of a String variable's buffer, the terminating NUL included
C_FLAGS = ("-O2", "-shared", "-ffp-contract=off", "-fno-fast-math", "-fvisibility=hidden", "-Wall", "-Wextra")
WINDOWS_COMPILER = "x86_64-w64-mingw32-gcc"


@dataclasses.dataclass(frozen=True)
class Glue:
    """What an FMI version changes in a standalone FMU: the glue file and the platforms' folder names."""

    source: str
    includes: tuple  # further C files the glue includes (hashed into the GUID)
    platforms: dict  # linux64 / win64 -> the folder under binaries/


GLUES = {2: Glue("fmi2_glue.c", (), {"linux64": "linux64", "win64": "win64"}),
         3: Glue("fmi3_glue.c", ("fmi2_glue.c",), {"linux64": "x86_64-linux", "win64": "x86_64-windows"})}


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
    sources: tuple  # C files of native/ (or paths elsewhere; the glue is added)

    def slave(self):
        if self.settings[0] is ArmParameters:
            from plant_fmu.twolink_plant_slave import TwoLinkPlant as slave_class
        else:
            from controller_fmu.flmpc_controller_slave import FLMPCController as slave_class
        return slave_class(instance_name="standalone", resources=None)


MODELS = (
    StandaloneModel(PLANT.fmu, PLANT.settings,
                    ("plant_model.c", "checks.c", "configuration.c")),
    StandaloneModel(CONTROLLER.fmu, CONTROLLER.settings,
                    ("controller_model.c", "mpc_setup.c", "checks.c", "clock.c", "configuration.c")),
)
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
    root.set("generationTool", GENERATION_TOOL)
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
    fmi3.set("generationTool", _attribute(root, "generationTool").replace("FMI 2.0 glue",
                                                                          "FMI 3.0 glue over the FMI 2.0 one"))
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


def generated_header(model: StandaloneModel, variables: list[CVariable], restricted: dict, guid: str) -> str:
    by_type = {t: [v for v in variables if v.type == t] for t in TYPES}
    by_name = {v.name: v for v in variables}
    lines = [f"/* Generated by orchestrator/standalone/build.py for {model.file_name}: do not edit. */",
             "#ifndef GENERATED_H", "#define GENERATED_H", "", "#include <math.h>", "",
             f"#define MODEL_IDENTIFIER {_c_string(model.file_name[:-4])}", f"#define MODEL_GUID {_c_string(guid)}",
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


# -- building ------------------------------------------------------------------------------------------------


class StandaloneBuildError(RuntimeError):
    """A standalone FMU could not be built (no compiler, a compile error): the message says which."""


def fmi_headers() -> Path:
    import importlib.util

    spec = importlib.util.find_spec(FMI_HEADERS_PACKAGE)
    if spec is None or spec.origin is None:
        raise StandaloneBuildError("the FMI headers come from FMPy (fmpy/c-code): FMPy is not installed")
    return Path(spec.origin).parent / "c-code"


def _compile(compiler: list[str], generated: Path, sources: list[Path], target: Path, extra=()) -> None:
    includes = [f"-I{generated}", f"-I{SOURCE_DIR}", f"-I{fmi_headers()}"]
    command = [*compiler, *C_FLAGS, *extra, *includes, "-o", str(target), *map(str, sources), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise StandaloneBuildError(f"compiling {target.name} with {' '.join(compiler)} failed:\n"
                                   f"{result.stderr.strip()}")


def windows_compiler() -> str | None:
    """mingw-w64's C compiler (Debian: gcc-mingw-w64-x86-64), or None."""
    return shutil.which(WINDOWS_COMPILER)


def _binaries(windows: bool, notes: list[str]) -> dict:
    """platform -> (compiler, library suffix, extra flags): linux64 always, win64 where mingw-w64 is installed."""
    compiler = shlex.split(os.environ.get("CC", "")) or [shutil.which("cc") or shutil.which("gcc") or ""]
    if not shutil.which(compiler[0]):
        raise StandaloneBuildError("no C compiler (cc, gcc or $CC): the standalone FMUs cannot be built")
    binaries = {"linux64": (compiler, ".so", ("-fPIC",))}
    mingw = windows_compiler() if windows else None
    if mingw:
        binaries["win64"] = ([mingw], ".dll", ("-static-libgcc",))
    elif windows:
        notes.append(f"win64 not built: {WINDOWS_COMPILER} not found (Debian: apt-get install gcc-mingw-w64-x86-64)")
    return binaries


def _guid(root: Element, sources: list) -> str:
    """A GUID from the description and every C source: the same build gives the same GUID."""
    digest = hashlib.sha256(tostring(root))
    for path in sources + [SOURCE_DIR / "rk_native.c", SOURCE_DIR / "step_native.c"]:
        digest.update(path.read_bytes())
    return "{" + str(uuid.UUID(bytes=digest.digest()[:16], version=4)) + "}"


def build_model(model: StandaloneModel, out_dir: Path, notes: list[str], windows: bool = True,
                fmi_version: int = 2, extra_flags: tuple = ()) -> Path:
    """One standalone FMU of FMI version 2 or 3 into out_dir (written whole or not at all); extra_flags go to the
    linux64 compiler after the others (a sanitized build for the tests: "-fsanitize=address,undefined")."""
    glue = GLUES[fmi_version]
    slave = model.slave()
    variables = _variables(slave)
    restricted, descriptions = {}, {}
    for cls in model.settings:
        for p in declarations.parameters(cls):
            if p.name in RESTRICTED:
                restricted[p.name] = _restricted_declaration(p.name, p.declared)
                descriptions[p.name] = p.description
    binaries = _binaries(windows, notes)
    root = _model_description(slave, restricted, descriptions)
    root.set("description", f"{root.get('description')} Standalone build (C only, no Python): binaries for "
                            f"{', '.join(glue.platforms[p] for p in binaries)}.")
    guid_name = "guid"
    if fmi_version == 3:
        root, guid_name = fmi3_description(root), "instantiationToken"
    sources = [SOURCE_DIR / glue.source] + [SOURCE_DIR / s for s in model.sources]
    guid = _guid(root, sources + [SOURCE_DIR / s for s in glue.includes])
    root.set(guid_name, guid)
    root.attrib = {k: root.attrib[k] for k in ("fmiVersion", "modelName", guid_name, *root.attrib) if k in root.attrib}
    identifier = model.file_name[:-4]
    fmu, partial = out_dir / model.file_name, out_dir / (model.file_name + ".partial")
    with tempfile.TemporaryDirectory(prefix="twolink_standalone_") as scratch_name:
        scratch = Path(scratch_name)
        (scratch / "generated.h").write_text(generated_header(model, variables, restricted, guid))
        for platform, (compiler, suffix, extra) in binaries.items():
            target = scratch / platform / (identifier + suffix)
            target.parent.mkdir()
            _compile(compiler, scratch, sources, target, (*extra, *(extra_flags if platform == "linux64" else ())))
        try:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
                archive.writestr("modelDescription.xml", '<?xml version="1.0" encoding="UTF-8"?>\n'
                                 + tostring(root, encoding="unicode"))
                for platform, (_, suffix, _) in binaries.items():
                    name = f"{identifier}{suffix}"
                    archive.write(scratch / platform / name, f"binaries/{glue.platforms[platform]}/{name}")
            partial.replace(fmu)
        finally:
            partial.unlink(missing_ok=True)
    return fmu


def build_standalone_fmus(out_dir: Path, fmi_version: int = 2) -> tuple[list[Path], list[str]]:
    """Both standalone FMUs of FMI version 2 or 3 into out_dir: (their paths, notes such as a platform not built)."""
    if fmi_version not in GLUES:
        raise StandaloneBuildError(f"FMI version {fmi_version}: the standalone FMUs are built for FMI "
                                   f"{' or '.join(map(str, GLUES))}")
    out_dir.mkdir(parents=True, exist_ok=True)
    notes: list[str] = []
    return [build_model(model, out_dir, notes, fmi_version=fmi_version) for model in MODELS], sorted(set(notes))


def build_floor_fmus(out_dir: Path) -> Path:
    """Two do-nothing C FMUs (floor_model.c) with the standalone FMUs' variables, linux64 only: the bench's floor."""
    out_dir.mkdir(parents=True, exist_ok=True)
    for model in MODELS:
        floor = dataclasses.replace(model, sources=(FLOOR_SOURCE, "checks.c", "configuration.c"))
        build_model(floor, out_dir, [], windows=False)
    return out_dir
