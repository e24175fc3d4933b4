"""An outside checker: apfnav's reported physics against independent code on random scenes.

apfnav is used only through its public API (:func:`apfnav.parse_scenario`,
:func:`apfnav.simulate` and the results). Everything it reports is recomputed here from the
trajectories, the headings and the scenario alone, without apfnav's geometry: shapely for the
distance of a swept step (the robot's path, or its motion relative to a moving disc or to
another robot) to discs, polygons and points, NumPy for the rest. Checked on every scene:

(a) the least clearance and the collision episodes equal the independent swept geometry (for
    a unicycle, whose steps are arcs, the report is a bound that is never above the arc's
    clearance and never misses a collision);
(b) a unicycle's speed changes by at most ``max_accel·dt`` and its heading by at most
    ``max_turn_rate·dt`` a step, and its speed stays within ``[0, max_speed]``;
(c) the moving discs are where their waypoints put them, and a contact between two samples
    (a disc turning at a waypoint inside a step included) is caught;
(d) a collision between two robots is reported on both of them.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pytest
import shapely
from numpy.typing import NDArray

from apfnav import Result, ScenarioError, parse_scenario, simulate

SCENES = 40
#: clearances within this of a collision's threshold are not compared (rounding decides them)
AMBIGUOUS = 1e-9
#: points per arc when a unicycle's step is drawn as a polyline
ARC_POINTS = 33


# --------------------------------------------------------------------------------------------
# Random scenes
# --------------------------------------------------------------------------------------------
def _polygon(rng: np.random.Generator) -> list[list[float]]:
    # a star-shaped simple polygon near the robots' way
    n = int(rng.integers(3, 8))
    angles = (np.arange(n) + rng.uniform(0.0, 0.9, n)) * (2.0 * math.pi / n)
    radii = rng.uniform(0.5, 2.5, n)
    cx, cy = rng.uniform(4.0, 16.0), rng.uniform(-3.0, 3.0)
    return [
        [cx + r * math.cos(a), cy + r * math.sin(a)] for a, r in zip(angles, radii, strict=True)
    ]


def _mover(rng: np.random.Generator, horizon: float) -> dict[str, Any]:
    radius = float(rng.uniform(0.2, 1.0))
    if rng.random() < 0.3:
        return {
            "position": [float(rng.uniform(5.0, 15.0)), float(rng.uniform(-8.0, 8.0))],
            "velocity": [float(rng.normal(0.0, 0.3)), float(rng.normal(0.0, 0.6))],
            "radius": radius,
        }
    # waypoints at times that are no multiple of dt: the disc turns inside steps
    times = np.sort(rng.uniform(0.0, horizon, int(rng.integers(2, 6))))
    points = rng.uniform([0.0, -5.0], [20.0, 5.0], (len(times), 2))
    return {
        "radius": radius,
        "waypoints": [
            [float(t), float(x), float(y)] for t, (x, y) in zip(times, points, strict=True)
        ],
    }


def _robot(rng: np.random.Generator, name: str, start: list[float], dt: float) -> dict[str, Any]:
    robot: dict[str, Any] = {"name": name, "start": start}
    if rng.random() < 0.3:
        robot["radius"] = float(rng.uniform(0.0, 0.5))
    if rng.random() < 0.6:
        robot |= {
            "kinematics": "unicycle",
            "heading": float(rng.uniform(-math.pi, math.pi)),
            "max_speed": float(rng.uniform(0.5, 1.5)),
            "max_turn_rate": float(min(rng.uniform(0.2, 1.2), math.pi / dt)),
        }
        if rng.random() < 0.8:
            robot["max_accel"] = float(rng.uniform(0.05, 0.5))
    return robot


def random_scene(seed: int) -> Any:
    """A small random scene of seed ``seed`` (another draw when the model refuses one)."""
    rng = np.random.default_rng(seed)
    while True:
        dt = float(rng.choice([0.5, 1.0, 1.5]))
        iterations = int(rng.integers(20, 45))
        leader = _robot(rng, "leader", [0.0, float(rng.uniform(-1.0, 1.0))], dt)
        leader["role"] = "leader"
        robots = [leader]
        if seed % 5 == 0:  # a chain whose last robot starts ahead of the leader, facing it
            f1 = _robot(rng, "f1", [-6.0, float(rng.uniform(-2.0, 2.0))], dt)
            f2 = _robot(rng, "f2", [3.0, leader["start"][1] + float(rng.uniform(-0.3, 0.3))], dt)
            f1 |= {"role": "follower", "follows": "leader"}
            f2 |= {"role": "follower", "follows": "f1"}
            robots += [f1, f2]
        for n in range(0 if seed % 5 == 0 else int(rng.integers(0, 3))):
            f = _robot(rng, f"f{n + 1}", [float(-2.0 - 2.0 * n), float(rng.uniform(-2, 2))], dt)
            # a chain (f2 follows f1) or a fan (every follower follows the leader)
            follows = robots[-1]["name"] if rng.random() < 0.5 else "leader"
            f |= {"role": "follower", "follows": follows}
            f["min_distance"] = float(rng.uniform(0.0, 1.5))
            robots.append(f)
        obstacles: list[dict[str, Any]] = [
            {"position": rng.uniform([3.0, -3.0], [17.0, 3.0]).tolist(), "radius": r}
            for r in rng.uniform(0.0, 1.5, int(rng.integers(0, 4))).tolist()
        ]
        obstacles += [{"vertices": _polygon(rng)} for _ in range(int(rng.integers(0, 3)))]
        obstacles += [_mover(rng, iterations * dt) for _ in range(int(rng.integers(0, 3)))]
        if not obstacles:
            continue
        doc = {
            "name": f"outside-{seed}",
            "iterations": iterations,
            "dt": dt,
            # a weak repulsion: many scenes collide, many do not
            "forces": {
                "k_r": float(10.0 ** rng.uniform(-3.0, 0.5)),
                "safety_distance": float(rng.choice([0.0, 0.0, rng.uniform(0.0, 0.4)])),
            },
            "goal": {"position": [20.0, float(rng.uniform(-2.0, 2.0))], "tolerance": 1.0},
            "robots": robots,
            "obstacles": obstacles,
            "team": {"follower_repulsion": bool(rng.random() < 0.3)},
        }
        try:
            return parse_scenario(doc)
        except ScenarioError:
            continue


# --------------------------------------------------------------------------------------------
# Independent geometry
# --------------------------------------------------------------------------------------------
def _path(points: NDArray[np.float64]) -> shapely.Geometry:
    # a step as a shapely geometry: a point when the robot stood still
    if np.all(points == points[0]):
        return shapely.Point(points[0])
    return shapely.LineString(points)


def _interp(waypoints: list[list[float]], t: float) -> NDArray[np.float64]:
    # the disc's centre at time t: linear between waypoints, at rest before and after
    w = np.asarray(waypoints, dtype=np.float64)
    if t <= w[0, 0]:
        return w[0, 1:].copy()
    for a, b in itertools.pairwise(w):
        if t <= b[0]:
            s = (t - a[0]) / (b[0] - a[0])
            return a[1:] + s * (b[1:] - a[1:])
    return w[-1, 1:].copy()


def _centre(obstacle: Any, t: float) -> NDArray[np.float64]:
    if obstacle.waypoints is not None:
        return _interp([list(w) for w in obstacle.waypoints], t)
    velocity = np.asarray(obstacle.velocity or (0.0, 0.0))
    return np.asarray(obstacle.position) + t * velocity


def _breaks(obstacle: Any, t0: float, t1: float) -> list[float]:
    # the times in [t0, t1] where the disc's motion may change: the ends and its waypoints
    times = [t0, t1]
    if obstacle.waypoints is not None:
        times += [w[0] for w in obstacle.waypoints if t0 < w[0] < t1]
    return sorted(times)


class Motion:
    """A robot's motion over each step, rebuilt from its trajectory (and its headings)."""

    def __init__(self, robot: Any, spec: Any, dt: float) -> None:
        self.p = robot.trajectory
        self.h = robot.heading
        self.unicycle = spec.kinematics == "unicycle"
        self.radius = spec.radius
        self.dt = dt

    def at(self, k: int, s: float) -> NDArray[np.float64]:
        """The robot's position at fraction ``s`` of step ``k``: along the arc for a unicycle
        (constant speed and turn rate), along the chord for a holonomic robot."""
        a, b = self.p[k], self.p[k + 1]
        if not self.unicycle:
            return a + s * (b - a)
        turn = self.h[k + 1] - self.h[k]
        chord = math.hypot(*(b - a))
        length = chord / _sinc(turn / 2.0)  # the arc's length
        u = s * turn
        direction = self.h[k] + u / 2.0
        return a + s * length * _sinc(u / 2.0) * np.array(
            [math.cos(direction), math.sin(direction)]
        )

    def pieces(self, k: int, times: list[float]) -> list[NDArray[np.float64]]:
        """Points of step ``k`` at the fractions ``times`` (and between them, on an arc)."""
        out = []
        for s0, s1 in itertools.pairwise(times):
            n = ARC_POINTS if self.unicycle else 2
            out.append(np.array([self.at(k, s) for s in np.linspace(s0, s1, n)]))
        return out


def _sinc(x: float) -> float:
    return math.sin(x) / x if x != 0.0 else 1.0


def obstacle_clearance(m: Motion, k: int, obstacle: Any, d_s: float, k_dt: float) -> float:
    """The true clearance of step ``k`` from an obstacle (its boundary less radii and d_s)."""
    if obstacle.vertices is not None:
        step = _path(np.concatenate(m.pieces(k, [0.0, 1.0])))
        return float(step.distance(shapely.Polygon(obstacle.vertices))) - m.radius - d_s
    if obstacle.kind != "moving":
        step = _path(np.concatenate(m.pieces(k, [0.0, 1.0])))
        gap = step.distance(shapely.Point(obstacle.position))
        return float(gap) - obstacle.radius - m.radius - d_s
    # a moving disc: the robot's motion relative to it, piece by piece between its waypoints
    t0 = k_dt
    cuts = [(t - t0) / m.dt for t in _breaks(obstacle, t0, t0 + m.dt)]
    gap = math.inf
    for (s0, s1), piece in zip(itertools.pairwise(cuts), m.pieces(k, cuts), strict=True):
        c0, c1 = _centre(obstacle, t0 + s0 * m.dt), _centre(obstacle, t0 + s1 * m.dt)
        fractions = np.linspace(0.0, 1.0, len(piece))[:, None]
        relative = piece - (c0 + fractions * (c1 - c0))
        gap = min(gap, _path(relative).distance(shapely.Point(0.0, 0.0)))
    return float(gap) - obstacle.radius - m.radius - d_s


def pair_distance(a: Motion, b: Motion, k: int) -> float:
    """The least distance between the discs of two robots over step ``k``."""
    n = ARC_POINTS if (a.unicycle or b.unicycle) else 2
    s = np.linspace(0.0, 1.0, n)
    relative = np.array([a.at(k, x) - b.at(k, x) for x in s])
    return float(_path(relative).distance(shapely.Point(0.0, 0.0))) - a.radius - b.radius


def meets(robots: list[Any], i: int, r: int, follower_repulsion: bool) -> bool:
    """The pairs that are checked for collisions: the leader and every robot, a follower and
    the robot it follows, and (with follower repulsion) two followers."""
    if i == r:
        return False
    a, b = robots[i], robots[r]
    return (
        a.role == "leader"
        or b.role == "leader"
        or a.follows == b.name
        or b.follows == a.name
        or follower_repulsion
    )


def _episodes(clearances: dict[str, list[float]], limit: float) -> set[tuple[int, str]]:
    # the first step of every run of steps at or below the limit, per obstacle or robot
    out = set()
    for what, cs in clearances.items():
        for k, c in enumerate(cs):
            if c <= limit and (k == 0 or cs[k - 1] > limit):
                out.add((k, what))
    return out


def _ambiguous(clearances: dict[str, list[float]], limit: float) -> bool:
    return any(abs(c - limit) <= AMBIGUOUS for cs in clearances.values() for c in cs)


def check(result: Result) -> list[str]:
    """Every disagreement of a result with the independent computation, as a sentence."""
    s = result.scenario
    d_s = s.forces.safety_distance
    specs = list(s.robots)
    motions = [Motion(r, spec, s.dt) for r, spec in zip(result.robots, specs, strict=True)]
    n = result.robots[0].trajectory.shape[0] - 1
    bad: list[str] = []
    # (c) the moving discs are where their waypoints (or velocity) put them
    for name, track in result.obstacle_positions.items():
        j = int(name[len("obstacles[") : -1])
        want = np.array([_centre(s.obstacles[j], k * s.dt) for k in range(n + 1)])
        if not np.allclose(track, want, rtol=0.0, atol=1e-12):
            bad.append(f"{name}: positions differ from the waypoint interpolation")
    for i, (robot, spec, m) in enumerate(zip(result.robots, specs, motions, strict=True)):
        # (a), (c): clearances from every obstacle over every step, moving discs continuously
        obstacles = {
            f"obstacles[{j}]": [obstacle_clearance(m, k, o, d_s, k * s.dt) for k in range(n)]
            for j, o in enumerate(s.obstacles)
        }
        robots = {
            specs[r].name: [pair_distance(m, motions[r], k) for k in range(n)]
            for r in range(len(specs))
            if meets(specs, i, r, s.team.follower_repulsion)
        }
        true_min = min(min(cs) for cs in obstacles.values())
        truth = _episodes(obstacles, 0.0) | _episodes(robots, d_s)
        told = set(robot.violations)
        if not m.unicycle and not any(r.unicycle for r in motions):
            if abs(robot.min_clearance - true_min) > 1e-9:
                bad.append(f"{spec.name}: min_clearance {robot.min_clearance} != {true_min}")
            if told != truth and not (_ambiguous(obstacles, 0.0) or _ambiguous(robots, d_s)):
                bad.append(f"{spec.name}: episodes {sorted(told)} != {sorted(truth)}")
        else:
            # an arc: the report is a bound of the true clearance, never above it
            if robot.min_clearance > true_min + 1e-9:
                bad.append(f"{spec.name}: min_clearance {robot.min_clearance} > {true_min}")
            missed = {what for _, what in truth} - {what for _, what in told}
            deep = {w for w, cs in obstacles.items() if min(cs) < -AMBIGUOUS}
            deep |= {w for w, cs in robots.items() if min(cs) < d_s - AMBIGUOUS}
            if missed & deep:
                bad.append(f"{spec.name}: collisions with {sorted(missed & deep)} missed")
        clear_cut = not (_ambiguous(obstacles, 0.0) or _ambiguous(robots, d_s))
        if truth and clear_cut and robot.status != "collided":
            bad.append(f"{spec.name}: collides but is {robot.status}")
        # (b) a unicycle's limits, step by step
        if m.unicycle:
            turn = np.diff(robot.heading)
            chord = np.hypot(*np.diff(robot.trajectory, axis=0).T)
            speed = chord / (s.dt * np.array([_sinc(t / 2.0) for t in turn]))
            change = np.abs(np.diff(np.concatenate([[0.0], speed])))
            if np.abs(turn).max() > spec.max_turn_rate * s.dt * (1 + 1e-12):
                bad.append(f"{spec.name}: turns faster than max_turn_rate")
            if speed.max() > spec.max_speed * (1 + 1e-9):
                bad.append(f"{spec.name}: faster than max_speed")
            if spec.max_accel < math.inf:
                over = np.flatnonzero(change > spec.max_accel * s.dt * (1 + 1e-9) + 1e-12)
                if over.size:
                    bad.append(f"{spec.name}: speed changes beyond max_accel·dt at {over}")
    # (d) a robot-robot episode is reported on both robots
    names = [spec.name for spec in specs]
    for i, robot in enumerate(result.robots):
        for k, what in robot.violations:
            if what in names:
                other = result.robots[names.index(what)]
                if (k, names[i]) not in set(other.violations):
                    bad.append(f"{names[i]}-{what} at {k}: reported on one side only")
    return bad


# --------------------------------------------------------------------------------------------
# The checks
# --------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def results() -> list[Result]:
    return [simulate(random_scene(seed)) for seed in range(SCENES)]


def test_the_outside_checker_finds_no_disagreement(results: list[Result]) -> None:
    found = {r.scenario.name: check(r) for r in results}
    assert {name: bad for name, bad in found.items() if bad} == {}


def test_the_random_scenes_cover_what_is_checked(results: list[Result]) -> None:
    # not vacuous: collisions and clean runs, unicycles braking, discs turning inside steps,
    # polygons, chains of followers and robot-robot collisions all occur
    statuses = [r.status for r in results]
    assert 5 <= statuses.count("collided") <= len(results) - 5
    specs = [
        (r, spec)
        for res in results
        for r, spec in zip(res.robots, res.scenario.robots, strict=True)
    ]
    assert (
        sum(spec.kinematics == "unicycle" and spec.max_accel < math.inf for _, spec in specs) > 10
    )
    assert sum(o.vertices is not None for res in results for o in res.scenario.obstacles) > 10
    turning = [
        o
        for res in results
        for o in res.scenario.obstacles
        if o.waypoints is not None and any(w[0] / res.scenario.dt % 1.0 for w in o.waypoints)
    ]
    assert len(turning) > 10
    chains = [
        res
        for res in results
        if any(s.follows not in (None, "leader") for s in res.scenario.robots)
    ]
    assert len(chains) >= 3
    # a leader and the follower of its follower collide, and it is reported on both
    far = [
        r
        for res in results
        for r, spec in zip(res.robots, res.scenario.robots, strict=True)
        if spec.follows == "f1" and any(w == "leader" for _, w in r.violations)
    ]
    assert len(far) >= 2


def test_the_checker_sees_a_disc_turning_inside_a_step() -> None:
    # the checker is not blind to what it checks: the minimal case of a disc that turns at a
    # waypoint inside a step and passes through a robot standing at its goal
    s = parse_scenario(
        {
            "name": "bend",
            "iterations": 2,
            "goal": {"position": [0.0, 0.0]},
            "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0]}],
            "obstacles": [
                {"radius": 0.5, "waypoints": [[0.0, 10.0, 0.0], [0.5, 0.0, 0.0], [1.0, 10.0, 0.0]]}
            ],
        }
    )
    m = Motion(simulate(s).robots[0], s.robots[0], s.dt)
    assert obstacle_clearance(m, 0, s.obstacles[0], 0.0, 0.0) == -0.5
    assert obstacle_clearance(m, 1, s.obstacles[0], 0.0, 1.0) == 9.5
