"""FMI 3.0 co-simulation FMUs behind FmuInstance's interface: the master, the studies and the CLI run them as they
run FMI 2.0 ones (instance.open_instance picks the class by the model description's fmiVersion).

The orchestrator speaks FMI 2.0's type names (files.checked_fmu presents an FMI 3.0 Float64 as Real, Int32 as
Integer); this adapter maps them onto FMPy's FMU3Slave: fmi3GetFloat64 / fmi3SetInt32 ... with nValues, the
FMI 3.0 logger, fmi3EnterInitializationMode with the start time, fmi3DoStep whose flags are checked (the master
handles no events and asks for no early return: an FMU that still signals one is refused in one line), and
fmi3GetFMUState and its kin for the FMU state.
"""
from __future__ import annotations

import ctypes
from pathlib import Path

import fmpy
from fmpy.fmi3 import FMU3Slave, fmi3Warning

from orchestrator.cosim.files import checked_fmu
from orchestrator.cosim.instance import FmuInstance
from orchestrator.errors import FmuStepRefused


class Fmu3Instance(FmuInstance):
    SLAVE = FMU3Slave
    PLATFORM = fmpy.platform_tuple
    ACCESSORS = {"Real": ("getFloat64", "setFloat64"), "Integer": ("getInt32", "setInt32"),
                 "Boolean": ("getBoolean", "setBoolean"), "String": ("getString", "setString")}
    VALUE_CALLS = {"Real": ("fmi3GetFloat64", "fmi3SetFloat64"), "Integer": ("fmi3GetInt32", "fmi3SetInt32")}
    SIZED_VALUE_CALLS = True  # FMI 3.0's getters and setters take nValues after the values
    DO_STEP = "fmi3DoStep"
    STATE_CALLS = {"get": "getFMUState", "set": "setFMUState", "free": "freeFMUState",
                   "serialize": "serializeFMUState", "deserialize": "deserializeFMUState"}

    def _start(self):
        self._call(self.slave.instantiate, loggingOn=True, logMessage=self._log_message)
        self._instantiated = True
        self._call(self.slave.enterInitializationMode, startTime=0.0)
        # eventHandlingNeeded, terminateSimulation, earlyReturn: bytes of one word, which do_step reads once
        signals = ctypes.c_uint32(0)
        self._flags = [ctypes.c_bool.from_buffer(signals, k) for k in range(3)]
        self._last_time = ctypes.c_double()
        # noSetFMUStatePriorToCurrentPoint (a C bool), then the four results' pointers (made once)
        self._bind_do_step(ctypes.c_bool(True), *map(ctypes.byref, (*self._flags, self._last_time)), signals=signals)

    def _log_message(self, environment, status, category, message):
        self.log(environment, self.name, status, category, message)

    def _step_refused(self, t: float, status: int):
        """A refused status, else the flag fmi3DoStep set: the master handles no events and asks for no early return."""
        if status > fmi3Warning:
            self.refused(self.DO_STEP, status)
        event, terminate, early = self._flags
        what = ("asks to terminate the simulation" if terminate.value else "asks for event handling (the master "
                "has no event mode)" if event.value else f"returned early at t = {self._last_time.value!r} s")
        raise FmuStepRefused(f"{self.name}: fmi3DoStep at t = {t!r} s {what}")


def open_instance(path, instance_name: str, description=None) -> FmuInstance:
    """An FmuInstance of the co-simulation FMU at `path`, FMI 2.0 or 3.0 (its description's fmiVersion)."""
    description = description or checked_fmu(Path(path))
    cls = Fmu3Instance if description.fmiVersion.startswith("3") else FmuInstance
    return cls(path, instance_name, description)
