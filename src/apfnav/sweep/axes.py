"""The axes of a sweep: which scenario fields they may set and how their values are checked.

An axis is a scenario field path (``forces.k_r``, ``robots[0].start``) with a list of values
or a ``uniform`` draw, or ``obstacles`` as random ``discs``. A listed value is checked by
the scenario schema itself, on the base scenario with that one value set.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from apfnav.world.scenario import Scenario, ScenarioError, parse_scenario

__all__ = ["FIELDS", "MAX_DISCS", "Axis", "parse_axis", "set_field"]

#: Most obstacles a ``discs`` axis may draw per scenario.
MAX_DISCS = 100_000
#: Field paths that an axis may set: (pattern, kind). ``#`` stands for an index.
FIELDS: dict[str, str] = {
    "dt": "float",
    "iterations": "int",
    "side": "side",
    "forces.k_r": "float",
    "forces.safety_distance": "float",
    "forces.epsilon": "float",
    "forces.influence_radius": "float",
    "goal.position": "vector",
    "goal.tolerance": "float",
    "robots[#].start": "vector",
    "robots[#].k_a": "float",
    "robots[#].min_distance": "float",
    "robots[#].max_step": "float",
    "obstacles[#].position": "vector",
    "obstacles[#].radius": "float",
    "obstacles": "discs",
    "detection.stall_window": "int",
    "detection.stall_threshold": "float",
    "detection.oscillation_period": "int",
    "detection.oscillation_tolerance": "float",
    "detection.stop_at_stall": "bool",
}
_INDEX = re.compile(r"\[(\d+)\]")


@dataclass(frozen=True)
class Axis:
    """One validated axis.

    Attributes
    ----------
    path : str
        The scenario field path (``forces.k_r``, ``robots[0].start``, ``obstacles``).
    kind : {"float", "int", "bool", "side", "vector", "discs"}
        What the field holds.
    index : int or None
        The robot or obstacle index in the path.
    values : tuple or None
        The listed values (grid points, or choices of a random design).
    low, high : tuple of float or None
        Bounds of a ``uniform`` axis (one per component), or the corners of a ``discs`` box.
    count : tuple of int
        ``discs``: the numbers of discs (grid points, or choices).
    radius : tuple of float
        ``discs``: least and largest radius (equal: a fixed radius).
    clearance : float
        ``discs``: a disc is redrawn while its boundary is within the safety distance plus
        this of a robot's start or the goal.
    """

    path: str
    kind: str
    index: int | None = None
    values: tuple[Any, ...] | None = None
    low: tuple[float, ...] | None = None
    high: tuple[float, ...] | None = None
    count: tuple[int, ...] = ()
    radius: tuple[float, float] = (0.0, 0.0)
    clearance: float = 0.0

    @property
    def random(self) -> bool:
        """Whether the axis draws random numbers whatever the design."""
        return self.values is None

    @property
    def levels(self) -> int:
        """Its number of grid points (1 for a uniform axis, drawn at every point)."""
        if self.kind == "discs":
            return len(self.count)
        return 1 if self.values is None else len(self.values)

    def canonical(self) -> dict[str, Any]:
        """The JSON-ready definition (floats as floats: ``1`` and ``1.0`` hash alike)."""
        if self.kind == "discs":
            return {
                "random": "discs",
                "count": list(self.count),
                "low": list(self.low or ()),
                "high": list(self.high or ()),
                "radius": list(self.radius),
                "clearance": self.clearance,
            }
        if self.values is None:
            return {"random": "uniform", "low": list(self.low or ()), "high": list(self.high or ())}
        return {"values": [list(v) if isinstance(v, tuple) else v for v in self.values]}


def _pattern(path: str) -> tuple[str, int | None]:
    index = [int(m) for m in _INDEX.findall(path)]
    return _INDEX.sub("[#]", path), (index[0] if len(index) == 1 else None)


def parse_axis(
    path: str, raw: Any, base: Scenario, check: Scenario, fail: Any, *, where: str = ""
) -> Axis:
    """Validate one axis of a spec.

    Parameters
    ----------
    path : str
        Its field path.
    raw : Any
        Its definition: a list of values, ``{random = "uniform", low, high}`` or (for
        ``obstacles``) ``{random = "discs", count, low, high, radius, clearance}``.
    base : Scenario
        The base scenario (for index ranges).
    check : Scenario
        The scenario listed values are checked on (the base, without its obstacles when a
        ``discs`` axis replaces them).
    fail : callable
        Makes the error to raise from a reason and a field.
    where : str, optional
        What ``base`` is, for an index out of its range (default "the base scenario").

    Returns
    -------
    Axis
        The validated axis.
    """
    field = f'axes."{path}"'
    pattern, index = _pattern(path)
    kind = FIELDS.get(pattern)
    if kind is None or ("#" in pattern and index is None):
        close = difflib.get_close_matches(pattern, list(FIELDS), n=1, cutoff=0.6)
        hint = f"did you mean {close[0].replace('#', str(index or 0))!r}?" if close else ""
        raise fail(f"unknown field path; {hint or 'sweepable: ' + ', '.join(FIELDS)}", field)
    if index is not None:
        have = len(base.robots if pattern.startswith("robots") else base.obstacles)
        if index >= have:
            raise fail(f"out of range: {where or 'the base scenario'} has {have} of them", field)
        if pattern == "obstacles[#].position" and base.obstacles[index].position is None:
            kind = "a polygon" if base.obstacles[index].vertices is not None else "on waypoints"
            raise fail(f"obstacle {index} is {kind}: it has no position to set", field)
    if kind == "discs":
        return _discs(raw, field, fail)
    if isinstance(raw, Mapping) and set(raw) == {"values"}:
        raw = raw["values"]  # the canonical form of a list
    if isinstance(raw, Mapping):
        if raw.get("random") != "uniform" or set(raw) != {"random", "low", "high"}:
            raise fail("a random axis is {random = 'uniform', low = ..., high = ...}", field)
        if kind not in ("float", "vector"):
            raise fail(f"a {kind} field takes a list of values, not a uniform draw", field)
        low = _value(raw["low"], kind, f"{field}.low", fail)
        high = _value(raw["high"], kind, f"{field}.high", fail)
        lo, hi = (low, high) if kind == "vector" else ((low,), (high,))
        if any(a > b for a, b in zip(lo, hi, strict=True)):
            raise fail("low must not exceed high", f"{field}.low")
        for end, v in (("low", low), ("high", high)):
            _check_value(check, path, v, f"{field}.{end}", fail)
        return Axis(path, kind, index, None, tuple(lo), tuple(hi))
    if not isinstance(raw, list):
        raise fail("must be a list of values or {random = 'uniform', low, high}", field)
    if not raw:
        raise fail("empty axis: give at least one value", field)
    values = tuple(_value(v, kind, f"{field}[{i}]", fail) for i, v in enumerate(raw))
    for i, v in enumerate(values):
        _check_value(check, path, v, f"{field}[{i}]", fail)
    return Axis(path, kind, index, values)


def _number(v: Any, field: str, fail: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise fail(f"must be a number, not {v!r}", field)
    if not math.isfinite(float(v)):
        raise fail(f"must be finite, not {v!r} (leave a field out of the axes for infinite)", field)
    return float(v)


def _value(v: Any, kind: str, field: str, fail: Any) -> Any:
    if kind == "float":
        return _number(v, field, fail)
    if kind == "vector":
        if not isinstance(v, list | tuple) or len(v) != 2:
            raise fail(f"must be a pair [x, y], not {v!r}", field)
        return (_number(v[0], f"{field}[0]", fail), _number(v[1], f"{field}[1]", fail))
    if kind == "int":
        if isinstance(v, bool) or not isinstance(v, int):
            raise fail(f"must be an integer, not {v!r}", field)
        return v
    if kind == "bool":
        if not isinstance(v, bool):
            raise fail(f"must be true or false, not {v!r}", field)
        return v
    if v not in ("right", "left", "auto"):
        raise fail(f"must be 'right', 'left' or 'auto', not {v!r}", field)
    return v


def set_field(data: dict[str, Any], path: str, value: Any) -> None:
    """Set the field at ``path`` of scenario ``data`` (:meth:`~apfnav.Scenario.parameters`).

    Parameters
    ----------
    data : dict
        The scenario's parameters, changed in place.
    path : str
        A field path of :data:`FIELDS` with its index (``robots[0].start``).
    value : Any
        The value (a tuple is stored as a list).

    Examples
    --------
    >>> data = {"forces": {"k_r": 1.0}, "robots": [{"start": [0.0, 0.0]}]}
    >>> set_field(data, "robots[0].start", (1.0, 2.0)); set_field(data, "forces.k_r", 5.0)
    >>> data
    {'forces': {'k_r': 5.0}, 'robots': [{'start': [1.0, 2.0]}]}
    """
    parts = [int(p) if p.isdigit() else p for p in re.split(r"[.\[\]]+", path) if p]
    node: Any = data
    for part in parts[:-1]:
        node = node[part]
    node[parts[-1]] = list(value) if isinstance(value, tuple) else value


def _check_value(base: Scenario, path: str, value: Any, field: str, fail: Any) -> None:
    # the scenario schema decides: the base with this one value set must be valid
    data = base.parameters()
    set_field(data, path, value)
    try:
        parse_scenario(data, source="base")
    except ScenarioError as err:
        if err.field == path or err.field.startswith(path + "["):
            raise fail(err.reason, field) from None
        # a clash of two axes' values (or of a random draw) is a point of status "invalid"


def _discs(raw: Any, field: str, fail: Any) -> Axis:
    keys = {"random", "count", "low", "high", "radius", "clearance"}
    if not isinstance(raw, Mapping) or raw.get("random") != "discs":
        raise fail(
            "obstacles takes {random = 'discs', count, low, high[, radius, clearance]}", field
        )
    for key in raw:
        if key not in keys:
            raise fail(f"unknown key; valid keys: {', '.join(sorted(keys))}", f"{field}.{key}")
    for key in ("count", "low", "high"):
        if key not in raw:
            raise fail("required", f"{field}.{key}")
    count = raw["count"] if isinstance(raw["count"], list) else [raw["count"]]
    if not count:
        raise fail("empty axis: give at least one count", f"{field}.count")
    for i, c in enumerate(count):
        if isinstance(c, bool) or not isinstance(c, int) or not 0 <= c <= MAX_DISCS:
            raise fail(f"must be an integer in [0, {MAX_DISCS}], not {c!r}", f"{field}.count[{i}]")
    low = _value(raw["low"], "vector", f"{field}.low", fail)
    high = _value(raw["high"], "vector", f"{field}.high", fail)
    if low[0] > high[0] or low[1] > high[1]:
        raise fail("low must not exceed high", f"{field}.low")
    r = raw.get("radius", 0.0)
    radius = (
        (_number(r, f"{field}.radius", fail),) * 2
        if not isinstance(r, list)
        else tuple(_number(v, f"{field}.radius[{i}]", fail) for i, v in enumerate(r))
    )
    if len(radius) != 2 or not 0.0 <= radius[0] <= radius[1]:
        raise fail(
            "must be r >= 0 or [least, largest] with 0 <= least <= largest", f"{field}.radius"
        )
    clearance = _number(raw.get("clearance", 0.0), f"{field}.clearance", fail)
    if clearance < 0.0:
        raise fail("must be >= 0", f"{field}.clearance")
    return Axis(
        "obstacles", "discs", None, None, low, high, tuple(count), (radius[0], radius[1]), clearance
    )
