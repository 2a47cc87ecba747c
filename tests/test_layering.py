"""The layering of the packages, read from their import statements (every import, also inside functions).

The FMUs bundle plant_fmu, controller_fmu and twolink_shared: they import nothing of the orchestrator. The
physics and control core imports no FMI; the settings declarations nothing at all of the project. Inside the
orchestrator, the rooms import only rooms below them: cosim nothing of studies, bench or cli, nor of the registry (a
generic master: the studies and the API pass the models' checks in); ssp nothing of studies, bench or cli; studies
nothing of bench or cli. The command (cli/) imports nothing of the orchestrator but the API, the errors, the
defaults and itself: each command is one API call. No import cycle between modules anywhere.
The C tree (native/), read from its #include lines, printed: the FMI headers only in their glue, the glues' shared
instance layer only under them, the arm and the compiled steps on their own, no include cycle.
"""
import ast
from fnmatch import fnmatch
from pathlib import Path

import pytest

from orchestrator import toolchain
from orchestrator.registry import MODELS

ROOT = Path(__file__).parents[1]
PACKAGES = ("twolink_shared", "plant_fmu", "controller_fmu", "orchestrator")
FMI = ("pythonfmu", "fmpy", "twolink_shared.slave", "twolink_shared.variable")
SLAVES = tuple(model.slave for model in MODELS.values())
RULES = {  # module files (glob) -> modules (prefixes) they must not import
    "twolink_shared/declarations.py": FMI + ("plant_fmu", "controller_fmu", "orchestrator", "numpy", "scipy"),
    "twolink_shared/*.py": ("plant_fmu", "controller_fmu", "orchestrator", "fmpy"),
    "plant_fmu/*.py": ("controller_fmu", "orchestrator", "fmpy"),
    "controller_fmu/*.py": ("orchestrator", "fmpy"),
    "orchestrator/cosim/*.py": ("orchestrator.studies", "orchestrator.bench", "orchestrator.cli",
                                "orchestrator.ssp", "orchestrator.api", "orchestrator.registry"),
    "orchestrator/ssp/*.py": ("orchestrator.studies", "orchestrator.bench", "orchestrator.cli", "orchestrator.api"),
    "orchestrator/studies/*.py": ("orchestrator.bench", "orchestrator.cli", "orchestrator.api"),
    "orchestrator/studies/sweep/*.py": ("orchestrator.bench", "orchestrator.cli", "orchestrator.api"),
    "orchestrator/bench/*.py": ("orchestrator.cli", "orchestrator.api"),
}
# What the command may import of the orchestrator: its own modules, the API, the errors and the defaults.
CLI_ALLOWED = ("orchestrator.cli", "orchestrator.api", "orchestrator.errors", "orchestrator.defaults")
# The rooms as the README's "How the pieces fit" lists them: each imports only those before it.
ROOM_ORDER = ("twolink_shared", "plant_fmu", "controller_fmu", "orchestrator.defaults", "orchestrator.errors", "orchestrator.registry",
              "orchestrator.toolchain", "orchestrator.standalone", "orchestrator.build", "orchestrator.host_env",
              "orchestrator.cosim", "orchestrator.ssp", "orchestrator.studies", "orchestrator.bench", "orchestrator.api",
              "orchestrator.cli")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path) -> set[str]:
    """Every module `path` imports, by full name (`from a.b import c` gives a.b and a.b.c)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
            names |= {f"{node.module}.{alias.name}" for alias in node.names}
    return names


def project_files() -> list[Path]:
    return sorted(path for package in PACKAGES for path in (ROOT / package).rglob("*.py"))


def within(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


@pytest.mark.parametrize("pattern", RULES)
def test_layering(pattern):
    files = [path for path in project_files() if fnmatch(str(path.relative_to(ROOT)), pattern)]
    assert files, pattern
    for path in files:
        forbidden = sorted(m for m in imported_modules(path) for prefix in RULES[pattern] if within(m, prefix))
        assert not forbidden, f"{path.relative_to(ROOT)} imports {forbidden}"


def test_the_slaves_are_the_only_modules_of_the_models_that_import_fmi():
    for path in project_files():
        relative = str(path.relative_to(ROOT))
        if relative.startswith(("plant_fmu/", "controller_fmu/")):
            imports_fmi = any(within(m, prefix) for m in imported_modules(path) for prefix in FMI)
            assert imports_fmi == (relative in SLAVES), relative


def project_dependencies(path: Path, modules) -> set[str]:
    """The project's modules `path` needs: for `from package import submodule`, the submodule alone (its
    package's __init__ may be the one importing `path`, which Python allows)."""
    needed = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            needed |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            submodules = {f"{node.module}.{alias.name}" for alias in node.names} & set(modules)
            needed |= submodules if len(submodules) == len(node.names) else {node.module} | submodules
    return needed & set(modules)


def cli_violations(paths) -> list[str]:
    """'FILE imports MODULE' for each import of the orchestrator outside CLI_ALLOWED (`orchestrator` alone, the
    package of them all, is allowed: `from orchestrator import api`)."""
    return [f"{path.name} imports {m}" for path in paths for m in sorted(imported_modules(path))
            if within(m, "orchestrator") and m != "orchestrator" and not any(within(m, a) for a in CLI_ALLOWED)]


def test_the_command_imports_only_the_api_the_errors_and_the_defaults():
    files = sorted((ROOT / "orchestrator" / "cli").glob("*.py"))
    assert len(files) >= 8
    assert cli_violations(files) == []


def test_a_command_importing_past_the_api_is_caught(tmp_path):
    planted = tmp_path / "simulate.py"
    planted.write_text("from orchestrator import api\n\ndef cmd(args):\n"
                       "    from orchestrator.studies.scenario import closed_loop_system\n"
                       "    from orchestrator.api.runs import simulate\n")
    assert cli_violations([planted]) == ["simulate.py imports orchestrator.studies.scenario",
                                         "simulate.py imports orchestrator.studies.scenario.closed_loop_system"]


def test_no_import_cycle():
    modules = {module_name(path): path for path in project_files()}
    graph = {name: project_dependencies(path, modules) - {name} for name, path in modules.items()}
    done: set[str] = set()

    def visit(name, stack):
        if name in stack:
            raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(name):] + [name]))
        if name not in done:
            for other in sorted(graph[name]):
                visit(other, stack + [name])
            done.add(name)

    for name in sorted(graph):
        visit(name, [])


def test_the_rules_can_fail(tmp_path):
    """A planted forbidden import is seen (the parser reads imports inside functions too)."""
    path = tmp_path / "m.py"
    path.write_text("def f():\n    from orchestrator.cli.options import whole_number\n")
    assert "orchestrator.cli.options" in imported_modules(path)


def room(module: str) -> int | None:
    return next((i for i, prefix in enumerate(ROOM_ORDER) if within(module, prefix)), None)


def test_each_room_imports_only_the_rooms_before_it():
    upward = []
    for path in project_files():
        own = room(module_name(path))
        upward += [f"{module_name(path)} imports {m}" for m in sorted(imported_modules(path))
                   if own is not None and (room(m) or 0) > own]
    assert not upward


# -- the C tree: native/'s include graph --------------------------------------------------------------------------

FMI_HEADER = "fmi[23]*.h"
GLUES = {"fmi2_glue.c": "fmi2*.h", "fmi3_glue.c": "fmi3*.h"}
PHYSICS = ("arm_model.h", "rk_native.c", "step_native.c")  # the arm and the compiled steps, nothing of FMI or models
MODEL_LAYERS = ("plant_model.c", "controller_model.c", "rk_setup.c")  # the one-translation-unit model layers


def include_violations(graph: dict[str, list[str]]) -> list[str]:
    """What breaks the C tree's layering, one line each: each FMI header is included by its glue only; no file
    includes a glue, and instance.h (what the glues share) is included by the glues and instance.c only; the arm
    and the compiled steps include nothing but the arm's equations; a .c file is included by a model layer only;
    every included project file exists; no include cycle."""
    problems = []
    for file, included in graph.items():
        for name in included:
            if fnmatch(name, FMI_HEADER) and not (file in GLUES and fnmatch(name, GLUES[file])):
                problems.append(f"{file} includes the FMI header {name}")
            elif name in GLUES:
                problems.append(f"{file} includes the glue {name}")
            elif name == "instance.h" and file not in (*GLUES, "instance.c"):
                problems.append(f"{file} includes instance.h, the glues' shared layer")
            elif file in PHYSICS and name != "arm_model.h":
                problems.append(f"{file} (the arm, a compiled step) includes {name}")
            elif name.endswith(".c") and file not in MODEL_LAYERS:
                problems.append(f"{file} includes the C file {name}")
            elif not fnmatch(name, FMI_HEADER) and name != "generated.h" and name not in graph:
                problems.append(f"{file} includes {name}, which is not in native/")

    def visit(name, stack):
        if name in stack:
            problems.append("include cycle: " + " -> ".join(stack[stack.index(name):] + [name]))
            return
        for other in graph.get(name, ()):
            visit(other, stack + [name])

    for name in graph:
        visit(name, [])
    return problems


def test_the_c_trees_include_graph_keeps_its_layers(capsys):
    graph = toolchain.include_graph()
    with capsys.disabled():  # the graph, for the reader of the test log
        print("\nnative/'s include graph:\n" + "\n".join(f"  {file} -> {', '.join(included) or '-'}"
                                                        for file, included in graph.items()))
    assert {"arm_model.h", "fmi2_glue.c", "fmi3_glue.c", "instance.c", "model.h"} <= set(graph)
    assert graph["fmi3_glue.c"] == ["fmi3Functions.h", "instance.h"]
    assert include_violations(graph) == []


@pytest.mark.parametrize("file, planted", [("fmi3_glue.c", "fmi2_glue.c"), ("plant_model.c", "fmi2Functions.h"),
                                           ("step_native.c", "model.h"), ("checks.c", "instance.h"),
                                           ("model.h", "configuration.h")])
def test_a_planted_include_violation_is_seen(file, planted):
    graph = toolchain.include_graph()
    graph[file] = graph[file] + [planted]
    assert include_violations(graph), (file, planted)
