"""Robots and worlds beyond the paper, run end to end: physical outcomes, oracles, invariants.

Unicycle kinematics, polygon and moving obstacles, formations with offsets (see the README,
"Robots and worlds beyond the paper"), through :func:`apfnav.simulate`, the batch engine and
the built-in scenarios.
"""

from __future__ import annotations

import copy
import json
from typing import Any

import jsonschema
import numpy as np
import pytest
import shapely

from apfnav import ScenarioError, builtin, parse_scenario, simulate, simulate_batch
from apfnav.physics.laws import attraction, obstacle_force
from apfnav.physics.polygons import polygon_force

NEW = ["unicycle-pair", "polygon-corridor", "moving-crossing", "v-formation"]
OTHER = {"right": "left", "left": "right"}


def test_every_new_builtin_reaches_and_collides_nowhere() -> None:
    for name in NEW:
        r = simulate(builtin(name))
        assert r.status == "reached", name
        assert all(x.violated is None for x in r.robots), name
        assert all(x.min_clearance > 0.0 for x in r.robots), name


# --------------------------------------------------------------------------------------------
# Unicycles
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("side", ["right", "left"])
def test_a_unicycle_never_exceeds_its_speed_or_turn_rate(side: str) -> None:
    s = builtin("unicycle-pair")
    r = simulate(s, side=side)
    assert r.status == "reached"
    for robot, spec in zip(r.robots, s.robots, strict=True):
        assert robot.heading is not None
        step = np.hypot(*np.diff(robot.trajectory, axis=0).T)
        turn = np.abs(np.diff(robot.heading))
        assert step.max() <= spec.max_speed * s.dt * (1 + 1e-12)
        assert turn.max() <= spec.max_turn_rate * s.dt * (1 + 1e-12)
        # both limits are reached somewhere: the test is not vacuous
        assert step.max() > 0.99 * spec.max_speed * s.dt
        assert turn.max() > 0.99 * spec.max_turn_rate * s.dt
        # it drives along its heading: each chord leaves at the heading plus half the turn
        moving = step > 1e-9
        chord = np.arctan2(*np.diff(robot.trajectory, axis=0)[moving][:, ::-1].T)
        mid = (robot.heading[:-1] + np.diff(robot.heading) / 2)[moving]
        assert np.abs(np.angle(np.exp(1j * (chord - mid)))).max() < 1e-9


def test_the_perpendicular_force_brings_the_unicycle_pair_in_much_sooner() -> None:
    classic = simulate(builtin("unicycle-pair"), method="classic")
    perpendicular = simulate(builtin("unicycle-pair"))
    assert [r.status for r in perpendicular.robots] == ["reached", "reached"]
    assert classic.robots[1].status != "reached"
    lead_c, lead_p = classic.leader.reached_at, perpendicular.leader.reached_at
    assert lead_c is not None and lead_p is not None and lead_c > lead_p + 50


def test_a_holonomic_robot_with_kinematics_set_explicitly_gives_the_same_bytes() -> None:
    s = builtin("paper-2")
    data = s.model_dump()
    for robot in data["robots"]:
        robot["kinematics"] = "holonomic"
    explicit = parse_scenario(data)
    a, b = simulate(s), simulate(explicit)
    assert a.trajectory.tobytes() == b.trajectory.tobytes()
    assert a.force.tobytes() == b.force.tobytes()
    assert a.to_json() == b.to_json()
    assert "heading" not in json.loads(a.to_json())["robots"][0]


def test_unicycle_clearance_is_the_chord_less_the_bulge() -> None:
    # a unicycle turning hard past a disc: min_clearance never exceeds the clearance at any
    # recorded position, and is below the chord's clearance by the bulge
    s = parse_scenario(
        {
            "name": "turn",
            "iterations": 40,
            "forces": {"k_r": 3.0},
            "goal": {"position": [0.0, 20.0]},
            "robots": [
                {
                    "name": "u",
                    "role": "leader",
                    "start": [0.0, 0.0],
                    "heading": 0.0,
                    "kinematics": "unicycle",
                    "max_speed": 2.0,
                    "max_turn_rate": 0.6,
                }
            ],
            "obstacles": [{"position": [6.0, 3.0], "radius": 1.0}],
        }
    )
    r = simulate(s)
    path = r.leader.trajectory
    at_points = np.hypot(*(path - [6.0, 3.0]).T) - 1.0
    assert r.leader.min_clearance <= at_points.min()
    assert r.leader.min_clearance > 0.0


# --------------------------------------------------------------------------------------------
# Polygons
# --------------------------------------------------------------------------------------------
def _box_world(**extra: Any) -> dict[str, Any]:
    doc: dict[str, Any] = {
        "name": "box",
        "iterations": 120,
        "forces": {"k_r": 4.0, "safety_distance": 0.2},
        "goal": {"position": [30.0, 0.5]},
        "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0], "max_step": 0.5}],
        "obstacles": [{"vertices": [[12.0, -4.0], [16.0, -4.0], [16.0, 0.0], [12.0, 0.0]]}],
    }
    doc.update(extra)
    return doc


def test_a_robot_s_radius_counts_in_the_polygon_start_and_goal_checks() -> None:
    # 1.0 above the box's top edge, safety distance 0.2: a point robot is clear there; a robot
    # of radius 1.0 touches the edge (its disc's clearance is 0), so it is refused, as it is
    # beside a disc obstacle
    robot = {"name": "r", "role": "leader", "start": [14.0, 1.0], "max_step": 0.5}
    assert parse_scenario(_box_world(robots=[robot])).robots[0].start == (14.0, 1.0)
    with pytest.raises(ScenarioError, match="starts inside the safety distance") as err:
        parse_scenario(_box_world(robots=[{**robot, "radius": 1.0}]))
    assert err.value.field == "robots[0].start"
    sized = {**robot, "start": [0.0, 0.0], "radius": 1.0}
    with pytest.raises(ScenarioError, match=r"leader radius 1\.0") as err:
        parse_scenario(_box_world(robots=[sized], goal={"position": [14.0, 1.0]}))
    assert err.value.field == "goal.position"
    clear = parse_scenario(_box_world(robots=[sized], goal={"position": [14.0, 1.5]}))
    assert clear.goal.position == (14.0, 1.5)


def test_a_robot_passing_a_polygon_corner_keeps_its_clearance() -> None:
    s = parse_scenario(_box_world())
    r = simulate(s)
    assert r.status == "reached"
    box = shapely.Polygon(s.obstacles[0].vertices)
    path = shapely.LineString(r.leader.trajectory)
    clearance = path.distance(box) - 0.2  # the whole path's, by shapely
    assert r.leader.min_clearance == pytest.approx(clearance, abs=1e-12)
    assert clearance > 0.1
    # it went round the box (x 12..16, y -4..0), past its corners: below it, turning right
    xs = r.leader.trajectory[:, 0]
    beside = r.leader.trajectory[(xs > 12.0) & (xs < 16.0), 1]
    assert beside.size > 3 and (beside < -4.0).all()


def test_polygon_forces_in_the_run_are_the_polygon_law() -> None:
    s = parse_scenario(_box_world())
    r = simulate(s)
    v = np.array(s.obstacles[0].vertices)
    for k in (0, 20, 30, 40):
        q = r.trajectory[k, 0]
        expected = attraction(q, s.goal.position, k_a=1.0) + polygon_force(
            q, v, k_r=4.0, side="right", safety_distance=0.2
        )
        np.testing.assert_allclose(r.force[k, 0], expected, rtol=1e-12, atol=1e-15)


def test_a_path_through_a_polygon_is_a_collision_with_its_index() -> None:
    doc = _box_world(forces={"k_r": 1e-9})
    doc["obstacles"] = [{"position": [40.0, 40.0]}] + doc["obstacles"]
    doc["goal"] = {"position": [30.0, -2.0]}
    r = simulate(parse_scenario(doc))
    assert r.status == "collided"
    assert r.leader.violated == "obstacles[1]"  # scenario order, not table order


# --------------------------------------------------------------------------------------------
# Moving obstacles
# --------------------------------------------------------------------------------------------
def test_a_moving_obstacle_that_crosses_between_two_samples_is_a_collision() -> None:
    # the robot steps 4 units along x per iteration; the disc crosses its way at 8 units per
    # iteration, mid-step. At every sample the two are more than 2 radii apart.
    doc = {
        "name": "cross",
        "iterations": 6,
        "forces": {"k_r": 1e-9},
        "goal": {"position": [24.0, 0.0]},
        "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0], "k_a": 4.0}],
        "obstacles": [{"position": [6.0, -12.0], "radius": 0.5, "velocity": [0.0, 8.0]}],
    }
    r = simulate(parse_scenario(doc))
    track = r.obstacle_positions["obstacles[0]"]
    sampled = np.hypot(*(r.leader.trajectory - track).T) - 0.5
    assert sampled.min() > 1.0
    assert r.status == "collided"
    assert r.leader.violations == [(1, "obstacles[0]")]
    assert r.leader.min_clearance == pytest.approx(-0.5)


def test_moving_obstacle_forces_are_the_disc_law_at_each_snapshot() -> None:
    s = builtin("moving-crossing")
    r = simulate(s)
    tracks = r.obstacle_positions
    f = s.forces
    kw = {
        "k_r": f.k_r,
        "side": "right",
        "radius": 1.0,
        "safety_distance": f.safety_distance,
        "influence_radius": f.influence_radius,
    }
    for k in range(0, 40, 3):
        q = r.trajectory[k, 0]
        expected = attraction(q, s.goal.position) + sum(
            obstacle_force(q, t[k], **kw) for t in tracks.values()
        )
        np.testing.assert_allclose(r.force[k, 0], expected, rtol=1e-12, atol=1e-15)
    assert np.abs(r.force[:40, 0] - attraction(r.trajectory[:40, 0], s.goal.position)).max() > 0.1


def test_the_crossing_collides_without_repulsion() -> None:
    s = builtin("moving-crossing")
    r = simulate(s.with_overrides(forces={**s.forces.model_dump(), "k_r": 1e-9}))
    assert r.status == "collided"
    assert r.leader.first_violation == 13


# --------------------------------------------------------------------------------------------
# Formations
# --------------------------------------------------------------------------------------------
def test_a_v_formation_settles_within_min_distance_of_its_offsets() -> None:
    s = builtin("v-formation")
    r = simulate(s)
    assert r.status == "reached"
    errors = r.formation_error
    assert set(errors) == {"left-1", "right-1", "left-2", "right-2"}
    for robot, spec in zip(r.robots[1:], s.robots[1:], strict=True):
        assert robot.formation_error is not None and robot.formation_error_mean is not None
        # the documented bound: at the end each follower is within min_distance of its point
        assert robot.formation_error[-1] <= spec.min_distance
        assert robot.formation_error_mean <= 2 * spec.min_distance
        assert robot.final_distance == pytest.approx(robot.formation_error[-1], abs=1e-12)
    # the V: left followers to the left of the leader's direction, right ones to the right
    end = r.trajectory[-1]
    assert end[1, 1] > 2.0 and end[3, 1] > 6.0 and end[2, 1] < -2.0 and end[4, 1] < -6.0
    doc = json.loads(r.to_json())
    assert doc["robots"][1]["formation_error_max"] == r.robots[1].formation_error_max


def test_followers_repel_each_other_only_when_asked() -> None:
    # two followers aiming at the same point: with follower_repulsion they keep apart
    doc = {
        "name": "crowd",
        "iterations": 80,
        "goal": {"position": [30.0, 0.0]},
        "robots": [
            {"name": "l", "role": "leader", "start": [0.0, 0.0], "max_step": 0.3},
            *[
                {
                    "name": n,
                    "role": "follower",
                    "follows": "l",
                    "start": [-3.0, y],
                    "offset": [-3.0, 0.0],
                    "k_a": 0.5,
                    "min_distance": 0.3,
                }
                for n, y in (("a", 1.0), ("b", -1.0))
            ],
        ],
    }
    alone = simulate(parse_scenario(doc))
    doc["team"] = {"follower_repulsion": True}
    apart = simulate(parse_scenario(doc))

    def gap(r: Any) -> float:
        return float(np.hypot(*(r.trajectory[-1, 1] - r.trajectory[-1, 2])))

    assert gap(alone) < 0.7
    assert gap(apart) > 2.0 * gap(alone)


# --------------------------------------------------------------------------------------------
# Invariants: mirror, translation, rotation; batch equals single runs
# --------------------------------------------------------------------------------------------
def _moved(s: Any, f: Any, v: Any = None) -> Any:
    # the scenario with every point moved by f and every velocity by v (default f)
    v = v or f
    data = copy.deepcopy(s.model_dump())
    data["goal"]["position"] = f(data["goal"]["position"])
    for robot in data["robots"]:
        robot["start"] = f(robot["start"])
        if robot["heading"] is not None:
            raise ValueError("give headings in the transformed frame by hand")
    for o in data["obstacles"]:
        if o["position"] is not None:
            o["position"] = f(o["position"])
        if o["vertices"] is not None:
            o["vertices"] = [f(p) for p in o["vertices"]]
        if o["velocity"] is not None:
            o["velocity"] = v(o["velocity"])
        if o["waypoints"] is not None:
            o["waypoints"] = [[w[0], *f(w[1:])] for w in o["waypoints"]]
    return parse_scenario(data)


def _flip(p: Any) -> list[float]:
    return [float(p[0]), -float(p[1]) + 0.0]


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("name", ["polygon-corridor", "moving-crossing", "v-formation"])
def test_each_new_kind_of_obstacle_mirrors_with_the_other_side(name: str, side: str) -> None:
    s = builtin(name)
    if name == "v-formation":  # its left and right followers swap names: mirror the offsets
        data = s.model_dump()
        for robot in data["robots"]:
            robot["offset"] = [robot["offset"][0], -robot["offset"][1] + 0.0]
        m = _moved(parse_scenario(data), _flip)
    else:
        m = _moved(s, _flip)
    a = simulate(s, side=side)
    b = simulate(m, side=OTHER[side])
    flipped = a.trajectory * [1.0, -1.0]
    np.testing.assert_allclose(b.trajectory, flipped, rtol=0.0, atol=1e-9)
    assert [x.status for x in a.robots] == [x.status for x in b.robots]
    assert np.abs(flipped - a.trajectory).max() > 0.5  # not its own mirror image


@pytest.mark.parametrize("name", ["polygon-corridor", "moving-crossing"])
def test_translation_and_rotation_move_the_path_alike(name: str) -> None:
    s = builtin(name)
    a = simulate(s).trajectory
    shift = np.array([7.5, -3.25])
    t = simulate(
        _moved(
            s,
            lambda p: [float(p[0] + shift[0]), float(p[1] + shift[1])],
            lambda v: [float(v[0]), float(v[1])],
        )
    ).trajectory
    np.testing.assert_allclose(t, a + shift, rtol=0.0, atol=1e-9)

    def quarter(p: Any) -> list[float]:  # rotation by 90 degrees: exact
        return [-float(p[1]) + 0.0, float(p[0])]

    rotated = simulate(_moved(s, quarter)).trajectory
    np.testing.assert_allclose(rotated, np.stack([-a[..., 1], a[..., 0]], -1), atol=1e-9)


def test_batch_equals_single_runs_for_every_new_builtin() -> None:
    scenarios = [builtin(n) for n in NEW] + [builtin("paper-2")]
    out = simulate_batch(scenarios, record="full")
    for b, s in enumerate(scenarios):
        single = simulate(s)
        batched = out.result(b)
        assert np.array_equal(batched.trajectory, single.trajectory)
        assert np.array_equal(batched.force, single.force)
        assert np.array_equal(batched.metrics, single.metrics)
        assert batched.heading is not None and single.heading is not None
        assert np.array_equal(batched.heading, single.heading)
        assert batched.to_json() == single.to_json()
    metrics_only = simulate_batch(scenarios, record="metrics")
    assert np.array_equal(metrics_only.metrics, out.metrics)


def test_result_json_of_the_new_kinds_matches_the_schema() -> None:
    from pathlib import Path

    schema = json.loads((Path(__file__).parent / "data" / "result.schema.json").read_text("utf-8"))
    for name in NEW:
        doc = json.loads(simulate(builtin(name)).to_json())
        jsonschema.validate(doc, schema)
        heading = [r for r in doc["robots"] if "heading" in r]
        assert len(heading) == (2 if name == "unicycle-pair" else 0)
        assert ("obstacle_positions" in doc) == (name == "moving-crossing")
