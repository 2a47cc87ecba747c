"""Collects the log messages FMUs send to their host, for one-line error reports."""
from __future__ import annotations

import re

STATUS_NAMES = ("ok", "warning", "discard", "error", "fatal", "pending")


class FmuLog:
    """An FMI 2.0 logger callback (for FMPy) that keeps every message."""

    def __init__(self):
        self.messages: list[tuple[str, str, str]] = []  # (instance, status, message)

    def __call__(self, component_environment, instance_name, status, category, message):
        entry = (_text(instance_name), STATUS_NAMES[status] if 0 <= status < 6 else str(status), _text(message))
        self.messages.append(entry)

    def last_problem(self) -> str | None:
        """The last message of status discard (a refused step), error or fatal, on one line."""
        for instance, status, message in reversed(self.messages):
            if status in ("discard", "error", "fatal"):
                return f"{instance}: {_unwrapped(' '.join(message.split()))}"
        return None


def _text(value) -> str:
    return value.decode("utf-8", "replace") if isinstance(value, bytes) else str(value)


def _unwrapped(message: str) -> str:
    """pythonfmu reports a Python exception as 'Fatal py exception encountered: [...] Error("text")': keep the text."""
    match = re.search(r"\w+(?:Error|Exception)\((['\"])(.*)\1\)", message)
    return match.group(2) if match else message
