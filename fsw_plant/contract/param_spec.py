"""Parameter specs (pure): one ``ParamSpec`` per node parameter, with its type, unit, range,
choices, description and checks; the ``--help`` text and the docs' tables come from them.

``fsw_plant.contract.params`` declares them on a node and checks changes with them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

KINDS = ("bool", "int", "float", "str", "float[]", "str[]")


def _kind_of(default: object) -> str:
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, int):
        return "int"
    if isinstance(default, float):
        return "float"
    if isinstance(default, str):
        return "str"
    if isinstance(default, list | tuple) and default and all(isinstance(v, str)
                                                             for v in default):
        return "str[]"
    return "float[]"


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: ``default`` (its type sets the kind unless ``kind`` is given),
    ``description``, ``unit``, inclusive range ``low``..``high`` or exclusive lower bound
    ``above`` (numbers, and each element of a float array), ``choices`` (strings), ``length``
    (arrays), ``read_only`` and ``check`` (an extra rule: value -> reason, '' if fine)."""

    name: str
    default: object
    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    length: int | None = None
    read_only: bool = False
    kind: str = ""
    check: Callable[[object], str] | None = None
    above: float | None = None

    def __post_init__(self) -> None:
        if not self.kind:
            object.__setattr__(self, "kind", _kind_of(self.default))
        if self.kind not in KINDS:
            raise ValueError(f"{self.name}: unknown kind {self.kind!r}")

    def coerce(self, value: object) -> object:
        """``value`` as the spec's kind (ints as floats for float kinds; arrays as lists)."""
        if self.kind == "float":
            return float(value)
        if self.kind == "float[]":
            return [float(v) for v in value]
        if self.kind == "str[]":
            return list(value)
        return value

    def problem(self, value: object) -> str:
        """Why ``value`` is not acceptable ('' if it is)."""
        name, unit = self.name, f" {self.unit}" if self.unit else ""
        if self.kind == "bool":
            return "" if isinstance(value, bool) else f"{name} must be true or false"
        if self.kind == "str":
            if not isinstance(value, str):
                return f"{name} must be a string"
            if self.choices and value not in self.choices:
                return f"{name} must be one of {', '.join(self.choices)}, got {value!r}"
        elif self.kind in ("int", "float"):
            integral = isinstance(value, int) and not isinstance(value, bool)
            if not (integral or (self.kind == "float" and isinstance(value, float))):
                what = "an integer" if self.kind == "int" else "a number"
                return f"{name} must be {what}, got {value!r}"
            reason = self._range_problem(name, float(value), unit)
            if reason:
                return reason
        else:
            reason = self._array_problem(value, unit)
            if reason:
                return reason
        return self.check(value) if self.check is not None else ""

    def _range_problem(self, label: str, value: float, unit: str) -> str:
        if not math.isfinite(value):
            return f"{label} must be finite, got {value}"
        if self.above is not None and not value > self.above:
            return f"{label} must be > {self.above:g}{unit}, got {value:g}"
        low = -math.inf if self.low is None else self.low
        high = math.inf if self.high is None else self.high
        if not low <= value <= high:
            return f"{label} = {value:g}{unit} is outside [{low:g}, {high:g}]{unit}"
        return ""

    def _array_problem(self, value: object, unit: str) -> str:
        name = self.name
        if isinstance(value, str | bytes) or not hasattr(value, "__len__"):
            return f"{name} must be a list"
        values = list(value)
        if self.length is not None and len(values) != self.length:
            return f"{name} needs {self.length} values, got {len(values)}"
        for i, v in enumerate(values):
            if self.kind == "str[]":
                if not isinstance(v, str):
                    return f"{name}[{i}] must be a string"
                continue
            if isinstance(v, bool) or not isinstance(v, int | float):
                return f"{name}[{i}] must be a number, got {v!r}"
            reason = self._range_problem(f"{name}[{i}]", float(v), unit)
            if reason:
                return reason
        return ""


def _default_text(spec: ParamSpec) -> str:
    if spec.kind == "float[]" and not spec.default:
        return "[] (empty)"
    if spec.kind == "str":
        return repr(spec.default)
    if spec.kind == "float[]":
        return "[" + ", ".join(f"{v:g}" for v in spec.default) + "]"
    if spec.kind == "float":
        return f"{spec.default:g}"
    return str(spec.default).lower() if spec.kind == "bool" else str(spec.default)


def _range_text(spec: ParamSpec) -> str:
    if spec.choices:
        return "one of " + ", ".join(spec.choices)
    if spec.above is not None:
        return f"({spec.above:g}, {'inf' if spec.high is None else f'{spec.high:g}'}]"
    if spec.low is None and spec.high is None:
        return ""
    low = "-inf" if spec.low is None else f"{spec.low:g}"
    high = "inf" if spec.high is None else f"{spec.high:g}"
    return f"[{low}, {high}]"


def help_text(node_name: str, executable: str, specs: Sequence[ParamSpec]) -> str:
    """What ``<executable> --help`` prints: usage and one line per parameter."""
    lines = [f"usage: {executable} [--ros-args -p NAME:=VALUE ...]", "",
             f"Runs the ROS 2 node {node_name}. Parameters (set with -p NAME:=VALUE; "
             "'ro' = read-only after start):"]
    width = max(len(spec.name) for spec in specs)
    for spec in specs:
        rule = _range_text(spec)
        unit = f" {spec.unit}" if spec.unit else ""
        flags = " ro" if spec.read_only else ""
        lines.append(f"  {spec.name:<{width}}  {spec.kind:<7} default {_default_text(spec)}"
                     f"{unit}{(' ' + rule) if rule else ''}{flags}: {spec.description}")
    return "\n".join(lines)


def markdown_table(specs: Sequence[ParamSpec]) -> str:
    """The specs as a Markdown table (name, type, default, unit, range, read-only, meaning)."""
    rows = ["| name | type | default | unit | range | read-only | description |",
            "|---|---|---|---|---|---|---|"]
    for spec in specs:
        rows.append(f"| `{spec.name}` | {spec.kind} | {_default_text(spec)} | {spec.unit} | "
                    f"{_range_text(spec)} | {'yes' if spec.read_only else ''} | "
                    f"{spec.description} |")
    return "\n".join(rows)


