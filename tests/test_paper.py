"""The paper's two scenarios meet every item of section 3 of the interpretation.

Asserted on the simulation results directly (not through the claims table of
:mod:`apfnav.paper.reproduction`), with the reference runs' numbers as golden values where they are
exact. Geometry is checked by hand: both scenarios lie on the diagonal ``y = x`` travelled
north-east, so a point is on the right of the direction of travel exactly when ``y < x``, and
its projection on the start–goal line is ``(x + y) / sqrt(2)``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav import Result, builtin, simulate
from apfnav.analysis.follow import settling_iteration

SQRT2 = math.sqrt(2.0)


@pytest.fixture(scope="module")
def s1_classic() -> Result:
    return simulate(builtin("paper-1"), method="classic")


@pytest.fixture(scope="module")
def s1_right() -> Result:
    return simulate(builtin("paper-1"), method="perpendicular", side="right")


@pytest.fixture(scope="module")
def s2_classic() -> Result:
    return simulate(builtin("paper-2"), method="classic")


@pytest.fixture(scope="module")
def s2_right() -> Result:
    return simulate(builtin("paper-2"), method="perpendicular", side="right")


def _equilibrium_gap() -> float:
    """Distance a* before the first obstacle at which classic APF balances, by bisection.

    On the diagonal behind three point obstacles 20*sqrt(2) apart, the unit attraction (k_a1
    = 1) balances the three repulsions (eq 7, k_r = 100, d_s = 0, eps = 1e-3), all pointing
    back along the line: 100/(a+eps)^2 + 100/(a+20√2+eps)^2 + 100/(a+40√2+eps)^2 = 1.
    """

    def excess(a: float) -> float:
        return sum(100.0 / (a + k * 20.0 * SQRT2 + 1e-3) ** 2 for k in range(3)) - 1.0

    lo, hi = 5.0, 20.0  # excess(5) > 0 (pushed back), excess(20) < 0 (pulled on)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) > 0.0 else (lo, mid)
    return 0.5 * (lo + hi)


# ---- scenario 1, classic APF (figure 2) -----------------------------------------------------
def test_s1_classic_does_not_reach_the_goal(s1_classic: Result) -> None:
    lead = s1_classic.leader
    assert lead.reached_at is None
    assert lead.status == "stalled"
    assert s1_classic.goal_distance.min() > 2.0
    # reference runs: 109.47 units from the goal
    assert lead.final_distance == pytest.approx(109.46994514392411, abs=1e-6)


def test_s1_classic_stalls(s1_classic: Result) -> None:
    path = s1_classic.leader.trajectory
    moved = np.hypot(*np.diff(path[-11:], axis=0).T).sum()
    assert moved < 0.01
    assert s1_classic.leader.stalled_at is not None


def test_s1_classic_stays_on_the_diagonal_bit_identical(s1_classic: Result) -> None:
    path = s1_classic.leader.trajectory
    assert path.shape == (101, 2)
    assert np.array_equal(path[:, 0], path[:, 1])  # x == y exactly, at every position


def test_s1_classic_stall_point_is_the_equilibrium_before_the_first_obstacle(
    s1_classic: Result,
) -> None:
    a_star = _equilibrium_gap()
    assert a_star == pytest.approx(10.475, abs=1e-3)  # "about 10.5 units before it"
    end = s1_classic.leader.trajectory[-1]
    gap = (30.0 - end[0]) * SQRT2  # on the diagonal, before (30, 30)
    assert gap > 0.0
    assert gap == pytest.approx(a_star, abs=1e-9)
    # and so the final distance is 70*sqrt(2) + a*: the stall point is a* before (30, 30)
    assert s1_classic.leader.final_distance == pytest.approx(70.0 * SQRT2 + a_star, abs=1e-9)


# ---- scenario 1, perpendicular force to the right (figure 3) --------------------------------
def test_s1_right_reaches_the_goal_at_iteration_64(s1_right: Result) -> None:
    lead = s1_right.leader
    assert lead.status == "reached"
    assert lead.reached_at == 64  # reference runs: first within 2 units at iteration 64
    g = s1_right.goal_distance
    assert g[63] > 2.0 >= g[64]
    assert np.all(g[64:] <= 2.0)
    # section 4: path length and its ratio to the straight start-goal distance, 100 * sqrt 2
    steps = np.diff(lead.trajectory, axis=0)
    assert lead.path_length == pytest.approx(np.hypot(steps[:, 0], steps[:, 1]).sum(), rel=1e-12)
    assert lead.path_ratio == pytest.approx(lead.path_length / (100.0 * math.sqrt(2.0)))
    assert 1.0 < lead.path_ratio < 1.1  # the detour to the right costs about 6 %


def test_s1_right_passes_the_obstacles_on_the_right(s1_right: Result) -> None:
    x, y = s1_right.leader.trajectory.T
    # obstacles at (30,30), (50,50), (70,70): projections 30√2..70√2, i.e. 60 <= x + y <= 140
    passing = (x + y >= 60.0) & (x + y <= 140.0)
    assert passing.sum() >= 10
    assert np.all(y[passing] < x[passing])  # strictly right of the north-east heading


def test_s1_right_has_no_safety_violation(s1_right: Result) -> None:
    lead = s1_right.leader
    assert lead.min_clearance > 0.0
    assert lead.first_violation is None
    obstacles = np.array([o.position for o in s1_right.scenario.obstacles])
    sampled = np.hypot(*(lead.trajectory[:, None, :] - obstacles[None]).transpose(2, 0, 1))
    assert lead.min_clearance <= sampled.min()  # segments are at least as close as samples


# ---- scenario 2, perpendicular force to the right (figures 4-6) -----------------------------
def test_s2_right_leader_reaches_and_holds_from_iteration_46(s2_right: Result) -> None:
    lead = s2_right.leader
    assert lead.reached_at == 46
    assert 40 <= lead.reached_at <= 65
    g = s2_right.goal_distance
    assert g[45] > 2.0
    assert np.all(g[46:] <= 2.0)
    assert np.all(lead.trajectory[46:] == lead.trajectory[46])  # it holds its position


def test_s2_right_distance_grows_while_the_leader_travels(s2_right: Result) -> None:
    d = s2_right.leader_follower_distance["follower"]
    assert d.shape == (101,)
    assert d[0] == pytest.approx(10.0 * SQRT2)
    assert int(np.argmin(d[:47])) == 6
    assert np.all(np.diff(d[6:47]) > 0.0)  # rising every iteration from 6 to the arrival
    assert int(np.argmax(d)) == 46  # the peak is at the leader's arrival
    assert d[46] == pytest.approx(33.374, abs=1e-3)


def test_s2_right_distance_comes_down_to_l_s_and_settles_at_73(s2_right: Result) -> None:
    d = s2_right.leader_follower_distance["follower"]
    assert np.all(np.diff(d[46:74]) < 0.0)  # falling every iteration after the peak
    assert d[72] > 2.0 >= d[73]
    band = s2_right.scenario.dt * s2_right.scenario.robots[1].k_a  # one follower step
    assert band == 1.0
    assert settling_iteration(d, 2.0, band) == 73  # the paper: about iteration 70
    follower = s2_right.robots[1]
    assert follower.settled_at == 73 and s2_right.leader.settled_at is None
    assert follower.path_ratio is None
    assert follower.to_dict()["settled_at"] == 73
    assert np.all(d[73:] <= 2.0 + band)
    # The documented departure: it does not stay at or below l_s, it chatters around it.
    assert d[73:].max() > 2.0
    assert d[73:].min() == pytest.approx(1.544, abs=1e-3)


def test_s2_right_both_robots_pass_on_the_right(s2_right: Result) -> None:
    # obstacles (18,18)..(24,24): projections 18√2..24√2, i.e. 36 <= x + y <= 48
    for robot in s2_right.robots:
        x, y = robot.trajectory.T
        passing = (x + y >= 36.0) & (x + y <= 48.0)
        assert passing.sum() >= 3, robot.name
        assert np.all(y[passing] < x[passing]), robot.name


def test_s2_right_no_safety_violation_and_no_collision(s2_right: Result) -> None:
    assert s2_right.status == "reached"
    for robot in s2_right.robots:
        assert robot.min_clearance > 0.0, robot.name
        assert robot.first_violation is None, robot.name
    d = s2_right.leader_follower_distance["follower"]
    follower = s2_right.robots[1]
    assert 0.0 < follower.min_robot_distance <= d.min()
    assert follower.min_robot_distance == s2_right.leader.min_robot_distance


# ---- scenario 2, classic APF -----------------------------------------------------------------
def test_s2_classic_leader_does_not_reach_the_goal(s2_classic: Result) -> None:
    lead = s2_classic.leader
    assert lead.reached_at is None
    assert lead.status != "reached"
    assert s2_classic.goal_distance.min() > 2.0
