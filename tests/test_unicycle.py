"""The unicycle controller and its exact arc (beyond the paper)."""

from __future__ import annotations

import math

import numpy as np

from apfnav.physics.unicycle import arc_bulge, unicycle_step


def test_limits_are_never_exceeded_on_random_forces() -> None:
    rng = np.random.default_rng(1)
    for _ in range(5000):
        x, y = rng.uniform(-10.0, 10.0, 2)
        theta = rng.uniform(-10.0, 10.0)
        v_prev = rng.uniform(0.0, 2.0)
        fx, fy = rng.normal(0.0, 3.0, 2)
        dt = rng.uniform(0.05, 2.0)
        max_speed, max_turn, max_accel = rng.uniform(0.1, 2.0), rng.uniform(0.05, 1.5), 0.7
        nx, ny, nth, v = unicycle_step(
            x, y, theta, v_prev, fx, fy, dt, max_speed, max_turn, max_accel
        )
        assert 0.0 <= v <= max_speed
        assert abs(v - v_prev) <= max_accel * dt * (1 + 1e-12) or v in (0.0, max_speed)
        assert abs(nth - theta) <= max_turn * dt * (1 + 1e-12)
        assert math.hypot(nx - x, ny - y) <= v * dt * (1 + 1e-12)  # a chord, never longer


def test_speed_is_the_projection_of_the_force_on_the_heading() -> None:
    # facing +x, F = (0.6, 0.8): v = 0.6; the heading error atan2(0.8, 0.6) in one step
    _, _, theta, v = unicycle_step(0.0, 0.0, 0.0, 0.0, 0.6, 0.8, 1.0, 5.0, math.pi)
    assert v == 0.6
    assert theta == math.atan2(0.8, 0.6)
    # a force behind the robot: no speed (it never reverses), the largest turn
    x, y, theta, v = unicycle_step(1.0, 2.0, 0.0, 0.0, -1.0, 0.1, 1.0, 5.0, 0.25)
    assert (x, y, v) == (1.0, 2.0, 0.0) and theta == 0.25
    # no force: no command
    assert unicycle_step(1.0, 2.0, 0.3, 1.0, 0.0, 0.0, 1.0, 5.0, 1.0) == (1.0, 2.0, 0.3, 0.0)


def test_the_step_is_the_exact_arc() -> None:
    rng = np.random.default_rng(2)
    for _ in range(500):
        theta = rng.uniform(-3.0, 3.0)
        fx, fy = rng.normal(0.0, 1.0, 2)
        dt = rng.uniform(0.1, 1.0)
        x, y, th, v = unicycle_step(0.0, 0.0, theta, 0.0, fx, fy, dt, 3.0, 1.0)
        omega = (th - theta) / dt
        if abs(omega) < 1e-6:
            continue
        r = v / omega  # closed form of the circle
        assert abs(x - r * (math.sin(th) - math.sin(theta))) <= 1e-12
        assert abs(y + r * (math.cos(th) - math.cos(theta))) <= 1e-12


def test_every_point_of_the_arc_lies_within_its_bulge_of_the_chord() -> None:
    rng = np.random.default_rng(4)
    for _ in range(300):
        theta = rng.uniform(-3.0, 3.0)
        v, turn = rng.uniform(0.1, 3.0), rng.uniform(-math.pi, math.pi)
        ex = v * math.sin(turn / 2) / (turn / 2) * math.cos(theta + turn / 2)
        ey = v * math.sin(turn / 2) / (turn / 2) * math.sin(theta + turn / 2)
        bulge = arc_bulge(math.hypot(ex, ey), turn)
        for s in np.linspace(0.0, 1.0, 21):
            a = s * turn
            px = v * s * (math.sin(a / 2) / (a / 2) if a else 1.0) * math.cos(theta + a / 2)
            py = v * s * (math.sin(a / 2) / (a / 2) if a else 1.0) * math.sin(theta + a / 2)
            t = min(max((px * ex + py * ey) / (ex * ex + ey * ey), 0.0), 1.0)
            assert math.hypot(px - t * ex, py - t * ey) <= bulge * (1 + 1e-9) + 1e-15


def test_offset_point_in_the_frame_of_the_robot_followed() -> None:
    import numpy as np

    from apfnav.physics.formation import formation_error, offset_point

    # heading +y: forward is +y, left is -x
    x, y = offset_point(1.0, 2.0, math.pi / 2, 3.0, 1.0)
    assert abs(x - 0.0) < 1e-15 and abs(y - 5.0) < 1e-15
    assert offset_point(1.5, -2.5, 0.3, 0.0, 0.0) == (1.5, -2.5)  # the paper's follower
    trajectory = np.array([[[0.0, 0.0], [-2.0, 1.0]], [[1.0, 0.0], [-1.0, 2.0]]])
    heading = np.zeros((2, 2))
    out = np.empty((2, 2))
    formation_error(
        trajectory, heading, np.array([-1, 0]), np.array([[0.0, 0.0], [-2.0, 1.0]]), out
    )
    np.testing.assert_array_equal(out, [[0.0, 0.0], [0.0, 1.0]])


def test_without_a_force_the_robot_brakes_within_max_accel() -> None:
    # facing +x at speed 1, no force (a follower within min_distance, say), max_accel 0.25:
    # the speed falls to 0.75 in one step, not to 0, and the robot drives on straight
    x, y, theta, v = unicycle_step(1.0, 2.0, 0.0, 1.0, 0.0, 0.0, 1.0, 5.0, 1.0, 0.25)
    assert (x, y, theta, v) == (1.75, 2.0, 0.0, 0.75)
    # from rest it stays at rest
    assert unicycle_step(1.0, 2.0, 0.3, 0.0, 0.0, 0.0, 1.0, 5.0, 1.0, 0.25) == (1.0, 2.0, 0.3, 0.0)


def test_a_unicycle_held_at_the_goal_brakes_over_as_many_steps_as_it_needs() -> None:
    # speeds 0.25, 0.5, 0.75, 1 (max_accel 0.25, dt 1), then 1, 1 to x = 4.5, within the
    # tolerance 1.2 of the goal (5, 0): held there, it brakes along its heading at 0.25 a
    # step (0.75, 0.5, 0.25, 0) and stops at x = 6, still within the tolerance: reached at
    # position 6, the force zero from then on
    from apfnav import parse_scenario, simulate

    s = parse_scenario(
        {
            "name": "brake",
            "iterations": 14,
            "goal": {"position": [5.0, 0.0], "tolerance": 1.2},
            "robots": [
                {
                    "name": "u",
                    "role": "leader",
                    "start": [0.0, 0.0],
                    "heading": 0.0,
                    "kinematics": "unicycle",
                    "max_speed": 1.0,
                    "max_turn_rate": 0.5,
                    "max_accel": 0.25,
                }
            ],
        }
    )
    r = simulate(s)
    x = r.leader.trajectory[:, 0]
    speeds = np.diff(x)
    np.testing.assert_array_equal(
        x, [0.0, 0.25, 0.75, 1.5, 2.5, 3.5, 4.5, 5.25, 5.75, 6.0, 6.0, 6.0, 6.0, 6.0, 6.0]
    )
    assert np.abs(np.diff(np.concatenate([[0.0], speeds]))).max() <= 0.25
    assert np.all(r.leader.trajectory[:, 1] == 0.0)
    assert np.all(r.force[6:, 0] == 0.0)
    assert r.leader.reached_at == 6 and r.leader.status == "reached"
