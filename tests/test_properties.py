"""Property-based tests over generated valid scenarios (Hypothesis, derandomised).

The generator mixes free layouts with the hard ones: robot, obstacle and goal exactly aligned
(integer coordinates on an axis or a diagonal, so the SAROG trap is exact in floating point), a
robot starting at its goal, coincident obstacles, an obstacle exactly at the influence radius,
a follower exactly at ``min_distance`` from its leader, and speed limits.

Symmetries are checked two ways:

* **exactly** (bit for bit) for the transformations that floating point performs without
  rounding: rotations by multiples of 90° and mirrors across the axes and diagonals (with
  right and left swapped), on every generated scenario, aligned ones included;
* **to 1e-9 relative** for any rotation, translation, or mirror across any line. Those
  transformations round the input (by ~1e-16 relative), and a run amplifies such a
  perturbation by its condition number; near a singular configuration (an unstable
  equilibrium, a robot at exactly the goal tolerance, the follower switch or the influence
  radius) the amplification is unbounded and no tolerance would hold. So each scenario's
  amplification is first measured by perturbing its starts (each robot in its own direction)
  by ``±1e-8`` relative, which measures the smooth sensitivity, and by ``±1e-13``, which also
  catches a jump at a threshold within rounding distance; the scenario is used only if both
  stay below ``1e4``. Then rounding (1e-16) cannot grow past about 1e-11, nor can a jump go
  beyond 1e-9, relative to the size of the scene.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

from apfnav import simulate
from apfnav.analysis.result import Result
from apfnav.engine.simulate import to_arrays
from apfnav.physics import kernel, laws
from apfnav.physics.metrics import METRIC_NAMES, column, violations
from apfnav.physics.structs import DISC, ROBOT, SCALARS, Obstacles, table
from apfnav.world.scenario import LIMIT, Scenario, ScenarioError, parse_scenario

SETTINGS = settings(
    derandomize=True,
    database=None,
    deadline=None,
    max_examples=120,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)
AMPLIFICATION_LIMIT = 1e4

INT = st.integers(-30, 30).map(float)
REAL = st.floats(-30.0, 30.0, allow_nan=False, allow_infinity=False)
Point = tuple[float, float]
Transform = Callable[[Point], Point]


# --------------------------------------------------------------------------------------------
# Generated scenarios
# --------------------------------------------------------------------------------------------
@st.composite
def scenario_dicts(draw: st.DrawFn, exact: bool = False) -> dict[str, Any]:
    """A scenario document; ``exact``: integer coordinates only (alignments are common)."""
    coord = INT if exact else st.one_of(INT, REAL)
    point = st.tuples(coord, coord)
    radius = st.sampled_from([0.0, 0.5, 1.0])
    start = draw(point)
    goal = draw(point)
    obstacles = [
        {"position": list(draw(point)), "radius": draw(radius)}
        for _ in range(draw(st.integers(0, 3)))
    ]
    forces: dict[str, Any] = {
        "k_r": draw(st.sampled_from([1.0, 10.0, 100.0]) | st.floats(0.5, 100.0)),
        "safety_distance": draw(st.sampled_from([0.0, 0.0, 0.5])),
    }
    layout = draw(st.sampled_from(["free", "aligned", "at-goal", "coincident", "at-influence"]))
    if layout == "aligned":  # start, obstacle and goal exactly on an axis or a diagonal
        ux, uy = draw(st.sampled_from([(1, 0), (0, 1), (1, 1), (1, -1), (-1, 0), (-1, -1)]))
        n = draw(st.integers(2, 8))
        m = draw(st.integers(1, n - 1))
        size = draw(st.integers(2, 6))
        goal = (start[0] + ux * n * size, start[1] + uy * n * size)
        obstacles.insert(
            0, {"position": [start[0] + ux * m * size, start[1] + uy * m * size], "radius": 0.0}
        )
    elif layout == "at-goal":
        goal = start
    elif layout == "coincident" and obstacles:
        obstacles.append({"position": list(obstacles[0]["position"]), "radius": draw(radius)})
    elif layout == "at-influence" and obstacles:
        o = obstacles[0]
        rx = start[0] - o["position"][0]
        ry = start[1] - o["position"][1]
        forces["influence_radius"] = math.sqrt(rx * rx + ry * ry) - o["radius"]  # exactly
    robots: list[dict[str, Any]] = [
        {"name": "leader", "role": "leader", "start": list(start), "k_a": draw(st.floats(0.2, 5))}
    ]
    if draw(st.booleans()):
        robots[0]["max_step"] = draw(st.sampled_from([0.5, 1.0, 3.0]))
    if draw(st.booleans()):
        if layout == "aligned" and draw(st.booleans()):  # behind the leader on the line
            back = draw(st.integers(1, 4))
            f_start = (start[0] - ux * back, start[1] - uy * back)
        else:
            f_start = draw(point)
        dx = f_start[0] - start[0]
        dy = f_start[1] - start[1]
        l_s = draw(st.sampled_from([0.0, 2.0, math.sqrt(dx * dx + dy * dy)]))  # or exactly l
        robots.append(
            {
                "name": "follower",
                "role": "follower",
                "follows": "leader",
                "start": list(f_start),
                "k_a": draw(st.floats(0.2, 5)),
                "min_distance": l_s,
            }
        )
    return {
        "name": f"prop-{layout}",
        "iterations": draw(st.integers(1, 40)),
        "dt": draw(st.sampled_from([0.5, 1.0, 2.0])),
        "method": draw(st.sampled_from(["classic", "perpendicular"])),
        "side": draw(st.sampled_from(["right", "left"])),
        "forces": forces,
        "goal": {"position": list(goal), "tolerance": draw(st.sampled_from([0.5, 1.0, 2.0]))},
        "robots": robots,
        "obstacles": obstacles,
    }


def valid(doc: dict[str, Any]) -> Scenario:
    try:
        return parse_scenario(doc)
    except ScenarioError:
        reject()
        raise  # pragma: no cover - reject() raises


def transform(doc: dict[str, Any], f: Transform, *, swap_side: bool = False) -> dict[str, Any]:
    """The document with every position mapped by ``f`` (and right/left swapped)."""
    out = json.loads(json.dumps(doc))
    out["goal"]["position"] = list(f(tuple(doc["goal"]["position"])))
    for r, r0 in zip(out["robots"], doc["robots"], strict=True):
        r["start"] = list(f(tuple(r0["start"])))
    for o, o0 in zip(out["obstacles"], doc["obstacles"], strict=True):
        o["position"] = list(f(tuple(o0["position"])))
    if swap_side:
        out["side"] = {"right": "left", "left": "right"}[doc["side"]]
    return out


def apply(f: Transform, xy: np.ndarray) -> np.ndarray:
    flat = xy.reshape(-1, 2)
    return np.array([f((float(x), float(y))) for x, y in flat]).reshape(xy.shape)


def scale_of(*arrays: np.ndarray) -> float:
    return max(1.0, *(float(np.abs(a).max()) for a in arrays if a.size))


def amplification(doc: dict[str, Any], trajectory: np.ndarray) -> float:
    """How much the run amplifies a perturbation of its starts (see the module docstring)."""
    worst = 0.0
    for relative in (1e-8, 1e-13):  # a smooth sensitivity, and a jump at a threshold
        delta = relative * scale_of(trajectory)
        for sign in (1.0, -1.0):
            moved = json.loads(json.dumps(doc))
            for i, r in enumerate(moved["robots"]):  # each robot its own way
                dx, dy = math.cos(2.0 + 1.9 * i), math.sin(2.0 + 1.9 * i)
                r["start"] = [r["start"][0] + sign * delta * dx, r["start"][1] + sign * delta * dy]
            try:
                other = simulate(parse_scenario(moved)).trajectory
            except ScenarioError:
                return math.inf
            worst = max(worst, float(np.abs(other - trajectory).max()) / delta)
    return worst


# --------------------------------------------------------------------------------------------
# No NaN, no infinity
# --------------------------------------------------------------------------------------------
def assert_finite(result: Result) -> None:
    assert np.isfinite(result.trajectory).all()
    assert np.isfinite(result.force).all()
    table = result.metrics
    unbounded = set()  # nothing to measure against: infinite by definition
    if not result.scenario.obstacles:
        unbounded.add("min_clearance")
    if len(result.scenario.robots) == 1:
        unbounded.add("min_robot_distance")
    for name in METRIC_NAMES:
        values = table[:, column(name)]
        if name in unbounded:
            assert (values == math.inf).all()
        else:
            assert np.isfinite(values).all(), name
    json.loads(result.to_json())  # strict JSON: would raise on NaN or infinity


@SETTINGS
@given(scenario_dicts())
def test_no_nan_or_infinity(doc: dict[str, Any]) -> None:
    assert_finite(simulate(valid(doc)))


@st.composite
def extreme_dicts(draw: st.DrawFn) -> dict[str, Any]:
    """Scenarios at the edges of the valid ranges (numbers up to LIMIT, gains down to 1/LIMIT)."""
    big = st.sampled_from([-LIMIT, -1e9, -1.0, 0.0, 1e-6, 1.0, 1e9, LIMIT])
    gain = st.sampled_from([1 / LIMIT, 1e-6, 1.0, 1e6, LIMIT])
    point = st.tuples(big, big)
    return {
        "name": "extreme",
        "iterations": draw(st.integers(1, 15)),
        "dt": draw(gain),
        "method": draw(st.sampled_from(["classic", "perpendicular"])),
        "forces": {
            "k_r": draw(gain),
            "epsilon": draw(gain),
            "safety_distance": draw(st.sampled_from([0.0, 1.0, LIMIT / 10])),
        },
        "goal": {"position": list(draw(point)), "tolerance": draw(gain)},
        "robots": [
            {"name": "l", "role": "leader", "start": list(draw(point)), "k_a": draw(gain)},
            {
                "name": "f",
                "role": "follower",
                "follows": "l",
                "start": list(draw(point)),
                "k_a": draw(gain),
                "min_distance": draw(st.sampled_from([0.0, 1.0, LIMIT])),
            },
        ],
        "obstacles": [
            {"position": list(draw(point)), "radius": draw(st.sampled_from([0.0, 1.0, LIMIT]))}
            for _ in range(draw(st.integers(0, 3)))
        ],
    }


@SETTINGS
@given(extreme_dicts())
def test_extreme_valid_scenarios_stay_finite(doc: dict[str, Any]) -> None:
    assert_finite(simulate(valid(doc)))


# --------------------------------------------------------------------------------------------
# Symmetries
# --------------------------------------------------------------------------------------------
EXACT: dict[str, tuple[Transform, bool]] = {
    "rotate-90": (lambda p: (-p[1], p[0]), False),
    "rotate-180": (lambda p: (-p[0], -p[1]), False),
    "rotate-270": (lambda p: (p[1], -p[0]), False),
    "mirror-x-axis": (lambda p: (p[0], -p[1]), True),
    "mirror-y-axis": (lambda p: (-p[0], p[1]), True),
    "mirror-diagonal": (lambda p: (p[1], p[0]), True),
    "mirror-antidiagonal": (lambda p: (-p[1], -p[0]), True),
}


@SETTINGS
@given(st.one_of(scenario_dicts(exact=True), scenario_dicts()), st.sampled_from(sorted(EXACT)))
def test_exact_rotations_and_mirrors_are_bit_identical(doc: dict[str, Any], name: str) -> None:
    f, swap = EXACT[name]
    base = simulate(valid(doc))
    moved = simulate(valid(transform(doc, f, swap_side=swap)))
    assert np.array_equal(moved.trajectory, apply(f, base.trajectory))
    assert np.array_equal(moved.force, apply(f, base.force))
    assert np.array_equal(moved.metrics, base.metrics)
    assert [r.status for r in moved.robots] == [r.status for r in base.robots]


def compare_transformed(doc: dict[str, Any], f: Transform, swap: bool) -> None:
    base = simulate(valid(doc))
    if amplification(doc, base.trajectory) >= AMPLIFICATION_LIMIT:
        reject()  # ill-conditioned: rounding of the transformed input is amplified too far
    moved = simulate(valid(transform(doc, f, swap_side=swap)))
    expected = apply(f, base.trajectory)
    scale = scale_of(base.trajectory, moved.trajectory)
    assert float(np.abs(moved.trajectory - expected).max()) <= 1e-9 * scale


@SETTINGS
@given(
    scenario_dicts(),
    st.floats(0.0, 2 * math.pi),
    st.tuples(st.floats(-100.0, 100.0), st.floats(-100.0, 100.0)),
)
def test_rotation_and_translation_move_the_path_alike(
    doc: dict[str, Any], angle: float, shift: Point
) -> None:
    c, s = math.cos(angle), math.sin(angle)
    compare_transformed(
        doc, lambda p: (c * p[0] - s * p[1] + shift[0], s * p[0] + c * p[1] + shift[1]), False
    )


@SETTINGS
@given(
    scenario_dicts(),
    st.floats(0.0, math.pi),
    st.tuples(st.floats(-50.0, 50.0), st.floats(-50.0, 50.0)),
)
def test_mirror_across_any_line_swaps_the_side(
    doc: dict[str, Any], angle: float, through: Point
) -> None:
    # reflection across the line through `through` with direction `angle`
    c, s = math.cos(2 * angle), math.sin(2 * angle)

    def mirror(p: Point) -> Point:
        x, y = p[0] - through[0], p[1] - through[1]
        return (c * x + s * y + through[0], s * x - c * y + through[1])

    compare_transformed(doc, mirror, True)


# --------------------------------------------------------------------------------------------
# The classic force is minus the gradient of its potential
# --------------------------------------------------------------------------------------------
def gradient(u: Callable[[np.ndarray], np.ndarray], q: np.ndarray) -> np.ndarray:
    """Central differences of ``u`` at ``q`` (step 1e-6 relative)."""
    h = 1e-6 * max(1.0, float(np.abs(q).max()))
    stencil = q + np.array([[h, 0.0], [-h, 0.0], [0.0, h], [0.0, -h]])
    v = u(stencil)
    return np.array([v[0] - v[1], v[2] - v[3]]) / (2 * h)


def close(force: np.ndarray, minus_grad: np.ndarray) -> bool:
    return bool(np.abs(force - minus_grad).max() <= 1e-6 * max(1.0, float(np.abs(force).max())))


POINT = st.tuples(REAL, REAL)


@SETTINGS
@given(
    POINT,
    POINT,
    st.lists(st.tuples(POINT, st.sampled_from([0.0, 0.5, 2.0])), max_size=4),
    POINT,
    st.floats(0.1, 10.0),
    st.floats(1.0, 100.0),
    st.sampled_from([0.0, 0.5]),
    st.sampled_from([1e-3, 0.1, 1.0]),
)
def test_classic_forces_are_minus_the_gradient_of_their_potentials(
    q: Point,
    goal: Point,
    obstacles: list[tuple[Point, float]],
    follower: Point,
    k_a: float,
    k_r: float,
    d_s: float,
    eps: float,
) -> None:
    qa = np.array(q)
    # stay where the potentials are smooth: off the goal, outside every safety distance
    if math.dist(q, goal) < 0.5 or math.dist(q, follower) - d_s < 0.5:
        reject()
    if any(math.dist(q, o) - r - d_s < 0.5 for o, r in obstacles):
        reject()
    rep = {"k_r": k_r, "safety_distance": d_s, "epsilon": eps}
    # each law with its own potential
    f_a = laws.attraction(qa, goal, k_a=k_a)
    assert close(f_a, -gradient(lambda p: laws.attraction_potential(p, goal, k_a=k_a), qa))
    f_f = laws.follower_attraction(qa, goal, k_a=k_a, min_distance=0.25)  # beyond l_s
    assert close(f_f, -gradient(lambda p: laws.attraction_potential(p, goal, k_a=k_a), qa))
    for o, r in obstacles:
        f_r = laws.repulsion(qa, o, radius=r, **rep)
        u_r = partial(laws.repulsion_potential, q_o=o, radius=r, **rep)
        assert close(f_r, -gradient(u_r, qa))
    # and the leader's total classic force in the kernel (obstacles and the follower)

    def total(p: np.ndarray) -> np.ndarray:
        u = laws.attraction_potential(p, goal, k_a=k_a)
        u = u + laws.repulsion_potential(p, follower, **rep)
        for o, r in obstacles:
            u = u + laws.repulsion_potential(p, o, radius=r, **rep)
        return np.asarray(u)

    scalars = table(
        SCALARS,
        1,
        goal=goal,
        tolerance=1.0,
        k_r=k_r,
        safety_distance=d_s,
        epsilon=eps,
        influence_radius=math.inf,
        side=0,
        dt=1.0,
    )
    positions = np.array([q, follower])
    force = kernel.robot_force(
        0,
        positions,
        table(ROBOT, 2, start=positions, target=[-1, 0], k_a=[k_a, 1.0]),
        Obstacles(
            table(
                DISC,
                len(obstacles),
                centre=np.array([o for o, _ in obstacles], dtype=np.float64).reshape(-1, 2),
                radius=[r for _, r in obstacles],
            )
        ),
        scalars,
    )
    assert close(np.array(force), -gradient(total, qa))


# --------------------------------------------------------------------------------------------
# Determinism
# --------------------------------------------------------------------------------------------
@SETTINGS
@given(scenario_dicts())
def test_two_runs_give_bit_identical_json(doc: dict[str, Any]) -> None:
    scenario = valid(doc)
    first = simulate(scenario).to_json()
    assert simulate(scenario).to_json() == first
    again = parse_scenario(json.loads(first))  # a result document is a scenario too
    assert simulate(again).to_json() == first


# --------------------------------------------------------------------------------------------
# The collision checker
# --------------------------------------------------------------------------------------------
@SETTINGS
@given(scenario_dicts())
def test_min_clearance_is_never_above_a_sampled_clearance(doc: dict[str, Any]) -> None:
    result = simulate(valid(doc))
    d_s = result.scenario.forces.safety_distance
    a = to_arrays(result.scenario)
    t = result.trajectory
    for i, robot in enumerate(result.robots):
        discs = a.obstacles.discs
        for (ox, oy), r in zip(discs["centre"].tolist(), discs["radius"].tolist(), strict=True):
            dx = t[:, i, 0] - ox
            dy = t[:, i, 1] - oy
            assert robot.min_clearance <= (np.sqrt(dx * dx + dy * dy) - r - d_s).min()
        for j in range(t.shape[1]):
            target = a.robots["target"]
            if j != i and (target[i] < 0 or target[j] == i or target[i] == j):
                dx = t[:, i, 0] - t[:, j, 0]
                dy = t[:, i, 1] - t[:, j, 1]
                assert robot.min_robot_distance <= np.sqrt(dx * dx + dy * dy).min()
        collided = robot.min_clearance <= 0 or robot.min_robot_distance <= d_s
        assert (robot.status == "collided") == collided == bool(robot.violations)


@SETTINGS
@given(
    st.tuples(REAL, REAL),
    st.floats(0.1, 5.0),
    st.sampled_from([0.0, 0.25, 1.0]),
    st.floats(0.0, 2 * math.pi),
    st.floats(0.0, 0.99),
    st.floats(0.0, 1.0),
    st.floats(1.02, 10.0),
    st.floats(1.02, 10.0),
    st.integers(0, 5),
)
def test_a_step_across_an_obstacle_is_always_caught(
    centre: Point,
    radius: float,
    d_s: float,
    heading: float,
    offset: float,
    side: float,
    before: float,
    after: float,
    k: int,
) -> None:
    # A segment whose nearest point to the centre is `offset * R` away (R = radius + d_s),
    # with both endpoints more than R away, as step k of a path that is elsewhere far off.
    big = radius + d_s
    ux, uy = math.cos(heading), math.sin(heading)
    nx, ny = -uy, ux
    sign = 1.0 if side < 0.5 else -1.0
    foot = (centre[0] + sign * offset * big * nx, centre[1] + sign * offset * big * ny)
    a = (foot[0] - before * big * ux, foot[1] - before * big * uy)
    b = (foot[0] + after * big * ux, foot[1] + after * big * uy)
    far = (centre[0] + 100.0 * big * nx, centre[1] + 100.0 * big * ny)
    path = np.array([far] * k + [a, b] + [(b[0] + 100.0 * big * nx, b[1] + 100.0 * big * ny)])
    traj = path[:, None, :]
    obstacles = np.array([[centre[0] + 500.0 * big, centre[1]], centre])
    rad = np.array([radius, radius])
    scalars = table(
        SCALARS,
        1,
        goal=(1e6, 1e6),
        tolerance=1.0,
        k_r=1.0,
        safety_distance=d_s,
        epsilon=1e-3,
        influence_radius=math.inf,
        side=0,
        dt=1.0,
    )
    sampled = np.hypot(path[:, 0] - centre[0], path[:, 1] - centre[1]) - big
    assert sampled[k] > 0 and sampled[k + 1] > 0  # both ends of the step are clear
    robots = table(ROBOT, 1, start=path[:1], target=-1)
    world = Obstacles(table(DISC, 2, centre=obstacles, radius=rad))
    out = np.empty((1, len(METRIC_NAMES)))
    from apfnav.physics import metrics

    metrics.compute(traj, robots, world, scalars, out)
    events = violations(traj, robots, world, scalars).tolist()
    assert [0, k, 1] in events
    assert out[0, column("first_violation")] <= k
    assert out[0, column("min_clearance")] <= (offset - 1.0) * big + 1e-9 * scale_of(path)
