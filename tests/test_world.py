"""The scenario schema's extensions: robot kinematics, polygon and moving obstacles, teams."""

from __future__ import annotations

import typing
from typing import Any

import numpy as np
import pytest
import shapely

from apfnav import builtin, parse_scenario
from apfnav.world.scenario import ScenarioError


def doc(**extra: Any) -> dict[str, Any]:
    base: dict[str, Any] = {
        "name": "w",
        "goal": {"position": [20.0, 0.0]},
        "robots": [{"name": "a", "role": "leader", "start": [0.0, 0.0]}],
    }
    base.update(extra)
    return base


def test_polygon_vertices_are_normalised_counter_clockwise() -> None:
    cw = [[5.0, -1.0], [5.0, 1.0], [7.0, 1.0], [7.0, -1.0], [5.0, -1.0]]  # closed, clockwise
    s = parse_scenario(doc(obstacles=[{"vertices": cw}]))
    v = s.obstacles[0].vertices
    assert v is not None and len(v) == 4
    assert shapely.Polygon(v).exterior.is_ccw
    assert sorted(v) == sorted(tuple(p) for p in cw[:-1])
    assert s.obstacles[0].kind == "polygon"
    # a parameters dict reads back as the same scenario
    assert parse_scenario(s.parameters()) == s


@pytest.mark.parametrize(
    ("obstacle", "field", "reason"),
    [
        ({"vertices": [[5, 0], [6, 0], [5, 1], [6, 1]]}, "obstacles[0].vertices", "simple"),
        ({"vertices": [[5, 0], [6, 0], [6, 0], [6, 1]]}, "obstacles[0].vertices", "repeated"),
        ({"vertices": [[5, 0], [6, 0], [7, 0]]}, "obstacles[0].vertices", ""),
        ({"vertices": [[5, 0], [6, 0], [6, 1]], "radius": 1.0}, "obstacles[0].radius", "radius"),
        ({"radius": 1.0}, "obstacles[0]", "position"),
        ({"position": [5, 5], "waypoints": [[0, 5, 5]]}, "obstacles[0].position", "either"),
        ({"waypoints": [[0, 5, 5]], "velocity": [1, 0]}, "obstacles[0].velocity", "either"),
        ({"waypoints": [[1, 5, 5], [0.5, 5, 4]]}, "obstacles[0].waypoints", "increase"),
        ({"vertices": [[-1, -1], [1, -1], [1, 1], [-1, 1]]}, "robots[0].start", "inside"),
        ({"vertices": [[19, -1], [21, -1], [21, 1], [19, 1]]}, "goal.position", "inside"),
    ],
)
def test_bad_obstacles_are_refused_with_their_field(
    obstacle: dict[str, Any], field: str, reason: str
) -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc(obstacles=[obstacle]))
    assert info.value.field == field
    assert reason in info.value.reason


@pytest.mark.parametrize(
    ("robot", "field"),
    [
        ({"kinematics": "unicycle", "max_turn_rate": 1.0}, "robots[0].max_speed"),
        ({"kinematics": "unicycle", "max_speed": 1.0}, "robots[0].max_turn_rate"),
        (
            {"kinematics": "unicycle", "max_speed": 1.0, "max_turn_rate": 4.0},
            "robots[0].max_turn_rate",
        ),
        ({"max_speed": 1.0}, "robots[0].max_speed"),
        ({"max_accel": 1.0}, "robots[0].max_accel"),
        ({"kinematics": "bicycle"}, "robots[0].kinematics"),
        ({"offset": [1.0, 0.0]}, "robots[0].offset"),
    ],
)
def test_bad_robots_are_refused_with_their_field(robot: dict[str, Any], field: str) -> None:
    data = doc()
    data["robots"][0].update(robot)
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data)
    assert info.value.field == field


def test_moving_obstacle_tracks() -> None:
    s = parse_scenario(
        doc(
            obstacles=[
                {"position": [5.0, 5.0], "velocity": [0.5, -1.0], "radius": 1.0},
                {"waypoints": [[1.0, 0.0, 8.0], [3.0, 4.0, 8.0], [4.0, 4.0, 6.0]]},
                {"position": [9.0, 9.0]},
            ]
        )
    )
    assert [o.kind for o in s.obstacles] == ["moving", "moving", "disc"]
    t = [0.0, 1.0, 2.0, 3.5, 10.0]
    np.testing.assert_array_equal(
        s.obstacles[0].track(t), [[5.0, 5.0], [5.5, 4.0], [6.0, 3.0], [6.75, 1.5], [10.0, -5.0]]
    )
    np.testing.assert_array_equal(
        s.obstacles[1].track(t), [[0.0, 8.0], [0.0, 8.0], [2.0, 8.0], [4.0, 7.0], [4.0, 6.0]]
    )
    np.testing.assert_array_equal(s.obstacles[2].track(t), [[9.0, 9.0]] * 5)


def test_a_moving_obstacle_may_start_away_from_a_goal_it_later_covers() -> None:
    # only static obstacles are checked against the goal; every one against the starts
    s = parse_scenario(doc(obstacles=[{"position": [20.0, 0.0], "velocity": [0.0, 1.0]}]))
    assert s.obstacles[0].kind == "moving"
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc(obstacles=[{"waypoints": [[0.0, 0.5, 0.0]], "radius": 1.0}]))
    assert info.value.field == "robots[0].start"


def test_the_paper_scenarios_keep_their_defaults() -> None:
    s = builtin("paper-2")
    for r in s.robots:
        assert r.kinematics == "holonomic" and r.heading is None and r.offset == (0.0, 0.0)
    assert all(o.kind == "disc" for o in s.obstacles)
    assert s.team.follower_repulsion is False


# --- numbers are numbers: a boolean or a string is refused in every numeric field ---


def _numeric_fields() -> list[str]:
    """Every field path of the schema whose value is a number (or numbers), found by walking
    the models: a new numeric field is covered without editing this list."""
    from apfnav.world import parts
    from apfnav.world.model import Scenario

    sections = {
        "": Scenario,
        "forces.": parts.Forces,
        "goal.": parts.Goal,
        "robots[0].": parts.Robot,
        "obstacles[0].": parts.Obstacle,
        "detection.": parts.Detection,
        "options.": parts.Options,
        "team.": parts.Team,
        "baseline.": parts.Baseline,
    }

    def leaves(annotation: Any) -> set[Any]:
        args = typing.get_args(annotation)
        if typing.get_origin(annotation) is typing.Annotated:
            return leaves(args[0])
        return set().union(*(leaves(a) for a in args)) if args else {annotation}

    out = []
    for prefix, model in sections.items():
        for name, info in model.model_fields.items():
            kinds = leaves(info.annotation)
            if kinds & {int, float} and bool not in kinds:
                out.append(prefix + name)
    return out


def _with(path: str, value: Any) -> dict[str, Any]:
    data = doc(obstacles=[{"position": [10.0, 5.0]}])
    head, _, name = path.rpartition(".")
    if not head:
        data[name] = value
        return data
    section, _, index = head.partition("[")
    part = data.setdefault(section, {})
    if index:
        part = part[int(index.rstrip("]"))]
    part[name] = value
    return data


def test_the_walk_finds_the_numeric_fields() -> None:
    fields = _numeric_fields()
    for known in ("duration", "iterations", "dt", "version", "forces.k_r", "robots[0].k_a"):
        assert known in fields
    assert "goal_scaling" not in fields and "detection.stop_at_stall" not in fields


@pytest.mark.parametrize("value", [True, False, "5", "1.5", "inf"], ids=repr)
@pytest.mark.parametrize("path", _numeric_fields())
def test_a_boolean_or_a_string_in_a_numeric_field_is_refused(path: str, value: Any) -> None:
    # ``duration = true`` ran for 1 s and ``duration = "5"`` ran 100 iterations: both refused
    with pytest.raises(ScenarioError) as err:
        parse_scenario(_with(path, value), source="s.toml")
    assert err.value.source == "s.toml"
    assert err.value.field == path or err.value.field.startswith(path + "[")
    assert "\n" not in str(err.value)
