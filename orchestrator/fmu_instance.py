"""One FMI 2.0 co-simulation instance over FMPy, addressed by variable name, with its log kept."""
from __future__ import annotations

from pathlib import Path

from fmpy import extract
from fmpy.fmi2 import (FMU2Slave, fmi2Fatal, calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)

from orchestrator.errors import UserError
from orchestrator.fmu_files import checked_fmu
from orchestrator.fmu_log import FmuLog


class FmuStepRefused(RuntimeError):
    """An FMU answered a call with discard, error or fatal; the message is its last log line."""


class FmuInstance:
    """Instantiates the FMU at `path` and enters initialization mode; `initialize()` leaves it."""

    def __init__(self, path: Path, instance_name: str, model_name: str | None = None,
                 log: FmuLog | None = None, unzip_dir: str | None = None):
        self.path, self.name = Path(path), instance_name
        self.description = checked_fmu(self.path, model_name)
        self.vars = {v.name: v for v in self.description.modelVariables}
        self.log = log if log is not None else FmuLog()
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self.log)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._closed = self._fatal = False
        self.unzip_dir = unzip_dir or extract(str(self.path))
        self.slave = FMU2Slave(guid=self.description.guid, unzipDirectory=self.unzip_dir,
                               modelIdentifier=self.description.coSimulation.modelIdentifier,
                               instanceName=instance_name)
        self._call(self.slave.instantiate, callbacks=self._callbacks, loggingOn=True)
        self._call(self.slave.setupExperiment, startTime=0.0)
        self._call(self.slave.enterInitializationMode)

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

    def get_reals(self, refs: list[int]) -> list[float]:
        return list(self._call(self.slave.getReal, refs))

    def get_integers(self, refs: list[int]) -> list[int]:
        return list(self._call(self.slave.getInteger, refs))

    def set_reals(self, refs: list[int], values: list[float]):
        self._call(self.slave.setReal, refs, values)

    def initialize(self):
        """Leave initialization mode; an error the FMU logged there (a bad parameter) is raised."""
        first = len(self.log.messages)
        self._call(self.slave.exitInitializationMode)
        errors = [m for _, status, m in self.log.messages[first:] if status in ("error", "fatal")]
        if errors:
            raise FmuStepRefused(f"{self.name}: {errors[-1]}")
        return self

    def do_step(self, t: float, dt: float):
        self._call(self.slave.doStep, currentCommunicationPoint=t, communicationStepSize=dt)

    def close(self):
        """Terminate and free the instance (once); its logger callback must outlive it."""
        if self._closed:
            return
        self._closed = True
        if self._fatal:
            return  # FMI 2.0: after fmi2Fatal no function may be called, freeInstance included
        try:
            self.slave.terminate()
        except Exception:
            pass  # an instance that failed may refuse terminate; it is freed all the same
        self.slave.freeInstance()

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
