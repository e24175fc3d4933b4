"""Scenarios: frozen, validated configuration objects.

Their files are read by :mod:`apfnav.world.files`.

The schema is the public contract of apfnav (see the README). Every field is validated on
load; unknown keys, wrong types, non-finite numbers and inconsistent teams raise
:class:`ScenarioError`, which names the file, the field path (``robots[1].min_distance``)
and the reason.
"""

from __future__ import annotations

import difflib
import math
import re
import reprlib
from collections.abc import Mapping, Sequence
from typing import Annotated, Any, Literal

import numpy as np
import pydantic_core
from numpy.typing import NDArray
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    Strict,
    ValidationError,
    field_validator,
    model_validator,
)

from apfnav.physics.schema import (
    OSCILLATION_PERIOD,
    OSCILLATION_TOLERANCE,
    PROGRESS_THRESHOLD,
    PROGRESS_WINDOW,
    STALL_THRESHOLD,
    STALL_WINDOW,
)
from apfnav.world.checks import check_kinds, check_polygons, polygon_vertices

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

#: Largest magnitude of any number in a scenario; a positive gain, step, tolerance or
#: speed limit is also at least ``1 / LIMIT``, and a coordinate is 0 or at least that in
#: magnitude. Within these bounds no force, position or metric of a run can overflow (the
#: largest push is ``k_r / epsilon**2 <= 1e36``), so a valid scenario gives finite results.
LIMIT = 1e12
#: Largest scenario (or result) file read, in bytes.
MAX_DOCUMENT_BYTES = 16 * 2**20
#: Largest YAML document, in nodes once every alias is expanded (defeats "billion laughs").
MAX_YAML_NODES = 1_000_000


def _not_tiny(v: float) -> float:
    if v < 1 / LIMIT:
        raise ValueError(f"must be at least {1 / LIMIT:g}")
    return v


def _resolved(v: float) -> float:
    # a coordinate of magnitude below 1e-154 squares to zero; 1 / LIMIT is the resolution
    if v != 0.0 and abs(v) < 1 / LIMIT:
        raise ValueError(f"must be 0 or at least {1 / LIMIT:g} in magnitude")
    return v


Finite = Annotated[
    float, Strict(), Field(allow_inf_nan=False, ge=-LIMIT, le=LIMIT), AfterValidator(_resolved)
]


Positive = Annotated[
    float, Strict(), Field(allow_inf_nan=False, gt=0.0, le=LIMIT), AfterValidator(_not_tiny)
]
NonNegative = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=0.0, le=LIMIT)]
Position = tuple[Finite, Finite]
#: What a robot name may be: letters, digits, ``_``, ``.``, ``-`` and inner spaces, not
#: ``goal`` (the leader's target). So a name never reads as an obstacle (``obstacles[0]``)
#: or as the goal in ``target`` and ``violated``, and never breaks a printed line.
ROBOT_NAME_PATTERN = r"^\w(?:[\w .-]*[\w.-])?$"
#: Names a robot may not have.
RESERVED_NAMES = frozenset({"goal"})


def _robot_name(v: str) -> str:
    if v in RESERVED_NAMES:
        raise ValueError("the name is reserved (it names the leader's target)")
    if not re.fullmatch(ROBOT_NAME_PATTERN, v):
        raise ValueError("a robot name is letters, digits, '_', '.', '-' and inner spaces")
    return v


def _printable_name(v: str) -> str:
    if not v.isprintable():
        raise ValueError("must be printable text, without control characters")
    return v


Name = Annotated[
    str, Strict(), Field(min_length=1, max_length=200), AfterValidator(_printable_name)
]
RobotName = Annotated[
    str, Strict(), Field(min_length=1, max_length=200), AfterValidator(_robot_name)
]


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
        self.reason = _printable(reason)
        self.field = _printable(field)
        self.source = _printable(source)
        super().__init__(str(self))

    def __str__(self) -> str:
        where = self.source or "<scenario>"
        if self.field:
            where = f"{where}: {self.field}"
        return f"{where}: {self.reason}"


def _printable(text: str) -> str:
    # one line of printable text: control characters, line breaks and lone surrogates escaped
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


def _none_is_infinite(v: Any) -> Any:
    # ``null`` (or a missing key) means infinite; NaN is refused before the number checks
    if v is None:
        return math.inf
    if isinstance(v, float) and math.isnan(v):
        raise ValueError("must be a number or infinite, not NaN")
    return v


class Forces(_Frozen):
    """Repulsion parameters shared by every robot (eqs 7 and 11)."""

    k_r: Positive = 100.0
    safety_distance: NonNegative = 0.0
    epsilon: Positive = 1e-3
    influence_radius: Annotated[float, Strict(), Field(gt=0.0)] = math.inf

    _influence_radius = field_validator("influence_radius", mode="before")(_none_is_infinite)


class Goal(_Frozen):
    """The leader's goal and its tolerance."""

    position: Position
    tolerance: Positive = 2.0


class Robot(_Frozen):
    """One robot of the team: the leader, or a follower of another robot.

    ``kinematics`` is ``"holonomic"`` (the paper's point robot, ``q += dt·F``, the default)
    or ``"unicycle"`` (beyond the paper: heading, speed and turn-rate limits, see
    :mod:`apfnav.physics.unicycle`), which needs ``max_speed`` and ``max_turn_rate``.
    ``heading`` is the initial heading (radians); unset, the robot starts facing its target.
    ``offset = [forward, left]`` (followers) places the follower's target point in the frame
    of the robot it follows (beyond the paper; default ``[0, 0]``: the robot itself).
    """

    name: RobotName
    role: Literal["leader", "follower"]
    start: Position
    k_a: Positive = 1.0
    follows: RobotName | None = None
    min_distance: NonNegative = 0.0
    max_step: Annotated[float, Strict(), Field(gt=0.0), AfterValidator(_not_tiny)] = math.inf
    #: Radius of the robot's disc (beyond the paper, whose robots are points: default 0).
    #: Clearance, collisions and the repulsion use the distance between the robot's disc
    #: and the obstacle's disc (and between two robots' discs).
    radius: NonNegative = 0.0
    kinematics: Literal["holonomic", "unicycle"] = "holonomic"
    heading: Finite | None = None
    max_speed: Annotated[float, Strict(), Field(gt=0.0), AfterValidator(_not_tiny)] = math.inf
    max_turn_rate: Annotated[float, Strict(), Field(gt=0.0), AfterValidator(_not_tiny)] = math.inf
    max_accel: Annotated[float, Strict(), Field(gt=0.0), AfterValidator(_not_tiny)] = math.inf
    offset: Position = (0.0, 0.0)

    _limits = field_validator("max_step", "max_speed", "max_turn_rate", "max_accel", mode="before")(
        _none_is_infinite
    )


Waypoint = tuple[NonNegative, Finite, Finite]


class Obstacle(_Frozen):
    """An obstacle: a disc (the paper's are points: radius 0) or a polygon.

    A disc has ``position`` and ``radius``; a polygon has ``vertices`` (beyond the paper; a
    simple polygon, normalised to counter-clockwise order on load). A disc may move (beyond
    the paper): at constant ``velocity`` from ``position``, or along ``waypoints``
    ``[[t, x, y], ...]`` (piecewise linear in time, holding the first and last positions
    before and after), instead of ``position``.
    """

    position: Position | None = None
    radius: NonNegative = 0.0
    vertices: Annotated[
        list[Position] | None,
        Field(min_length=3, max_length=100_000),
        AfterValidator(polygon_vertices),
    ] = None
    velocity: Position | None = None
    waypoints: Annotated[list[Waypoint] | None, Field(min_length=1, max_length=1_000_000)] = None

    @property
    def kind(self) -> Literal["disc", "polygon", "moving"]:
        """``"disc"`` (static), ``"polygon"`` or ``"moving"`` (a disc with a motion)."""
        if self.vertices is not None:
            return "polygon"
        if self.velocity is not None or self.waypoints is not None:
            return "moving"
        return "disc"

    def track(self, times: Any) -> NDArray[np.float64]:
        """Positions of a disc at the given times, ``(len(times), 2)``.

        Parameters
        ----------
        times : array_like
            Times (the step ``k`` of a run is at ``k·dt``).

        Returns
        -------
        ndarray
            The centre at each time (constant for a static disc).
        """
        t = np.asarray(times, dtype=np.float64).reshape(-1)
        if self.waypoints is not None:
            w = np.array(self.waypoints, dtype=np.float64).reshape(-1, 3)
            return np.stack([np.interp(t, w[:, 0], w[:, 1]), np.interp(t, w[:, 0], w[:, 2])], -1)
        assert self.position is not None
        x, y = self.position
        vx, vy = self.velocity if self.velocity is not None else (0.0, 0.0)
        return np.stack([x + t * vx, y + t * vy], -1)


class Team(_Frozen):
    """Team options beyond the paper.

    ``follower_repulsion`` (default false, as eq 13): followers also repel each other, with
    the obstacle law of a point, so that a formation does not collide.
    """

    follower_repulsion: Annotated[bool, Strict()] = False


class Detection(_Frozen):
    """Stall and oscillation detection (see :mod:`apfnav.physics.metrics`) and the early stop.

    ``stall_window`` (iterations, default 10) and ``stall_threshold`` (total displacement
    over the window, default 0.01) define a standstill; ``oscillation_period`` (longest
    cycle, default 4; below 2 disables it) and ``oscillation_tolerance`` (default 1e-3) an
    oscillation. ``progress_window`` (iterations; default 0, off, as in the paper) and
    ``progress_threshold`` (distance, default 0.1) define a robot that makes no progress: it
    moved at least the threshold over the window, yet came less than the threshold nearer
    its target (beyond the paper; ``stall_kind = "no_progress"``). With ``stop_at_stall``
    the run ends at the first iteration where some robot is stalled and every robot is
    stalled or at rest.
    """

    stall_window: Annotated[int, Strict(), Field(ge=1, le=1_000_000)] = STALL_WINDOW
    stall_threshold: NonNegative = STALL_THRESHOLD
    oscillation_period: Annotated[int, Strict(), Field(ge=0, le=1_000)] = OSCILLATION_PERIOD
    oscillation_tolerance: NonNegative = OSCILLATION_TOLERANCE
    stop_at_stall: Annotated[bool, Strict()] = False
    progress_window: Annotated[int, Strict(), Field(ge=0, le=1_000_000)] = PROGRESS_WINDOW
    progress_threshold: NonNegative = PROGRESS_THRESHOLD


class Options(_Frozen):
    """Parameters of the methods beyond the paper (``side = "auto"``, ``gate``,
    ``goal_scaling``, ``escape``, ``guide``); see the README, "Methods beyond the paper".

    ``gate_angle`` (degrees, default 30): with ``gate = "aligned"`` the perpendicular force
    of an obstacle is full when the obstacle lies exactly on the way to the target, fades
    linearly in the cosine to zero at this angle off it, and is off for an obstacle farther
    than the target. ``escape_window`` (iterations) and ``escape_progress`` (distance): with
    an ``escape`` rule, a leader that came less than ``escape_progress`` nearer the goal over
    the last window is stuck; 0 (the default) means automatic: ``escape_progress`` is 4% of
    the leader's start–goal distance and ``escape_window`` the iterations it takes to travel
    15 times that at full speed. ``guide_cell`` (default 0: 1/200 of the scene's larger
    side), ``guide_lookahead`` (default 0: four cells) and ``guide_margin`` (default 0, extra
    inflation) shape the grid guide of ``guide = "grid"``.
    """

    gate_angle: Annotated[float, Strict(), Field(gt=0.0, le=90.0)] = 30.0
    escape_window: Annotated[int, Strict(), Field(ge=0, le=1_000_000)] = 0
    escape_progress: NonNegative = 0.0
    guide_cell: NonNegative = 0.0
    guide_lookahead: NonNegative = 0.0
    guide_margin: NonNegative = 0.0


class Baseline(_Frozen):
    """The literature's baselines (beyond the paper; see :mod:`apfnav.physics.baselines`).

    ``law`` chooses the obstacle law: ``"paper"`` (default: the paper's ``F_r`` plus, with
    ``method = "perpendicular"``, ``F_p``), ``"tangential"`` (the classic repulsion plus a
    tangential field of gain ``tangential_gain`` within the influence radius, turning to
    ``side``) or ``"khatib"`` (Khatib's FIRAS repulsion with ``η = k_r`` and ``ρ0`` the
    influence radius, and the conic/quadratic attraction, quadratic within
    ``quadratic_radius`` of the goal). ``random_steps > 0`` adds the random escape: after a
    standstill (as ``[detection]`` defines it) a push of the robot's free speed in a random
    direction seeded by ``seed`` is added to its force for that many steps.
    """

    law: Literal["paper", "tangential", "khatib"] = "paper"
    tangential_gain: NonNegative = 0.0
    quadratic_radius: Positive = 1.0
    random_steps: Annotated[int, Strict(), Field(ge=0, le=1_000_000)] = 0
    seed: Annotated[int, Strict(), Field(ge=0, le=2**32 - 1)] = 0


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
    #: Length of the run in seconds, instead of ``iterations`` (exactly one of the two may
    #: be given): ``iterations = ceil(duration / dt)``.
    duration: Annotated[float | None, Field(default=None, gt=0.0, le=LIMIT)] = None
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
    obstacles: Annotated[list[Obstacle], Field(max_length=1_000_000)] = []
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
        ok = isinstance(duration, number) and isinstance(dt, number) and not isinstance(dt, bool)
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
        return [
            j for kind in ("disc", "polygon", "moving") for j, k in enumerate(kinds) if k == kind
        ]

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
# Validation: pydantic for the shape, then the team and geometry checks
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
    # every robot reaches the leader: each chain is walked once (linear in the team)
    index = {r.name: i for i, r in enumerate(s.robots)}
    reaches = [r.follows is None for r in s.robots]  # the leader reaches itself
    for i in range(len(s.robots)):
        path: list[int] = []
        on_path: set[int] = set()
        j = i
        while not reaches[j]:
            if j in on_path:
                fail("followers form a cycle that reaches no leader", f"robots[{i}].follows")
            path.append(j)
            on_path.add(j)
            follows = s.robots[j].follows
            assert follows is not None
            j = index[follows]
        for k in path:
            reaches[k] = True


#: Most robot–robot and robot–obstacle pairs a scenario may have (each is one force per step).
MAX_INTERACTIONS = 10**8


def _check_geometry(s: Scenario, source: str) -> None:
    def fail(reason: str, field: str) -> None:
        raise ScenarioError(reason, field=field, source=source)

    n_robots, n_obstacles = len(s.robots), len(s.obstacles)
    if n_robots * (n_robots + n_obstacles) > MAX_INTERACTIONS:
        fail(
            f"too large: {n_robots} robots and {n_obstacles} obstacles make more than"
            f" {MAX_INTERACTIONS} interactions per iteration",
            "robots",
        )
    d_s = s.forces.safety_distance
    starts = np.array([r.start for r in s.robots], dtype=np.float64)
    sizes = np.array([r.radius for r in s.robots], dtype=np.float64)
    discs = [j for j, o in enumerate(s.obstacles) if o.kind != "polygon"]
    if discs:
        centres = np.concatenate([s.obstacles[j].track([0.0]) for j in discs])
        radius = np.array([s.obstacles[j].radius for j in discs], dtype=np.float64)
        static = np.array([s.obstacles[j].kind == "disc" for j in discs])
        g = np.asarray(s.goal.position)
        r_leader = s.leader.radius
        inside = np.flatnonzero((np.hypot(*(g - centres).T) - radius - r_leader <= d_s) & static)
        if inside.size:
            j = discs[int(inside[0])]
            size = f" + leader radius {r_leader}" if r_leader else ""
            fail(
                f"the goal lies inside obstacles[{j}] (radius {s.obstacles[j].radius}{size}"
                f" + safety distance {d_s})",
                "goal.position",
            )
        chunk = max(1, 10**6 // len(discs))
        for lo in range(0, n_robots, chunk):
            rel = starts[lo : lo + chunk, None, :] - centres[None, :, :]
            gap = np.hypot(rel[..., 0], rel[..., 1]) - radius - sizes[lo : lo + chunk, None]
            hit = np.argwhere(gap <= d_s)
            if hit.size:
                i, j = lo + int(hit[0, 0]), discs[int(hit[0, 1])]
                fail(
                    f"robot {s.robots[i].name!r} starts inside the safety distance of"
                    f" obstacles[{j}]",
                    f"robots[{i}].start",
                )
    check_polygons(s, fail)
    index = {r.name: i for i, r in enumerate(s.robots)}
    leader = s.leader_index
    for i, r in enumerate(s.robots):
        others = [index[r.follows]] if r.follows is not None else []
        if i != leader:
            others.append(leader)
        for j in sorted(set(others)):
            if math.dist(starts[i], starts[j]) - sizes[i] - sizes[j] <= d_s:
                fail(
                    f"robot {r.name!r} starts within the safety distance ({d_s}) of robot"
                    f" {s.robots[j].name!r}",
                    f"robots[{i}].start",
                )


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


#: Farthest a float32 run may take a position from the origin: its squared distances stay
#: below 1e36, well inside float32's range (3.4e38).
FLOAT32_REACH = 1e18


def check_float32(s: Scenario, *, source: str = "<scenario>") -> None:
    """Refuse a scenario whose float32 run could overflow (``dtype="float32"`` of a batch).

    The bound is conservative: the farthest coordinate (with the largest radius) plus
    ``iterations`` times the largest possible step must stay within :data:`FLOAT32_REACH`,
    where a step is ``dt`` times the largest force (the largest ``k_a`` plus twice ``k_r /
    epsilon**2`` per obstacle and robot), or ``max_step`` if that is smaller; that force
    must stay below ``1e35``. Within these bounds no float32 position, force or distance of
    the run is infinite or NaN.

    Parameters
    ----------
    s : Scenario
        The scenario.
    source : str, optional
        Where it came from, for the message.

    Raises
    ------
    ScenarioError
        If the bound does not hold.
    """
    horizon = [0.0, s.iterations * s.dt]  # a moving disc's farthest points are its track's ends
    points = [
        s.goal.position,
        *(r.start for r in s.robots),
        *(p for o in s.obstacles for p in (o.vertices or [])),
        *(tuple(p) for o in s.obstacles if o.vertices is None for p in o.track(horizon)),
        *(tuple(w[1:]) for o in s.obstacles for w in (o.waypoints or [])),
    ]
    extent = max(abs(c) for p in points for c in p) + max(
        (o.radius for o in s.obstacles), default=0.0
    )
    f = s.forces
    push = 2.0 * (len(s.obstacles) + len(s.robots)) * f.k_r / f.epsilon**2
    force = max(r.k_a for r in s.robots) + push
    step = min(s.dt * force, max(r.max_step for r in s.robots))
    reach = extent + s.iterations * step
    if not (reach <= FLOAT32_REACH and force <= FLOAT32_REACH**2 / 10):
        raise ScenarioError(
            f"out of float32 range: forces could reach {force:.3g} and positions {reach:.3g}"
            f" (at most {FLOAT32_REACH**2 / 10:g} and {FLOAT32_REACH:g}; force k_a + 2 n k_r /"
            " epsilon**2, position extent + iterations x step); use dtype float64, or fewer"
            " iterations, a larger epsilon, a smaller k_r or a max_step",
            source=source,
        )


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
                field=_printable(extra[0]),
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
    _check_team(scenario, source)
    check_kinds(scenario, source)
    _check_geometry(scenario, source)
    return scenario
