"""Scenario checks beyond the field types: how the parts of a scenario fit together.

The team (one leader, unique names, every follower's chain reaching the leader), the
geometry (the goal and every start clear of the obstacles and of the robots they follow),
the fields that go together for the kinds beyond the paper (a unicycle's limits, a
polygon's vertices, a moving disc's motion), polygon clearance of the starts and the goal,
and the float32 range of a run. Polygons are validated and normalised with shapely
(imported when a scenario has polygons).
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from apfnav.world.base import ScenarioError

if TYPE_CHECKING:  # pragma: no cover
    from apfnav.world.model import Scenario

__all__ = [
    "FLOAT32_REACH",
    "MAX_INTERACTIONS",
    "check_float32",
    "check_geometry",
    "check_kinds",
    "check_polygons",
    "check_team",
    "polygon_vertices",
]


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

    The distance is the robot's disc's (the leader's for the goal): its radius counts, as it
    does for disc obstacles.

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
    r_leader = s.leader.radius  # the robot's own disc counts, as for disc obstacles
    for j, vertices in polygons:
        shape = Polygon(vertices)
        goal = Point(s.goal.position)
        if shape.contains(goal) or shape.exterior.distance(goal) - r_leader <= d_s:
            size = f" + leader radius {r_leader}" if r_leader else ""
            fail(
                f"the goal lies inside obstacles[{j}] (a polygon, + safety distance {d_s}{size})",
                "goal.position",
            )
        for i, r in enumerate(s.robots):
            start = Point(r.start)
            if shape.contains(start) or shape.exterior.distance(start) - r.radius <= d_s:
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


def check_team(s: Scenario, source: str) -> None:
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


def check_geometry(s: Scenario, source: str) -> None:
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
