"""Sphinx configuration of the manual: `make docs` builds it into build/docs/, failing on any warning.

The CLI page and the FMUs' variables are generated at build time from the code (_ext/generated.py).
"""
import dataclasses
import sys
from pathlib import Path

from sphinx.util import logging

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))
sys.path.insert(0, str(HERE / "_ext"))

project = "twolink-flmpc"
extensions = ["sphinx.ext.autodoc", "numpydoc", "myst_parser", "generated"]
exclude_patterns = ["_build", "_ext"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
myst_heading_anchors = 3
html_theme = "alabaster"
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # numpydoc's sections say the types
nitpicky = True  # a reference to a name that is not documented is a warning (an error with -W)
# Names of other libraries, which this offline build cannot link (no intersphinx inventories).
nitpick_ignore_regex = [("py:class", r"(pandas|pathlib|numpy|np|pd)\..*"),
                        ("py:class", r"(str|int|float|bool|dict|list|tuple|sequence|mapping|array_like|value)"),
                        ("py:class", r"(optional|of|to|or|shape|None|floats|\d+)"), ("py:class", r".*\(.*|.*\)")]
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
# Every documented object must have a docstring (missing_docstring below) that documents its parameters
# (PR01, PR02); but the methods of the system description and master, and the enum, say them in prose.
numpydoc_validation_checks = {"PR01", "PR02"}
numpydoc_validation_exclude = {r"\.__\w+__$", r"\._\w+$", r"^orchestrator\.System(Description)?\.\w+$",
                               r"^controller_fmu\.Status$"}


def declared_parameters(app, what, name, obj, options, lines):
    """A settings dataclass's Parameters section from its declarations (twolink_shared/declarations.py): one
    source for both. A dataclass with no declarations documents its fields in its own Parameters section."""
    if what != "class" or not dataclasses.is_dataclass(obj) or any(line.strip() == "Parameters" for line in lines):
        return
    section = ["", "Parameters", "----------"]
    for field in dataclasses.fields(obj):
        if "nested" in field.metadata:
            cls, prefix, _ = field.metadata["nested"]
            section += [f"{field.name} : {cls.__name__}", f"    Its parameters under ``{prefix}``."]
            continue
        if "declared" not in field.metadata:
            logging.getLogger(__name__).warning(f"{name}.{field.name}: a field neither declared nor documented "
                                                f"in a Parameters section")
            continue
        declared = field.metadata["declared"]
        kind = f"pair of {declared.kind.__name__}" if declared.pair else declared.kind.__name__
        unit = f" [{declared.unit}]" if declared.unit else ""
        allowed = declared.range_text()
        fmi = declared.fmi_name or field.name
        section += [f"{field.name} : {kind}",
                    f"    {declared.description.format(i='i')}{unit}; default ``{field.default!r}``"
                    f"{'; ' + allowed if allowed else ''}. FMU parameter "
                    f"{f'``{fmi}[1]``, ``{fmi}[2]``' if declared.pair else f'``{fmi}``'}."]
    examples = next((i for i, line in enumerate(lines) if line.strip() == "Examples"), len(lines))
    lines[examples:examples] = section + [""]


def missing_docstring(app, what, name, obj, options, lines):
    """A documented object without a docstring is a warning (an error under -W)."""
    if not any(line.strip() for line in lines):
        logging.getLogger(__name__).warning(f"{name}: a public {what} without a docstring")


def setup(app):
    app.connect("autodoc-process-docstring", missing_docstring, priority=300)
    app.connect("autodoc-process-docstring", declared_parameters, priority=400)  # before numpydoc's 500
