"""The methods beyond the paper, against hand-built cases with known outcomes.

Automatic side, gating, goal-scaled repulsion, escape by following, the grid guide and the
robot's radius (README, "Methods beyond the paper"). The paper's own methods are covered by
the golden files (tests/test_golden.py), which these options must leave unchanged.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from apfnav import builtin, simulate
from apfnav.physics.laws import obstacle_force
from apfnav.physics.steer import steered_force, turn
from apfnav.world.scenario import Scenario, parse_scenario


def _mirror(s: Scenario) -> Scenario:
    # (x, y) -> (x, -y) for every point of the scene
    data = s.parameters()
    data["goal"]["position"] = [data["goal"]["position"][0], -data["goal"]["position"][1]]
    for r in data["robots"]:
        r["start"] = [r["start"][0], -r["start"][1]]
    for o in data["obstacles"]:
        o["position"] = [o["position"][0], -o["position"][1]]
    return parse_scenario(data)


def _scene(**fields: Any) -> Scenario:
    return parse_scenario({"name": "hand-built", **fields})


# the PythonRobotics potential-field example: start, goal and point obstacles
PYTHONROBOTICS: dict[str, Any] = {
    "iterations": 200,
    "goal": {"position": [30.0, 30.0]},
    "robots": [{"name": "leader", "role": "leader", "start": [0.0, 10.0]}],
    "obstacles": [{"position": p} for p in ([15.0, 25.0], [5.0, 15.0], [20.0, 26.0], [25.0, 25.0])],
}


# --------------------------------------------------------------------------------------------
# the laws
# --------------------------------------------------------------------------------------------
def test_a_fixed_side_without_gate_is_the_papers_law_bit_for_bit() -> None:
    rng = np.random.default_rng(3)
    q = rng.uniform(-10, 10, (200, 2))
    q_o = rng.uniform(-10, 10, (200, 2))
    target = rng.uniform(-10, 10, (200, 2))
    for side in ("right", "left", None):
        paper = obstacle_force(q, q_o, k_r=3.0, side=side, radius=0.5, safety_distance=0.1)
        steered = steered_force(q, q_o, target, k_r=3.0, side=side, radius=0.5, safety_distance=0.1)
        assert np.array_equal(paper, steered)


def test_auto_side_passes_each_obstacle_on_the_shorter_side() -> None:
    # heading east: an obstacle left of the way is passed on the right (turn +1), one on the
    # right on the left; the force then points away from the obstacle's side of the way
    q, goal = [0.0, 0.0], [10.0, 0.0]
    assert turn(q, [5.0, 0.5], goal).tolist() == 1.0
    assert turn(q, [5.0, -0.5], goal).tolist() == -1.0
    left = steered_force(q, [5.0, 0.5], goal, k_r=1.0)
    right = steered_force(q, [5.0, -0.5], goal, k_r=1.0)
    assert left[1] < 0.0 < right[1]
    # exact alignment: the paper's side, right
    assert turn(q, [5.0, 0.0], goal).tolist() == 1.0


def test_gate_is_full_on_the_way_off_beyond_the_angle_and_behind_the_target() -> None:
    q, goal = [0.0, 0.0], [10.0, 0.0]
    assert turn(q, [5.0, 0.0], goal, side="right", gate_angle=30.0).tolist() == 1.0
    a = math.radians(20.0)
    w = float(turn(q, [5 * math.cos(a), 5 * math.sin(a)], goal, side="right", gate_angle=30.0))
    c30 = math.cos(math.radians(30.0))
    assert w == pytest.approx((math.cos(a) - c30) / (1 - c30), rel=1e-12)
    a = math.radians(31.0)
    assert turn(q, [5 * math.cos(a), 5 * math.sin(a)], goal, gate_angle=30.0).tolist() == 0.0
    # an obstacle beyond the goal: nothing to go round
    assert turn(q, [12.0, 0.0], goal, side="left", gate_angle=30.0).tolist() == 0.0


# --------------------------------------------------------------------------------------------
# automatic side
# --------------------------------------------------------------------------------------------
def test_auto_side_reaches_paper_1_and_its_mirror_image() -> None:
    paper = builtin("paper-1")
    for s in (paper, _mirror(paper)):
        result = simulate(s, side="auto")
        assert result.status == "reached"
        assert result.leader.min_clearance > 0.0


def test_auto_side_is_mirror_symmetric() -> None:
    # near-aligned obstacles (both sides of the diagonal): the mirrored scene gives the
    # mirrored path, bit for bit
    base = builtin("paper-1").parameters()
    base["obstacles"] = [
        {"position": [30.0, 30.001], "radius": 0.0},
        {"position": [50.0, 49.9], "radius": 0.0},
        {"position": [70.001, 70.0], "radius": 0.0},
    ]
    s = parse_scenario(base)
    for gate in ("always", "aligned"):
        one = simulate(s.with_overrides(side="auto", gate=gate))
        two = simulate(_mirror(s).with_overrides(side="auto", gate=gate))
        assert np.array_equal(one.trajectory[..., 0], two.trajectory[..., 0])
        assert np.array_equal(one.trajectory[..., 1], -two.trajectory[..., 1])
        assert one.status == two.status


def test_auto_side_turns_away_from_an_offset_obstacle() -> None:
    # an obstacle just left of the straight line: auto passes it on the right (below the
    # line), as the fixed right side does; left would go round the long way
    s = _scene(
        iterations=200,
        goal={"position": [20.0, 0.0]},
        robots=[{"name": "r", "role": "leader", "start": [0.0, 0.0]}],
        obstacles=[{"position": [10.0, 0.5], "radius": 1.0}],
        forces={"k_r": 5.0, "influence_radius": 3.0},
    )
    auto = simulate(s, side="auto")
    assert auto.status == "reached"
    ys = auto.leader.trajectory[:, 1]
    assert ys.min() < -1.0 and ys.max() <= 1e-12


# --------------------------------------------------------------------------------------------
# gating and goal scaling
# --------------------------------------------------------------------------------------------
def test_gating_removes_the_orbit_in_the_pythonrobotics_scene() -> None:
    s = _scene(**PYTHONROBOTICS)
    always = simulate(s, side="right")
    gated = simulate(s.with_overrides(side="right", gate="aligned"))
    # always on, the robot circles round the obstacle by the goal: it ends far from it
    assert always.leader.final_distance > 20.0
    # gated, it goes straight to the goal's neighbourhood and stays there (the goal itself
    # lies inside the obstacle's push, where no method of the paper can settle)
    assert gated.leader.final_distance < 8.0
    assert gated.leader.path_length < 0.7 * always.leader.path_length
    assert gated.status == "stalled"


def test_goal_scaling_makes_a_goal_near_an_obstacle_reachable() -> None:
    # the PythonRobotics scene with apfnav's default gains: the obstacle (25, 25), 7.1 from the
    # goal, pushes harder there than the attraction pulls; the classic field settles short
    s = _scene(**PYTHONROBOTICS)
    classic = simulate(s, method="classic")
    assert classic.status != "reached" and classic.leader.final_distance > 7.0
    scaled = simulate(s.with_overrides(method="classic", goal_scaling=True))
    assert scaled.status == "reached"
    assert scaled.leader.min_clearance > 0.0


def test_auto_gated_goal_scaled_reaches_the_pythonrobotics_scene() -> None:
    s = _scene(**PYTHONROBOTICS).with_overrides(side="auto", gate="aligned", goal_scaling=True)
    result = simulate(s)
    assert result.status == "reached"
    assert result.leader.min_clearance > 0.0


# --------------------------------------------------------------------------------------------
# robot radius
# --------------------------------------------------------------------------------------------
def test_a_robot_radius_is_an_obstacle_radius_of_the_same_size() -> None:
    # robot radius r against discs of radius rho: the same run as a point robot against
    # discs of radius rho + r, and the clearance is measured between the discs
    fields: dict[str, Any] = {
        "iterations": 150,
        "goal": {"position": [30.0, 0.5]},
        "forces": {"k_r": 20.0, "influence_radius": 6.0},
    }
    sized = _scene(
        **fields,
        robots=[{"name": "r", "role": "leader", "start": [0.0, 0.0], "radius": 0.5}],
        obstacles=[{"position": [15.0, 0.0], "radius": 2.0}],
    )
    point = _scene(
        **fields,
        robots=[{"name": "r", "role": "leader", "start": [0.0, 0.0]}],
        obstacles=[{"position": [15.0, 0.0], "radius": 2.5}],
    )
    a, b = simulate(sized), simulate(point)
    assert np.array_equal(a.trajectory, b.trajectory)
    assert a.leader.min_clearance == b.leader.min_clearance


def test_a_robot_radius_changes_the_clearance_by_exactly_the_radius() -> None:
    # the obstacle beyond the influence radius either way: the same straight path, and the
    # clearance between the discs is the point robot's less the radius
    def run(radius: float) -> float:
        s = _scene(
            iterations=40,
            goal={"position": [30.0, 0.0]},
            forces={"influence_radius": 1.0},
            robots=[{"name": "r", "role": "leader", "start": [0.0, 0.0], "radius": radius}],
            obstacles=[{"position": [15.0, 4.0], "radius": 1.0}],
        )
        result = simulate(s)
        assert np.array_equal(result.leader.trajectory[:, 1], np.zeros(41))
        return result.leader.min_clearance

    assert run(0.0) == 3.0
    assert run(0.5) == 2.5
    assert run(1.25) == 1.75


def test_the_start_check_uses_the_robots_disc() -> None:
    from apfnav.world.scenario import ScenarioError

    with pytest.raises(ScenarioError, match=r"robots\[0\]\.start"):
        _scene(
            goal={"position": [10.0, 0.0]},
            robots=[{"name": "r", "role": "leader", "start": [0.0, 0.0], "radius": 1.5}],
            obstacles=[{"position": [2.0, 0.0], "radius": 0.5}],
        )


# --------------------------------------------------------------------------------------------
# escape and guide
# --------------------------------------------------------------------------------------------
def _u_trap(**fields: Any) -> Scenario:
    # a U of discs open toward the robot, across the straight way to the goal
    wall = [[12.0, y] for y in np.arange(-4.0, 4.01, 0.5)]
    wall += [[x, 4.0] for x in np.arange(8.0, 11.9, 0.5)]
    wall += [[x, -4.0] for x in np.arange(8.0, 11.9, 0.5)]
    return _scene(
        iterations=1500,
        dt=0.05,
        forces={"k_r": 0.05, "safety_distance": 0.2, "influence_radius": 1.0},
        goal={"position": [20.0, 0.0], "tolerance": 0.3},
        robots=[{"name": "r", "role": "leader", "start": [0.0, 0.0], "max_step": 0.1}],
        obstacles=[{"position": [float(x), float(y)], "radius": 0.2} for x, y in wall],
        detection={"progress_window": 200, "progress_threshold": 0.25},
        **fields,
    )


def test_the_u_trap_stalls_every_local_method_of_the_paper() -> None:
    s = _u_trap()
    for kw in ({"method": "classic"}, {"side": "right"}, {"side": "left"}):
        result = simulate(s, **kw)  # type: ignore[arg-type]
        assert result.status == "stalled", kw
        assert result.leader.trajectory[:, 0].max() < 12.0  # never through the wall


def test_the_grid_guide_reaches_through_the_u_trap() -> None:
    result = simulate(_u_trap(guide="grid", method="classic"))
    assert result.status == "reached"
    assert result.leader.min_clearance > 0.0


def test_escape_by_following_leaves_a_trap_that_stalls_the_fixed_side() -> None:
    s = _u_trap(escape="follow", options={"escape_window": 40, "escape_progress": 0.3})
    assert simulate(s.with_overrides(escape="none"), side="right").status == "stalled"
    result = simulate(s, side="right")
    assert result.status == "reached"
    assert result.leader.min_clearance > 0.0


# --------------------------------------------------------------------------------------------
# time in seconds
# --------------------------------------------------------------------------------------------
def test_duration_gives_the_iterations_and_results_carry_seconds() -> None:
    s = builtin("paper-1").parameters()
    del s["iterations"]
    s["duration"] = 200.0  # dt = 2
    timed = parse_scenario(s)
    assert timed.iterations == 100
    result = simulate(timed)
    assert result.leader.reached_at == 64
    assert result.leader.reached_at_time == 128.0
    assert result.to_dict()["robots"][0]["reached_at_time"] == 128.0
    assert parse_scenario(timed.parameters()) == timed
    assert timed.with_overrides(iterations=50).duration is None
    # the paper's JSON has no new key
    assert "reached_at_time" not in simulate(builtin("paper-1")).to_dict()["robots"][0]


def test_iterations_and_duration_together_are_refused() -> None:
    from apfnav.world.scenario import ScenarioError

    with pytest.raises(ScenarioError, match="either 'iterations' or 'duration'"):
        _scene(
            iterations=10,
            duration=5.0,
            goal={"position": [1.0, 0.0]},
            robots=[{"name": "r", "role": "leader", "start": [0.0, 0.0]}],
        )


def test_every_method_beyond_the_paper_gives_the_same_bits_in_a_batch() -> None:
    from apfnav import simulate_batch

    u = _u_trap()
    scenarios = [
        u.with_overrides(guide="grid", method="classic"),
        u.with_overrides(escape="follow", side="right"),
        u.with_overrides(escape="switch", side="auto", gate="aligned", goal_scaling=True),
        _scene(**PYTHONROBOTICS).with_overrides(side="auto", gate="aligned", goal_scaling=True),
        builtin("paper-2").with_overrides(side="auto"),
    ]
    sized = builtin("paper-2").parameters()
    for r in sized["robots"]:
        r["radius"] = 0.5
    scenarios.append(parse_scenario(sized))
    out = simulate_batch(scenarios, record="full")
    for b, scenario in enumerate(scenarios):
        single = simulate(scenario)
        batched = out.result(b)
        np.testing.assert_array_equal(batched.trajectory, single.trajectory, strict=True)
        np.testing.assert_array_equal(batched.metrics, single.metrics, strict=True)
        assert batched.status == single.status
    # the guide and following leave the U; switching sides does not, and says so
    assert [out.result(b).status for b in range(3)] == ["reached", "reached", "stalled"]
