"""The parts of a scenario: its forces, goal, robots, obstacles, team and settings.

Each is a frozen pydantic model whose fields are validated on load (unknown keys are
errors); :class:`apfnav.world.model.Scenario` puts them together and checks how they fit.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import AfterValidator, Field, Strict, field_validator

from apfnav.physics.schema import (
    OSCILLATION_PERIOD,
    OSCILLATION_TOLERANCE,
    PROGRESS_THRESHOLD,
    PROGRESS_WINDOW,
    STALL_THRESHOLD,
    STALL_WINDOW,
)
from apfnav.world.base import (
    Finite,
    Frozen,
    NonNegative,
    Position,
    Positive,
    RobotName,
    none_is_infinite,
    not_tiny,
)
from apfnav.world.checks import polygon_vertices

__all__ = [
    "Baseline",
    "Detection",
    "Forces",
    "Goal",
    "Obstacle",
    "Options",
    "Robot",
    "Team",
    "Waypoint",
]


class Forces(Frozen):
    """Repulsion parameters shared by every robot (eqs 7 and 11)."""

    k_r: Positive = 100.0
    safety_distance: NonNegative = 0.0
    epsilon: Positive = 1e-3
    influence_radius: Annotated[float, Strict(), Field(gt=0.0)] = math.inf

    _influence_radius = field_validator("influence_radius", mode="before")(none_is_infinite)


class Goal(Frozen):
    """The leader's goal and its tolerance."""

    position: Position
    tolerance: Positive = 2.0


class Robot(Frozen):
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
    max_step: Annotated[float, Strict(), Field(gt=0.0), AfterValidator(not_tiny)] = math.inf
    #: Radius of the robot's disc (beyond the paper, whose robots are points: default 0).
    #: Clearance, collisions and the repulsion use the distance between the robot's disc
    #: and the obstacle's disc (and between two robots' discs).
    radius: NonNegative = 0.0
    kinematics: Literal["holonomic", "unicycle"] = "holonomic"
    heading: Finite | None = None
    max_speed: Annotated[float, Strict(), Field(gt=0.0), AfterValidator(not_tiny)] = math.inf
    max_turn_rate: Annotated[float, Strict(), Field(gt=0.0), AfterValidator(not_tiny)] = math.inf
    max_accel: Annotated[float, Strict(), Field(gt=0.0), AfterValidator(not_tiny)] = math.inf
    offset: Position = (0.0, 0.0)

    _limits = field_validator("max_step", "max_speed", "max_turn_rate", "max_accel", mode="before")(
        none_is_infinite
    )


Waypoint = tuple[NonNegative, Finite, Finite]


class Obstacle(Frozen):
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


class Team(Frozen):
    """Team options beyond the paper.

    ``follower_repulsion`` (default false, as eq 13): followers also repel each other, with
    the obstacle law of a point, so that a formation does not collide.
    """

    follower_repulsion: Annotated[bool, Strict()] = False


class Detection(Frozen):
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


class Options(Frozen):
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


class Baseline(Frozen):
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
