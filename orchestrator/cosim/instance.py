"""One FMI 2.0 co-simulation instance over FMPy, addressed by variable name, with its log kept (FMI 3.0: fmi3.py's
Fmu3Instance, the same interface)."""
from __future__ import annotations

import ctypes
import functools
import os
import shutil
import tempfile
import urllib.parse
import zipfile
import zlib
from pathlib import Path

import fmpy
import numpy as np
from fmpy import extract
from fmpy.fmi2 import (
    FMU2Slave,
    calloc,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Fatal,
    fmi2Integer,
    fmi2Real,
    fmi2ValueReference,
    fmi2Warning,
    free,
)

from orchestrator.cosim.files import checked_fmu
from orchestrator.cosim.log import FmuLog
from orchestrator.errors import FmuStepRefused, UserError

# Where an FMU may be extracted if the temporary folder cannot be used (tried in this order).
FALLBACK_TEMP_FOLDERS = ("/tmp", "/var/tmp", "/dev/shm")


def _uri_safe(folder: str) -> bool:
    """True if FMPy's file URI of `folder` holds it unchanged: nothing percent-encoded (pythonfmu decodes only %20)."""
    return urllib.parse.quote(folder) == folder


def extraction_folder() -> Path:
    """A new, empty folder for an FMU's files, under a base whose path needs no percent-encoding.

    pythonfmu 0.7's slave crashes the host inside fmi2Instantiate when the resource URI is
    percent-encoded (it uses the URI's path without decoding it; a non-ASCII TMPDIR does it), so a base
    like that is skipped for the first of FALLBACK_TEMP_FOLDERS that is plain and writable.
    """
    bases = [tempfile.gettempdir(), *FALLBACK_TEMP_FOLDERS]
    for base in dict.fromkeys(os.path.abspath(b) for b in bases):
        if _uri_safe(base) and os.path.isdir(base):
            try:
                return Path(tempfile.mkdtemp(prefix="twolink-fmu-", dir=base))
            except OSError:
                continue
    raise UserError(f"no temporary folder with a plain ASCII path to extract FMUs to "
                    f"(tried {', '.join(dict.fromkeys(bases))}): set TMPDIR to one")


def extracted(path: Path) -> Path:
    """The FMU at `path` extracted to a new extraction_folder(); the folder is removed again if that fails."""
    folder = extraction_folder()
    try:
        extract(str(path), unzipdir=str(folder))
    except BaseException as error:
        shutil.rmtree(folder, ignore_errors=True)
        if isinstance(error, (zipfile.BadZipFile, zlib.error, EOFError)):
            raise UserError(f"FMU file {path}: corrupt contents ({error})") from None
        if isinstance(error, OSError):
            raise UserError(f"FMU file {path}: cannot extract it to {folder} ({error.strerror})") from None
        if isinstance(error, Exception):
            raise UserError(f"FMU file {path}: cannot be extracted ({error})") from None
        raise
    return folder


def logging_callbacks(log: FmuLog) -> fmi2CallbackFunctions:
    """FMI 2.0 callbacks that send every message to `log` (keep them alive as long as the instance)."""
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(log)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    return callbacks


def binary_path(path: Path, unzip_dir: Path, model_identifier: str, platform: str = fmpy.platform) -> Path:
    """The FMU's shared library for this platform (its FMI version's folder name) in `unzip_dir`, which must be there."""
    relative = f"binaries/{platform}/{model_identifier}{fmpy.sharedLibraryExtension}"
    if not (unzip_dir / relative).is_file():
        raise UserError(f"FMU file {path}: no binary for this platform ({relative} is missing)")
    return unzip_dir / relative


class ValueBlock:
    """A fixed set of Real or Integer variables, got or set in one FMI call through preallocated buffers.

    The master's hot path: FMPy's getReal/setReal build new ctypes arrays each call. `array` is a
    numpy view of the buffer: `fetch()` fills it from the FMU, `send()` sends what it holds. `into`: a
    float64 numpy array of the block's size for a Real block to read into directly (no copy). `cursor`: the
    address the calls read into and send from (a c_void_p, the buffer's); a caller may point it at other memory
    of the block's size and type, which it keeps alive (the container master reads each row into its table).
    """

    C_TYPES = {"Real": (fmi2Real, np.float64), "Integer": (fmi2Integer, np.int32)}  # fmi3Float64, fmi3Int32 alike

    def __init__(self, instance: "FmuInstance", refs: list[int], kind: str = "Real", into: np.ndarray | None = None):
        c_type, dtype = self.C_TYPES[kind]
        get_name, set_name = instance.VALUE_CALLS[kind]
        self.size = len(refs)
        size = ctypes.c_size_t(self.size)  # a ctypes value: the call converts no Python int (0.2-0.4 us a call)
        self._sizes = (size,) if instance.SIZED_VALUE_CALLS else ()
        self.refs = (fmi2ValueReference * self.size)(*refs)
        self.values = (c_type * self.size)() if into is None else (c_type * self.size).from_buffer(into)
        self.array = np.frombuffer(self.values, dtype=dtype) if self.size else np.empty(0, dtype)
        self.cursor = ctypes.c_void_p(ctypes.addressof(self.values))
        arguments = (instance.handle, self.refs, size, self.cursor, *self._sizes)
        # The raw calls, untyped, with their arguments bound once: the handle, the references and the cursor.
        self._get = functools.partial(instance.raw(get_name), *arguments)
        self._set = functools.partial(instance.raw(set_name), *arguments)
        self._instance, self._names = instance, (get_name, set_name)

    def fetch(self):
        status = self._get()
        if status > fmi2Warning:
            self._instance.refused(self._names[0], status)

    def send(self):
        status = self._set()
        if status > fmi2Warning:
            self._instance.refused(self._names[1], status)

    def get(self) -> list:
        self.fetch()
        return self.values[:]

    def set(self, values):
        self.values[:] = values
        self.send()


class FmuInstance:
    """Instantiates the FMU at `path` and enters initialization mode; `initialize()` leaves it.

    `description`: its FMPy ModelDescription, if already read (a SystemDescription keeps it); else it is read here.
    The class attributes are what an FMI version changes (fmi3.py's Fmu3Instance sets FMI 3.0's).
    """

    SLAVE = FMU2Slave
    PLATFORM = fmpy.platform  # the binaries' folder
    ACCESSORS = {"Real": ("getReal", "setReal"), "Integer": ("getInteger", "setInteger"),
                 "Boolean": ("getBoolean", "setBoolean"), "String": ("getString", "setString")}
    VALUE_CALLS = {"Real": ("fmi2GetReal", "fmi2SetReal"), "Integer": ("fmi2GetInteger", "fmi2SetInteger")}  # raw
    DO_STEP = "fmi2DoStep"
    SIZED_VALUE_CALLS = False  # FMI 3.0's raw getters and setters take nValues too
    LOGGING = True  # fmi2Instantiate's loggingOn
    STATE_CALLS = {"get": "getFMUstate", "set": "setFMUstate", "free": "freeFMUstate",
                   "serialize": "serializeFMUstate", "deserialize": "deSerializeFMUstate"}  # FMPy's methods

    def __init__(self, path: Path, instance_name: str, description=None):
        self.path, self.name = Path(path), instance_name
        self.description = description or checked_fmu(self.path)
        self.vars = {v.name: v for v in self.description.modelVariables}
        self.log = FmuLog()
        self._fatal = self._instantiated = False
        self.unzip_dir: Path | None = None
        self._closed = False
        try:
            self.unzip_dir = extracted(self.path)
            self.slave = self._loaded_slave()
            self._start()
        except BaseException:
            self.close()
            raise

    def _start(self):
        """Instantiate and enter initialization mode."""
        self._callbacks = logging_callbacks(self.log)
        self._call(self.slave.instantiate, callbacks=self._callbacks, loggingOn=self.LOGGING)
        self._instantiated = True
        self._call(self.slave.setupExperiment, startTime=0.0)
        self._call(self.slave.enterInitializationMode)
        self._bind_do_step(1)  # noSetFMUStatePriorToCurrentPoint: fmi2True, an int

    def _bind_do_step(self, *flags, signals: ctypes.c_uint32 | None = None):
        """The raw doStep, untyped, bound to the handle, the time and step (ctypes values do_step sets) and `flags`.
        signals: a word whose bytes are doStep's results beyond its status (FMI 3.0's flags; FMI 2.0 has none: 0)."""
        self._time, self._step = ctypes.c_double(), ctypes.c_double()
        self._do_step = functools.partial(self.raw(self.DO_STEP), self.handle, self._time, self._step, *flags)
        self._signals = ctypes.c_uint32(0) if signals is None else signals

    @property
    def handle(self) -> ctypes.c_void_p:
        """The instance (fmi2Component / fmi3Instance) as a ctypes value, as untyped calls take it."""
        return ctypes.c_void_p(self.slave.component)

    def raw(self, name: str):
        """The FMU's function `name` without the argtypes FMPy gives it: ctypes passes each argument as the ctypes
        object it is (a value by value; an array or byref() as a pointer) rather than through each argtype's
        from_param, about 1.5 us less a call with pointers (README, Speed). Every argument must be a ctypes object of
        the C parameter's type (a Python int only for a C int)."""
        typed = self.slave._functions[name]
        untyped = type(typed)(ctypes.cast(typed, ctypes.c_void_p).value)
        untyped.restype = typed.restype
        return untyped

    def _loaded_slave(self):
        assert self.unzip_dir is not None  # extracted first
        identifier = self.description.coSimulation.modelIdentifier
        library = binary_path(self.path, self.unzip_dir, identifier, self.PLATFORM)
        work_dir = os.getcwd()
        try:
            return self.SLAVE(guid=self.description.guid, unzipDirectory=str(self.unzip_dir),
                              modelIdentifier=identifier, instanceName=self.name)
        except Exception as error:
            reason = str(error).replace(f"Failed to load shared library {library}. ", "").replace(f"{library}: ", "")
            raise UserError(f"FMU file {self.path}: {library.relative_to(self.unzip_dir)} is not a loadable "
                            f"library ({reason})") from None
        finally:
            os.chdir(work_dir)  # FMPy changes into the binary's folder and stays there if loading fails

    def variable(self, name: str):
        if name not in self.vars:
            raise UserError(f"FMU {self.path} ({self.name}): no variable named {name!r}")
        return self.vars[name]

    def set(self, name: str, value):
        v = self.variable(name)
        convert = {"Real": float, "Integer": int, "Boolean": bool, "String": str}[v.type]
        self._call(getattr(self.slave, self.ACCESSORS[v.type][1]), [v.valueReference], [convert(value)])

    def get(self, name: str):
        v = self.variable(name)
        value = self._call(getattr(self.slave, self.ACCESSORS[v.type][0]), [v.valueReference])[0]
        return value.decode() if isinstance(value, bytes) else value

    def block(self, refs: list[int], kind: str = "Real", into=None) -> ValueBlock:
        return ValueBlock(self, refs, kind, into)

    def refused(self, function: str, status: int):
        """Raise for a call that returned discard, error or fatal, with the FMU's last logged problem."""
        self._fatal = self._fatal or status == fmi2Fatal
        raise FmuStepRefused(self.log.last_problem() or f"{self.name}: {function} returned status {status}")

    def initialize(self):
        """Leave initialization mode; an error the FMU logged there (a bad parameter) is raised."""
        first = len(self.log.messages)
        self._call(self.slave.exitInitializationMode)
        errors = [m for _, status, m in self.log.messages[first:] if status in ("error", "fatal")]
        if errors:
            raise FmuStepRefused(f"{self.name}: {errors[-1]}")
        return self

    def do_step(self, t: float, dt: float):
        self._time.value, self._step.value = t, dt
        status = self._do_step()
        if status > fmi2Warning or self._signals.value:  # fmi3Warning alike
            self._step_refused(t, status)

    def _step_refused(self, t: float, status: int):
        self.refused(self.DO_STEP, status)

    # FMU state: opaque handles of the FMU (fmi2GetFMUstate), serializable to bytes and back.

    def get_state(self):
        return self._call(getattr(self.slave, self.STATE_CALLS["get"]))

    def set_state(self, state):
        self._call(getattr(self.slave, self.STATE_CALLS["set"]), state)

    def free_state(self, state):
        self._call(getattr(self.slave, self.STATE_CALLS["free"]), state)

    def serialize_state(self, state) -> bytes:
        return bytes(self._call(getattr(self.slave, self.STATE_CALLS["serialize"]), state))

    def deserialize_state(self, data: bytes):
        return self._call(getattr(self.slave, self.STATE_CALLS["deserialize"]), data)

    def close(self):
        """Terminate and free the instance (once); its logger callback must outlive it. Removes the extracted files."""
        if self._closed:
            return
        self._closed = True
        try:
            # FMI 2.0: after fmi2Fatal no function may be called, freeInstance included
            if self._instantiated and not self._fatal:
                try:
                    self.slave.terminate()
                except Exception:
                    pass  # an instance that failed may refuse terminate; it is freed all the same
                self.slave.freeInstance()
        finally:
            # The library stays loaded (pythonfmu keeps its interpreter); its extracted files can go.
            if self.unzip_dir is not None:
                shutil.rmtree(self.unzip_dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        if getattr(self, "_closed", True):
            return  # never set up (an error before extraction) or closed already
        try:
            self.close()
        except Exception:
            pass  # at interpreter exit FMPy or shutil may be gone: nothing to report from a destructor

    def _call(self, function, *args, **kwargs):
        try:
            return function(*args, **kwargs)
        except Exception as error:
            self._fatal = self._fatal or getattr(error, "status", None) == fmi2Fatal
            raise FmuStepRefused(self.log.last_problem() or f"{self.name}: {error}") from None
