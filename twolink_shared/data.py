"""Checks of plain data read back from outside (an FMU state, JSON): type and range, or a one-line ValueError.

A state restored by fmi2SetFMUstate may come from anywhere (bytes a host kept, edited or corrupted): every
field goes through one of these before anything of the instance changes. JSON gives int, float, bool, str,
list and dict: a bool is refused where a number belongs, a float where an integer belongs, a string anywhere
but text.
"""
from __future__ import annotations

import math

MAX_TEXT = 4096  # characters of a text field (a logged fault's reason)


def real(value, name: str, low: float = -math.inf, high: float = math.inf, finite: bool = True) -> float:
    """`value` as a float: a number (not a bool) within [low, high]; never NaN, infinite only if not `finite`."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} = {value!r}: must be a number")
    value = float(value)
    if finite and not math.isfinite(value):
        raise ValueError(f"{name} = {value!r}: must be a finite number")
    if not low <= value <= high:  # a NaN fails
        raise ValueError(f"{name} = {value!r}: must be within [{low:g}, {high:g}]")
    return value


def any_real(value, name: str) -> float:
    """`value` as a float: any number, NaN and infinities included (an input echoed back as it came)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} = {value!r}: must be a number")
    return float(value)


def reals(value, name: str, length: int, low: float = -math.inf, high: float = math.inf) -> tuple:
    """A list of `length` finite numbers within [low, high], as a tuple of floats."""
    return tuple(real(v, f"{name}[{i}]", low, high) for i, v in enumerate(_list(value, name, length), start=1))


def any_reals(value, name: str, length: int) -> tuple:
    """A list of `length` numbers, NaN and infinities included, as a tuple of floats."""
    return tuple(any_real(v, f"{name}[{i}]") for i, v in enumerate(_list(value, name, length), start=1))


def _list(value, name: str, length: int) -> list | tuple:
    if not isinstance(value, (list, tuple)) or len(value) != length:
        raise ValueError(f"{name} = {str(value)[:80]}: must be a list of {length} numbers")
    return value


def integer(value, name: str, low: int, high: int) -> int:
    """`value` as an int (not a bool, not a float) within [low, high]."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{name} = {value!r}: must be an integer")
    if not low <= value <= high:
        raise ValueError(f"{name} = {value!r}: must be within [{low}, {high}]")
    return value


def boolean(value, name: str) -> bool:
    if not isinstance(value, bool):
        raise ValueError(f"{name} = {value!r}: must be true or false")
    return value


def text(value, name: str) -> str:
    if not isinstance(value, str) or len(value) > MAX_TEXT:
        raise ValueError(f"{name} = {str(value)[:80]!r}: must be a string of at most {MAX_TEXT} characters")
    return value


def fields(value, name: str, keys) -> dict:
    """`value` as a dict with exactly these keys."""
    if not isinstance(value, dict):
        raise ValueError(f"{name}: must be a mapping, not {type(value).__name__}")
    if set(value) != set(keys):
        wrong = sorted(map(str, set(value) ^ set(keys)))
        raise ValueError(f"{name}: fields {', '.join(wrong)} missing or unknown")
    return value
