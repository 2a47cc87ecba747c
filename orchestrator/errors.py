"""Every exception and warning of the orchestrator, in one place: the user errors the CLI reports as one line
without a traceback, and the other ends a build or a run can meet."""
import stat


EXIT_INTERRUPTED = 130  # the twolink command's exit status after Ctrl-C (128 + SIGINT, as a shell reports it)


class UserError(Exception):
    """Bad input from the user (a file, a variable, an option): the message says which."""


class FmuStepRefused(RuntimeError):
    """An FMU answered a call with discard, error or fatal; the message is its last log line."""


class NativeBuildError(UserError):
    """The project's C did not compile (or the library did not load): the message quotes the compiler's first
    error."""


class StandaloneBuildError(UserError):
    """A standalone FMU could not be built (no compiler, a compile error): the message says which."""


class SweepIncomplete(UserError):
    """Points of a sweep did not run (a lost Dask cluster, not the points' fault): `counts` are the sweep's
    (``points``, ``skipped``, ``ok``, ``failed``, ``not_run``, ``not_run_reason``); running it again runs them."""

    def __init__(self, message: str, counts: dict):
        super().__init__(message)
        self.counts = counts


class NoCompilerWarning(UserWarning):
    """build_fmus found no C compiler: the FMUs run the Python steps."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT), taken between two FMI calls: `time` is the simulated time reached (None: before the loop)."""

    def __init__(self, time: float | None = None, where: str = ""):
        super().__init__(time)
        self.time, self.where = time, where


class SystemWarning(UserWarning):
    """A system that runs but rarely means what its user meant (orchestrator.studies.checks): a model mismatch, an
    input nothing sets, an order that delays a signal. One line; strict=True (--strict) makes it a UserError."""


def did_you_mean(name: str, candidates) -> str:
    """' (did you mean X, Y?)' for the candidates closest to a mistyped `name` (difflib; case aside), or ''. An
    array's name without its index suggests every element: 'tau_max' -> 'tau_max[1], tau_max[2]'."""
    import difflib

    candidates = list(dict.fromkeys(str(c) for c in candidates))
    elements = [c for c in candidates if c.startswith(f"{name}[")]
    if not elements:
        lowered = {c.lower(): c for c in candidates}
        close = [name.lower()] if name.lower() in lowered else \
            difflib.get_close_matches(name.lower(), list(lowered), n=3, cutoff=0.6)
        elements = [lowered[c] for c in close]
    return f" (did you mean {', '.join(elements)}?)" if elements else ""


_SPECIAL_FILES = ((stat.S_ISLNK, "a symlink"), (stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a character device"),
                  (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket"))


def kind_of(mode: int) -> str:
    """What a file of `mode` (os.stat's st_mode) is, for a message ("a folder", "a FIFO", ...); "" for a regular file."""
    for test, name in _SPECIAL_FILES:
        if test(mode):
            return name
    return "" if stat.S_ISREG(mode) else "not a regular file"
