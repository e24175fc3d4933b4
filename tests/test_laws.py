"""Golden values of the force laws, eqs (1)-(13), derived by hand.

Every expected number below is worked out in the comment beside it from the paper's formula
(see the interpretation, section 1); none is recomputed by a second implementation of a law.
Geometry is chosen so that the arithmetic is exact: the 3-4-5 triangle gives ``d = 5`` and
``d_o = (0.6, 0.8)``, and ``d_s = eps = 0.5`` makes ``d - d_s + eps = 5``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from apfnav.physics import kernel, laws
from apfnav.physics.structs import DISC, ROBOT, SCALARS, Obstacles, table

SQRT_HALF = math.sqrt(0.5)  # 1/√2
SQRT10 = math.sqrt(10.0)
INF = math.inf

# The nice repulsion set-up used throughout: k_r = 100, d_s = 0.5, eps = 0.5. At a boundary
# distance d = 5 the magnitude of eq (7) is 100 / (5 - 0.5 + 0.5)^2 = 100 / 25 = 4.
NICE = {"k_r": 100.0, "safety_distance": 0.5, "epsilon": 0.5}


# --------------------------------------------------------------------------------------------
# unit(v)
# --------------------------------------------------------------------------------------------
def test_unit_golden_and_zero() -> None:
    # |(3, 4)| = 5, so unit = (3/5, 4/5); |(-2, 0)| = 2, unit = (-1, 0).
    assert_array_equal(laws.unit([3.0, 4.0]), [0.6, 0.8])
    assert_array_equal(laws.unit([-2.0, 0.0]), [-1.0, 0.0])
    # unit(0) = 0, never NaN.
    assert_array_equal(laws.unit([0.0, 0.0]), [0.0, 0.0])
    assert_array_equal(laws.unit(np.zeros((3, 4, 2))), np.zeros((3, 4, 2)))


def test_unit_rejects_wrong_shape() -> None:
    with pytest.raises(ValueError, match=r"\(\.\.\., 2\)"):
        laws.unit([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"\(\.\.\., 2\)"):
        laws.unit(1.0)


# --------------------------------------------------------------------------------------------
# eqs (1), (4): leader attraction F_a1 = k_a1 * unit(q_g - q_l)
# --------------------------------------------------------------------------------------------
def test_attraction_golden() -> None:
    # q_g - q_l = (4, 6) - (1, 2) = (3, 4); unit = (0.6, 0.8); k_a1 = 2 -> (1.2, 1.6).
    assert_allclose(laws.attraction([1.0, 2.0], [4.0, 6.0], k_a=2.0), [1.2, 1.6], rtol=1e-15)
    # Scenario 1's first step: (100, 100) - (0, 0) has direction (1, 1)/√2; k_a1 = 1.
    assert_allclose(
        laws.attraction([0.0, 0.0], [100.0, 100.0], k_a=1.0), [SQRT_HALF, SQRT_HALF], rtol=1e-15
    )
    # The magnitude is k_a1 however far the goal: (0, -1e6) from the origin -> (0, -k_a).
    assert_array_equal(laws.attraction([0.0, 0.0], [0.0, -1e6], k_a=0.5), [0.0, -0.5])


def test_attraction_at_goal_is_zero() -> None:
    # q_l == q_g: unit(0) = 0, so F_a1 = 0 (no NaN).
    assert_array_equal(laws.attraction([7.0, -3.0], [7.0, -3.0], k_a=5.0), [0.0, 0.0])


# --------------------------------------------------------------------------------------------
# eqs (2), (3), (5): follower attraction, on iff l = |q_l - q_f| >= l_s
# --------------------------------------------------------------------------------------------
def test_follower_attraction_golden() -> None:
    # q_l - q_f = (4, 5) - (1, 1) = (3, 4): l = 5 (eq 2); l_s = 1 < l, so on:
    # F_a2 = 3 * (0.6, 0.8) = (1.8, 2.4).
    got = laws.follower_attraction([1.0, 1.0], [4.0, 5.0], k_a=3.0, min_distance=1.0)
    assert_allclose(got, [1.8, 2.4], rtol=1e-15)


def test_follower_switch_exactly_at_min_distance() -> None:
    # l = sqrt(3^2 + 4^2) = 5 exactly in floating point. At l == l_s the attraction is ON.
    on = laws.follower_attraction([1.0, 1.0], [4.0, 5.0], k_a=3.0, min_distance=5.0)
    assert_allclose(on, [1.8, 2.4], rtol=1e-15)
    # l_s one ulp above 5: l < l_s, the attraction is OFF.
    off = laws.follower_attraction(
        [1.0, 1.0], [4.0, 5.0], k_a=3.0, min_distance=float(np.nextafter(5.0, INF))
    )
    assert_array_equal(off, [0.0, 0.0])
    # The paper's l_s = 2: leader at distance exactly 2 -> on, (1, 0); one ulp closer -> off.
    # (sqrt(x * x) == x exactly in IEEE arithmetic, so l is exactly the offset below.)
    assert_array_equal(
        laws.follower_attraction([0.0, 0.0], [2.0, 0.0], k_a=1.0, min_distance=2.0), [1.0, 0.0]
    )
    just_below = float(np.nextafter(2.0, 0.0))
    assert_array_equal(
        laws.follower_attraction([0.0, 0.0], [just_below, 0.0], k_a=1.0, min_distance=2.0),
        [0.0, 0.0],
    )


def test_follower_on_the_leader_is_zero_not_nan() -> None:
    # l = 0 >= l_s = 0, so the gain is on, but unit(0) = 0: the force is 0.
    got = laws.follower_attraction([2.0, 2.0], [2.0, 2.0], k_a=1.0, min_distance=0.0)
    assert_array_equal(got, [0.0, 0.0])


# --------------------------------------------------------------------------------------------
# eqs (6), (7): repulsion F_r = k_r / (d - d_s + eps)^2 * d_o, d_o = unit(q_r - q_o)
# --------------------------------------------------------------------------------------------
def test_repulsion_golden_nice() -> None:
    # q_r - q_o = (3, 4): d = 5, d_o = (0.6, 0.8); |F_r| = 100 / 25 = 4 -> (2.4, 3.2).
    assert_allclose(laws.repulsion([3.0, 4.0], [0.0, 0.0], **NICE), [2.4, 3.2], rtol=1e-15)


def test_repulsion_golden_paper_epsilon() -> None:
    # The interpretation's check: robot (0, 0), obstacle (50, 50), k_r = 100, d_s = 0,
    # eps = 1e-3. d_o = (0 - 50, 0 - 50)/|.| = (-1, -1)/√2 (eq 6, away from the obstacle).
    # d = 50√2 = 70.71067811865...; (d + eps)^2 = 5000 + 2 * 70.7106781 * 1e-3 + 1e-6
    #   = 5000.1414223562; |F_r| = 100 / 5000.1414223562
    #   = 0.02 * (1 - 2.828447e-5 + 8.0e-10) = 0.019999434327 (to 12 digits).
    got = laws.repulsion([0.0, 0.0], [50.0, 50.0], k_r=100.0, epsilon=1e-3)
    m = 0.019999434327
    assert_allclose(got, [-m * SQRT_HALF, -m * SQRT_HALF], rtol=1e-10)
    # Its direction alone is d_o.
    assert_allclose(laws.unit(got), [-SQRT_HALF, -SQRT_HALF], rtol=1e-15)


def test_repulsion_uses_distance_to_the_boundary() -> None:
    # Obstacle of radius 1 at the origin, robot at (6, 8): centre distance 10, so the
    # boundary distance d = 10 - 1 = 9 (interpretation 2.2). With d_s = 2, eps = 2:
    # d - d_s + eps = 9, and k_r = 81 gives |F_r| = 81 / 81 = 1 -> (0.6, 0.8).
    got = laws.repulsion(
        [6.0, 8.0], [0.0, 0.0], k_r=81.0, radius=1.0, safety_distance=2.0, epsilon=2.0
    )
    assert_allclose(got, [0.6, 0.8], rtol=1e-15)


@pytest.mark.parametrize(
    ("robot", "radius"),
    [
        ([1.0, 0.0], 0.0),  # d = 1 < d_s = 2
        ([2.0, 0.0], 0.0),  # d = d_s exactly: the gap is 0
        ([0.01, 0.0], 0.0),  # deep inside
        ([0.5, 0.0], 1.0),  # inside the disc itself: d = -0.5
    ],
)
def test_repulsion_clamped_inside_safety_distance(robot: list[float], radius: float) -> None:
    # Inside d_s the gap d - d_s is clamped at 0: |F_r| = k_r / eps^2 = 100 / 1e-6 = 1e8,
    # pointing away from the obstacle, (1, 0) here.
    got = laws.repulsion(
        robot, [0.0, 0.0], k_r=100.0, radius=radius, safety_distance=2.0, epsilon=1e-3
    )
    assert_allclose(got, [1e8, 0.0], rtol=1e-12)
    mag = laws.repulsion_magnitude(
        [-3.0, 0.0, 1.0, 2.0], k_r=100.0, safety_distance=2.0, epsilon=1e-3
    )
    assert_allclose(mag, [1e8] * 4, rtol=1e-12)


def test_repulsion_magnitude_golden() -> None:
    # k_r / (d - d_s + eps)^2 with k_r = 100, d_s = 0.5, eps = 0.5:
    # d = 5 -> 100/25 = 4; d = 10 -> 100/100 = 1; d = 0 (clamped) -> 100/0.25 = 400.
    got = laws.repulsion_magnitude([5.0, 10.0, 0.0], **NICE)
    assert_allclose(got, [4.0, 1.0, 400.0], rtol=1e-15)


# --------------------------------------------------------------------------------------------
# eq (10): d_p, right (-d_o.y, d_o.x), left (d_o.y, -d_o.x)
# --------------------------------------------------------------------------------------------
def test_perpendicular_direction_both_sides() -> None:
    # Interpretation check: d_o = (-1, -1)/√2 (robot (0,0), obstacle (50,50)).
    # right: (-d_o.y, d_o.x) = (1, -1)/√2, south-east; left: (d_o.y, -d_o.x) = (-1, 1)/√2.
    d_o = [-SQRT_HALF, -SQRT_HALF]
    assert_array_equal(laws.perpendicular_direction(d_o, side="right"), [SQRT_HALF, -SQRT_HALF])
    assert_array_equal(laws.perpendicular_direction(d_o, side="left"), [-SQRT_HALF, SQRT_HALF])
    # d_o = (0.6, 0.8): right (-0.8, 0.6), left (0.8, -0.6).
    assert_array_equal(laws.perpendicular_direction([0.6, 0.8], side="right"), [-0.8, 0.6])
    assert_array_equal(laws.perpendicular_direction([0.6, 0.8], side="left"), [0.8, -0.6])


def test_perpendicular_direction_needs_a_side() -> None:
    with pytest.raises(ValueError, match="right"):
        laws.perpendicular_direction([1.0, 0.0], side="classic")
    with pytest.raises(ValueError, match="side"):
        laws.perpendicular_direction([1.0, 0.0], side="up")


def test_side_code() -> None:
    assert laws.side_code("right") == 1
    assert laws.side_code("left") == -1
    assert laws.side_code(None) == laws.side_code("classic") == 0
    with pytest.raises(ValueError, match="side"):
        laws.side_code("middle")


# --------------------------------------------------------------------------------------------
# eq (11): F_p = k_r / (d - d_s + eps)^2 * d_p
# --------------------------------------------------------------------------------------------
def test_perpendicular_golden_both_sides() -> None:
    # d = 5, d_o = (0.6, 0.8), |F_p| = 4. right d_p = (-0.8, 0.6) -> (-3.2, 2.4);
    # left d_p = (0.8, -0.6) -> (3.2, -2.4).
    right = laws.perpendicular([3.0, 4.0], [0.0, 0.0], side="right", **NICE)
    left = laws.perpendicular([3.0, 4.0], [0.0, 0.0], side="left", **NICE)
    assert_allclose(right, [-3.2, 2.4], rtol=1e-15)
    assert_allclose(left, [3.2, -2.4], rtol=1e-15)


def test_perpendicular_paper_check_points_south_east() -> None:
    # Robot (0,0), obstacle (50,50): |F_p| = |F_r| = 0.019999434327 (see the repulsion test),
    # right d_p = (1, -1)/√2: the right-hand side of a north-east heading.
    got = laws.perpendicular([0.0, 0.0], [50.0, 50.0], side="right", k_r=100.0, epsilon=1e-3)
    m = 0.019999434327
    assert_allclose(got, [m * SQRT_HALF, -m * SQRT_HALF], rtol=1e-10)
    assert got[0] > 0.0 > got[1]


# the laws' domain: a coordinate is 0 or at least 1e-12 in magnitude (as in a valid scenario),
# so no difference of two positions is a vector too small to normalise (laws.VECTOR_MIN)
coordinate = st.floats(-100.0, 100.0, allow_nan=False).filter(lambda x: x == 0 or abs(x) >= 1e-12)


@settings(max_examples=60, derandomize=True, deadline=None)
@given(
    q=st.tuples(coordinate, coordinate),
    q_o=st.tuples(coordinate, coordinate),
    safety_distance=st.floats(0.0, 5.0),
    side=st.sampled_from(["right", "left"]),
)
def test_perpendicular_has_the_magnitude_of_repulsion_and_is_orthogonal(
    q: tuple[float, float], q_o: tuple[float, float], safety_distance: float, side: str
) -> None:
    kw = {"k_r": 100.0, "safety_distance": safety_distance, "epsilon": 1e-3}
    f_r = laws.repulsion(q, q_o, **kw)
    f_p = laws.perpendicular(q, q_o, side=side, **kw)
    # |F_p| = |F_r| (eq 11 has the magnitude of eq 7) and F_p . F_r = 0 (d_p is d_o turned
    # by 90 degrees), both up to rounding.
    norm = float(np.hypot(*f_r))
    assert float(np.hypot(*f_p)) == pytest.approx(norm, rel=1e-12, abs=1e-300)
    assert abs(float(f_p @ f_r)) <= 1e-12 * norm * norm
    # Right of the heading -d_o is d_o turned by +90 degrees: d_p(right) = (-d_o.y, d_o.x),
    # so the cross product d_o x d_p = d_o.x^2 + d_o.y^2 > 0 for right, < 0 for left.
    cross = float(f_r[0] * f_p[1] - f_r[1] * f_p[0])
    if norm > 0.0:
        assert (cross > 0.0) == (side == "right")


def test_perpendicular_needs_a_side() -> None:
    with pytest.raises(ValueError, match="right"):
        laws.perpendicular([1.0, 0.0], [0.0, 0.0], side="classic")


# --------------------------------------------------------------------------------------------
# F_r + F_p for one obstacle (the summand of eqs 8, 9, 12, 13)
# --------------------------------------------------------------------------------------------
def test_obstacle_force_golden() -> None:
    # F_r = (2.4, 3.2); right F_p = (-3.2, 2.4) -> (-0.8, 5.6); left (3.2, -2.4) -> (5.6, 0.8);
    # classic (no F_p, eqs 8 and 9) -> F_r alone.
    q, q_o = [3.0, 4.0], [0.0, 0.0]
    assert_allclose(laws.obstacle_force(q, q_o, side="right", **NICE), [-0.8, 5.6], rtol=1e-14)
    assert_allclose(laws.obstacle_force(q, q_o, side="left", **NICE), [5.6, 0.8], rtol=1e-14)
    assert_allclose(laws.obstacle_force(q, q_o, side=None, **NICE), [2.4, 3.2], rtol=1e-15)
    # The paper's check: m * ((-1,-1) + (1,-1))/√2 = m * (0, -√2) = (0, -0.028283471265).
    got = laws.obstacle_force([0.0, 0.0], [50.0, 50.0], side="right", k_r=100.0, epsilon=1e-3)
    assert abs(got[0]) <= 1e-17
    assert_allclose(got[1], -0.019999434327 * math.sqrt(2.0), rtol=1e-10)


# --------------------------------------------------------------------------------------------
# Coincident points: no NaN anywhere
# --------------------------------------------------------------------------------------------
def test_no_nan_at_coincident_points() -> None:
    p = [4.0, -1.0]
    with np.errstate(all="raise"):  # no overflow or invalid operation on the way either
        assert_array_equal(laws.unit([0.0, 0.0]), [0.0, 0.0])
        assert_array_equal(laws.attraction(p, p, k_a=2.0), [0.0, 0.0])
        assert_array_equal(laws.follower_attraction(p, p, k_a=2.0), [0.0, 0.0])
        assert_array_equal(laws.repulsion(p, p, k_r=100.0), [0.0, 0.0])
        for side in ("right", "left"):
            assert_array_equal(laws.perpendicular(p, p, side=side), [0.0, 0.0])
            assert_array_equal(laws.obstacle_force(p, p, side=side, radius=1.0), [0.0, 0.0])
        assert_array_equal(laws.perpendicular_direction([0.0, 0.0], side="right"), [0.0, 0.0])


# --------------------------------------------------------------------------------------------
# Influence radius
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("side", [None, "right", "left"])
def test_influence_radius_cuts_off_beyond_and_acts_at(side: str | None) -> None:
    # d = 5. With influence_radius = 5 the obstacle still acts (only d > R is cut):
    # F_r = (2.4, 3.2) plus F_p as in test_obstacle_force_golden.
    expected = {None: [2.4, 3.2], "right": [-0.8, 5.6], "left": [5.6, 0.8]}[side]
    q, q_o = [3.0, 4.0], [0.0, 0.0]
    at = laws.obstacle_force(q, q_o, side=side, influence_radius=5.0, **NICE)
    assert_allclose(at, expected, rtol=1e-14)
    # One ulp below 5: d > R, zero force.
    below = float(np.nextafter(5.0, 0.0))
    assert_array_equal(
        laws.obstacle_force(q, q_o, side=side, influence_radius=below, **NICE), [0.0, 0.0]
    )
    assert_array_equal(laws.repulsion(q, q_o, influence_radius=below, **NICE), [0.0, 0.0])
    if side is not None:
        assert_array_equal(
            laws.perpendicular(q, q_o, side=side, influence_radius=below, **NICE), [0.0, 0.0]
        )
    # Far beyond the radius, the force is exactly zero too.
    far = laws.obstacle_force([300.0, 400.0], q_o, side=side, influence_radius=5.0, **NICE)
    assert_array_equal(far, [0.0, 0.0])
    assert_array_equal(laws.repulsion_magnitude([5.0, 6.0], influence_radius=5.0, **NICE), [4, 0])


def test_influence_radius_counts_from_the_boundary() -> None:
    # Radius 1 at the origin, robot at (6, 8): d = 9 (not 10). R = 9 acts, R just below cuts.
    kw = {"k_r": 81.0, "radius": 1.0, "safety_distance": 2.0, "epsilon": 2.0}
    assert_allclose(laws.repulsion([6.0, 8.0], [0.0, 0.0], influence_radius=9.0, **kw), [0.6, 0.8])
    assert_array_equal(
        laws.repulsion([6.0, 8.0], [0.0, 0.0], influence_radius=8.999, **kw), [0.0, 0.0]
    )


# --------------------------------------------------------------------------------------------
# Potentials: F = -grad U (central differences)
# --------------------------------------------------------------------------------------------
def test_potentials_golden_and_gradient() -> None:
    # U_a = k_a * |q_g - q| = 2 * 5 = 10; U_r = k_r / (d - d_s + eps) = 100 / 5 = 20.
    assert float(laws.attraction_potential([0.0, 0.0], [3.0, 4.0], k_a=2.0)) == 10.0
    assert float(laws.repulsion_potential([3.0, 4.0], [0.0, 0.0], **NICE)) == 20.0
    h = 1e-6
    q = np.array([3.0, 4.0])
    e = np.eye(2) * h
    grad_a = [
        (laws.attraction_potential(q + e[i], [10.0, -2.0], k_a=2.0)
         - laws.attraction_potential(q - e[i], [10.0, -2.0], k_a=2.0)) / (2 * h)
        for i in range(2)
    ]  # fmt: skip
    assert_allclose(laws.attraction(q, [10.0, -2.0], k_a=2.0), -np.array(grad_a), rtol=1e-7)
    grad_r = [
        (laws.repulsion_potential(q + e[i], [0.0, 0.0], **NICE)
         - laws.repulsion_potential(q - e[i], [0.0, 0.0], **NICE)) / (2 * h)
        for i in range(2)
    ]  # fmt: skip
    assert_allclose(laws.repulsion(q, [0.0, 0.0], **NICE), -np.array(grad_r), rtol=1e-7)


# --------------------------------------------------------------------------------------------
# Broadcasting over (..., 2): one robot, a team, a batch
# --------------------------------------------------------------------------------------------
def test_broadcasting_matches_elementwise() -> None:
    rng = np.random.default_rng(7)
    B, R, M = 3, 4, 5
    q = rng.uniform(-20.0, 20.0, size=(B, R, 1, 2))
    q_o = rng.uniform(-20.0, 20.0, size=(B, 1, M, 2))
    radius = rng.uniform(0.0, 2.0, size=M)
    kw = {"k_r": 100.0, "safety_distance": 0.5, "epsilon": 1e-3, "influence_radius": 15.0}
    batch = laws.obstacle_force(q, q_o, side="right", radius=radius, **kw)
    assert batch.shape == (B, R, M, 2)
    rep = laws.repulsion(q, q_o, radius=radius, **kw)
    perp = laws.perpendicular(q, q_o, side="left", radius=radius, **kw)
    for b in range(B):
        for r in range(R):
            for m in range(M):
                one = (q[b, r, 0], q_o[b, 0, m])
                assert_array_equal(
                    batch[b, r, m],
                    laws.obstacle_force(*one, side="right", radius=radius[m], **kw),
                )
                assert_array_equal(rep[b, r, m], laws.repulsion(*one, radius=radius[m], **kw))
                assert_array_equal(
                    perp[b, r, m], laws.perpendicular(*one, side="left", radius=radius[m], **kw)
                )
    # A team (R, 2) against one goal / one leader position (2,).
    team = q[0, :, 0]
    goal = np.array([1.0, 2.0])
    att = laws.attraction(team, goal, k_a=1.5)
    fol = laws.follower_attraction(team, goal, k_a=1.5, min_distance=20.0)
    units = laws.unit(team)
    assert att.shape == fol.shape == units.shape == (R, 2)
    for r in range(R):
        assert_array_equal(att[r], laws.attraction(team[r], goal, k_a=1.5))
        assert_array_equal(
            fol[r], laws.follower_attraction(team[r], goal, k_a=1.5, min_distance=20.0)
        )
        assert_array_equal(units[r], laws.unit(team[r]))


# --------------------------------------------------------------------------------------------
# eqs (8)/(12) and (9)/(13): totals through kernel.robot_force on a hand-built snapshot
# --------------------------------------------------------------------------------------------
# Snapshot: leader L = (0, 0), follower F1 = (0, -5) following L, follower F2 = (5, 0)
# following F1, one point obstacle O = (-3, -4); goal (0, 10); k_r = 100, d_s = eps = 0.5.
POSITIONS = np.array([[0.0, 0.0], [0.0, -5.0], [5.0, 0.0]])
TARGET = np.array([-1, 0, 1], dtype=np.int64)
K_A = np.array([2.0, 3.0, 1.0])
OBSTACLES = np.array([[-3.0, -4.0]])
RADIUS = np.zeros(1)


def _force(i: int, side: int, min_distance: float = 2.0) -> tuple[float, float]:
    scalars = table(
        SCALARS,
        1,
        goal=(0.0, 10.0),
        tolerance=2.0,
        k_r=100.0,
        safety_distance=0.5,
        epsilon=0.5,
        influence_radius=INF,
        side=side,
        dt=1.0,
    )
    robots = table(ROBOT, 3, start=POSITIONS, target=TARGET, k_a=K_A, min_distance=min_distance)
    obstacles = Obstacles(table(DISC, 1, centre=OBSTACLES, radius=RADIUS))
    return kernel.robot_force(i, POSITIONS, robots, obstacles, scalars)


def test_leader_total_force_eq_8_and_12() -> None:
    # F_a1 = 2 * unit((0, 10) - (0, 0)) = (0, 2).
    # Obstacle: L - O = (3, 4), d = 5, |.| = 4: F_r = (2.4, 3.2), right F_p = (-3.2, 2.4).
    # Follower F1 as an obstacle: L - F1 = (0, 5), d_o = (0, 1), |.| = 4:
    #   F_r = (0, 4), right F_p = 4 * (-1, 0) = (-4, 0).
    # Follower F2 as an obstacle: L - F2 = (-5, 0), d_o = (-1, 0), |.| = 4:
    #   F_r = (-4, 0), right F_p = 4 * (-0, -1) = (0, -4).
    # eq (12), right: (0,2) + (2.4,3.2) + (-3.2,2.4) + (0,4) + (-4,0) + (-4,0) + (0,-4)
    #   = (-8.8, 7.6).
    assert_allclose(_force(0, side=1), (-8.8, 7.6), rtol=1e-14)
    # Left: F_p flips sign: (0,2) + (2.4,3.2) + (3.2,-2.4) + (0,4) + (4,0) + (-4,0) + (0,4)
    #   = (5.6, 10.8).
    assert_allclose(_force(0, side=-1), (5.6, 10.8), rtol=1e-14)
    # eq (8), classic: (0,2) + (2.4,3.2) + (0,4) + (-4,0) = (-1.6, 9.2).
    assert_allclose(_force(0, side=0), (-1.6, 9.2), rtol=1e-14)


def test_follower_total_force_eq_9_and_13() -> None:
    # F_a2 = 3 * unit(L - F1) = 3 * (0, 1) = (0, 3), since l = 5 >= l_s = 2.
    # Obstacle: F1 - O = (3, -1), d = √10, |.| = 100 / (√10 - 0.5 + 0.5)^2 = 10,
    #   d_o = (3, -1)/√10: F_r = √10 (3, -1); right d_p = (1, 3)/√10: F_p = √10 (1, 3).
    # The leader is NOT an obstacle for the follower (nor is F2).
    # eq (13), right: (0, 3) + √10 (4, 2) = (4√10, 3 + 2√10).
    assert_allclose(_force(1, side=1), (4 * SQRT10, 3 + 2 * SQRT10), rtol=1e-14)
    # eq (9), classic: (0, 3) + √10 (3, -1) = (3√10, 3 - √10).
    assert_allclose(_force(1, side=0), (3 * SQRT10, 3 - SQRT10), rtol=1e-14)
    # l = 5 < l_s = 6: the attraction is off, only the obstacle remains: √10 (4, 2).
    assert_allclose(_force(1, side=1, min_distance=6.0), (4 * SQRT10, 2 * SQRT10), rtol=1e-14)
    # At l == l_s = 5 exactly the attraction is on again.
    assert_allclose(_force(1, side=1, min_distance=5.0), (4 * SQRT10, 3 + 2 * SQRT10), rtol=1e-14)
