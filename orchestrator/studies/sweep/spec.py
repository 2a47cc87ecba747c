"""The SPEC of `twolink sweep`: a TOML file naming the points of a parameter study.

    stop_time = 10.0            # s, every point (default 10)
    timeout = 120               # s per point; a point still running then is recorded as failed (default 300)
    master = "gauss-seidel"     # the master ordering; a list makes it an axis (default gauss-seidel)

    [grid]                      # every combination of the values listed (a single value: fixed)
    "controller.Nu" = [2, 3, 5, 10]
    "controller.tail" = ["zero", "hold"]
    "controller.lambda" = [1e-6, 1e-5, 1e-4, 1e-3]
    "controller.solver" = "ldp"
    "plant.m2" = {scale = [0.8, 1.0, 1.2], also = ["I2"]}
    reference = [{kind = "square"}, {kind = "square", amplitude = [0.25, 0.5]},
                 {kind = "sine", amplitude = [0.2, 0.625], period = 1.1}]

    [random]                    # `samples` draws (numpy, `seed`), each crossed with every grid point
    samples = 20
    seed = 1
    "controller.lambda" = {log_uniform = [1e-6, 1e-2]}
    "controller.N2" = {integers = [10, 30]}          # inclusive
    "controller.mapping" = {choice = ["box", "exact"]}
    "plant.m1" = {scale_uniform = [0.9, 1.1]}

Names are the FMUs' own parameter names (`twolink parameters`), prefixed by the instance:
`controller.NAME`, `plant.NAME` (`controller.arm.m2`, `plant."tau_max[1]"` in TOML needs the quotes
around the bracketed part). Dotted keys may be written quoted ("controller.Nu") or as TOML tables
(controller.Nu, [grid.controller]); both mean the same.

Model mismatch: `plant.X = {scale = S}` for an arm parameter X (m1 m2 l1 l2 lc1 lc2 I1 I2 g) sets the
plant's X to S times the controller's model of it (`controller.arm.X`, its default unless the point sets
it); `also = [...]` scales other arm parameters by the same factor (a payload on link 2: m2 and I2).
The result records the factor as the column `plant.X.scale`.

`reference`: tables of `kind` (step, square, sine) and optionally `amplitude` (a pair), `period`,
`offset` (a pair): the controller's built-in reference (`controller.reference`, `reference_amplitude[i]`,
`reference_period`, `reference_offset[i]`), the kind's documented default for what a table leaves out.
The result also gets a column `reference`, a label such as "square 0.5/1".

Bounded work: the points are counted before any is made; a SPEC of more than `max_points` is refused
(`twolink sweep`: 100,000 unless `--max-points N` allows more), and so is one whose points, listed, would
take more than half the memory available (POINT_MEMORY a point); listing LISTING_SAID points or more is said. `stop_time` must be at least
one communication step (10 ms) and at most 1e5 s (10^7 steps a point); `timeout` at most a day.

Every point is checked against the declarations before anything runs: an unknown name, a value of the
wrong type or out of range, a broken cross-setting rule (Nu <= N2 ...) is a one-line UserError naming
the SPEC file and "component.parameter". A point's settings (its columns) are its key for resumption.
"""
from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

from controller_fmu.reference import DEFAULTS as REFERENCE_DEFAULTS
from controller_fmu.reference import REFERENCE_KINDS
from orchestrator.cosim.files import read_bounded
from orchestrator.defaults import MASTER, MASTERS, STEP
from orchestrator.errors import UserError, did_you_mean
from orchestrator.registry import CONTROLLER, MODELS, checked_settings, declared_parameters
from plant_fmu.model import ArmParameters
from twolink_shared.declarations import parameters

TOP_LEVEL = {"stop_time", "timeout", "master", "grid", "random"}
ARM = tuple(p.name for p in parameters(ArmParameters))  # m1 m2 l1 l2 lc1 lc2 I1 I2 g
DISTRIBUTIONS = {"uniform", "log_uniform", "integers", "choice", "scale_uniform"}
LEAF_KEYS = {"scale", "also"} | DISTRIBUTIONS
REFERENCE_KEYS = {"kind", "amplitude", "period", "offset"}
MODEL_OF = {model.instance: model.name for model in MODELS.values()}  # the closed loop's instances
MAX_STOP_TIME = 1e5        # s: 10^7 steps, a result frame of about 2 GB in the runner
MAX_TIMEOUT = 86_400.0     # s per point
POINT_MEMORY = 2048        # bytes a listed point takes, about (1.1 kB measured with 5 settings columns)
LISTING_SAID = 100_000     # points from which listing them is said (they are listed at about 3,000-10,000 a second)
MAX_SPEC_FILE = 1 << 24    # bytes of a SPEC file (and its copy in a sweep folder): a few kB describe a study


@dataclass(frozen=True)
class Point:
    """One closed loop of a sweep: `settings` are its result columns (and key), the rest what the runner sets."""
    settings: dict
    controller: dict
    plant: dict
    master: str
    stop_time: float

    @functools.cached_property
    def key(self) -> str:
        """A short stable id of the settings: equal settings, equal key."""
        text = json.dumps(self.settings, sort_keys=True)
        return hashlib.sha1(text.encode()).hexdigest()[:16]

    def request(self) -> dict:
        """What a runner needs (JSON)."""
        return {"key": self.key, "controller": self.controller, "plant": self.plant,
                "master": self.master, "stop_time": self.stop_time}


@dataclass(frozen=True)
class SweepSpec:
    path: Path
    text: str
    points: tuple[Point, ...]
    columns: tuple[str, ...]   # the settings columns, in order
    stop_time: float
    timeout: float
    key: str = ""              # spec_hash: the results of a sweep folder belong to this SPEC


def _flatten(table: dict, spec_path, where: str, prefix: str = "") -> dict:
    """{"controller": {"Nu": [..]}} -> {"controller.Nu": [..]}; distribution/scale tables are leaves.

    A name given twice (a quoted "controller.Nu" and a [grid.controller] table's Nu) or an empty table is
    refused."""
    flat = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and not value:
            raise _fail(spec_path, where, f"{name} = {{}}: an empty table sets nothing")
        if isinstance(value, dict) and not (set(value) & LEAF_KEYS) and name != "reference":
            items = list(_flatten(value, spec_path, where, name + ".").items())
        else:
            items = [(name, value)]
        for flat_name, flat_value in items:
            if flat_name in flat:
                raise _fail(spec_path, where, f"{flat_name}: given twice (a quoted key and a table?)")
            flat[flat_name] = flat_value
    return flat


class _Axis:
    """One named axis: its candidate values (already checked individually)."""

    def __init__(self, where: str, name: str | tuple[str, ...], values: list):
        self.where, self.name, self.values = where, name, values


def _fail(spec_path, where, message) -> UserError:
    return UserError(f"sweep spec {spec_path}: {where}{message}")


def _check_name(spec_path, where, name) -> tuple[str, str]:
    component, dot, parameter = name.partition(".")
    if name in ("reference", "master"):
        return name, ""
    if not dot or component not in MODEL_OF:
        raise _fail(spec_path, where, f"{name}: unknown name{did_you_mean(name, [*MODEL_OF, 'reference', 'master'])}"
                                      " (controller.NAME, plant.NAME, reference or master)")
    if parameter not in declared_parameters(MODEL_OF[component]):
        suggestion = did_you_mean(parameter, declared_parameters(MODEL_OF[component]))
        raise _fail(spec_path, where, f"{name}: {MODEL_OF[component]} has no parameter {parameter!r}{suggestion} "
                                      "('twolink parameters' lists them)")
    return component, parameter


def _check_value(spec_path, where, name, value):
    """A single value of `name`, checked by its declaration (as the point will be)."""
    component, parameter = _check_name(spec_path, where, name)
    if component == "master":
        if value not in MASTERS:
            raise _fail(spec_path, where, f"master = {value!r}: must be one of {', '.join(MASTERS)}")
        return value
    if component == "reference":
        return _reference(spec_path, where, value)
    try:
        checked_settings(component, MODEL_OF[component], {parameter: value})
    except UserError as error:
        raise _fail(spec_path, where, str(error)) from None
    declared = declared_parameters(MODEL_OF[component])[parameter]
    return float(value) if declared.kind is float else value


def _reference(spec_path, where, table) -> dict:
    """A reference table as controller parameters, the kind's documented defaults filled in."""
    if not isinstance(table, dict) or "kind" not in table or set(table) - REFERENCE_KEYS:
        raise _fail(spec_path, where, f"reference = {table!r}: must be a table of kind (and amplitude, period, "
                                      "offset)")
    kind = table["kind"]
    if kind not in REFERENCE_KINDS:
        raise _fail(spec_path, where, f"reference kind = {kind!r}: must be one of {', '.join(REFERENCE_KINDS)}")
    default = {"amplitude": (0.0, 0.0), "period": 4.0, "offset": (0.0, 0.0), **REFERENCE_DEFAULTS[kind]}
    values = {"reference": kind}
    for key in ("amplitude", "offset"):
        pair = table.get(key, default[key])
        if not (isinstance(pair, (list, tuple)) and len(pair) == 2):
            raise _fail(spec_path, where, f"reference {key} = {pair!r}: must be a pair [joint 1, joint 2]")
        for i, v in enumerate(pair, start=1):
            values[f"reference_{key}[{i}]"] = v
    values["reference_period"] = table.get("period", default["period"])
    try:
        checked_settings(CONTROLLER.instance, CONTROLLER.name, values)
    except UserError as error:
        raise _fail(spec_path, where, f"reference {table!r}: {error}") from None
    return {k: float(v) if k != "reference" else v for k, v in values.items()}


def _scale(spec_path, where, name, factor, also) -> dict:
    component, parameter = _check_name(spec_path, where, name)
    if component != "plant" or parameter not in ARM:
        raise _fail(spec_path, where, f"{name}: scale applies to the plant's arm parameters only "
                                      f"(plant.{', plant.'.join(ARM)})")
    for other in also:
        if other not in ARM:
            raise _fail(spec_path, where, f"{name} also = {other!r}: must be one of {', '.join(ARM)}")
    if isinstance(factor, bool) or not isinstance(factor, (int, float)) or not (math.isfinite(factor) and factor > 0):
        raise _fail(spec_path, where, f"{name} scale = {factor!r}: must be a number > 0")
    return {"scale": float(factor), "parameters": (parameter, *also)}


def _axis_length(value) -> int:
    """How many values the [grid] entry `value` gives (_grid_axis's, before checking them)."""
    if isinstance(value, dict) and isinstance(value.get("scale"), list):
        return len(value["scale"])
    return len(value) if isinstance(value, list) else 1


def _grid_axis(spec_path, name, value) -> _Axis:
    where = "[grid] "
    if isinstance(value, dict):  # {scale = [...], also = [...]}
        if set(value) - {"scale", "also"} or "scale" not in value:
            raise _fail(spec_path, where, f"{name} = {value!r}: a table in [grid] must be {{scale = [...], "
                                          "also = [...]}")
        factors = value["scale"] if isinstance(value["scale"], list) else [value["scale"]]
        also = value.get("also", [])
        return _Axis(where, name, [_scale(spec_path, where, name, f, also) for f in factors])
    values = value if isinstance(value, list) else [value]
    if not values:
        raise _fail(spec_path, where, f"{name} = []: an axis needs at least one value")
    return _Axis(where, name, [_check_value(spec_path, where, name, v) for v in values])


def _random_samples(spec_path, table) -> int:
    samples = table.get("samples")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise _fail(spec_path, "[random] ", f"samples = {samples!r}: must be an integer >= 1")
    return samples


def _random_axes(spec_path, table) -> list[_Axis]:
    import numpy as np

    where = "[random] "
    table = dict(table)
    samples, seed = _random_samples(spec_path, table), table.pop("seed", None)
    table.pop("samples")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise _fail(spec_path, where, f"seed = {seed!r}: must be an integer >= 0 (the draws are reproducible)")
    rng = np.random.default_rng(seed)
    columns = {}
    for name, dist in _flatten(table, spec_path, where).items():
        if not (isinstance(dist, dict) and len(set(dist) & DISTRIBUTIONS) == 1
                and set(dist) <= DISTRIBUTIONS | {"also"}):
            raise _fail(spec_path, where, f"{name} = {dist!r}: must be one of {{uniform = [a, b]}}, "
                                          "{log_uniform = [a, b]}, {integers = [a, b]}, {choice = [...]}, "
                                          "{scale_uniform = [a, b], also = [...]}")
        (kind,) = set(dist) & DISTRIBUTIONS
        arg = dist[kind]
        if kind == "choice":
            if not isinstance(arg, list) or not arg:
                raise _fail(spec_path, where, f"{name} choice = {arg!r}: must be a non-empty list")
            draws = [arg[int(i)] for i in rng.integers(0, len(arg), samples)]
        else:
            number = int if kind == "integers" else (int, float)
            if not (isinstance(arg, list) and len(arg) == 2 and all(isinstance(a, number) and not isinstance(a, bool)
                                                                     and math.isfinite(a) for a in arg)
                    and arg[0] <= arg[1]):
                what = "integers" if kind == "integers" else "finite numbers"
                raise _fail(spec_path, where, f"{name} {kind} = {arg!r}: must be [low, high], {what}, low <= high")
            low, high = arg
            if kind == "integers":
                draws = [int(v) for v in rng.integers(low, high + 1, samples)]
            elif kind == "log_uniform":
                if low <= 0:
                    raise _fail(spec_path, where, f"{name} log_uniform = {arg!r}: bounds must be > 0")
                draws = [float(v) for v in np.exp(rng.uniform(math.log(low), math.log(high), samples))]
            else:
                draws = [float(v) for v in rng.uniform(low, high, samples)]
        if kind == "scale_uniform":
            columns[name] = [_scale(spec_path, where, name, f, dist.get("also", [])) for f in draws]
        else:
            columns[name] = [_check_value(spec_path, where, name, v) for v in draws]
    # the random part is one axis whose values are the samples (all names drawn together)
    return [_Axis(where, tuple(columns), list(zip(*columns.values())))] if columns else []


@functools.lru_cache(maxsize=4096)
def _checked(component: str, items: tuple):
    """checked_settings once for each distinct setting of a component (points share most of theirs)."""
    checked_settings(component, MODEL_OF[component], dict(items))


def _settings_of(assignment: dict, spec_path) -> Point:
    """The point of one combination {name: value} (values as the axes checked them)."""
    settings: dict = {}
    controller: dict = {}
    plant: dict = {}
    scales: dict = {}
    master = MASTER
    for name, value in assignment.items():
        if name == "master":
            master = settings["master"] = value
        elif name == "reference":
            controller.update(value)
            settings["reference"] = (f"{value['reference']} {value['reference_amplitude[1]']:g}/"
                                     f"{value['reference_amplitude[2]']:g}")
            settings.update({f"controller.{k}": v for k, v in value.items()})
        elif isinstance(value, dict):  # a scale
            settings[f"{name}.scale"] = value["scale"]
            scales[name] = value
        else:
            component, _, parameter = name.partition(".")
            (controller if component == "controller" else plant)[parameter] = value
            settings[name] = value
    if "master" not in settings:
        settings["master"] = master
    arm_defaults = declared_parameters(CONTROLLER.name)
    for name, value in scales.items():
        for parameter in value["parameters"]:
            model = controller.get(f"arm.{parameter}", arm_defaults[f"arm.{parameter}"].default)
            if parameter in plant:
                raise _fail(spec_path, "", f"plant.{parameter}: set both directly and by a scale")
            plant[parameter] = value["scale"] * model
    for component, values in (("controller", controller), ("plant", plant)):
        try:
            _checked(component, tuple(values.items()))
        except UserError as error:
            point = ", ".join(f"{k} = {v!r}" for k, v in settings.items())
            raise _fail(spec_path, "", f"{error} (point {point})") from None
    return Point(settings, controller, plant, master, 0.0)


def load_spec(path: Path, max_points: int | None = None, say=None) -> SweepSpec:
    """The SPEC at `path`, every point checked; UserError (one line, naming the file) on any problem.

    `say(line)`: told how far the listing is, every 10 % or 30 s, for a SPEC of LISTING_SAID points or more."""
    path = Path(path)
    try:
        text = read_bounded(path, "sweep spec", MAX_SPEC_FILE, "a SPEC file").decode()
    except UnicodeDecodeError as error:
        raise UserError(f"sweep spec {path}: not UTF-8 text (byte {error.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise UserError(f"sweep spec {path}: not TOML ({error})") from None
    return spec_from_dict(data, path, text, max_points, say)


def spec_hash(data: dict) -> str:
    """The SPEC as run, whatever its layout or comments: the key of a sweep folder's results."""
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()


def _bounded(path, name, value, low, high, low_text):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
        raise _fail(path, "", f"{name} = {value!r}: must be a number > 0")
    if not low <= value <= high:
        raise _fail(path, "", f"{name} = {value!r}: must be at least {low_text} and at most {high:g} s")


def _check_listable(path, count: int):
    """A one-line UserError if the points of a SPEC, all listed at once, would take more than half the memory."""
    from orchestrator.cosim.files import size_text
    from orchestrator.cosim.resources import available_memory

    available = available_memory()
    if available is not None and count * POINT_MEMORY > available // 2:
        raise _fail(path, "", f"{count:,} points: listing them would take about {size_text(count * POINT_MEMORY)}, "
                              f"more than half the memory available ({size_text(available)}): split the study")


class _Listing:
    """Progress of listing a SPEC's points, for `say` (one line every 10 % or 30 s) when there are many."""

    def __init__(self, total: int, say=None):
        self.total, self.say, self.done = total, say if total >= LISTING_SAID else None, 0
        self.next_tenth, self.last = 1, time.monotonic()

    def update(self):
        self.done += 1
        if self.say is None:
            return
        now = time.monotonic()
        if self.done * 10 >= self.next_tenth * self.total or now - self.last >= 30:
            self.next_tenth, self.last = self.done * 10 // self.total + 1, now
            self.say(f"listing the SPEC's points: {self.done:,}/{self.total:,} ({100 * self.done // self.total} %)")


def spec_from_dict(data: dict, path: Path = Path("<spec>"), text: str = "",
                   max_points: int | None = None, say=None) -> SweepSpec:
    unknown = set(data) - TOP_LEVEL
    if unknown:
        key = sorted(unknown)[0]
        raise _fail(path, "", f"{key}: unknown key{did_you_mean(key, TOP_LEVEL)} (known: {', '.join(sorted(TOP_LEVEL))})")
    stop_time, timeout = data.get("stop_time", 10.0), data.get("timeout", 300.0)
    _bounded(path, "stop_time", stop_time, STEP, MAX_STOP_TIME, f"the communication step {STEP:g} s")
    _bounded(path, "timeout", timeout, 0.0, MAX_TIMEOUT, "0")
    grid = data.get("grid", {})
    if not isinstance(grid, dict) or not isinstance(data.get("random", {}), dict):
        raise _fail(path, "", "[grid] and [random] must be tables")
    grid = _flatten(grid, path, "[grid] ")
    if "master" in data:
        if "master" in grid:
            raise _fail(path, "", "master: given both at the top level and in [grid]")
        grid["master"] = data["master"]
    count = math.prod(_axis_length(value) for value in grid.values())  # before any point is made
    if "random" in data:
        count *= _random_samples(path, data["random"])
    if max_points is not None and count > max_points:
        raise _fail(path, "", f"{count:,} points, more than {max_points:,}: split the study, or allow it "
                              f"with --max-points {count}")
    _check_listable(path, count)
    axes = [_grid_axis(path, name, value) for name, value in grid.items()]
    if "random" in data:
        random_axes = _random_axes(path, data["random"])
        for name in (random_axes[0].name if random_axes else ()):
            if name in grid:
                raise _fail(path, "[random] ", f"{name}: also in [grid]")
        axes += random_axes
    points, seen = [], set()
    listing = _Listing(count, say)
    for combination in itertools.product(*(axis.values for axis in axes)):
        listing.update()
        assignment: dict = {}
        for axis, value in zip(axes, combination):
            if isinstance(axis.name, tuple):
                assignment.update(zip(axis.name, value))
            else:
                assignment[axis.name] = value
        point = _settings_of(assignment, path)
        settings = {**point.settings, "stop_time": float(stop_time)}
        point = Point(settings, point.controller, point.plant, point.master, float(stop_time))
        if point.key not in seen:  # equal settings (e.g. a repeated value) are one point
            seen.add(point.key)
            points.append(point)
    columns = tuple(points[0].settings) if points else ()
    return SweepSpec(path, text, tuple(points), columns, float(stop_time), float(timeout), spec_hash(data))
