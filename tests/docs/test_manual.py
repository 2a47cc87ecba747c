"""The manual's generated pages (docs/reference/_ext/generated.py) say everything the code declares."""
import argparse
import dataclasses
import importlib.util
from pathlib import Path

import pytest

from orchestrator.cli.main import build_parser
from orchestrator.cosim.description import Component, SystemDescription
from orchestrator.registry import MODELS, declared_parameters

EXTENSION = Path(__file__).parents[2] / "docs" / "reference" / "_ext" / "generated.py"
START_TEXT = {float: float, int: int, bool: lambda text: text == "true", str: str}  # a modelDescription's start


@pytest.fixture(scope="module")
def generated():
    spec = importlib.util.spec_from_file_location("generated", EXTENSION)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def option_lines(lines):
    return [line.removeprefix(".. option:: ") for line in lines if line.startswith(".. option:: ")]


def commands(parser):
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def test_cli_page_lists_every_command_and_option(generated):
    parser = build_parser()
    page = generated.cli_lines(parser)
    titles = [line for line in page if line.startswith("``twolink ")]
    assert titles == [f"``twolink {name}``" for name in commands(parser)]
    for name, sub in commands(parser).items():
        section = page[page.index(f"``twolink {name}``"):]
        following = [line for line in section[1:] if line.startswith("``twolink ")]
        section = section[:section.index(following[0])] if following else section
        signatures = " ".join(option_lines(section))
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            for string in action.option_strings or [action.metavar or action.dest]:
                assert string in signatures, f"twolink {name} {string} is not on the CLI page"


def test_every_option_has_a_help_text():
    """The CLI page shows each option's help: an option without one is undocumented (make docs warns too)."""
    parser = build_parser()
    missing = [f"twolink {name} {action.option_strings[0] if action.option_strings else action.dest}"
               for name, sub in commands(parser).items() for action in sub._actions
               if not isinstance(action, argparse._HelpAction) and not (action.help or "").strip()]
    assert not missing, f"options without a help text: {', '.join(missing)}"


def test_an_option_without_help_is_warned_about(generated, caplog):
    parser = argparse.ArgumentParser(prog="twolink")
    sub = parser.add_subparsers().add_parser("run", help="run it")
    sub.add_argument("--undocumented")
    lines = generated.cli_lines(parser)
    assert ".. option:: --undocumented UNDOCUMENTED" in lines
    assert "twolink run --undocumented" in caplog.text


def test_option_text_says_choices_default_and_escapes_markup(generated):
    parser = argparse.ArgumentParser()
    action = parser.add_argument("--fmus", choices=("a", "b"), default="a", help="every fmus/*.fmu or name_")
    text = generated.option_text(parser, action)
    assert text == r"every fmus/\*.fmu or name\_ One of ``a``, ``b``. Default ``a``."
    pair = parser.add_argument("--q-start", nargs=2, metavar=("Q1", "Q2"))
    assert generated.option_signature(parser, pair) == "--q-start Q1 Q2"  # as --help shows it


@pytest.mark.parametrize("model", MODELS)
def test_fmu_page_lists_every_declared_parameter(generated, model):
    rows = {row["name"]: row for row in generated.fmu_variables(model)}
    page = "\n".join(generated.fmu_lines(model))
    for name, parameter in declared_parameters(model).items():
        row = rows[name]
        assert row["causality"] == "parameter" and row["description"].startswith(parameter.description), name
        assert START_TEXT[parameter.kind](row["start"]) == parameter.default, name
        assert f"   * - ``{name}``" in page
    assert sum(row["causality"] in ("input", "output") for row in rows.values()) >= 6
    for row in rows.values():
        assert f"   * - ``{row['name']}``" in page


@pytest.mark.parametrize("cls", [Component, SystemDescription])
def test_every_field_of_the_system_description_is_documented(cls):
    doc = cls.__doc__
    for field in dataclasses.fields(cls):
        assert f"\n    {field.name} : " in doc, f"{cls.__name__}.{field.name} has no description"
