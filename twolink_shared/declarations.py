"""Settings declared once, the way a Modelica model declares its parameters: free of FMI.

A model's settings are a frozen dataclass whose fields are made with `setting(...)`
(type from the default, unit, description, range or choices, FMI name) or `nested(...)`
(another such dataclass under a name prefix, e.g. the controller's "arm."). Everything
else is derived from that one declaration:

- validation with one-line messages naming the FMI name (`check(self)` in `__post_init__`);
- the flat list of FMI scalar parameters (`parameters(cls)`: a pair field `tau_max` becomes
  `tau_max[1]`, `tau_max[2]`), which the FMU slaves register and the command line accepts;
- construction from FMI-named values (`build(cls, values)`), and back (`values(instance)`);
- text to value for the command line and sweep files (`Parameter.parse`).
"""
from __future__ import annotations

import dataclasses
import functools
import math
import reprlib
from dataclasses import dataclass
from typing import Any, Mapping

_SHOWN = reprlib.Repr()
_SHOWN.maxlist = _SHOWN.maxtuple = _SHOWN.maxdict = 8
_SHOWN.maxstring = _SHOWN.maxother = 80


def shown(value) -> str:
    """`value` as Python writes it, cut short where long (a list of 20,000 numbers shows its first 8): a message
    about it stays readable on one line."""
    return _SHOWN.repr(value)

__all__ = ["Declared", "Parameter", "setting", "nested", "check", "parameters", "build", "values", "parse_text"]

_KINDS = (bool, int, float, str)  # bool before int: a bool is an int


@dataclass(frozen=True)
class Declared:
    """The declaration of one setting (field metadata)."""

    kind: type                  # bool, int, float or str; of each element for a pair
    description: str            # "{i}" is the joint number for a pair
    unit: str | None = None
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    choices: tuple | None = None
    fmi_name: str | None = None  # when it differs from the field's name (e.g. "lambda" for lam)
    pair: bool = False          # a (joint 1, joint 2) pair: FMI scalars name[1], name[2]

    def range_text(self) -> str:
        """The allowed values, as the messages say them ("" if any value of the type)."""
        if self.choices is not None:
            return f"one of {', '.join(map(str, self.choices))}"
        parts = []
        if self.minimum is not None:
            parts.append(f"{'>' if self.exclusive_minimum else '>='} {self.minimum:g}")
        if self.maximum is not None:
            parts.append(f"<= {self.maximum:g}")
        return " and ".join(parts)

    def checked(self, name: str, value):
        """`value` converted to the declared kind (int -> float), or ValueError naming `name`."""
        kind = self.kind
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if type(value) is not kind:
            raise ValueError(f"{name} = {shown(value)}: must be {_KIND_TEXT[kind]}")
        if isinstance(value, float) and not math.isfinite(value):  # type(value) is kind: kind is float
            raise ValueError(f"{name} = {shown(value)}: must be a finite number")
        if not self._in_range(value):
            raise ValueError(f"{name} = {shown(value)}: must be {self.range_text()}")
        return value

    def _in_range(self, value) -> bool:
        if self.choices is not None:
            return value in self.choices
        if self.minimum is not None and not (value > self.minimum if self.exclusive_minimum
                                             else value >= self.minimum):
            return False
        return self.maximum is None or value <= self.maximum


_KIND_TEXT = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}


def setting(default, description: str, unit: str | None = None, *, minimum=None, maximum=None,
            exclusive_minimum: bool = False, choices=None, fmi_name: str | None = None):
    """A declared dataclass field; a tuple default makes a (joint 1, joint 2) pair."""
    pair = isinstance(default, tuple)
    kind = type(default[0] if pair else default)
    if kind not in _KINDS:
        raise TypeError(f"setting default {default!r}: must be a bool, int, float or str (or a pair)")
    declared = Declared(kind, description, unit, minimum, maximum, exclusive_minimum,
                        tuple(choices) if choices is not None else None, fmi_name, pair)
    return dataclasses.field(default=default, metadata={"declared": declared})


def nested(cls, prefix: str, description: str):
    """A field holding another declared dataclass, its FMI names under `prefix` (e.g. "arm.")."""
    return dataclasses.field(default=cls(), metadata={"nested": (cls, prefix, description)})


@dataclass(frozen=True)
class Parameter:
    """One FMI scalar parameter derived from a declaration."""

    name: str            # the FMI name, e.g. "lambda", "tau_max[2]", "arm.m1"
    path: tuple          # field names from the root dataclass, e.g. ("arm", "m1")
    index: int | None    # 0 or 1 for an element of a pair
    declared: Declared
    default: Any
    description: str     # with the nesting's prefix text and the joint number filled in

    @property
    def kind(self) -> type:
        return self.declared.kind

    @property
    def unit(self) -> str | None:
        return self.declared.unit

    def parse(self, text: str):
        """The value of `text` (from a command line or a file) for this parameter; ValueError naming it."""
        kind = self.declared.kind
        try:
            value = parse_text(kind, text)
        except ValueError:
            raise ValueError(f"{self.name} = {shown(text)}: must be {_KIND_TEXT[kind]}") from None
        return self.declared.checked(self.name, value)


_BOOLEANS = {"true": True, "false": False, "1": True, "0": False}


def parse_text(kind: type, text: str):
    """`text` as a value of `kind` (bool, int, float or str); a bool is true/false or 1/0, in any case. ValueError
    if it is none."""
    if kind is bool:
        if text.strip().lower() not in _BOOLEANS:
            raise ValueError(f"{text!r}: not true or false")
        return _BOOLEANS[text.strip().lower()]
    return text if kind is str else kind(text)


def check(instance) -> None:
    """Validate every declared field of a frozen dataclass instance in place (conversions included)."""
    for field in dataclasses.fields(instance):
        value = getattr(instance, field.name)
        if "nested" in field.metadata:
            cls = field.metadata["nested"][0]
            if not isinstance(value, cls):
                raise ValueError(f"{field.name} = {shown(value)}: must be an {cls.__name__}")
            continue
        declared: Declared = field.metadata["declared"]
        name = declared.fmi_name or field.name
        if declared.pair:
            if not isinstance(value, (tuple, list)) or len(value) != 2:
                raise ValueError(f"{name} = {shown(value)}: must be two values (joint 1, joint 2)")
            value = tuple(declared.checked(f"{name}[{i}]", v) for i, v in enumerate(value, start=1))
        else:
            value = declared.checked(name, value)
        object.__setattr__(instance, field.name, value)


@functools.cache  # a class's declarations are fixed: derived once (a sweep describes every point: 0.4 ms a point)
def parameters(cls, prefix: str = "", describe: str = "", path: tuple = ()) -> tuple[Parameter, ...]:
    """The FMI scalar parameters of a declared dataclass, in declaration order (a tuple of frozen Parameters)."""
    result: list[Parameter] = []
    for field in dataclasses.fields(cls):
        if "nested" in field.metadata:
            inner, inner_prefix, text = field.metadata["nested"]
            result += parameters(inner, prefix + inner_prefix, describe + text, path + (field.name,))
            continue
        declared: Declared = field.metadata["declared"]
        name = prefix + (declared.fmi_name or field.name)
        if declared.pair:
            pair: Any = field.default  # a declared pair's default is a tuple
            result += [Parameter(f"{name}[{i}]", path + (field.name,), i - 1, declared, pair[i - 1],
                                 describe + declared.description.format(i=i)) for i in (1, 2)]
        else:
            result.append(Parameter(name, path + (field.name,), None, declared, field.default,
                                    describe + declared.description))
    return tuple(result)


def build(cls, given: Mapping[str, Any], prefix: str = ""):
    """An instance of `cls` from values by FMI name (the others at their defaults); validated.

    Unknown names are a ValueError naming the first one.
    """
    declared = {p.name: p for p in parameters(cls, prefix)}
    unknown = [name for name in given if name not in declared]
    if unknown:
        raise ValueError(f"{unknown[0]}: no such parameter")
    return _build(cls, given, prefix)


def _build(cls, given, prefix):
    kwargs = {}
    for field in dataclasses.fields(cls):
        if "nested" in field.metadata:
            inner, inner_prefix, _ = field.metadata["nested"]
            kwargs[field.name] = _build(inner, given, prefix + inner_prefix)
            continue
        declared: Declared = field.metadata["declared"]
        name = prefix + (declared.fmi_name or field.name)
        if declared.pair:
            kwargs[field.name] = tuple(given.get(f"{name}[{i}]", field.default[i - 1]) for i in (1, 2))
        else:
            kwargs[field.name] = given.get(name, field.default)
    return cls(**kwargs)


def values(instance, prefix: str = "") -> dict[str, Any]:
    """The instance's values by FMI name (the inverse of `build`)."""
    result = {}
    for p in parameters(type(instance), prefix):  # type: ignore[arg-type]  # mypy takes a class for no Hashable
        value = instance
        for name in p.path:
            value = getattr(value, name)
        result[p.name] = value if p.index is None else value[p.index]
    return result
