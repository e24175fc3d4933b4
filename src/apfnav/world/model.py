"""Scenarios: frozen, validated configuration objects.

Their files are read by :mod:`apfnav.world.files`. The parts of a scenario (robots,
obstacles, forces, ...) are in :mod:`apfnav.world.parts`, its bounded numbers and its error
in :mod:`apfnav.world.base`, the checks of how the parts fit in :mod:`apfnav.world.checks`;
every public name of those is importable from here too.

The schema is the public contract of apfnav (see the README). Every field is validated on
load; unknown keys, wrong types, non-finite numbers and inconsistent teams raise
:class:`ScenarioError`, which names the file, the field path (``robots[1].min_distance``)
and the reason.
"""

from __future__ import annotations

import difflib
import math
import reprlib
from collections.abc import Mapping, Sequence
from typing import Annotated, Any, Literal

import pydantic_core
from pydantic import BaseModel, Field, Strict, ValidationError, model_validator

from apfnav.physics.codes import OBSTACLE_KINDS
from apfnav.world.base import LIMIT as LIMIT
from apfnav.world.base import MAX_DOCUMENT_BYTES as MAX_DOCUMENT_BYTES
from apfnav.world.base import MAX_YAML_NODES as MAX_YAML_NODES
from apfnav.world.base import RESERVED_NAMES as RESERVED_NAMES
from apfnav.world.base import ROBOT_NAME_PATTERN as ROBOT_NAME_PATTERN
from apfnav.world.base import Finite as Finite
from apfnav.world.base import Frozen
from apfnav.world.base import Name as Name
from apfnav.world.base import NonNegative as NonNegative
from apfnav.world.base import Position as Position
from apfnav.world.base import Positive as Positive
from apfnav.world.base import RobotName as RobotName
from apfnav.world.base import ScenarioError as ScenarioError
from apfnav.world.base import printable as printable
from apfnav.world.checks import FLOAT32_REACH as FLOAT32_REACH
from apfnav.world.checks import MAX_INTERACTIONS as MAX_INTERACTIONS
from apfnav.world.checks import check_float32 as check_float32
from apfnav.world.checks import check_geometry, check_kinds, check_team
from apfnav.world.parts import Baseline as Baseline
from apfnav.world.parts import Detection as Detection
from apfnav.world.parts import Forces as Forces
from apfnav.world.parts import Goal as Goal
from apfnav.world.parts import Obstacle as Obstacle
from apfnav.world.parts import Options as Options
from apfnav.world.parts import Robot as Robot
from apfnav.world.parts import Team as Team
from apfnav.world.parts import Waypoint as Waypoint

__all__ = [
    "LIMIT",
    "MAX_DOCUMENT_BYTES",
    "MAX_INTERACTIONS",
    "MAX_YAML_NODES",
    "Baseline",
    "Detection",
    "Forces",
    "Goal",
    "Obstacle",
    "Options",
    "Robot",
    "Scenario",
    "ScenarioError",
    "Team",
    "check_float32",
    "is_result",
    "parse_scenario",
]


class Scenario(Frozen):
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
    #: Length of the run in seconds, instead of ``iterations`` (exactly one of the two may
    #: be given): ``iterations = ceil(duration / dt)``.
    #: A number (not a boolean or a string), like every number of the schema.
    duration: Annotated[float, Strict(), Field(allow_inf_nan=False, gt=0.0, le=LIMIT)] | None = None
    method: Literal["classic", "perpendicular"] = "perpendicular"
    #: ``"auto"`` (beyond the paper) picks the side per obstacle and step from the geometry.
    side: Literal["right", "left", "auto"] = "right"
    #: ``"aligned"`` (beyond the paper) turns the perpendicular force on only near alignment.
    gate: Literal["always", "aligned"] = "always"
    #: Beyond the paper: what a leader stuck despite the method does (``"switch"`` sides or
    #: ``"follow"`` the boundary; see :mod:`apfnav.physics.escape`).
    escape: Literal["none", "switch", "follow"] = "none"
    #: Beyond the paper: scale each obstacle's force by ``ρ_g / (ρ_g + d)`` (goals near
    #: obstacles become reachable; see :mod:`apfnav.physics.steer`).
    goal_scaling: Annotated[bool, Strict()] = False
    #: ``"grid"`` (beyond the paper): the attraction tracks a shortest path on a grid.
    guide: Literal["none", "grid"] = "none"
    dt: Positive = 1.0
    forces: Forces = Forces()
    goal: Goal
    robots: Annotated[list[Robot], Field(min_length=1, max_length=10_000)]
    # pydantic copies a field's default: a list is safe here (ruff cannot see the BaseModel)
    obstacles: Annotated[list[Obstacle], Field(max_length=1_000_000)] = []  # noqa: RUF012
    detection: Detection = Detection()
    options: Options = Options()
    team: Team = Team()
    baseline: Baseline = Baseline()

    @model_validator(mode="before")
    @classmethod
    def _duration_or_iterations(cls, data: Any) -> Any:
        # exactly one of iterations and duration; a duration sets iterations
        if not isinstance(data, Mapping) or data.get("duration") is None:
            return data
        if data.get("iterations") is not None:
            raise ValueError("give either 'iterations' or 'duration', not both")
        duration, dt = data["duration"], data.get("dt", 1.0)
        number = (int, float)
        ok = all(isinstance(v, number) and not isinstance(v, bool) for v in (duration, dt))
        if ok and math.isfinite(duration) and math.isfinite(dt) and duration > 0 and dt > 0:
            steps = duration / dt
            near = round(steps)
            n = near if abs(steps - near) <= 1e-9 * max(1.0, steps) else math.ceil(steps)
            return {**data, "iterations": max(1, min(int(n), 10_000_001))}
        return data

    @property
    def leader(self) -> Robot:
        """The one robot whose role is ``leader``."""
        return self.robots[self.leader_index]

    @property
    def leader_index(self) -> int:
        """Index of the leader in :attr:`robots`."""
        return next(i for i, r in enumerate(self.robots) if r.role == "leader")

    @property
    def obstacle_order(self) -> list[int]:
        """Indices of :attr:`obstacles` in the order of the compiled tables.

        The static discs, then the polygons, then the moving discs, each in scenario order;
        an obstacle index ``m`` reported by :mod:`apfnav.physics.metrics` is
        ``obstacles[obstacle_order[m]]``.
        """
        kinds = [o.kind for o in self.obstacles]
        return [j for kind in OBSTACLE_KINDS for j, k in enumerate(kinds) if k == kind]

    def initial_headings(self) -> list[float]:
        """Each robot's initial heading (radians): its ``heading``, or toward its target.

        A robot without ``heading`` faces its target at the start (the goal for the leader,
        the start of the robot it follows for a follower; 0 when it starts on it).

        Returns
        -------
        list of float
            One per robot.
        """
        index = {r.name: i for i, r in enumerate(self.robots)}
        out = []
        for r in self.robots:
            if r.heading is not None:
                out.append(r.heading)
                continue
            tx, ty = (
                self.goal.position if r.follows is None else self.robots[index[r.follows]].start
            )
            dx, dy = tx - r.start[0], ty - r.start[1]
            out.append(math.atan2(dy, dx) if (dx, dy) != (0.0, 0.0) else 0.0)
        return out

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
        data = self._source_dump()
        changes = {k: v for k, v in changes.items() if v is not None}
        if "iterations" in changes:
            data.pop("duration", None)
        if "duration" in changes:
            data.pop("iterations", None)
        data.update(changes)
        return parse_scenario(data, source=f"{self.name} (overridden)")

    def parameters(self) -> dict[str, Any]:
        """Every field, defaults filled in, as JSON-ready data (infinities as ``None``).

        :func:`parse_scenario` of this dictionary gives back an equal scenario; a result
        JSON records it under ``parameters`` so that the run can be repeated exactly.

        Returns
        -------
        dict
            The resolved parameters.

        Examples
        --------
        >>> s = Scenario.model_validate({
        ...     "name": "one", "goal": {"position": [10.0, 0.0]},
        ...     "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0]}]})
        >>> p = s.parameters()
        >>> p["forces"]["influence_radius"], p["robots"][0]["max_step"], p["dt"]
        (None, None, 1.0)
        >>> parse_scenario(p) == s
        True
        """
        # pydantic writes and reads the JSON (infinities as null, the shortest repr of every
        # float, so each reads back exactly): several times faster than a walk in Python
        data: dict[str, Any] = pydantic_core.from_json(self.model_dump_json())
        if self.duration is not None:  # a scenario given by its duration records that
            data.pop("iterations")
        return data

    def _source_dump(self) -> dict[str, Any]:
        # every field; a scenario given by its duration records that, not the iterations
        data = self.model_dump()
        if self.duration is not None:
            data.pop("iterations")
        return data


# --------------------------------------------------------------------------------------------
# Validation: pydantic for the shape, then the team and geometry checks (apfnav.world.checks)
# --------------------------------------------------------------------------------------------
_MODELS: dict[str, type[BaseModel]] = {
    "": Scenario,
    "baseline": Baseline,
    "detection": Detection,
    "forces": Forces,
    "goal": Goal,
    "options": Options,
    "robots": Robot,
    "obstacles": Obstacle,
    "team": Team,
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
        reason = first["msg"].removeprefix("Value error, ")
        if "input" in first and first["type"] not in ("missing",):
            reason += f" (got {_short(first['input'])})"
            given = first["input"]
            if isinstance(given, str) and given.strip().lower().lstrip("+-.") in _INF_WORDS:
                reason += (
                    "; infinity is .inf in YAML and inf in TOML, and null (or leaving the key"
                    " out) means infinite for influence_radius and max_step"
                )
    return ScenarioError(reason, field=_field_path(loc), source=source)


_INF_WORDS = frozenset({"inf", "infinity", "nan"})


_REPR = reprlib.Repr()
_REPR.maxlevel = 2
_REPR.maxtuple = _REPR.maxlist = _REPR.maxdict = _REPR.maxset = _REPR.maxfrozenset = 4
_REPR.maxstring = _REPR.maxother = _REPR.maxlong = 40


def _short(value: Any) -> str:
    # bounded: never walks a huge or self-referencing input, never prints a 10**5000 int
    try:
        text = _REPR.repr(value)
    except ValueError:
        text = f"<{type(value).__name__}>"
    return text if len(text) <= 60 else text[:57] + "..."


#: Top-level keys of a result document (``Result.to_dict``, a batch line): the only keys a
#: document with ``apfnav_version`` and ``parameters`` may have.
RESULT_KEYS = (
    "apfnav_version",
    "parameters",
    "scenario",
    "method",
    "side",
    "iterations",
    "dt",
    "status",
    "robots",
    "leader_follower_distance",
    "obstacle_positions",
    "record",
    "dtype",
    "trajectory_stride",
)


def is_result(data: Any) -> bool:
    """Whether a parsed document is a result written by apfnav (not a scenario).

    Parameters
    ----------
    data : Any
        A parsed document.

    Returns
    -------
    bool
        ``True`` for a mapping with both ``apfnav_version`` and ``parameters``.
    """
    return isinstance(data, Mapping) and "apfnav_version" in data and "parameters" in data


def parse_scenario(data: Any, *, source: str = "<scenario>") -> Scenario:
    """Validate a document (already parsed from TOML, YAML or JSON) as a scenario.

    A result document written by apfnav (it has ``apfnav_version`` and ``parameters``) is
    accepted too: its ``parameters`` are the scenario, so a run can be repeated from its
    own JSON.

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
    if is_result(data):
        extra = sorted(str(k) for k in data if k not in RESULT_KEYS)
        if extra:
            raise ScenarioError(
                f"a result document (it has apfnav_version and parameters) has no key"
                f" {_short(extra[0])}; its keys are {', '.join(RESULT_KEYS)}",
                field=printable(extra[0]),
                source=source,
            )
        try:
            return parse_scenario(data["parameters"], source=source)
        except ScenarioError as err:
            field = f"parameters.{err.field}" if err.field else "parameters"
            raise ScenarioError(err.reason, field=field, source=source) from None
    try:
        scenario = Scenario.model_validate(dict(data))
    except ValidationError as err:
        raise _from_validation_error(err, source) from None
    except RecursionError:
        raise ScenarioError("document nested too deeply", source=source) from None
    check_team(scenario, source)
    check_kinds(scenario, source)
    check_geometry(scenario, source)
    return scenario
