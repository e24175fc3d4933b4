"""Scenario checks beyond the field types, for the kinds beyond the paper.

Which fields go together (a unicycle's limits, a polygon's vertices, a moving disc's motion),
and polygon clearance of the starts and the goal. Polygons are validated and normalised
with shapely (imported when a scenario has polygons).
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from apfnav.world.model import Scenario

__all__ = ["check_kinds", "check_polygons", "polygon_vertices"]


def polygon_vertices(v: list[tuple[float, float]] | None) -> list[tuple[float, float]] | None:
    """A simple polygon, counter-clockwise, the closing vertex dropped (shapely checks it).

    Parameters
    ----------
    v : list of (x, y) or None
        The vertices as given.

    Returns
    -------
    list of (x, y) or None
        The normalised vertices.

    Raises
    ------
    ValueError
        Fewer than 3 distinct vertices, a repeated vertex, self-intersection or no area.
    """
    if v is None:
        return None
    from shapely import Polygon
    from shapely.geometry.polygon import orient
    from shapely.validation import explain_validity

    points = list(v)
    if len(points) > 1 and points[0] == points[-1]:
        points.pop()
    if len(points) < 3:
        raise ValueError(f"a polygon needs at least 3 distinct vertices (got {len(points)})")
    for k, (a, b) in enumerate(zip(points, points[1:] + points[:1], strict=True)):
        if a == b:
            raise ValueError(f"vertex {k} is repeated")
    polygon = Polygon(points)
    if not polygon.is_valid:
        raise ValueError(f"not a simple polygon: {explain_validity(polygon)}")
    if not polygon.area > 0.0:
        raise ValueError("the polygon has no area")
    ring = list(orient(polygon, sign=1.0).exterior.coords)[:-1]
    return [(float(x), float(y)) for x, y in ring]


def check_polygons(s: Scenario, fail: Any) -> None:
    """Refuse a goal or a start inside a polygon or within the safety distance of one.

    Parameters
    ----------
    s : Scenario
        The scenario.
    fail : callable
        ``fail(reason, field)`` raises the scenario's error.
    """
    polygons = [(j, o.vertices) for j, o in enumerate(s.obstacles) if o.vertices is not None]
    if not polygons:
        return
    from shapely import Point, Polygon

    d_s = s.forces.safety_distance
    for j, vertices in polygons:
        shape = Polygon(vertices)
        if shape.contains(Point(s.goal.position)) or (
            shape.exterior.distance(Point(s.goal.position)) <= d_s
        ):
            fail(
                f"the goal lies inside obstacles[{j}] (a polygon, + safety distance {d_s})",
                "goal.position",
            )
        for i, r in enumerate(s.robots):
            if shape.contains(Point(r.start)) or shape.exterior.distance(Point(r.start)) <= d_s:
                fail(
                    f"robot {r.name!r} starts inside the safety distance of obstacles[{j}]",
                    f"robots[{i}].start",
                )


def check_kinds(s: Scenario, source: str) -> None:
    """Which fields go together: per robot its kinematics, per obstacle its kind and motion.

    Parameters
    ----------
    s : Scenario
        The scenario.
    source : str
        Where it came from, for the error.

    Raises
    ------
    ScenarioError
        Naming the field and the reason.
    """
    from apfnav.world.model import ScenarioError

    def fail(reason: str, field: str) -> None:
        raise ScenarioError(reason, field=field, source=source)

    for i, r in enumerate(s.robots):
        if r.kinematics == "holonomic":
            for key in ("max_speed", "max_turn_rate", "max_accel"):
                if getattr(r, key) < math.inf:
                    fail(
                        f"only a unicycle has {key} (set kinematics = 'unicycle', or bound a"
                        " holonomic robot's step with max_step)",
                        f"robots[{i}].{key}",
                    )
        else:
            for key in ("max_speed", "max_turn_rate"):
                if not getattr(r, key) < math.inf:
                    fail(f"a unicycle needs a finite {key}", f"robots[{i}].{key}")
            if r.max_turn_rate * s.dt > math.pi:
                fail(
                    f"max_turn_rate * dt must be at most pi (got {r.max_turn_rate * s.dt:g}):"
                    " a robot turns at most half a turn per step",
                    f"robots[{i}].max_turn_rate",
                )
        if r.role == "leader" and r.offset != (0.0, 0.0):
            fail("the leader has no offset (it goes to the goal)", f"robots[{i}].offset")
    for j, o in enumerate(s.obstacles):
        where = f"obstacles[{j}]"
        if o.vertices is not None:
            for key in ("position", "velocity", "waypoints"):
                if getattr(o, key) is not None:
                    fail(
                        f"a polygon obstacle has no {key} (its vertices place it; moving"
                        " polygons are not supported)",
                        f"{where}.{key}",
                    )
            if o.radius != 0.0:
                fail("a polygon obstacle has no radius", f"{where}.radius")
            continue
        if o.waypoints is not None:
            if o.position is not None:
                fail("give either position or waypoints, not both", f"{where}.position")
            if o.velocity is not None:
                fail("give either velocity or waypoints, not both", f"{where}.velocity")
            times = [w[0] for w in o.waypoints]
            if any(b <= a for a, b in itertools.pairwise(times)):
                fail("the waypoints' times must increase strictly", f"{where}.waypoints")
        elif o.position is None:
            fail("an obstacle needs position (a disc), vertices or waypoints", f"{where}")
