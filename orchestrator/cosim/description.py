"""The system description the master runs and the SSP writer writes, validated in one place.

As JSON (`SystemDescription.from_json`; FMU paths relative to the file's folder):

    {"components": [{"name": "controller", "fmu": "FLMPCController.fmu", "model": "FLMPCController",
                     "parameters": {"reference": "sine"}},
                    {"name": "plant", "fmu": "TwoLinkPlant.fmu", "model": "TwoLinkPlant"}],
     "connections": [["plant.q[1]", "controller.q[1]"], ["controller.tau[1]", "plant.tau[1]"], ...],
     "step": 0.01, "master": "gauss-seidel", "order": ["controller", "plant"]}

"model" (the modelName the FMU must have), "parameters", "connections", "step"
(0.01), "master" ("gauss-seidel") and "order" (the components' order) are optional.
Constructing a SystemDescription validates it against the FMUs' modelDescriptions
and keeps what it read (`model`, `variable`, `wires`); a problem is a one-line
UserError naming the component, variable or file.
"""
from __future__ import annotations

import json
import math
import numbers
from dataclasses import MISSING, asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from orchestrator.cosim.files import checked_fmu, read_bounded
from orchestrator.errors import UserError, did_you_mean
from orchestrator.defaults import MASTER, MASTERS, STEP
from twolink_shared.declarations import parse_text

JACOBI_MASTERS = ("jacobi", "container")  # every component steps from the same inputs (container: inside FMPy's container FMU)
MAX_SYSTEM_FILE = 1 << 24  # bytes of a system file: a few kB describe a system
SMALLEST_STEP = 1e-9  # s: libcosim counts time in nanoseconds, and FMI times of smaller steps lose their digits
CONNECTED_TYPES = ("Real", "Integer")  # what the master exchanges and records


def _is_number(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


# Which parameter values fit an FMI type; no conversions (2.0 is no Integer, "1" no Real).
FITS = {"Real": lambda value: _is_number(value) and math.isfinite(value),
        "Integer": lambda value: isinstance(value, numbers.Integral) and not isinstance(value, bool),
        "Boolean": lambda value: isinstance(value, bool),
        "String": lambda value: isinstance(value, str)}


def start_text(kind: str, value) -> str:
    """A validated value as FMI/SSV text (a Real round-trips exactly): for SSP and the container FMU."""
    if kind == "Real":
        return repr(float(value))
    if kind == "Boolean":
        return "true" if value else "false"
    return str(value)


@dataclass(frozen=True)
class Component:
    """One FMU instance of a system: its name, its FMU file, the model it must be, its parameter values.

    Parameters
    ----------
    name : str
        The instance's name, unique in the system and without ``.``: connections, ``order``, ``--param``
        and the result's columns (``plant.q[1]``) name variables as ``name.variable``.
    fmu : pathlib.Path or str
        The FMU file. In a JSON file, relative to the file's folder.
    model : str or None
        The ``modelName`` the FMU's modelDescription must have (``TwoLinkPlant``, ``FLMPCController``), or
        None (the default) to accept any model. The master knows no model: the studies and the API check a
        project model's parameters against its declarations (range, cross-setting rules such as ``N2 >= N1``;
        orchestrator/studies/models.py) before the FMU is loaded.
    parameters : dict
        Values set before initialization, by FMI variable name (``{"lambda": 1e-3, "tau_max[1]": 150.0}``):
        parameters, or the start values of inputs no connection sets. A value must fit the variable's FMI type without conversion
        (a JSON ``2.0`` is no Integer, ``"1"`` no Real; true/false for a Boolean). Default: none, the
        FMU's own start values.
    """
    name: str
    fmu: Path
    model: str | None = None
    parameters: dict = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "fmu", Path(self.fmu))
        object.__setattr__(self, "parameters", dict(self.parameters))


class Wire(NamedTuple):
    """A validated connection: `output` of component `source` to `input` of `target` (FMPy variables)."""
    source: str
    output: Any
    target: str
    input: Any


@dataclass(frozen=True)
class SystemDescription:
    """A system of FMU instances the master co-simulates: components, connections, step, master, order.

    Constructing one validates it against the FMUs' modelDescriptions (see the module docstring); a problem
    is a one-line UserError naming the component, variable or file.

    Parameters
    ----------
    components : sequence of Component
        The FMU instances, at least one, with unique names.
    connections : sequence of (str, str)
        Pairs ``("source.output", "target.input")``: after each communication step the master sets the
        input to the output's value. Both ends Real, or both Integer; each input connected once; an input
        left unconnected keeps its start value. Default: none.
    step : float
        The communication step in s, >= 1e-9 (a nanosecond; default 0.01). It must divide the controller's sampling time
        ``Ts`` when a controller is in the system.
    master : str
        How the master orders a communication step: ``"gauss-seidel"`` (default) steps the components one
        after the other in ``order`` and hands each one's outputs on before the next steps (no delay from
        controller to plant); ``"jacobi"`` steps all from the same values, then exchanges (what FMPy's SSP
        runner and libcosim do: the plant sees the controller's torque one step late); ``"container"`` is Jacobi
        too, run inside FMPy's container FMU (orchestrator/cosim/container.py): the same numbers, the exchange in C.
    order : sequence of str or None
        The components' names in the order they step (each once). None (default): the order of
        ``components``. Only the ``gauss-seidel`` master depends on it.
    """
    components: tuple[Component, ...]
    connections: tuple[tuple[str, str], ...] = ()
    step: float = STEP
    master: str = MASTER
    order: tuple[str, ...] | None = None  # None: the components' order (a tuple after __post_init__)
    if TYPE_CHECKING:  # derived by __post_init__, not part of the description
        _models: dict[str, Any] = field(init=False)
        _variables: dict[str, dict[str, Any]] = field(init=False)
        wires: tuple[Wire, ...] = field(init=False)

    def __post_init__(self):
        object.__setattr__(self, "components", tuple(self.components))
        object.__setattr__(self, "connections", tuple(tuple(c) for c in self.connections))
        names = [c.name for c in self.components]
        object.__setattr__(self, "order", tuple(names if self.order is None else self.order))
        if not (_is_number(self.step) and math.isfinite(self.step) and self.step > 0):
            raise UserError(f"system step = {self.step!r}: must be a number > 0")
        if self.step < SMALLEST_STEP:
            raise UserError(f"system step = {self.step!r}: must be >= {SMALLEST_STEP:g} s (a nanosecond)")
        object.__setattr__(self, "step", float(self.step))
        if self.master not in MASTERS:
            raise UserError(f"master {self.master!r}: must be one of {', '.join(MASTERS)}")
        if not self.components:
            raise UserError("system: no components")
        models = {}
        for component in self.components:
            if not isinstance(component.name, str) or not component.name or "." in component.name:
                raise UserError(f"component name {component.name!r}: must be non-empty and without '.'")
            if component.name in models:
                raise UserError(f"component name {component.name!r}: used twice")
            models[component.name] = checked_fmu(component.fmu, component.model)
        object.__setattr__(self, "_models", models)
        object.__setattr__(self, "_variables", {name: {v.name: v for v in model.modelVariables}
                                                for name, model in models.items()})
        for component in self.components:
            for name, value in component.parameters.items():
                self._check_value(component, name, value)
        if sorted(self.order) != sorted(names):
            raise UserError(f"order {list(self.order)}: must name each component once ({', '.join(names)})")
        object.__setattr__(self, "wires", self._wires())
        self._check_inputs_set()

    def model(self, component: str):
        """The FMPy ModelDescription of the component's FMU."""
        return self._models[component]

    def component(self, name: str) -> Component:
        """The component called `name`."""
        for component in self.components:
            if component.name == name:
                return component
        raise UserError(f"no component named {name!r} (components: {', '.join(self.order or ())})")

    def parse_value(self, component: str, name: str, text: str):
        """The value of `text` for variable `name` of `component`, by its FMI type (the studies parse the project's
        models' parameters by their declarations: orchestrator/studies/models.py)."""
        kind = self.variable(self.component(component).name, name).type
        try:
            return parse_text({"Real": float, "Integer": int, "String": str, "Boolean": bool}[kind], text)
        except (KeyError, ValueError):
            raise UserError(f"{component}.{name} = {text!r}: not a valid {kind} value") from None

    def with_parameters(self, changes: dict[str, dict]) -> "SystemDescription":
        """The same system with parameter values changed: {component: {name: value}}; validated."""
        for name in changes:
            self.component(name)
        components = tuple(replace(c, parameters={**c.parameters, **changes.get(c.name, {})}) for c in self.components)
        return replace(self, components=components)

    def variable(self, component: str, name: str):
        """The FMPy ScalarVariable `name` of the component."""
        if name not in self._variables[component]:
            path = next(c.fmu for c in self.components if c.name == component)
            raise UserError(f"FMU {path} ({component}): no variable named {name!r}"
                            f"{did_you_mean(name, self._variables[component])}")
        return self._variables[component][name]

    def _check_value(self, component: Component, name: str, value):
        v = self.variable(component.name, name)
        where = f"{component.name}.{name} = {value!r}"
        if v.causality not in ("parameter", "input"):
            raise UserError(f"{where}: {name} is not a parameter or input (causality {v.causality})")
        if not FITS.get(v.type, lambda _: False)(value):
            raise UserError(f"{where}: not a valid {v.type} value")

    def _check_inputs_set(self):
        """An input given a value must be one no connection sets (a constant input): else the value is lost."""
        sources = {(wire.target, wire.input.name): f"{wire.source}.{wire.output.name}" for wire in self.wires}
        for component in self.components:
            for name, value in component.parameters.items():
                if (component.name, name) in sources:
                    raise UserError(f"{component.name}.{name} = {value!r}: {name} is an input set by the connection "
                                    f"from {sources[component.name, name]}, not a parameter")

    def parameter_values(self, component: str) -> dict:
        """The values `component` is given for its parameters (without those for its unconnected inputs)."""
        return {name: value for name, value in self.component(component).parameters.items()
                if self.variable(component, name).causality == "parameter"}

    def _wires(self) -> tuple[Wire, ...]:
        wires: list[Wire] = []
        connected: set[str] = set()
        for source, target in self.connections:
            ends = []
            for end, causality in ((source, "output"), (target, "input")):
                component, _, variable = end.partition(".")
                if not variable:
                    raise UserError(f"connection {source} -> {target}: {end!r} must be 'component.variable'")
                if component not in self._models:
                    raise UserError(f"connection {source} -> {target}: no component named {component!r}")
                v = self.variable(component, variable)
                if v.causality != causality or v.type not in CONNECTED_TYPES:
                    raise UserError(f"connection {source} -> {target}: {end} is not a Real or Integer {causality}")
                ends += [component, v]
            wire = Wire(*ends)
            if wire.output.type != wire.input.type:
                raise UserError(f"connection {source} -> {target}: {wire.output.type} output to "
                                f"{wire.input.type} input")
            if target in connected:
                raise UserError(f"connection {source} -> {target}: {target} is already connected")
            connected.add(target)
            wires.append(wire)
        return tuple(wires)

    @classmethod
    def from_dict(cls, data, folder: Path = Path(".")) -> "SystemDescription":
        """The system of a JSON-shaped dict (see the module docstring); FMU paths relative to `folder`."""
        system = _json_fields(cls, data, "")
        system["components"] = [Component(**{**_json_fields(Component, c, f"components[{i}]."),
                                             "fmu": Path(folder) / c["fmu"]})
                                for i, c in enumerate(system["components"])]
        for i, connection in enumerate(system.get("connections", [])):
            if not (isinstance(connection, list) and len(connection) == 2
                    and all(isinstance(end, str) for end in connection)):
                raise UserError(f"connections[{i}]: must be a pair of strings [\"component.output\", "
                                f"\"component.input\"]")
        for i, name in enumerate(system.get("order", [])):
            if not isinstance(name, str):
                raise UserError(f"order[{i}]: must be a string")
        return cls(**system)

    @classmethod
    def from_json(cls, path: Path) -> "SystemDescription":
        """The system in the JSON file at `path`; every problem is a UserError naming the file (and the key)."""
        path = Path(path)
        text = read_bounded(path, "system file", MAX_SYSTEM_FILE, "a system file")
        try:
            data = json.loads(text.decode("utf-8"), object_pairs_hook=_unique_keys)
            return cls.from_dict(data, path.parent)
        except UnicodeDecodeError as error:
            raise UserError(f"system file {path}: not UTF-8 text (byte {error.object[error.start]:#04x} at "
                            f"offset {error.start})") from None
        except json.JSONDecodeError as error:
            raise UserError(f"system file {path}: not JSON ({error.msg}, line {error.lineno} "
                            f"column {error.colno})") from None
        except RecursionError:
            raise UserError(f"system file {path}: nested too deeply") from None
        except ValueError as error:  # e.g. an integer of more digits than Python converts
            raise UserError(f"system file {path}: not JSON ({error})") from None
        except UserError as error:
            raise UserError(f"system file {path}: {error}") from None

    def to_json(self) -> str:
        """The system as JSON text, which `from_json` reads back."""
        return json.dumps(asdict(self), indent=2, default=str)


# The JSON type of each field of SystemDescription and Component.
JSON_TYPES: dict[str, Any] = {"components": list, "connections": list, "step": numbers.Real, "master": str, "order": list,
                              "name": str, "fmu": str, "model": (str, type(None)), "parameters": dict}


def _json_fields(cls, data, where: str) -> dict:
    """The JSON object `data` as keyword arguments of the dataclass `cls`: known keys, all required ones, typed."""
    if not isinstance(data, dict):
        raise UserError(f"{where.rstrip('.') or 'the system'}: must be a JSON object")
    known = {f.name: f for f in fields(cls)}
    for key, value in data.items():
        if key not in known:
            raise UserError(f"{where}{key}: unknown key{did_you_mean(key, known)} (known: {', '.join(known)})")
        expected = JSON_TYPES[key]
        if not isinstance(value, expected) or (isinstance(value, bool) and expected is numbers.Real):
            raise UserError(f"{where}{key} = {value!r}: must be a JSON {_json_type_name(expected)}")
    for name, f in known.items():
        if name not in data and f.default is MISSING and f.default_factory is MISSING:
            raise UserError(f"{where}{name}: missing")
    return dict(data)


def _json_type_name(expected) -> str:
    names = {list: "array", dict: "object", str: "string", numbers.Real: "number", type(None): "null"}
    return " or ".join(names[t] for t in (expected if isinstance(expected, tuple) else (expected,)))


def _unique_keys(pairs) -> dict:
    keys = [key for key, _ in pairs]
    for key in keys:
        if keys.count(key) > 1:
            raise UserError(f"{key}: given twice")
    return dict(pairs)
