"""One FMI 2.0 co-simulation instance over FMPy, addressed by variable name, with its log kept."""
from __future__ import annotations

import shutil
from pathlib import Path

from fmpy import extract
from fmpy.fmi2 import (FMU2Slave, fmi2Fatal, fmi2Integer, fmi2Real, fmi2ValueReference, fmi2Warning, calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)

from orchestrator.errors import UserError
from orchestrator.fmu_files import checked_fmu
from orchestrator.fmu_log import FmuLog


class FmuStepRefused(RuntimeError):
    """An FMU answered a call with discard, error or fatal; the message is its last log line."""


class ValueBlock:
    """A fixed set of Real or Integer variables, got or set in one FMI call through preallocated buffers.

    The master's hot path: FMPy's getReal/setReal build new ctypes arrays each call.
    """

    C_TYPES = {"Real": (fmi2Real, "fmi2GetReal", "fmi2SetReal"),
               "Integer": (fmi2Integer, "fmi2GetInteger", "fmi2SetInteger")}

    def __init__(self, instance: "FmuInstance", refs: list[int], kind: str = "Real"):
        c_type, get_name, set_name = self.C_TYPES[kind]
        self.size = len(refs)
        self.refs = (fmi2ValueReference * self.size)(*refs)
        self.values = (c_type * self.size)()
        functions = instance.slave._functions
        self._get, self._set = functions[get_name], functions[set_name]
        self._instance, self._names = instance, (get_name, set_name)

    def get(self) -> list:
        status = self._get(self._instance.slave.component, self.refs, self.size, self.values)
        if status > fmi2Warning:
            self._instance.refused(self._names[0], status)
        return self.values[:]

    def set(self, values):
        self.values[:] = values
        status = self._set(self._instance.slave.component, self.refs, self.size, self.values)
        if status > fmi2Warning:
            self._instance.refused(self._names[1], status)


class FmuInstance:
    """Instantiates the FMU at `path` and enters initialization mode; `initialize()` leaves it.

    `description`: its FMPy ModelDescription, if already read (a SystemDescription keeps it); else it is read here.
    """

    def __init__(self, path: Path, instance_name: str, description=None):
        self.path, self.name = Path(path), instance_name
        self.description = description or checked_fmu(self.path)
        self.vars = {v.name: v for v in self.description.modelVariables}
        self.log = FmuLog()
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self.log)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._closed = self._fatal = self._instantiated = False
        self.unzip_dir = extract(str(self.path))
        self.slave = FMU2Slave(guid=self.description.guid, unzipDirectory=self.unzip_dir,
                               modelIdentifier=self.description.coSimulation.modelIdentifier,
                               instanceName=instance_name)
        self._call(self.slave.instantiate, callbacks=self._callbacks, loggingOn=True)
        self._instantiated = True
        self._call(self.slave.setupExperiment, startTime=0.0)
        self._call(self.slave.enterInitializationMode)
        self._do_step = self.slave._functions["fmi2DoStep"]

    def variable(self, name: str):
        if name not in self.vars:
            raise UserError(f"FMU {self.path} ({self.name}): no variable named {name!r}")
        return self.vars[name]

    def set(self, name: str, value):
        v = self.variable(name)
        if v.type == "Real":
            self._call(self.slave.setReal, [v.valueReference], [float(value)])
        elif v.type == "Integer":
            self._call(self.slave.setInteger, [v.valueReference], [int(value)])
        elif v.type == "Boolean":
            self._call(self.slave.setBoolean, [v.valueReference], [bool(value)])
        else:
            self._call(self.slave.setString, [v.valueReference], [str(value)])

    def get(self, name: str):
        v = self.variable(name)
        getter = {"Real": self.slave.getReal, "Integer": self.slave.getInteger,
                  "Boolean": self.slave.getBoolean, "String": self.slave.getString}[v.type]
        value = self._call(getter, [v.valueReference])[0]
        return value.decode() if isinstance(value, bytes) else value

    def block(self, refs: list[int], kind: str = "Real") -> ValueBlock:
        return ValueBlock(self, refs, kind)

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
        status = self._do_step(self.slave.component, t, dt, 1)
        if status > fmi2Warning:
            self.refused("fmi2DoStep", status)

    # FMU state: opaque handles of the FMU (fmi2GetFMUstate), serializable to bytes and back.

    def get_state(self):
        return self._call(self.slave.getFMUstate)

    def set_state(self, state):
        self._call(self.slave.setFMUstate, state)

    def free_state(self, state):
        self._call(self.slave.freeFMUstate, state)

    def serialize_state(self, state) -> bytes:
        return bytes(self._call(self.slave.serializeFMUstate, state))

    def deserialize_state(self, data: bytes):
        return self._call(self.slave.deSerializeFMUstate, data)

    def close(self):
        """Terminate and free the instance (once); its logger callback must outlive it."""
        if self._closed:
            return
        self._closed = True
        # FMI 2.0: after fmi2Fatal no function may be called, freeInstance included
        if self._instantiated and not self._fatal:
            try:
                self.slave.terminate()
            except Exception:
                pass  # an instance that failed may refuse terminate; it is freed all the same
            self.slave.freeInstance()
        # The library stays loaded (pythonfmu keeps its interpreter); its extracted files can go.
        shutil.rmtree(self.unzip_dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        if hasattr(self, "_closed"):
            self.close()

    def _call(self, function, *args, **kwargs):
        try:
            return function(*args, **kwargs)
        except Exception as error:
            self._fatal = self._fatal or getattr(error, "status", None) == fmi2Fatal
            raise FmuStepRefused(self.log.last_problem() or f"{self.name}: {error}") from None
