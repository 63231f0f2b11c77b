"""Parameter studies: a base scenario and axes of values, expanded into ordinary scenarios.

A sweep in the configuration::

    sweeps:
      hardness:
        base: weakpoly_flat                  # a scenario of the config
        seeds: {first: 10000, count: 100}    # per point, see below
        mode: grid                           # or zip
        set: {protocol.max_quench_steps: 500000}  # optional: the same at every point
        axes:
          bottom.stiffness_ratio: [1, 2, 5]            # a scenario field path: values
          bottom:                                      # whole values need labels
            values: [{shape: arcs, arc_radius: 20}, {shape: arcs, arcs: [...]}]
            labels: [hillvalley, cusps]

expands into one scenario per point (the grid of all combinations, or with
``mode: zip`` the lists taken side by side), named ``{sweep}-{label}[-{label}...]``
with the label of each axis value (``stiffness_ratio_5``, ``radius_max_0p51``, or the
given label).  A point is the base scenario's merged entry with each axis value set
at its path (a value replaces what was there); it is validated like any scenario,
cached like any scenario, and anything that takes a scenario name takes it.

Seeds: point number ``j`` of the sweep takes the seeds ``first + j count .. first +
(j + 1) count - 1``, so no two points share a realization and none shares one with
the base (choose ``first`` beyond the base's seeds).  ``j`` counts the values of each
axis in mixed radix 100 (``j = i_1 + 100 i_2 + ...`` for the value indices i_a; the
value index itself under ``zip``): appending a value to any axis adds points and
keeps every existing point's seeds, so only the new points run.  Inserting a value
in the middle of a list moves the seeds of the values after it.
"""

from __future__ import annotations

import copy
import itertools
import re
from dataclasses import dataclass
from typing import Any

import jsonschema

from .params import SCENARIO_NAME, ConfigError

#: Values per axis: the radix of the point numbers that pick the seeds.
MAX_AXIS_VALUES = 100
#: Fields a sweep may not set: they choose realizations, not physics.
NOT_SWEPT = ("realizations", "seeds")
LABEL = re.compile(r"[A-Za-z0-9_-]+")


@dataclass(frozen=True)
class Axis:
    """One swept scenario field.

    Attributes
    ----------
    path : str
        Dotted field path in a scenario entry (``deformation``, ``radius.max``,
        ``protocol.gas_speed``, ``friction.mu``, ``bottom``).
    values : tuple
        The values, in order.
    labels : tuple of str
        One file-name-safe label per value (for point names and string coordinates).
    """

    path: str
    values: tuple[Any, ...]
    labels: tuple[str, ...]

    @property
    def name(self) -> str:
        """The axis's dimension name in the summary: the path with '_' for '.'."""
        return self.path.replace(".", "_")

    @property
    def numeric(self) -> bool:
        """True when every value is a number (a numeric coordinate)."""
        return all(isinstance(v, int | float) and not isinstance(v, bool) for v in self.values)


@dataclass(frozen=True)
class Point:
    """One scenario of a sweep: its name, value index per axis and seeds."""

    name: str
    index: tuple[int, ...]
    first_seed: int


@dataclass(frozen=True)
class Sweep:
    """A validated sweep (see the module doc)."""

    name: str
    base: str
    mode: str
    axes: tuple[Axis, ...]
    first_seed: int
    count: int
    #: Fields set at every point, as (path, value) pairs (the config's ``set``).
    fixed: tuple[tuple[str, Any], ...] = ()

    def points(self) -> list[Point]:
        """Every point, in grid (first axis slowest) or zip order."""
        if self.mode == "zip":
            indices = [(i,) * len(self.axes) for i in range(len(self.axes[0].values))]
        else:
            indices = list(itertools.product(*(range(len(a.values)) for a in self.axes)))
        out = []
        for index in indices:
            label = "-".join(a.labels[i] for a, i in zip(self.axes, index))
            j = (
                index[0]
                if self.mode == "zip"
                else sum(i * MAX_AXIS_VALUES**k for k, i in enumerate(index))
            )
            out.append(Point(f"{self.name}-{label}", index, self.first_seed + j * self.count))
        return out

    def value(self, point: Point, axis: Axis) -> Any:
        return axis.values[point.index[self.axes.index(axis)]]


def format_label(axis_path: str, value: Any) -> str:
    """The default label of a scalar value: ``{last path part}_{value}``, '.' -> 'p', '-' -> 'm'."""
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise ConfigError(
            f"axis {axis_path!r}: value {value!r} is not a number or string; "
            "give the axis as {values: [...], labels: [...]}"
        )
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        text = str(int(value))
    else:
        text = str(value)
    text = text.replace(".", "p").replace("-", "m").replace("+", "")
    return f"{axis_path.rsplit('.', 1)[-1]}_{text}"


def _field_schema(schema: dict[str, Any], path: str, where: str) -> dict[str, Any]:
    """The schema node of a scenario field path, with $refs resolved."""
    defs = schema["$defs"]
    node = defs["scenario_fields"]
    done: list[str] = []
    for part in path.split("."):
        while "$ref" in node:
            node = {
                **defs[node["$ref"].rsplit("/", 1)[-1]],
                **{k: v for k, v in node.items() if k != "$ref"},
            }
        props = node.get("properties")
        if not props or part not in props:
            at = ".".join(done) or "a scenario"
            allowed = ", ".join(sorted(props)) if props else "none (not a mapping)"
            raise ConfigError(
                f"{where}: unknown scenario field {path!r} ({part!r} is not a "
                f"field of {at}; allowed: {allowed})"
            )
        node = props[part]
        done.append(part)
    while "$ref" in node:
        node = {
            **defs[node["$ref"].rsplit("/", 1)[-1]],
            **{k: v for k, v in node.items() if k != "$ref"},
        }
    return node


def _axis(schema: dict[str, Any], path: str, spec: Any, where: str) -> Axis:
    if path.split(".")[0] in NOT_SWEPT:
        raise ConfigError(
            f"{where}: {path!r} chooses realizations, not physics; set the sweep's seeds instead"
        )
    node = _field_schema(schema, path, where)
    if isinstance(spec, dict):
        values, labels = list(spec["values"]), spec.get("labels")
    else:
        values, labels = list(spec), None
    if not values:
        raise ConfigError(f"{where}: the list of values is empty")
    if len(values) > MAX_AXIS_VALUES:
        raise ConfigError(f"{where}: {len(values)} values, at most {MAX_AXIS_VALUES}")
    validator = jsonschema.Draft202012Validator({**node, "$defs": schema["$defs"]})
    for i, value in enumerate(values):
        error = jsonschema.exceptions.best_match(validator.iter_errors(value))
        if error is not None:
            raise ConfigError(
                f"{where}[{i}]: value {value!r} is not allowed for {path!r}: {error.message}"
            )
    if labels is None:
        labels = [format_label(path, v) for v in values]
    elif len(labels) != len(values):
        raise ConfigError(f"{where}.labels: {len(labels)} labels for {len(values)} values")
    for label in labels:
        if not isinstance(label, str) or LABEL.fullmatch(label) is None:
            raise ConfigError(
                f"{where}.labels: {label!r} is not a file-name-safe label "
                "(letters, digits, '_' and '-')"
            )
    if len(set(labels)) != len(labels):
        raise ConfigError(f"{where}: two values have the same label; labels: {', '.join(labels)}")
    return Axis(path, tuple(values), tuple(labels))


def parse(config: dict[str, Any], schema: dict[str, Any]) -> dict[str, Sweep]:
    """The config's ``sweeps`` section as Sweep objects (schema-valid input assumed).

    Raises ConfigError naming the sweep and the axis for an unknown base or field path,
    an empty or ill-typed value list, zipped lists of different lengths, or a point
    name that is not a safe file name.
    """
    sweeps = {}
    scenarios = config.get("scenarios", {})
    for name, spec in (config.get("sweeps") or {}).items():
        where = f"sweeps.{name}"
        if spec["base"] not in scenarios:
            raise ConfigError(
                f"{where}.base: unknown scenario {spec['base']!r}; defined: "
                f"{', '.join(sorted(scenarios))}"
            )
        mode = spec.get("mode", "grid")
        axes = tuple(
            _axis(schema, path, values, f"{where}.axes.{path}")
            for path, values in spec["axes"].items()
        )
        if mode == "zip" and len({len(a.values) for a in axes}) > 1:
            sizes = ", ".join(f"{a.path}: {len(a.values)}" for a in axes)
            raise ConfigError(f"{where}: mode zip needs lists of one length; got {sizes}")
        fixed = tuple(
            (path, _axis(schema, path, [value], f"{where}.set.{path}").values[0])
            for path, value in (spec.get("set") or {}).items()
        )
        swept = {a.path for a in axes} & {path for path, _ in fixed}
        if swept:
            raise ConfigError(f"{where}.set: {', '.join(sorted(swept))} is also an axis")
        sweep = Sweep(
            name,
            spec["base"],
            mode,
            axes,
            spec["seeds"]["first"],
            spec["seeds"]["count"],
            fixed,
        )
        for point in sweep.points():
            if SCENARIO_NAME.fullmatch(point.name) is None:
                raise ConfigError(
                    f"{where}: point name {point.name!r} is not a safe file-name "
                    "component of at most 64 characters; shorten the sweep name "
                    "or give the axes shorter labels"
                )
        sweeps[name] = sweep
    return sweeps


def _set(entry: dict[str, Any], path: str, value: Any) -> None:
    *parents, leaf = path.split(".")
    node = entry
    for part in parents:
        node = node.setdefault(part, {})
    node[leaf] = copy.deepcopy(value)


def point_entries(sweep: Sweep, base_entry: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Point name -> scenario entry: the base's merged entry with ``set`` and the axis values."""
    base = copy.deepcopy(base_entry)
    for key in NOT_SWEPT:
        base.pop(key, None)
    for path, value in sweep.fixed:
        _set(base, path, value)
    entries = {}
    for point in sweep.points():
        entry = copy.deepcopy(base)
        for axis in sweep.axes:
            _set(entry, axis.path, sweep.value(point, axis))
        entry["seeds"] = {"first": point.first_seed, "count": sweep.count}
        entries[point.name] = entry
    return entries


def coordinate(axis: Axis) -> list[Any]:
    """The axis's coordinate values: the numbers, or the labels for other values."""
    return [float(v) for v in axis.values] if axis.numeric else list(axis.labels)


def check_seed_ranges(sweeps: dict[str, Sweep]) -> None:
    """Refuse two points (of any sweeps) whose seed ranges overlap."""
    ranges = sorted(
        (p.first_seed, p.first_seed + s.count, p.name) for s in sweeps.values() for p in s.points()
    )
    for (lo0, hi0, a), (lo1, hi1, b) in itertools.pairwise(ranges):
        if lo1 < hi0:
            raise ConfigError(
                f"sweeps: the seeds of {a} ({lo0} .. {hi0 - 1}) and {b} "
                f"({lo1} .. {hi1 - 1}) overlap; give the sweeps seed ranges "
                f"further apart (a sweep spans count x {MAX_AXIS_VALUES}^axes "
                "seeds in grid mode)"
            )


__all__ = [
    "Axis",
    "MAX_AXIS_VALUES",
    "Point",
    "Sweep",
    "check_seed_ranges",
    "coordinate",
    "format_label",
    "parse",
    "point_entries",
]
