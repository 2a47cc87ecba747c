"""The pythonfmu base class both FMUs use.

pythonfmu 0.7 writes no units and no <InitialUnknowns>; this base registers
declared variables (twolink_shared/variable.py) and writes `unit` attributes,
<UnitDefinitions> and <ModelStructure><InitialUnknowns> into the description.
"""
from __future__ import annotations

import ctypes
import gc
import json
import math
import operator
import sys
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Initial, Fmi2Status
from pythonfmu.variables import Boolean, Integer, Real, String

from twolink_shared.data import boolean, fields
from twolink_shared.declarations import build, parameters
from twolink_shared.variable import Variable, declared_variables

# SI exponents (and factor) of every unit the project's FMUs use, for <UnitDefinitions>.
BASE_UNITS: dict[str, dict[str, float]] = {
    "s": {"s": 1},
    "us": {"s": 1, "factor": 1e-6},
    "kg": {"kg": 1},
    "m": {"m": 1},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "m/s2": {"m": 1, "s": -2},
    "kg.m2": {"kg": 1, "m": 2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
}

_TYPES = {float: Real, int: Integer, bool: Boolean, str: String}
INITIALIZATION_FAILED = -1  # the `status` output of an instance whose initialization failed
STATE_REFUSED = -2  # the `status` output of an instance refusing its steps after a failed fmi2SetFMUstate
STATE_FORMAT = 1  # of the FMU state dict (and its serialized JSON): bump when save_state's contents change
# A configured copy of an FMU (orchestrator.ssp.configured) carries this file in its resources: parameter values by
# FMI name that replace the start values of parameters and inputs, for hosts that set none (its modelDescription
# says the same).
CONFIGURATION_FILE = "twolink_configuration.json"
MAX_CONFIGURATION = 65536  # bytes of the configuration file read, as the standalone FMUs' reader (configuration.c)


def read_configuration(resources: str | None) -> tuple[dict, str | None]:
    """(parameter values, None) from the FMU's configuration file; ({}, None) without one; ({}, reason) if
    it cannot be read."""
    path = Path(resources or ".") / CONFIGURATION_FILE
    if resources is None or not path.is_file():
        return {}, None
    try:
        with open(path, "rb") as file:
            text = file.read(MAX_CONFIGURATION + 1)
        if len(text) > MAX_CONFIGURATION:
            raise ValueError(f"larger than {MAX_CONFIGURATION} bytes")
        configured = json.loads(text.decode("utf-8"))["parameters"]
        if not isinstance(configured, dict):
            raise ValueError("'parameters' is not an object")
        return configured, None
    except RecursionError:
        return {}, f"{CONFIGURATION_FILE}: unreadable (nested too deeply)"
    except (OSError, ValueError, KeyError, TypeError) as error:
        return {}, f"{CONFIGURATION_FILE}: unreadable ({error})"


FREED: list = []  # every FmuState the host freed, kept alive (FmuState)


class FmuState(dict):
    """An FMU state as handed to the host (fmi2GetFMUstate, fmi2DeSerializeFMUstate): a dict that outlives its
    fmi2FreeFMUstate.

    pythonfmu's C++ side hands the host this object's address and frees it with a bare Py_XDECREF; a host
    that then passes the freed address to fmi2SetFMUstate (or serializes it) made Python read freed memory:
    a segfault. When the last reference goes, the finalizer empties the dict, marks it freed and keeps the
    object alive in FREED (Python calls a finalizer once, so a state is never handed out twice): the
    address stays valid while the process lives, and a freed state is refused by name. It costs an empty
    dict, about 100 bytes, per state freed.
    """

    freed = False

    def __del__(self, kept=FREED):  # `kept` bound now: module globals may be gone when the interpreter ends
        self.clear()
        self.freed = True
        kept.append(self)
FREED_STATE = "a state the host freed (fmi2FreeFMUstate) was passed"


UARRAY = "scipy._lib._uarray._uarray"  # scipy's dispatch module, imported by scipy.fft
_PINNED: set = set()  # ids of the uarray functions given a reference never released
_SCANNED_AT = [0]  # len(sys.modules) at the last scan for them: they are made when scipy's modules are imported


def pin_uarray_functions() -> None:
    """Give each of scipy's uarray `_Function` objects one reference that is never released.

    scipy.integrate (dop853) and cvxpy import scipy.optimize, whose linprog imports scipy.linalg.interpolative
    and with it scipy.fft, built on uarray. When pythonfmu finalizes the embedded interpreter at the host's
    exit (Py_FinalizeEx on its worker thread, the library unloading), uarray frees its functions twice
    (`Function::clear`): the host segfaulted at exit in most runs. Pinned, they are never freed by the
    interpreter (the process's end frees their memory): 28 small objects, a leak by design.

    The scan of every object costs about 1 ms per 1,500 objects (50 ms in a process holding cvxpy), paid by
    every new instance at its first step until this was gated: it runs again only after new imports.
    """
    uarray = sys.modules.get(UARRAY)
    if uarray is None or len(sys.modules) == _SCANNED_AT[0]:
        return
    _SCANNED_AT[0] = len(sys.modules)
    for obj in gc.get_objects():
        if type(obj) is uarray._Function and id(obj) not in _PINNED:
            ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))
            _PINNED.add(id(obj))


class DeclaredSlave(Fmi2Slave):
    """pythonfmu slave whose variables carry units and whose outputs are initial unknowns."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._units: dict[str, str] = {}
        self._ranges: dict[str, tuple] = {}  # name -> (min, max) for the min/max attributes
        # Fast paths (get_real ... set_integer): Real or Integer -> {valueReference: getter or setter}, and
        # {valueReference: (attribute, key)} of a variable that is an item of a dict attribute of the slave;
        # (setters, Real or Integer) -> {tuple of valueReferences asked for: one reader or writer of them all}.
        self._getters: dict = {Real: {}, Integer: {}}
        self._setters: dict = {Real: {}, Integer: {}}
        self._items: dict = {Real: {}, Integer: {}}
        self._accessor_cache: dict = {}
        self.parameters: dict = {}  # parameter values by FMI name, set before initialization
        self._settings_classes: list = []  # the declared settings dataclasses of the parameters
        self.parameters_given: set = set()  # the names set by the host or the configuration file (not start values)
        self.configured, self.configuration_error = read_configuration(self.resources)
        self.configured_applied: set = set()
        self.initialization_error: str | None = "exitInitializationMode was not called"
        self.state_error: str | None = None  # a failed fmi2SetFMUstate: steps are refused until one succeeds
        self.last_step_refused = False

    def declare(self, var: Variable, causality: str, getter=None, setter=None, item: str | None = None):
        """Register `var` as 'input', 'output' or 'parameter' (fixed) of the FMU; set it to its configured value.

        `item`: the variable is `getattr(self, item)[var.name]` (a dict attribute, looked up at each access: a
        restored state may replace the dict), its getter and, for an input, its setter made here; a host's
        get or set of several such variables of one dict is then one call (`_accessor`)."""
        if item is not None:
            getter = lambda: getattr(self, item)[var.name]  # noqa: E731
            if causality == "input":
                setter = lambda value: getattr(self, item).__setitem__(var.name, value)  # noqa: E731
        kind = _TYPES[type(var.start)]
        options = dict(description=var.description, getter=getter, setter=setter)
        if causality == "parameter":
            options.update(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                           start=var.start)
        elif causality == "input":
            options.update(causality=Fmi2Causality.input, start=var.start)
        elif causality == "output":
            # Outputs depend on parameters (q starts at q_start): calculated, listed in InitialUnknowns.
            options.update(causality=Fmi2Causality.output, initial=Fmi2Initial.calculated)
        else:
            raise ValueError(f"causality {causality!r}: must be input, output or parameter")
        if kind is not Real and causality != "parameter":
            options["variability"] = Fmi2Variability.discrete
        if var.unit is not None:
            if var.unit not in BASE_UNITS:
                raise ValueError(f"variable {var.name}: unit {var.unit!r} is not in BASE_UNITS")
            self._units[var.name] = var.unit
        if kind in (Real, Integer) and (var.minimum is not None or var.maximum is not None):
            self._ranges[var.name] = (var.minimum, var.maximum)
        variable = kind(var.name, **options)
        self.register_variable(variable)
        if var.name in self.configured and setter is not None:  # a configured copy's value replaces the start
            setter(self.configured[var.name])
            self.configured_applied.add(var.name)
        if kind in self._getters:
            self._getters[kind][variable.value_reference] = getter
            if setter is not None:
                self._setters[kind][variable.value_reference] = setter
            if item is not None:
                self._items[kind][variable.value_reference] = (item, var.name)

    def declare_parameter(self, var: Variable):
        """Register `var` as a fixed parameter whose value lives in self.parameters."""
        self.parameters[var.name] = var.start
        self.declare(var, "parameter", getter=lambda: self.parameters[var.name],
                     setter=lambda v: self._set_parameter(var.name, v))

    def _set_parameter(self, name: str, value):
        self.parameters[name] = value
        self.parameters_given.add(name)

    def declare_settings(self, cls):
        """Register every parameter of the declared settings dataclass `cls` (see declarations)."""
        self._settings_classes.append(cls)
        for var in declared_variables(cls):
            self.declare_parameter(var)

    def settings(self, cls, given=None):
        """An instance of the declared `cls` from the parameter values set (or `given`); ValueError naming a
        bad one."""
        given = self.parameters if given is None else given
        return build(cls, {p.name: given[p.name] for p in parameters(cls)})

    # Fast paths for the Real and Integer variables a master gets and sets every step (pythonfmu's get_real ...
    # check each variable's type on every call): one reader or writer per tuple of valueReferences asked for.

    MAX_ACCESSORS = 256  # cached readers and writers; beyond, the cache starts again (a host asking ever new tuples)

    def _accessor(self, setters: bool, kind, vrs):
        key = (setters, kind, tuple(vrs))
        found = self._accessor_cache.get(key)
        if found is None:
            found = self._writer(kind, key[2]) if setters else self._reader(kind, key[2])
            if len(self._accessor_cache) >= self.MAX_ACCESSORS:
                self._accessor_cache.clear()
            self._accessor_cache[key] = found
        return found

    def _of(self, table: dict, kind, vrs: tuple, what: str) -> list:
        try:
            return [table[kind][vr] for vr in vrs]
        except KeyError as missing:
            raise TypeError(f"no {what}{kind.__name__} variable with valueReference {missing}") from None

    def _one_dict(self, kind, vrs: tuple) -> tuple[str, list] | None:
        """(attribute, keys) if every one of `vrs` is an item of the same dict attribute (declare's `item`)."""
        items = [self._items[kind].get(vr) for vr in vrs]
        if len(vrs) < 2 or None in items or len({attribute for attribute, _ in items}) != 1:
            return None
        return items[0][0], [name for _, name in items]

    def _reader(self, kind, vrs: tuple):
        """A function returning the values of `vrs`: one itemgetter of their dict, else each getter in turn."""
        getters = self._of(self._getters, kind, vrs, "")
        convert = float if kind is Real else int
        shared = self._one_dict(kind, vrs)
        if shared is None:
            return lambda: [convert(get()) for get in getters]
        attribute, keys = shared
        take = operator.itemgetter(*keys)
        return lambda: list(map(convert, take(getattr(self, attribute))))

    def _writer(self, kind, vrs: tuple):
        """A function setting `vrs` to its argument's values: one update of their dict, else each setter."""
        setters = self._of(self._setters, kind, vrs, "settable ")
        shared = self._one_dict(kind, vrs)
        if shared is None:
            def write(values):
                for set_value, value in zip(setters, values):
                    set_value(value)
            return write
        attribute, keys = shared
        return lambda values: getattr(self, attribute).update(zip(keys, values))

    def get_real(self, vrs):
        return self._accessor(False, Real, vrs)()

    def get_integer(self, vrs):
        return self._accessor(False, Integer, vrs)()

    def set_real(self, vrs, values):
        self._accessor(True, Real, vrs)(values)

    def set_integer(self, vrs, values):
        self._accessor(True, Integer, vrs)(values)

    def refusal_status(self) -> int | None:
        """The `status` output of an instance that refuses every step (INITIALIZATION_FAILED, STATE_REFUSED),
        else None."""
        if self.initialization_error:
            return INITIALIZATION_FAILED
        return STATE_REFUSED if self.state_error else None

    def log_error(self, message: str):
        self.log(message, Fmi2Status.error)

    # pythonfmu 0.7 turns a Python exception into fmi2Fatal and releases the Python
    # object; a host that then frees the instance, as most do, corrupts the
    # interpreter (a segfault a few instances later). So no exception may leave
    # the slave: failures are logged with fmi2Error and the steps refused.

    def exit_initialization_mode(self):
        """Calls `initialize`; if it fails the error is logged and every step refused."""
        try:
            unknown = sorted(set(self.configured) - self.configured_applied)
            if self.configuration_error or unknown:
                raise ValueError(self.configuration_error or f"{CONFIGURATION_FILE}: {unknown[0]}: no such parameter")
            self.initialize()
            self.initialization_error = None
        except Exception as error:
            self.initialization_error = f"initialization failed: {error}"
            self.log_error(self.initialization_error)

    def do_step(self, current_time: float, step_size: float) -> bool:
        """Calls `step`; an exception is logged and the step refused (fmi2Discard, logged as such), never
        fmi2Fatal."""
        self.last_step_refused = True
        refusal = self.initialization_error or self.state_error
        if refusal:
            self.log(f"t = {current_time:g} s: step refused: {refusal}", Fmi2Status.discard)
            return False
        if not (math.isfinite(step_size) and step_size > 0):
            self.log(f"t = {current_time:g} s: step refused: communication step size {step_size!r} "
                     f"must be a finite number > 0", Fmi2Status.discard)
            return False
        try:
            self.last_step_refused = not self.step(current_time, step_size)
        except Exception as error:  # the host must never lose the instance to a Python error
            self.log(f"t = {current_time:g} s: step refused, state kept: {error}", Fmi2Status.discard)
        pin_uarray_functions()  # scipy arrives at the first step (dop853); a no-op until more modules come
        return not self.last_step_refused

    # FMU state (fmi2GetFMUstate, fmi2SetFMUstate, fmi2(De)SerializeFMUstate). pythonfmu calls these four and
    # returns fmi2OK unless they raise, and raising loses the instance (above). So they never raise: a state
    # that cannot be taken or restored is logged with fmi2Error and every following step is refused
    # (fmi2Discard, naming the reason) until a valid state is set; the call itself still returns fmi2OK.

    def save_state(self) -> dict:
        """Everything of the slave that changes between steps, as JSON-able data (after initialization)."""
        raise NotImplementedError

    def restore_state(self, state: dict):
        """Continue from a save_state() of an instance with the same parameters; raise ValueError if it does not fit."""
        raise NotImplementedError

    def _get_fmu_state(self):
        try:
            if self.initialization_error:
                raise ValueError(self.initialization_error)
            return FmuState(model=type(self).__name__, format=STATE_FORMAT, parameters=dict(self.parameters),
                            last_step_refused=self.last_step_refused, state=self.save_state())
        except Exception as error:
            message = f"fmi2GetFMUstate: no state to save ({error})"
            self.log_error(message)
            return FmuState(error=message)

    def _set_fmu_state(self, state):
        try:
            self._restore(state)
            self.state_error = None
        except Exception as error:
            self.state_error = f"fmi2SetFMUstate failed, no state restored: {error}"
            self.log_error(self.state_error)

    def _restore(self, state):
        """Restore all of `state` or, raising, none of it: the instance's attributes are put back as they were
        (restore_state and initialize assign new objects; restore_state changes its model's only after every
        check)."""
        if getattr(state, "freed", False):
            raise ValueError(FREED_STATE)
        if not isinstance(state, dict) or "error" in state:
            raise ValueError(state.get("error", "not a state") if isinstance(state, dict) else "not a state")
        if state.get("model") != type(self).__name__ or state.get("format") != STATE_FORMAT:
            raise ValueError(f"a state of {state.get('model')!r} (format {state.get('format')!r}), "
                             f"not of {type(self).__name__} (format {STATE_FORMAT})")
        fields(state, "state", ("model", "format", "parameters", "last_step_refused", "state"))
        parameters = self._checked_parameters(state["parameters"])
        last_step_refused = boolean(state["last_step_refused"], "last_step_refused")
        attributes = dict(self.__dict__)
        try:
            if self.initialization_error or parameters != self.parameters:
                self.parameters = parameters  # a fresh instance or other parameters: rebuild the model first
                self.parameters_given = self.parameters_given | set(parameters)  # in force, as the saver resolved
                self.initialize()
                self.initialization_error = None
            self.restore_state(state["state"])
        except BaseException:
            self.__dict__.clear()
            self.__dict__.update(attributes)
            raise
        self.last_step_refused = last_step_refused

    def _checked_parameters(self, given) -> dict:
        """A state's parameter values: this FMU's names, each valid by its declaration (type and range)."""
        fields(given, "the state's parameters", self.parameters)
        for cls in self._settings_classes:
            self.settings(cls, given)
        return dict(given)

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        try:
            if getattr(state, "freed", False):
                raise ValueError(FREED_STATE)
            return json.dumps(state).encode("utf-8")
        except (TypeError, ValueError) as error:
            return json.dumps({"error": f"fmi2SerializeFMUstate: {error}"}).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        try:
            state = json.loads(bytes(data).decode("utf-8"))
            return FmuState(state) if isinstance(state, dict) else FmuState(error="not a state")
        except (UnicodeDecodeError, ValueError, RecursionError) as error:  # RecursionError: nested too deep
            return FmuState(error=f"fmi2DeSerializeFMUstate: not a state of this FMU ({error})")

    def initialize(self):
        """Build the model from the parameters; raise ValueError naming a bad one."""

    def step(self, current_time: float, step_size: float) -> bool:
        raise NotImplementedError

    def to_xml(self, model_options=dict()) -> Element:
        root = super().to_xml(model_options)
        for capability in ("canGetAndSetFMUstate", "canSerializeFMUstate"):
            root.find("CoSimulation").set(capability, "true")
        for element in root.find("ModelVariables"):
            name = element.get("name")
            if name in self._units:
                element.find("Real").set("unit", self._units[name])
            for attribute, bound in zip(("min", "max"), self._ranges.get(name, ())):
                if bound is not None:
                    element[0].set(attribute, repr(float(bound)) if element[0].tag == "Real" else str(int(bound)))
        self._insert_unit_definitions(root)
        self._insert_initial_unknowns(root)
        return root

    def _insert_unit_definitions(self, root: Element):
        definitions = Element("UnitDefinitions")
        for name in sorted(set(self._units.values())):
            unit = SubElement(definitions, "Unit", name=name)
            SubElement(unit, "BaseUnit", {k: f"{v:g}" for k, v in BASE_UNITS[name].items()})
        position = [child.tag for child in root].index("CoSimulation") + 1
        root.insert(position, definitions)

    def _insert_initial_unknowns(self, root: Element):
        structure = root.find("ModelStructure")
        assert structure is not None  # pythonfmu writes one
        calculated = [i for i, v in enumerate(self.vars.values(), start=1)
                      if v.causality == Fmi2Causality.output and v.initial == Fmi2Initial.calculated]
        if calculated:
            unknowns = SubElement(structure, "InitialUnknowns")
            for index in calculated:
                SubElement(unknowns, "Unknown", index=str(index))
