"""The manual's generated pages: the CLI from its argparse parser, the FMUs' variables from the slaves.

Directives (each reads the code at build time, so the pages cannot drift from it):

- ``.. twolink-cli::`` every command of ``twolink`` (orchestrator.cli.main.build_parser) with every
  option: its names, metavar, choices, default and help text. An option without help is a warning
  (an error under ``make docs``' -W).
- ``.. twolink-fmu:: MODEL`` a table of every variable the FMU's modelDescription declares (name,
  causality, type, unit, start value (the default), range, description), from the pythonfmu slave's own ``to_xml``.
- ``.. twolink-module-doc:: MODULE`` a module docstring written as plain text (indented blocks are
  examples): the documented formats of the system description and the sweep SPEC.

`cli_lines`, `fmu_lines` and `module_doc_lines` return the reStructuredText; tests/docs/ checks them.
"""
from __future__ import annotations

import argparse
import importlib
import re
import tempfile

from docutils import nodes
from docutils.parsers.rst import directives
from docutils.statemachine import StringList
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles

LOGGER = logging.getLogger(__name__)
SLAVES = {"TwoLinkPlant": ("plant_fmu.twolink_plant_slave", "TwoLinkPlant"),
          "FLMPCController": ("controller_fmu.flmpc_controller_slave", "FLMPCController")}


def escaped(text: str) -> str:
    """`text` as literal reStructuredText prose: no emphasis, references or substitutions from it."""
    return re.sub(r"([\\*`|_])", r"\\\1", text)


def subcommands(parser: argparse.ArgumentParser) -> dict[str, tuple[argparse.ArgumentParser, str]]:
    """{command name: (its parser, its one-line help)} in the order `--help` lists them."""
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {choice.dest: choice.help for choice in action._choices_actions}
    return {name: (sub, helps.get(name) or "") for name, sub in action.choices.items()}


def documented_actions(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    """The options and positional arguments of a command, without -h/--help."""
    return [a for a in parser._actions if not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction))]


def option_signature(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    """`--stop-time STOP_TIME`, `--q-start Q1 Q2`, `--flag`, `fmus`: what the option directive shows, with
    the metavar `--help` shows."""
    if not action.option_strings:
        return action.metavar or action.dest
    if action.nargs == 0:
        return ", ".join(action.option_strings)
    metavar = parser._get_formatter()._format_args(action, action.dest.upper())
    return ", ".join(f"{name} {metavar}" for name in action.option_strings)


def option_text(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    """The help text (%(default)s expanded), then the choices and the default if the help does not say them."""
    help_text = parser._get_formatter()._expand_help(action) if action.help else ""
    extra = []
    if action.choices and not isinstance(action.choices, dict):
        extra.append(f"One of {', '.join(f'``{choice}``' for choice in action.choices)}.")
    if action.option_strings and action.nargs != 0 and action.default not in (None, [], argparse.SUPPRESS) \
            and "default" not in help_text:
        extra.append(f"Default ``{action.default}``.")
    if isinstance(action, argparse._AppendAction):
        extra.append("Repeatable.")
    return " ".join([escaped(help_text)] + extra).strip()


def cli_lines(parser: argparse.ArgumentParser) -> list[str]:
    """The CLI page's body: a section per command, an option directive per option."""
    lines = [escaped(parser.description or ""), "", ".. code-block:: text", "",
             *("   " + line for line in parser.format_usage().splitlines()), ""]
    for name, (sub, summary) in subcommands(parser).items():
        title = f"``twolink {name}``"
        lines += [title, "-" * len(title), "", escaped(summary[:1].upper() + summary[1:]) + ".", ""]
        if sub.description:
            lines += [escaped(sub.description), ""]
        lines += [".. code-block:: text", "", *("   " + line for line in sub.format_usage().splitlines()), "",
                  f".. program:: twolink {name}", ""]
        for action in documented_actions(sub):
            text = option_text(sub, action)
            if not action.help:
                LOGGER.warning(f"twolink {name} {option_signature(sub, action)}: an option without a help text")
            lines += [f".. option:: {option_signature(sub, action)}", "", f"   {text or '(no help text)'}", ""]
    return lines


def fmu_variables(model: str) -> list[dict]:
    """Every ScalarVariable of the model's modelDescription, as the slave writes it: a dict per variable."""
    module, cls = SLAVES[model]
    with tempfile.TemporaryDirectory() as resources:
        slave = getattr(importlib.import_module(module), cls)(instance_name=model, resources=resources,
                                                              visible=False)
        root = slave.to_xml()
    rows = []
    for element in root.find("ModelVariables"):
        typed = element[0]
        rows.append({"name": element.get("name"), "causality": element.get("causality"), "type": typed.tag,
                     "unit": typed.get("unit", ""), "start": typed.get("start", ""),
                     "min": typed.get("min"), "max": typed.get("max"),
                     "description": element.get("description", "")})
    return rows


def _range(row: dict) -> str:
    """The FMI min and max attributes: "min 0.0", "min 1 max 2", ""."""
    return " ".join(f"{bound} {row[bound]}" for bound in ("min", "max") if row[bound] is not None)


def fmu_lines(model: str) -> list[str]:
    """A list table of the model's variables, inputs and outputs first, then its parameters."""
    order = {"input": 0, "output": 1, "parameter": 2}
    rows = sorted(fmu_variables(model), key=lambda row: order.get(row["causality"], 3))
    header = ["name", "causality", "type", "unit", "start (default)", "range", "description"]
    lines = [".. list-table::", "   :header-rows: 1", "   :widths: 16 9 8 7 9 10 41", "",
             f"   * - {header[0]}", *(f"     - {title}" for title in header[1:])]
    for row in rows:
        cells = [f"``{row['name']}``", row["causality"], row["type"], row["unit"],
                 f"``{row['start']}``" if row["start"] else "", _range(row), escaped(row["description"])]
        lines += [f"   * - {cells[0]}", *(f"     - {cell}" for cell in cells[1:])]
    return lines + [""]


def module_doc_lines(module: str) -> list[str]:
    """A module docstring as reStructuredText: single backquotes literal, indented blocks literal blocks."""
    text = importlib.import_module(module).__doc__ or ""
    lines, in_block = [], False
    for line in text.splitlines():
        indented = line.startswith("    ")
        if indented and not in_block:
            lines += [".. code-block:: text", ""]
        in_block = indented or (in_block and not line.strip())
        lines.append(line if in_block else re.sub(r"(?<!`)`([^`]+)`(?!`)", r"``\1``", line))
    return lines


class _Generated(SphinxDirective):
    def lines(self) -> list[str]:
        raise NotImplementedError

    def run(self):
        node = nodes.section()  # a holder: its children (sections of the CLI page's commands among them) go in
        nested_parse_with_titles(self.state, StringList(self.lines(), source=self.name), node)
        return node.children


class CliDirective(_Generated):
    def lines(self):
        from orchestrator.cli.main import build_parser

        return cli_lines(build_parser())


class FmuDirective(_Generated):
    required_arguments = 1

    def lines(self):
        return fmu_lines(self.arguments[0])


class ModuleDocDirective(_Generated):
    required_arguments = 1
    option_spec = {"skip-first": directives.flag}

    def lines(self):
        lines = module_doc_lines(self.arguments[0])
        return lines[1:] if "skip-first" in self.options else lines


def setup(app):
    app.add_directive("twolink-cli", CliDirective)
    app.add_directive("twolink-fmu", FmuDirective)
    app.add_directive("twolink-module-doc", ModuleDocDirective)
    return {"parallel_read_safe": True}
