"""Ctrl-C, SIGTERM and SIGHUP while FMUs are live: never raised inside an FMI call, taken by the master
between two calls. The three are handled alike (below, "SIGINT" stands for any of them); `signal_number()`
says which came, for the exit status 128 + its number.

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

SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))

_pending = False
_received = signal.SIGINT
_depth = 0
_previous: dict = {}


def _flag(signum, frame):
    global _pending, _received
    _pending, _received = True, signum


def _flag_and_raise(signum, frame):
    _flag(signum, frame)
    raise KeyboardInterrupt


def _set_handlers(handler) -> dict:
    """`handler` for every signal of SIGNALS; the handlers they had."""
    return {signum: signal.signal(signum, handler) for signum in SIGNALS}


def _restore(handlers: dict):
    """The handlers _set_handlers returned back in place (None, one not set from Python: the default)."""
    for signum, handler in handlers.items():
        if handler is None:
            handler = signal.default_int_handler if signum == signal.SIGINT else signal.SIG_DFL
        signal.signal(signum, handler)


class installed:
    """The twolink command's handlers (module docstring) while the block runs; the flag cleared first."""

    def __enter__(self):
        global _pending, _received
        self._active = threading.current_thread() is threading.main_thread()
        if self._active:
            _pending, _received = False, signal.SIGINT
            self._previous = _set_handlers(_flag_and_raise)
        return self

    def __exit__(self, exc_type, exc, tb):
        if self._active:
            _restore(self._previous)
        return False


def pending() -> bool:
    return _pending


def signal_number() -> int:
    """The signal of the last interrupt (SIGINT if none came)."""
    return _received


def exit_status() -> int:
    """128 + the last interrupt's signal number, as a shell reports a command the signal ended: 130 for Ctrl-C."""
    return 128 + int(_received)


def signal_name() -> str:
    """'' for Ctrl-C, else ' by SIGTERM' (or the signal that came): for the one-line message."""
    return "" if _received == signal.SIGINT else f" by {signal.Signals(_received).name}"


def check(time: float | None = None):
    """Raise Interrupted (at simulated `time`) if a SIGINT came inside the deferred block."""
    global _pending
    if _pending:
        _pending = False
        raise Interrupted(time)


class deferred:
    """A block in which SIGINT (SIGTERM, SIGHUP) is a flag for `check`; nested blocks share the outermost one's
    handlers."""

    def __enter__(self):
        global _depth, _previous
        self._active = threading.current_thread() is threading.main_thread()
        if self._active:
            if _depth == 0:  # a flag already set is an interrupt taken by nobody yet: the next check takes it
                _previous = _set_handlers(_flag)
            _depth += 1
        return self

    def __exit__(self, exc_type, exc, tb):
        global _depth, _pending
        if not self._active:
            return False
        _depth -= 1
        if _depth == 0:
            _restore(_previous)
            interrupted, _pending = _pending, False
            if interrupted and exc_type is None:
                raise Interrupted(None)
        return False
