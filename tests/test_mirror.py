"""Left and right are mirror images.

A scenario mirrored across its start–goal line, run with the other side, gives the mirrored
path (every robot, every iteration) to 1e-9.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from apfnav import Scenario, builtin, parse_scenario, simulate

OTHER = {"right": "left", "left": "right"}


def reflect(
    points: Any, origin: NDArray[np.float64], u: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Reflect points ``(..., 2)`` across the line through ``origin`` with unit direction ``u``."""
    rel = np.asarray(points, dtype=np.float64) - origin
    along = rel @ u
    return np.asarray(origin + 2.0 * along[..., None] * u - rel)


def swap_xy(points: Any) -> NDArray[np.float64]:
    """Reflect across the diagonal y = x: exact in floating point."""
    return np.asarray(points, dtype=np.float64)[..., ::-1].copy()


def transformed(scenario: Scenario, transform: Any, suffix: str = "mirrored") -> Scenario:
    """The scenario with the goal, every start and every obstacle moved by ``transform``."""
    data = scenario.model_dump()

    def m(p: Any) -> list[float]:
        return [float(v) for v in transform(p)]

    data["name"] = f"{scenario.name}-{suffix}"
    data["goal"]["position"] = m(data["goal"]["position"])
    for robot in data["robots"]:
        robot["start"] = m(robot["start"])
    for obstacle in data["obstacles"]:
        obstacle["position"] = m(obstacle["position"])
    return parse_scenario(data)


def line_mirror(scenario: Scenario) -> Any:
    """The reflection across the scenario's start–goal line (the leader's start to the goal)."""
    origin = np.asarray(scenario.leader.start, dtype=np.float64)
    goal = np.asarray(scenario.goal.position, dtype=np.float64)
    u = (goal - origin) / math.hypot(*(goal - origin))
    return lambda p: reflect(p, origin, u)


def asymmetric() -> Scenario:
    """A hand-made scenario with no symmetry: a leader and a follower (its own gain), three
    obstacles off the start–goal line with different radii, a safety distance."""
    return parse_scenario(
        {
            "name": "asymmetric",
            "iterations": 150,
            "dt": 1.0,
            "forces": {"k_r": 100.0, "safety_distance": 0.5, "epsilon": 1e-3},
            "goal": {"position": [60.0, 25.0], "tolerance": 2.0},
            "robots": [
                {"name": "leader", "role": "leader", "start": [0.0, 0.0]},
                {
                    "name": "follower",
                    "role": "follower",
                    "follows": "leader",
                    "start": [-6.0, 3.0],
                    "k_a": 1.2,
                    "min_distance": 2.0,
                },
            ],
            "obstacles": [
                {"position": [15.0, 4.0], "radius": 1.0},
                {"position": [30.0, 16.0], "radius": 2.0},
                {"position": [44.0, 15.0]},
            ],
        }
    )


def rotated_paper_1(degrees: float = 30.0) -> Scenario:
    """paper-1 rotated around its start (0, 0): the start–goal line is no longer an axis of
    the floating-point grid, so its mirror is a general reflection."""
    t = math.radians(degrees)
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    return transformed(builtin("paper-1"), lambda p: rot @ np.asarray(p), f"rotated-{degrees:g}")


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("name", ["paper-1", "paper-2"])
def test_paper_scenarios_mirror_across_the_diagonal(name: str, side: str) -> None:
    s = builtin(name)
    m = transformed(s, swap_xy)
    # Everything lies on y = x, so the mirrored scenario is the scenario itself.
    assert m.goal == s.goal
    assert m.obstacles == s.obstacles
    assert [r.start for r in m.robots] == [r.start for r in s.robots]
    a = simulate(s, method="perpendicular", side=side).trajectory
    b = simulate(m, method="perpendicular", side=OTHER[side]).trajectory
    np.testing.assert_allclose(b, swap_xy(a), rtol=0.0, atol=1e-9)
    # Not trivially true: the path leaves the diagonal, so right and left differ.
    assert np.abs(a - b).max() > 10.0


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("make", [asymmetric, rotated_paper_1], ids=["asymmetric", "rotated"])
def test_scenarios_mirror_across_a_general_start_goal_line(make: Any, side: str) -> None:
    s = make()
    mirror = line_mirror(s)
    m = transformed(s, mirror)
    # the mirror keeps the start and the goal (both on the line)
    np.testing.assert_allclose(m.leader.start, s.leader.start, atol=1e-12)
    np.testing.assert_allclose(m.goal.position, s.goal.position, atol=1e-12)
    a = simulate(s, method="perpendicular", side=side)
    b = simulate(m, method="perpendicular", side=OTHER[side])
    np.testing.assert_allclose(b.trajectory, mirror(a.trajectory), rtol=0.0, atol=1e-9)
    # the mirrored run has the same outcome
    assert [r.status for r in b.robots] == [r.status for r in a.robots]
    assert [r.reached_at for r in b.robots] == [r.reached_at for r in a.robots]
    # Not trivially true: the path is not its own mirror image.
    assert np.abs(mirror(a.trajectory) - a.trajectory).max() > 1.0


def test_reflect_is_a_reflection() -> None:
    # hand values: across the x-axis through (0, 1): (2, 3) -> (2, -1)
    origin = np.array([0.0, 1.0])
    u = np.array([1.0, 0.0])
    np.testing.assert_allclose(reflect([2.0, 3.0], origin, u), [2.0, -1.0])
    # across y = x: (1, 0) -> (0, 1), and reflecting twice is the identity
    u = np.array([1.0, 1.0]) / math.sqrt(2.0)
    np.testing.assert_allclose(reflect([1.0, 0.0], np.zeros(2), u), [0.0, 1.0], atol=1e-15)
    p = np.array([[3.0, -7.0], [0.5, 2.0]])
    np.testing.assert_allclose(reflect(reflect(p, origin, u), origin, u), p, atol=1e-12)
