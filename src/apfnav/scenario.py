"""Scenarios: frozen, validated configuration objects, and their TOML / YAML / JSON files.

The schema is the public contract of apfnav (see the README). Every field is validated on
load; unknown keys, wrong types, non-finite numbers and inconsistent teams raise
:class:`ScenarioError`, which names the file, the field path (``robots[1].min_distance``)
and the reason.
"""

from __future__ import annotations

import difflib
import json
import math
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, Strict, ValidationError, field_validator

__all__ = [
    "Forces",
    "Goal",
    "Obstacle",
    "Robot",
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "parse_scenario",
]

Finite = Annotated[float, Strict(), Field(allow_inf_nan=False)]
Positive = Annotated[float, Strict(), Field(allow_inf_nan=False, gt=0.0)]
NonNegative = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=0.0)]
Position = tuple[Finite, Finite]
Name = Annotated[str, Strict(), Field(min_length=1, max_length=200)]


class ScenarioError(ValueError):
    """A scenario that cannot be used, with where and why.

    Parameters
    ----------
    reason : str
        What is wrong.
    field : str, optional
        Field path, for example ``robots[1].min_distance``; empty for the whole document.
    source : str, optional
        The file (or built-in name) the scenario came from.
    """

    def __init__(self, reason: str, *, field: str = "", source: str = "") -> None:
        self.reason = reason
        self.field = field
        self.source = source
        super().__init__(str(self))

    def __str__(self) -> str:
        where = self.source or "<scenario>"
        if self.field:
            where = f"{where}: {self.field}"
        return f"{where}: {self.reason}"


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


def _infinite_if_none(v: Any) -> Any:
    return math.inf if v is None else v


class Forces(_Frozen):
    """Repulsion parameters shared by every robot (eqs 7 and 11)."""

    k_r: Positive = 100.0
    safety_distance: NonNegative = 0.0
    epsilon: Positive = 1e-3
    influence_radius: Annotated[float, Strict(), Field(gt=0.0)] = math.inf

    @field_validator("influence_radius", mode="before")
    @classmethod
    def _none_is_infinite(cls, v: Any) -> Any:
        v = _infinite_if_none(v)
        if isinstance(v, float) and math.isnan(v):
            raise ValueError("must be a number or infinite, not NaN")
        return v


class Goal(_Frozen):
    """The leader's goal and its tolerance."""

    position: Position
    tolerance: Positive = 2.0


class Robot(_Frozen):
    """One robot of the team: the leader, or a follower of another robot."""

    name: Name
    role: Literal["leader", "follower"]
    start: Position
    k_a: Positive = 1.0
    follows: Name | None = None
    min_distance: NonNegative = 0.0
    max_step: Annotated[float, Strict(), Field(gt=0.0)] = math.inf

    @field_validator("max_step", mode="before")
    @classmethod
    def _none_is_unbounded(cls, v: Any) -> Any:
        v = _infinite_if_none(v)
        if isinstance(v, float) and math.isnan(v):
            raise ValueError("must be a number or infinite, not NaN")
        return v


class Obstacle(_Frozen):
    """A disc obstacle (the paper's are points: radius 0)."""

    position: Position
    radius: NonNegative = 0.0


class Scenario(_Frozen):
    """A complete, validated scenario (see the schema in the README).

    Examples
    --------
    >>> s = Scenario.model_validate({
    ...     "name": "one", "goal": {"position": [10.0, 0.0]},
    ...     "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0]}]})
    >>> s.leader.name, s.iterations, s.method, s.side
    ('r', 100, 'perpendicular', 'right')
    """

    name: Name
    description: Annotated[str, Strict()] = ""
    version: Annotated[int, Strict(), Field(ge=1)] = 1
    iterations: Annotated[int, Strict(), Field(gt=0, le=10_000_000)] = 100
    method: Literal["classic", "perpendicular"] = "perpendicular"
    side: Literal["right", "left"] = "right"
    dt: Positive = 1.0
    forces: Forces = Forces()
    goal: Goal
    robots: Annotated[list[Robot], Field(min_length=1, max_length=10_000)]
    obstacles: Annotated[list[Obstacle], Field(max_length=1_000_000)] = []

    @property
    def leader(self) -> Robot:
        """The one robot whose role is ``leader``."""
        return next(r for r in self.robots if r.role == "leader")

    @property
    def leader_index(self) -> int:
        """Index of the leader in :attr:`robots`."""
        return next(i for i, r in enumerate(self.robots) if r.role == "leader")

    @property
    def robot_names(self) -> list[str]:
        """Names of the robots, in order."""
        return [r.name for r in self.robots]

    def with_overrides(self, **changes: Any) -> Scenario:
        """Return a copy with top-level fields replaced (``None`` values are ignored).

        Parameters
        ----------
        **changes
            Top-level fields, for example ``method="classic"`` or ``iterations=50``.

        Returns
        -------
        Scenario
            A new, re-validated scenario.
        """
        data = self.model_dump()
        data.update({k: v for k, v in changes.items() if v is not None})
        return parse_scenario(data, source=f"{self.name} (overridden)")


# --------------------------------------------------------------------------------------------
# Validation: pydantic for the shape, then the team and geometry checks
# --------------------------------------------------------------------------------------------
_MODELS: dict[str, type[BaseModel]] = {
    "": Scenario,
    "forces": Forces,
    "goal": Goal,
    "robots": Robot,
    "obstacles": Obstacle,
}


def _field_path(loc: Sequence[int | str]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


def _suggest(loc: Sequence[int | str]) -> str:
    parent = next((str(p) for p in reversed(loc[:-1]) if isinstance(p, str)), "")
    model = _MODELS.get(parent, Scenario)
    match = difflib.get_close_matches(str(loc[-1]), list(model.model_fields), n=1, cutoff=0.5)
    valid = ", ".join(model.model_fields)
    hint = f"did you mean '{match[0]}'? " if match else ""
    return f"unknown key; {hint}valid keys: {valid}"


def _from_validation_error(err: ValidationError, source: str) -> ScenarioError:
    first = err.errors(include_url=False)[0]
    loc = tuple(first["loc"])
    if first["type"] == "extra_forbidden":
        reason = _suggest(loc)
    else:
        reason = first["msg"]
        if "input" in first and first["type"] not in ("missing",):
            reason += f" (got {_short(first['input'])})"
    return ScenarioError(reason, field=_field_path(loc), source=source)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _check_team(s: Scenario, source: str) -> None:
    def fail(reason: str, field: str) -> None:
        raise ScenarioError(reason, field=field, source=source)

    leaders = [i for i, r in enumerate(s.robots) if r.role == "leader"]
    if not leaders:
        fail("no robot has role 'leader' (exactly one is needed)", "robots")
    if len(leaders) > 1:
        fail(f"more than one leader (robots {leaders}); exactly one is needed", "robots")
    seen: dict[str, int] = {}
    for i, r in enumerate(s.robots):
        if r.name in seen:
            fail(
                f"duplicate robot name {r.name!r} (also robots[{seen[r.name]}])",
                f"robots[{i}].name",
            )
        seen[r.name] = i
    for i, r in enumerate(s.robots):
        if r.role == "leader":
            if r.follows is not None:
                fail("the leader follows nobody; remove 'follows'", f"robots[{i}].follows")
            continue
        if r.follows is None:
            fail("a follower must name the robot it follows", f"robots[{i}].follows")
        if r.follows == r.name:
            fail("a follower cannot follow itself", f"robots[{i}].follows")
        if r.follows not in seen:
            fail(
                f"follows unknown robot {r.follows!r}; robots are {list(seen)}",
                f"robots[{i}].follows",
            )
    _check_chains(s, fail)


def _check_chains(s: Scenario, fail: Any) -> None:
    index = {r.name: i for i, r in enumerate(s.robots)}
    for i, r in enumerate(s.robots):
        seen = {i}
        cur = r
        while cur.follows is not None:
            j = index[cur.follows]
            if j in seen:
                fail("followers form a cycle that reaches no leader", f"robots[{i}].follows")
            seen.add(j)
            cur = s.robots[j]


def _check_geometry(s: Scenario, source: str) -> None:
    d_s = s.forces.safety_distance
    for j, o in enumerate(s.obstacles):
        gx = s.goal.position[0] - o.position[0]
        gy = s.goal.position[1] - o.position[1]
        if math.hypot(gx, gy) - o.radius <= d_s:
            raise ScenarioError(
                f"the goal lies inside obstacles[{j}] (radius {o.radius} + safety distance {d_s})",
                field="goal.position",
                source=source,
            )
        for i, r in enumerate(s.robots):
            dx = r.start[0] - o.position[0]
            dy = r.start[1] - o.position[1]
            if math.hypot(dx, dy) - o.radius <= d_s:
                raise ScenarioError(
                    f"robot {r.name!r} starts inside the safety distance of obstacles[{j}]",
                    field=f"robots[{i}].start",
                    source=source,
                )


def parse_scenario(data: Any, *, source: str = "<scenario>") -> Scenario:
    """Validate a document (already parsed from TOML, YAML or JSON) as a scenario.

    Parameters
    ----------
    data : Any
        The parsed document, normally a mapping.
    source : str, optional
        Where it came from, for error messages.

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ScenarioError
        If the document is not a valid scenario.
    """
    if not isinstance(data, Mapping):
        raise ScenarioError(
            f"the document must be a table/mapping, not {type(data).__name__}", source=source
        )
    try:
        scenario = Scenario.model_validate(dict(data))
    except ValidationError as err:
        raise _from_validation_error(err, source) from None
    except RecursionError:
        raise ScenarioError("document nested too deeply", source=source) from None
    _check_team(scenario, source)
    _check_geometry(scenario, source)
    return scenario


_FORMATS = {".toml": "toml", ".yaml": "yaml", ".yml": "yaml", ".json": "json"}


class _UniqueKeySafeLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing duplicate keys."""


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    loader.flatten_mapping(node)
    out: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            hash(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, "unhashable mapping key", key_node.start_mark
            ) from None
        if key in out:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark
            )
        out[key] = loader.construct_object(value_node, deep=True)
    return out


_UniqueKeySafeLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping
)


def _json_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"duplicate key {k!r}")
        out[k] = v
    return out


def parse_text(text: str, fmt: str, *, source: str) -> Any:
    """Parse the text of a scenario file in one of the formats, without validating it.

    Parameters
    ----------
    text : str
        File contents.
    fmt : {"toml", "yaml", "json"}
        Format.
    source : str
        Where it came from, for error messages.

    Returns
    -------
    Any
        The parsed document.

    Raises
    ------
    ScenarioError
        If the text is empty or not valid in that format.
    """
    if not text.strip():
        raise ScenarioError("the file is empty", source=source)
    try:
        if fmt == "toml":
            return tomllib.loads(text)
        if fmt == "json":
            return json.loads(text, object_pairs_hook=_json_pairs)
        return yaml.load(
            text, Loader=_UniqueKeySafeLoader
        )  # a safe loader: constructs plain data only
    except RecursionError:
        raise ScenarioError("document nested too deeply", source=source) from None
    except (tomllib.TOMLDecodeError, json.JSONDecodeError, yaml.YAMLError, ValueError) as err:
        reason = " ".join(str(err).split())
        raise ScenarioError(f"not valid {fmt.upper()}: {reason}", source=source) from None


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file (``.toml``, ``.yaml``/``.yml`` or ``.json``).

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ScenarioError
        If the file cannot be read, is in none of the formats or is not a valid scenario.
    """
    p = Path(path)
    source = str(path)
    fmt = _FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise ScenarioError(
            f"unknown format {p.suffix or '(no extension)'!r}; expected one of"
            f" {', '.join(_FORMATS)}",
            source=source,
        )
    try:
        raw = p.read_bytes()
    except OSError as err:
        raise ScenarioError(f"cannot read the file: {err.strerror or err}", source=source) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ScenarioError(f"not UTF-8 text (byte {err.start})", source=source) from None
    return parse_scenario(parse_text(text, fmt, source=source), source=source)
