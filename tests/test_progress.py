"""The no-progress stall (beyond the paper) and the robot's disc in the metrics, by hand.

Trajectories are built by hand: a robot that keeps moving without coming nearer its goal is
``stalled`` with ``stall_kind = "no_progress"``; one that approaches steadily, however slowly,
is not; ``stop_at_stall`` stops a run on it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from apfnav import simulate
from apfnav.physics import metrics
from apfnav.physics.metrics import METRIC_NAMES, STALL_KINDS
from apfnav.physics.structs import DISC, ROBOT, SCALARS, Obstacles, table
from apfnav.world.scenario import parse_scenario


def measure(
    traj: NDArray[np.float64],
    *,
    window: int = 50,
    threshold: float = 0.5,
    robot_radius: float = 0.0,
    obstacles: tuple[tuple[float, float], ...] = (),
) -> dict[str, float]:
    """The metrics row of a one-robot trajectory toward the goal (100, 0)."""
    t = np.asarray(traj, dtype=np.float64)[:, None, :]
    scalars = table(
        SCALARS,
        1,
        goal=(100.0, 0.0),
        tolerance=1.0,
        k_r=1.0,
        safety_distance=0.0,
        epsilon=1e-3,
        influence_radius=math.inf,
        side=0,
        dt=1.0,
        progress_window=window,
        progress_threshold=threshold,
    )
    robots = table(ROBOT, 1, start=t[0], target=[-1], radius=robot_radius)
    obs = np.asarray(obstacles, dtype=np.float64).reshape(-1, 2)
    world = Obstacles(table(DISC, len(obs), centre=obs, radius=1.0))
    out = np.empty((1, len(METRIC_NAMES)))
    metrics.compute(t, robots, world, scalars, out)
    return dict(zip(METRIC_NAMES, map(float, out[0]), strict=True))


def chatter(n: int) -> NDArray[np.float64]:
    # 20 steps of 1 toward the goal, then back and forth along y with a period of 8 steps
    # (longer than the oscillation detector's 4) and a slow drift in x, never nearer the goal
    t = [(float(k), 0.0) for k in range(21)]
    for k in range(1, n - 20):
        phase = k % 8
        y = float(phase if phase <= 4 else 8 - phase)
        t.append((20.0 - 0.001 * k, y))
    return np.array(t)


def test_a_chattering_robot_is_stalled_without_progress() -> None:
    row = measure(chatter(300))
    assert STALL_KINDS[int(row["stall_kind"])] == "no_progress"
    # the chatter began at position 20; the first window wholly without progress ends at
    # position 20 + 50 (the steps before it approached by 1 each): it began at 20 + a little
    assert 20 <= row["stalled_at"] <= 25
    # the detector off (window 0): no stall of any kind
    assert measure(chatter(300), window=0)["stall_kind"] == 0.0


def test_a_slow_steady_approach_is_not_a_stall() -> None:
    # 0.002 per step toward the goal: over any window its progress equals its path
    t = np.column_stack([0.002 * np.arange(401), np.zeros(401)])
    for threshold in (0.05, 0.5, 5.0):
        row = measure(t, threshold=threshold)
        assert row["stall_kind"] == 0.0 and row["stalled_at"] == -1.0


def test_an_orbiting_robot_is_stalled_and_stop_at_stall_fires_on_it() -> None:
    # the PythonRobotics scene with the paper's always-on right side and no cutoff: the
    # robot circles the obstacles round the goal; without the detector that is max_iterations
    base = {
        "name": "orbit",
        "iterations": 400,
        "goal": {"position": [30.0, 30.0]},
        "robots": [{"name": "r", "role": "leader", "start": [0.0, 10.0]}],
        "obstacles": [
            {"position": p} for p in ([15.0, 25.0], [5.0, 15.0], [20.0, 26.0], [25.0, 25.0])
        ],
    }
    assert simulate(parse_scenario(base)).status == "max_iterations"
    detection = {"progress_window": 50, "progress_threshold": 1.0}
    full = simulate(parse_scenario({**base, "detection": detection}))
    assert full.status == "stalled" and full.leader.stall_kind == "no_progress"
    stopped = simulate(parse_scenario({**base, "detection": {**detection, "stop_at_stall": True}}))
    assert stopped.status == "stalled" and stopped.leader.stall_kind == "no_progress"
    assert stopped.iterations < full.iterations
    assert np.array_equal(stopped.trajectory, full.trajectory[: stopped.iterations + 1])


def test_the_clearance_is_between_the_discs() -> None:
    # a straight path along y = 0 past a disc of radius 1 at (50, 4): the centre line is 4
    # from its centre, 3 from its boundary; a robot of radius 0.75 is 2.25 from it
    t = np.column_stack([np.arange(101.0), np.zeros(101)])
    assert measure(t, obstacles=((50.0, 4.0),))["min_clearance"] == 3.0
    assert measure(t, obstacles=((50.0, 4.0),), robot_radius=0.75)["min_clearance"] == 2.25
    # a robot of radius 3 touches it: a collision
    row = measure(t, obstacles=((50.0, 4.0),), robot_radius=3.0)
    assert row["min_clearance"] == 0.0 and row["first_violation"] >= 0
