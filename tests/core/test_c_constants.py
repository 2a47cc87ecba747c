"""The C steps' tolerances, limits and codes are the Python constants they transcribe.

Each `#define NAME VALUE /* module.NAME */` of native/step_native.c and native/rk_native.c names the
Python constant it mirrors (a module of the Python package the C follows); a #define of a plain number must name one. The enums
of techniques, mappings, reference kinds and failures are controller_fmu/native.py's codes and
core.COMPILED_FAILURES.
"""
import importlib
import re
from pathlib import Path

import pytest

from controller_fmu import core
from controller_fmu import native as controller_native

ROOT = Path(__file__).parents[2]
# Each C file of native/ and the Python package whose modules its comments name.
C_FILES = {"native/step_native.c": "controller_fmu", "native/rk_native.c": "plant_fmu"}
DEFINE = re.compile(r"^#define\s+(\w+)\s+(.+?)\s*(?:/\*\s*(?:(\w+)\.(\w+))?.*?\*/)?\s*$", re.MULTILINE)
NUMBER = re.compile(r"^[\d\s.eE+\-*/()]+$")  # a value without other macros
ENUM = re.compile(r"enum\s+(\w+)\s*\{([^}]*)\}")


def define_mismatches(text: str, package: str) -> list[str]:
    """What does not match in the #defines of the C `text` of `package`: one line each."""
    problems = []
    for name, value, module, constant in DEFINE.findall(text):
        if not NUMBER.match(value):
            continue  # derived from other macros (MAX_N = 2 * MAX_MOVES)
        if not module:
            problems.append(f"#define {name} {value}: names no Python constant (/* module.NAME */)")
            continue
        expected = getattr(importlib.import_module(f"{package}.{module}"), constant)
        if eval(value, {"__builtins__": {}}) != expected:  # digits and operators only (NUMBER)
            problems.append(f"#define {name} {value}: {package}.{module}.{constant} is {expected!r}")
    return problems


def enums(text: str) -> dict[str, dict[str, int]]:
    """{enum name: {member: value}} of the C `text` (implicit values counted as C does)."""
    found = {}
    for name, body in ENUM.findall(text):
        members, value = {}, -1
        for item in filter(None, (part.strip() for part in body.split(","))):
            member, _, given = (piece.strip() for piece in item.partition("="))
            value = int(given) if given else value + 1
            members[member] = value
        found[name] = members
    return found


@pytest.mark.parametrize("path", C_FILES)
def test_every_define_is_its_python_constant(path):
    text = (ROOT / path).read_text()
    assert DEFINE.findall(text)
    assert define_mismatches(text, C_FILES[path]) == []


def test_a_planted_mismatch_is_found():
    text = (ROOT / "native/step_native.c").read_text().replace("#define FEASIBILITY_TOL 1e-9", "#define FEASIBILITY_TOL 1e-8")
    assert define_mismatches(text, "controller_fmu") == [
        "#define FEASIBILITY_TOL 1e-8: controller_fmu.qp.FEASIBILITY_TOL is 1e-09"]
    unnamed = "#define MAX_TERMS 128\n"
    assert define_mismatches(unnamed, "plant_fmu") == ["#define MAX_TERMS 128: names no Python constant "
                                                       "(/* module.NAME */)"]


def test_the_enums_are_the_python_codes():
    found = enums((ROOT / "native/step_native.c").read_text())
    for enum, codes in (("technique", controller_native.TECHNIQUE_CODES), ("mapping", controller_native.MAPPING_CODES),
                        ("reference_kind", controller_native.REFERENCE_CODES)):
        assert {member.lower(): value for member, value in found[enum].items()} == codes, enum
    assert sorted(found["failure"].values()) == sorted(core.COMPILED_FAILURES)
