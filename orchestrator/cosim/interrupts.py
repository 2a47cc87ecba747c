"""Ctrl-C while FMUs are live: never raised inside an FMI call, taken by the master between two calls.

Python's default SIGINT handler raises KeyboardInterrupt in whatever Python code runs, and
during an FMI call that is a pythonfmu slave's: pythonfmu turns it into fmi2Fatal ("Fatal py
exception ... KeyboardInterrupt") and the instance is lost. Inside `deferred()` a SIGINT only
sets a flag; the master calls `check(t)` between steps, which raises `Interrupted` there, and the
FMUs are terminated and freed as on any other error. Leaving the block restores the previous
handler and raises a SIGINT that came after the last check. Outside the main thread (where
signal handlers cannot be set) it does nothing.

The twolink command runs inside `installed()`: there a SIGINT outside `deferred()` raises
KeyboardInterrupt as Python's default handler does, and also sets the flag. C code that clears
Python errors (a library's callback, a dict look-up) can swallow a KeyboardInterrupt, and a C
extension's import turns one into ImportError: the flag remembers the interrupt, the next `check`
or the command's end takes it (`pending`).
"""
from __future__ import annotations

import signal
import threading

from orchestrator.errors import Interrupted

_pending = False
_depth = 0
_previous = None


def _flag(signum, frame):
    global _pending
    _pending = True


def _flag_and_raise(signum, frame):
    _flag(signum, frame)
    raise KeyboardInterrupt


class installed:
    """The twolink command's SIGINT handler (module docstring) while the block runs; the flag cleared first."""

    def __enter__(self):
        global _pending
        self._active = threading.current_thread() is threading.main_thread()
        if self._active:
            _pending = False
            self._previous = signal.signal(signal.SIGINT, _flag_and_raise)
        return self

    def __exit__(self, exc_type, exc, tb):
        if self._active:
            signal.signal(signal.SIGINT, self._previous)
        return False


def pending() -> bool:
    return _pending


def check(time: float | None = None):
    """Raise Interrupted (at simulated `time`) if a SIGINT came inside the deferred block."""
    global _pending
    if _pending:
        _pending = False
        raise Interrupted(time)


class deferred:
    """A block in which SIGINT is a flag for `check`; nested blocks share the outermost one's handler."""

    def __enter__(self):
        global _depth, _previous, _pending
        self._active = threading.current_thread() is threading.main_thread()
        if self._active:
            if _depth == 0:  # a flag already set is an interrupt taken by nobody yet: the next check takes it
                _previous = signal.signal(signal.SIGINT, _flag)
            _depth += 1
        return self

    def __exit__(self, exc_type, exc, tb):
        global _depth, _pending
        if not self._active:
            return False
        _depth -= 1
        if _depth == 0:
            signal.signal(signal.SIGINT, _previous if _previous is not None else signal.default_int_handler)
            interrupted, _pending = _pending, False
            if interrupted and exc_type is None:
                raise Interrupted(None)
        return False
