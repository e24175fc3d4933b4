"""Metrics against hand-derived values: segment collisions, episodes, stalls, oscillations.

Trajectories are built by hand, so every expected number is worked out in the comments.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pytest

from apfnav import builtin, simulate
from apfnav.analysis.result import Result
from apfnav.engine.simulate import to_arrays
from apfnav.physics import metrics
from apfnav.physics.metrics import METRIC_NAMES, column
from apfnav.physics.structs import DISC, ROBOT, SCALARS, Obstacles, table
from apfnav.world.scenario import ScenarioError, parse_scenario


def measure(
    traj: Sequence[Any],
    *,
    target: Sequence[int] = (-1,),
    min_distance: Sequence[float] | None = None,
    obstacles: Sequence[tuple[float, float]] = (),
    radius: Sequence[float] | None = None,
    goal: tuple[float, float] = (100.0, 0.0),
    tolerance: float = 1.0,
    d_s: float = 0.0,
    window: int = 10,
    threshold: float = 0.01,
) -> tuple[list[dict[str, float]], np.ndarray]:
    """Metrics rows (as dicts) and violation episodes of a hand-made trajectory."""
    t = np.asarray(traj, dtype=np.float64)
    if t.ndim == 2:  # one robot
        t = t[:, None, :]
    n_robots = t.shape[1]
    obs = np.asarray(obstacles, dtype=np.float64).reshape(-1, 2)
    rad = np.zeros(len(obs)) if radius is None else np.asarray(radius, dtype=np.float64)
    md = np.zeros(n_robots) if min_distance is None else np.asarray(min_distance, float)
    tgt = np.asarray(target, dtype=np.int64)
    scalars = _scalars(
        goal, tolerance, safety_distance=d_s, stall_window=window, stall_threshold=threshold
    )
    robots = table(ROBOT, n_robots, start=t[0], target=tgt, min_distance=md)
    world = Obstacles(table(DISC, len(obs), centre=obs, radius=rad))
    out = np.empty((n_robots, len(METRIC_NAMES)))
    metrics.compute(t, robots, world, scalars, out)
    rows = [dict(zip(METRIC_NAMES, map(float, row), strict=True)) for row in out]
    return rows, metrics.violations(t, robots, world, scalars)


def _scalars(goal: Any, tolerance: float, **fields: Any) -> np.ndarray:
    # the one-row scalars table of these tests: the paper's law, no influence limit
    base = {"k_r": 1.0, "safety_distance": 0.0, "epsilon": 1e-3, "influence_radius": math.inf}
    return table(SCALARS, 1, goal=goal, tolerance=tolerance, side=0, dt=1.0, **(base | fields))


def line(xs: Sequence[float], y: float = 0.0) -> list[tuple[float, float]]:
    return [(x, y) for x in xs]


# --------------------------------------------------------------------------------------------
# Collisions on segments
# --------------------------------------------------------------------------------------------
def test_a_step_over_an_obstacle_is_a_collision() -> None:
    # (-5,0) -> (5,0) passes through the centre of a disc of radius 1 + d_s 0.5: clearance
    # 0 - 1 - 0.5 = -1.5, though both sampled points are 5 - 1.5 = 3.5 clear.
    rows, events = measure([(-5.0, 0.0), (5.0, 0.0)], obstacles=[(0.0, 0.0)], radius=[1.0], d_s=0.5)
    assert rows[0]["min_clearance"] == -1.5
    assert rows[0]["first_violation"] == 0
    assert rows[0]["violated_obstacle"] == 0
    assert rows[0]["n_violations"] == 1
    assert events.tolist() == [[0, 0, 0]]


def test_min_clearance_comes_from_the_segment_not_the_points() -> None:
    # (-5,2) -> (5,2) passes (0,0) at distance 2 (at t = 1/2): 2 - 0.5 - 0.25 = 1.25;
    # the endpoints are sqrt(29) - 0.75 = 4.635... away.
    rows, events = measure(
        [(-5.0, 2.0), (5.0, 2.0)], obstacles=[(0.0, 0.0)], radius=[0.5], d_s=0.25
    )
    assert rows[0]["min_clearance"] == 1.25
    assert rows[0]["first_violation"] == -1
    assert rows[0]["n_violations"] == 0
    assert events.shape == (0, 3)


def test_touching_the_safety_disc_is_a_violation() -> None:
    # passes (0,0) at distance exactly 1 = radius 0.5 + d_s 0.5: clearance 0, a violation
    rows, _ = measure([(-1.0, 1.0), (1.0, 1.0)], obstacles=[(0.0, 0.0)], radius=[0.5], d_s=0.5)
    assert rows[0]["min_clearance"] == 0.0
    assert rows[0]["first_violation"] == 0


def test_every_violation_episode_is_reported() -> None:
    # x = 0..6 then back 5, 4, 3, 2 (segment k goes from position k to k + 1), d_s = 0.5:
    # obstacle 0 at (2.5, 0.4) is 0.4 from segments 2 (2->3) and 9 (3->2), 0.64 from their
    # neighbours; obstacle 1 at (6, 0.3) is 0.3 from segments 5 (5->6) and 6 (6->5), one
    # episode. Least clearance 0.3 - 0.5 = -0.2.
    xs = [0, 1, 2, 3, 4, 5, 6, 5, 4, 3, 2]
    rows, events = measure(line(xs), obstacles=[(2.5, 0.4), (6.0, 0.3)], radius=[0.0, 0.0], d_s=0.5)
    assert events.tolist() == [[0, 2, 0], [0, 5, 1], [0, 9, 0]]
    assert rows[0]["n_violations"] == 3
    assert (rows[0]["first_violation"], rows[0]["violated_obstacle"]) == (2, 0)
    assert rows[0]["min_clearance"] == pytest.approx(-0.2, abs=1e-15)


def test_robots_meeting_mid_step_collide() -> None:
    # leader (-1,0) -> (1,0), follower (1,0) -> (-1,0): both at the origin at t = 1/2,
    # although 2 apart at both samples.
    traj = [[(-1.0, 0.0), (1.0, 0.0)], [(1.0, 0.0), (-1.0, 0.0)]]
    rows, events = measure(traj, target=[-1, 0])
    assert [r["min_robot_distance"] for r in rows] == [0.0, 0.0]
    assert events.tolist() == [[0, 0, -3], [1, 0, -2]]  # -2 - r: robot r
    assert [r["violated_obstacle"] for r in rows] == [-3.0, -2.0]


def test_crossing_paths_at_different_times_do_not_collide() -> None:
    # The paths cross at the origin, the leader in step 0 and the follower in step 1.
    # Step 0: relative position (-1,2) -> (1,1), nearest the origin at t = 4/5, at
    # (0.6, 1.2): sqrt(1.8). Step 1: (1,1) -> (3,-1), nearest at t = 0: sqrt(2).
    leader = [(-1.0, 0.0), (1.0, 0.0), (3.0, 0.0)]
    follower = [(0.0, -2.0), (0.0, -1.0), (0.0, 1.0)]
    rows, events = measure(np.stack([leader, follower], axis=1), target=[-1, 0])
    assert rows[0]["min_robot_distance"] == pytest.approx(math.sqrt(1.8), rel=1e-15)
    assert rows[1]["min_robot_distance"] == rows[0]["min_robot_distance"]
    assert events.shape == (0, 3)


def test_followers_of_one_leader_do_not_check_each_other() -> None:
    # two followers of the leader pass through each other; only leader pairs are checked
    leader = [(0.0, 5.0), (0.0, 5.0)]
    f1 = [(-1.0, 0.0), (1.0, 0.0)]
    f2 = [(1.0, 0.0), (-1.0, 0.0)]
    rows, events = measure(np.stack([leader, f1, f2], axis=1), target=[-1, 0, 0])
    assert events.shape == (0, 3)
    # follower 1 to the leader: (-1,-5) -> (1,-5), least distance 5
    assert rows[1]["min_robot_distance"] == 5.0


def test_a_leader_and_a_follower_of_its_follower_collide_on_both_sides() -> None:
    # the chain leader <- f1 <- f2: the leader (-1,0) -> (1,0) and f2 (1,0) -> (-1,0) meet at
    # the origin mid-step (f1 stands far off); the pair is reported on both robots
    leader = [(-1.0, 0.0), (1.0, 0.0)]
    f1 = [(0.0, 5.0), (0.0, 5.0)]
    f2 = [(1.0, 0.0), (-1.0, 0.0)]
    rows, events = measure(np.stack([leader, f1, f2], axis=1), target=[-1, 0, 1])
    assert events.tolist() == [[0, 0, -4], [2, 0, -2]]  # -2 - r: robot r
    assert rows[2]["min_robot_distance"] == 0.0 == rows[0]["min_robot_distance"]
    assert rows[2]["violated_obstacle"] == -2.0 and rows[2]["first_violation"] == 0


def test_a_moving_disc_that_turns_at_a_waypoint_inside_a_step_is_caught() -> None:
    # dt = 1; the robot stands at its goal (held); the disc of radius 0.5 is at (10, 0) at
    # t = 0 and t = 1 but at the robot, (0, 0), at the waypoint t = 0.5 inside step 0: a
    # gap of -0.5 on that step, which the samples alone (both 9.5 clear) would miss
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
    r = simulate(s)
    assert r.robots[0].min_clearance == -0.5
    assert r.robots[0].violations == [(0, "obstacles[0]")]
    assert r.robots[0].status == "collided"


# --------------------------------------------------------------------------------------------
# Stalls and oscillations
# --------------------------------------------------------------------------------------------
def test_standstill_away_from_the_goal_is_a_stall_from_where_it_stopped() -> None:
    # x = 0..7, then 12 more positions at 7: the windows ending at 17, 18, 19 have moved 0,
    # the one ending at 16 moved 1; the stall began at position 17 - 10 = 7.
    rows, _ = measure(line([*range(8), *[7] * 12]))
    assert rows[0]["stalled_at"] == 7
    assert metrics.STALL_KINDS[int(rows[0]["stall_kind"])] == "standstill"
    assert rows[0]["at_target"] == 0
    assert rows[0]["path_length"] == 7.0


def test_standing_at_the_target_is_not_a_stall() -> None:
    rows, _ = measure(line([*range(8), *[7] * 12]), goal=(7.5, 0.0), tolerance=1.0)
    assert rows[0]["stalled_at"] == -1
    assert rows[0]["stall_kind"] == 0
    assert rows[0]["reached_at"] == 7  # x = 6 is 1.5 away, x = 7 is 0.5
    assert rows[0]["final_distance"] == 0.5


def test_two_point_oscillation() -> None:
    # 0, 1, ..., 6 then 5, 6, 5, 6, ...: position 7 is the first to repeat the one two
    # before (q7 = q5 = 5), so the oscillation began at 7 - 2 = 5.
    xs = [*range(7), *[5, 6] * 10]
    rows, _ = measure(line(xs))
    assert rows[0]["stalled_at"] == 5
    assert metrics.STALL_KINDS[int(rows[0]["stall_kind"])] == "oscillation"
    assert rows[0]["oscillation_period"] == 2


def test_three_cycle() -> None:
    tri = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]
    traj = [(-3.0, 0.0), (-2.0, 0.0), (-1.0, 0.0), *tri * 8]
    rows, _ = measure(traj)
    # position 6 repeats 3; the cycle began at 3 (the first tri point)
    assert (rows[0]["stalled_at"], rows[0]["oscillation_period"]) == (3, 3)


def test_zigzag_with_a_tiny_drift_is_an_oscillation() -> None:
    # y alternates 0 and 1 while x drifts 1e-4 per step: |q(k) - q(k-2)| = 2e-4 <= 1e-3
    traj = [(1e-4 * k, float(k % 2)) for k in range(30)]
    rows, _ = measure(traj)
    assert rows[0]["oscillation_period"] == 2
    assert rows[0]["stalled_at"] == 0


def test_slow_straight_motion_is_neither() -> None:
    # 0.0011 per step: 0.011 >= 0.01 over the window, and q(k) - q(k-2) = 0.0022 > 1e-3
    rows, _ = measure(line([0.0011 * k for k in range(30)]))
    assert rows[0]["stalled_at"] == -1 and rows[0]["stall_kind"] == 0
    # 0.0009 per step: 0.009 < 0.01 over the window, a standstill from the start
    rows, _ = measure(line([0.0009 * k for k in range(30)]))
    assert rows[0]["stalled_at"] == 0 and rows[0]["stall_kind"] == 1


def _pair_scenario() -> Any:
    return parse_scenario(
        {
            "name": "pair",
            "goal": {"position": [50.0, 0.0]},
            "robots": [
                {"name": "lead", "role": "leader", "start": [0.0, 0.0]},
                {
                    "name": "tail",
                    "role": "follower",
                    "follows": "lead",
                    "start": [3.0, 0.0],
                    "min_distance": 2.0,
                },
            ],
        }
    )


def test_an_oscillation_through_the_target_is_a_stall_not_a_success() -> None:
    # the follower alternates 3 and 1 away from its still leader (l_s = 2) and ends at 1,
    # within l_s: it is still stalled, never "reached"
    scenario = _pair_scenario()
    n = 22  # positions 0..21; the odd ones, the last among them, are 1 from the leader
    traj = np.zeros((n, 2, 2))
    traj[:, 1, 0] = [3.0 if k % 2 == 0 else 1.0 for k in range(n)]
    table = np.empty((2, len(METRIC_NAMES)))
    a = to_arrays(scenario)
    metrics.compute(traj, a.robots, a.obstacles, a.scalars, table)
    result = Result(
        scenario=scenario, trajectory=traj, force=np.zeros((n - 1, 2, 2)), metrics=table
    )
    tail = result.robots[1]
    assert table[1, column("at_target")] == 1.0
    assert (tail.status, tail.stall_kind) == ("stalled", "oscillation")
    assert result.robots[0].status == "stalled"  # the leader never moved, 50 from its goal


# --------------------------------------------------------------------------------------------
# Whole runs
# --------------------------------------------------------------------------------------------
def _jump_scenario() -> Any:
    return parse_scenario(
        {
            "name": "jump",
            "iterations": 3,
            "dt": 10.0,
            "forces": {"k_r": 1e-9},
            "goal": {"position": [100.0, 0.0]},
            "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0]}],
            "obstacles": [{"position": [5.0, 0.0], "radius": 0.5}],
        }
    )


def test_a_run_that_jumps_over_an_obstacle_is_collided() -> None:
    # dt = 10 and a negligible k_r: the first step goes from (0,0) to about (10,0), across
    # the obstacle of radius 0.5 at (5,0), though every sampled position is 4.5 clear.
    result = simulate(_jump_scenario())
    robot = result.robots[0]
    assert np.all(np.hypot(robot.trajectory[:, 0] - 5.0, robot.trajectory[:, 1]) > 4.9)
    assert robot.status == "collided" and result.status == "collided"
    assert robot.violations == [(0, "obstacles[0]")]
    assert robot.min_clearance == pytest.approx(-0.5, abs=1e-9)
    assert result.to_dict()["robots"][0]["violations"] == [[0, "obstacles[0]"]]


def test_classic_with_a_long_step_oscillates_in_front_of_the_obstacle() -> None:
    # dt = 12 makes the equilibrium before the first obstacle unstable: a two-point cycle
    result = simulate(builtin("paper-1").with_overrides(dt=12.0), method="classic")
    robot = result.robots[0]
    assert (robot.status, robot.stall_kind, robot.reached_at) == ("stalled", "oscillation", None)
    assert robot.stalled_at == 16
    t = robot.trajectory
    assert np.abs(t[-1] - t[-3]).max() < 1e-9 < np.abs(t[-1] - t[-2]).max()
    assert result.to_dict()["robots"][0]["stall_kind"] == "oscillation"


def test_stop_at_stall_ends_the_run_at_the_detected_stall() -> None:
    full = simulate(builtin("paper-1"), method="classic")
    early = simulate(builtin("paper-1"), method="classic", stop_at_stall=True)
    assert full.robots[0].stalled_at == 34
    # the stall is known one window later: 34 + 10
    assert early.iterations == 44
    assert early.trajectory.shape == (45, 1, 2) and early.force.shape == (44, 1, 2)
    assert np.array_equal(early.trajectory, full.trajectory[:45])
    assert (early.status, early.robots[0].stalled_at) == ("stalled", 34)
    assert len(early.to_dict()["robots"][0]["trajectory"]) == 45
    assert early.scenario.detection.stop_at_stall


def test_stop_at_stall_on_an_oscillation() -> None:
    early = simulate(
        builtin("paper-1").with_overrides(dt=12.0), method="classic", stop_at_stall=True
    )
    # began at 16, period 2, then a full window of repeats: 16 + 2 + 10
    assert early.iterations == 28
    assert early.robots[0].stall_kind == "oscillation"


@pytest.mark.parametrize("name", ["paper-1", "paper-2"])
def test_stop_at_stall_never_cuts_a_run_that_succeeds(name: str) -> None:
    full = simulate(builtin(name))
    early = simulate(builtin(name), stop_at_stall=True)
    assert early.iterations == full.iterations == 100
    assert early.to_json().replace('"stop_at_stall": true', '"stop_at_stall": false') == (
        full.to_json()
    )
    assert early.status == "reached"


def test_detection_options_are_validated() -> None:
    with pytest.raises(ScenarioError) as info:
        simulate(builtin("paper-1"), stall_window=0)
    assert info.value.field == "detection.stall_window"
    with pytest.raises(ScenarioError) as info:
        simulate(builtin("paper-1"), oscillation_tolerance=-1.0)
    assert info.value.field == "detection.oscillation_tolerance"


def test_a_leader_starting_at_its_goal_has_reached_at_once() -> None:
    scenario = parse_scenario(
        {
            "name": "home",
            "iterations": 20,
            "goal": {"position": [3.0, 4.0]},
            "robots": [{"name": "r", "role": "leader", "start": [3.0, 4.0]}],
            "obstacles": [{"position": [6.0, 8.0]}],
        }
    )
    robot = simulate(scenario, stop_at_stall=True).robots[0]
    # it holds from the start: at rest at its target is neither a stall nor a reason to stop
    assert (robot.status, robot.reached_at, robot.stalled_at) == ("reached", 0, None)
    assert robot.path_length == 0.0 and robot.trajectory.shape == (21, 2)
    assert robot.min_clearance == 5.0  # (3,4) to (6,8)


def test_without_the_episode_list_the_first_violation_is_still_listed() -> None:
    full = simulate(_jump_scenario())
    bare = Result(
        scenario=full.scenario, trajectory=full.trajectory, force=full.force, metrics=full.metrics
    )
    assert full.robots[0].violations == bare.robots[0].violations == [(0, "obstacles[0]")]
    assert bare.robots[0].status == "collided"


def test_a_stalled_follower_makes_the_run_stalled_even_when_the_leader_reaches() -> None:
    # The follower starts behind an obstacle exactly on its line to the leader (SAROG for the
    # follower, classic APF): it stalls on the line, while the leader walks to its goal.
    s = parse_scenario(
        {
            "name": "stuck follower",
            "method": "classic",
            "goal": {"position": [0.0, 10.0]},
            "robots": [
                {"name": "lead", "role": "leader", "start": [0.0, 0.0]},
                {
                    "name": "tail",
                    "role": "follower",
                    "follows": "lead",
                    "start": [0.0, -25.0],
                    "min_distance": 2.0,
                },
            ],
            "obstacles": [{"position": [0.0, -10.0]}],
        }
    )
    r = simulate(s)
    lead, tail = r.robots
    assert lead.status == "reached"
    assert tail.status == "stalled" and tail.stall_kind == "standstill"
    assert tail.final_distance > 20.0
    np.testing.assert_array_equal(tail.trajectory[:, 0], 0.0)  # it never leaves the line
    assert r.status == "stalled"  # never "reached" while a teammate is stuck
    assert r.to_dict()["status"] == "stalled"


@pytest.mark.parametrize("seed", range(4))
def test_the_screened_arrival_test_decides_as_the_distance_does(seed: int) -> None:
    # stall.reaches leaves out the root where the squared distance is certainly beyond the
    # limit; it must decide exactly as target_distance does, at the boundary above all:
    # points at distances within a few ulps of the tolerance, tolerances of every scale
    # (zero and subnormal ones among them), leaders and offset followers
    from apfnav.physics.stall import reaches, target_distance

    rng = np.random.default_rng(seed)
    n = 400
    tolerance = [0.0, 5e-324, 1e-160, 1e-3, 0.5, 2.0, 1e150][seed % 7 : seed % 7 + 4]
    for tol in tolerance:
        angle = rng.uniform(0.0, 2.0 * math.pi, n)
        # radii at the tolerance, a few ulps either side of it, and far away
        ulps = rng.integers(-4, 5, n)
        radius = np.full(n, tol)
        for u in range(n):
            for _ in range(abs(int(ulps[u]))):
                radius[u] = np.nextafter(radius[u], math.inf if ulps[u] > 0 else 0.0)
        radius[: n // 8] *= rng.uniform(0.0, 3.0, n // 8)
        goal = np.array([3.0, -2.0]) if tol < 1e100 else np.array([0.0, 0.0])
        lead = goal + np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1)
        trajectory = np.stack([lead, lead[::-1] + np.array([0.5, 0.25])], axis=1)  # (n, 2, 2)
        trajectory[n // 2, 0] = math.nan
        scalars = _scalars(goal, tol)
        robots = table(
            ROBOT,
            2,
            start=trajectory[0],
            target=[-1, 0],
            offset=[(0.0, 0.0), (-0.5, 0.25)],
            min_distance=[0.0, tol],
        )
        heading = np.repeat(rng.uniform(-3.0, 3.0, (n, 1)), 2, axis=1)
        decided = 0
        for k in range(n):
            for i in range(2):
                _, exact = target_distance(trajectory, heading, k, i, robots, scalars[0])
                assert reaches(trajectory, heading, k, i, robots, scalars[0]) == exact
                decided += exact
        assert 0 < decided < 2 * n or tol == 0.0
