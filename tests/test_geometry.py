"""The compiled geometry against shapely, and the polygon law against its oracles.

The compiled loop and the metrics compute every distance with :mod:`apfnav.physics.geometry`;
shapely (an independent, well-kept geometry library) is the reference here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
import shapely
from numpy.typing import NDArray

from apfnav.physics import geometry, shapes
from apfnav.physics.laws import obstacle_force
from apfnav.physics.polygons import polygon_force
from apfnav.physics.shapes import MOVER, POLYGON
from apfnav.physics.structs import BEND


def star_polygon(rng: np.random.Generator, n: int, scale: float = 5.0) -> NDArray[np.float64]:
    """A random simple polygon: ``n`` vertices at increasing angles (each gap below π) and
    random radii around a centre, counter-clockwise; non-convex in general."""
    angles = (np.arange(n) + rng.uniform(0.0, 0.9, n)) * (2.0 * math.pi / n)
    radii = rng.uniform(0.2, 1.0, n) * scale
    centre = rng.uniform(-10.0, 10.0, 2)
    return np.ascontiguousarray(
        centre + np.stack([radii * np.cos(angles), radii * np.sin(angles)], -1)
    )


def test_polygon_distance_equals_shapely_on_random_points_and_polygons() -> None:
    rng = np.random.default_rng(20261216)
    worst = 0.0
    for _ in range(200):
        poly = star_polygon(rng, int(rng.integers(3, 12)))
        ring = shapely.LinearRing(poly)
        assert shapely.Polygon(poly).is_valid
        for x, y in rng.uniform(-20.0, 20.0, (25, 2)):
            d = geometry.polygon_distance(poly, x, y)
            worst = max(worst, abs(d - ring.distance(shapely.Point(x, y))))
    assert worst <= 1e-12


def test_polygon_contains_agrees_with_shapely_off_the_boundary() -> None:
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(100):
        poly = star_polygon(rng, int(rng.integers(3, 10)))
        shape = shapely.Polygon(poly)
        for x, y in rng.uniform(-20.0, 20.0, (30, 2)):
            if shape.exterior.distance(shapely.Point(x, y)) < 1e-9:
                continue
            inside = geometry.polygon_contains(poly, 0, poly.shape[0], x, y)
            assert inside == shape.contains(shapely.Point(x, y))
            checked += 1
    assert checked > 2000


def test_segment_polygon_distance_equals_shapely() -> None:
    rng = np.random.default_rng(11)
    worst = 0.0
    zeros = 0
    for _ in range(150):
        poly = star_polygon(rng, int(rng.integers(3, 10)))
        shape = shapely.Polygon(poly)
        for ax, ay, bx, by in rng.uniform(-20.0, 20.0, (20, 4)):
            d = geometry.segment_polygon_distance(poly, 0, poly.shape[0], ax, ay, bx, by)
            ref = shapely.LineString([(ax, ay), (bx, by)]).distance(shape)
            zeros += ref == 0.0
            worst = max(worst, abs(d - ref))
    assert worst <= 1e-12
    assert zeros > 100  # crossing and inside segments were among them


def test_a_step_through_two_vertices_of_a_polygon_touches_it() -> None:
    # a step along a diamond's diagonal, beyond both of its ends, passes through two
    # vertices and the interior between them: distance 0 for every such diamond, though the
    # rounded orientation of a vertex on the step has either sign
    rng = np.random.default_rng(5)
    for _ in range(2000):
        c = rng.uniform(-10.0, 10.0, 2)
        a = rng.uniform(0.0, 2.0 * math.pi)
        u = rng.uniform(0.1, 5.0) * np.array([math.cos(a), math.sin(a)])
        n = rng.uniform(0.1, 3.0) * np.array([-math.sin(a), math.cos(a)])
        poly = np.ascontiguousarray([c - u, c - n, c + u, c + n])
        ax, ay = poly[0] + 0.5 * (poly[0] - poly[2])
        bx, by = poly[2] + 0.5 * (poly[2] - poly[0])
        assert geometry.segment_polygon_distance(poly, 0, 4, ax, ay, bx, by) == 0.0


@pytest.mark.parametrize(
    "step",
    [
        (-1.0, 0.0, 3.0, 0.0),  # exactly through two vertices
        (0.0, 0.0, 2.0, 0.0),  # from one vertex to the other, across the interior
        (-1.0, 1.0, 0.0, 0.0),  # ending on a vertex
        (0.5, 0.5, 1.5, 1.5),  # along an edge (collinear with it)
        (-1.0, -1.0, 3.0, 3.0),  # along an edge's line, beyond both of its ends
        (1.0, 3.0, 1.0, 0.5),  # ending inside
        (1.0, 0.5, 1.0, -0.5),  # inside all along
    ],
)
def test_every_step_that_touches_a_polygon_is_at_distance_zero(
    step: tuple[float, float, float, float],
) -> None:
    diamond = np.array([[0.0, 0.0], [1.0, -1.0], [2.0, 0.0], [1.0, 1.0]])
    assert shapely.LineString([step[:2], step[2:]]).intersects(shapely.Polygon(diamond))
    assert geometry.segment_polygon_distance(diamond, 0, 4, *step) == 0.0


def test_point_and_segment_pair_distances_equal_shapely() -> None:
    rng = np.random.default_rng(3)
    for ax, ay, bx, by, cx, cy in rng.uniform(-5.0, 5.0, (500, 6)):
        ref = shapely.LineString([(ax, ay), (bx, by)]).distance(shapely.Point(cx, cy))
        assert abs(geometry.point_segment_distance(ax, ay, bx, by, cx, cy) - ref) <= 1e-12
    for a0x, a0y, a1x, a1y, b0x, b0y, b1x, b1y in rng.uniform(-5.0, 5.0, (500, 8)):
        # relative motion: the origin against the segment of the differences
        ref = shapely.LineString([(a0x - b0x, a0y - b0y), (a1x - b1x, a1y - b1y)]).distance(
            shapely.Point(0.0, 0.0)
        )
        got = geometry.segment_pair_distance(a0x, a0y, a1x, a1y, b0x, b0y, b1x, b1y)
        assert abs(got - ref) <= 1e-12
    for ax, ay, bx, by, cx, cy, dx, dy in rng.uniform(-5.0, 5.0, (500, 8)):
        ref = shapely.LineString([(ax, ay), (bx, by)]).distance(
            shapely.LineString([(cx, cy), (dx, dy)])
        )
        got = geometry.segment_segment_distance(ax, ay, bx, by, cx, cy, dx, dy)
        assert abs(got - ref) <= 1e-12


SQUARE = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]


def test_polygon_force_hand_derived_values() -> None:
    # 3 to the right of the square's right edge, 1 above its bottom: d = 1, d_o = +x
    f = polygon_force([3.0, 1.0], SQUARE, k_r=4.0, epsilon=1.0)
    np.testing.assert_array_equal(f, [1.0, 0.0])  # 4 / (1 + 1)^2
    # beyond the corner (2, 2) along the diagonal: d = sqrt(2) * 3, direction (1, 1)/sqrt(2)
    f = polygon_force([5.0, 5.0], SQUARE, k_r=1.0, epsilon=0.0, side="left")
    mag = 1.0 / 18.0
    u = 1.0 / math.sqrt(2.0)
    np.testing.assert_allclose(f, [mag * (u + u), mag * (u - u)], atol=1e-17)
    # inside: pushed out through the nearest edge (the bottom one) with k_r / eps^2
    f = polygon_force([1.0, 0.25], SQUARE, k_r=1.0, epsilon=1e-3)
    np.testing.assert_allclose(f, [0.0, -1e6])
    # beyond a finite influence radius: nothing; at it: still acting
    assert not polygon_force([4.5, 1.0], SQUARE, influence_radius=2.0).any()
    assert polygon_force([4.0, 1.0], SQUARE, influence_radius=2.0)[0] > 0.0


def test_polygon_force_is_the_disc_law_at_the_nearest_boundary_point() -> None:
    rng = np.random.default_rng(5)
    for _ in range(50):
        poly = star_polygon(rng, 7)
        shape = shapely.Polygon(poly)
        q = rng.uniform(-20.0, 20.0, 2)
        if shape.contains(shapely.Point(q)):
            continue
        near = shapely.shortest_line(shape.exterior, shapely.Point(q)).boundary.geoms[0]
        f = polygon_force(q, poly, k_r=50.0, side="right")
        ref = obstacle_force(q, [near.x, near.y], k_r=50.0, side="right")
        np.testing.assert_allclose(f, ref, rtol=1e-9, atol=1e-15)


def test_polygon_repulsion_is_minus_the_gradient_of_its_potential() -> None:
    # U = k_r / (d - d_s + eps), d the distance to the boundary, outside the safety distance
    k_r, d_s, eps = 30.0, 0.1, 1e-3
    poly = np.array([[0.0, 0.0], [4.0, 0.0], [5.0, 3.0], [1.0, 4.0], [2.0, 1.5]])

    def potential(x: float, y: float) -> float:
        return k_r / (geometry.polygon_distance(poly, x, y) - d_s + eps)

    h = 1e-6
    for q in ([7.0, 1.0], [-2.0, -1.0], [1.2, 2.9], [6.0, 5.0]):
        grad = [
            (potential(q[0] + h, q[1]) - potential(q[0] - h, q[1])) / (2 * h),
            (potential(q[0], q[1] + h) - potential(q[0], q[1] - h)) / (2 * h),
        ]
        f = polygon_force(q, poly, k_r=k_r, safety_distance=d_s, epsilon=eps)
        np.testing.assert_allclose(f, -np.asarray(grad), rtol=1e-6)


@pytest.mark.parametrize("side", [None, "right", "left"])
def test_polygon_force_is_invariant_under_translation_and_rotation(side: str | None) -> None:
    rng = np.random.default_rng(17)
    poly = star_polygon(rng, 6)
    q = np.array([12.0, -9.0])
    f = polygon_force(q, poly, k_r=80.0, side=side)
    shift = np.array([3.5, -7.25])
    np.testing.assert_allclose(polygon_force(q + shift, poly + shift, k_r=80.0, side=side), f)
    a = 0.7
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    got = polygon_force(rot @ q, poly @ rot.T, k_r=80.0, side=side)
    np.testing.assert_allclose(got, rot @ f, rtol=1e-10)


def test_polygon_force_mirrors_with_the_other_side() -> None:
    rng = np.random.default_rng(23)
    poly = star_polygon(rng, 8)
    q = np.array([-15.0, 4.0])
    right = polygon_force(q, poly, side="right")
    # swapping x and y is a reflection; it reverses the order of the vertices (CW -> CCW)
    mirrored = np.ascontiguousarray(poly[::-1, ::-1])
    left = polygon_force(q[::-1], mirrored, side="left")
    np.testing.assert_allclose(left, right[::-1], rtol=1e-12)


def test_moving_disc_clearance_is_on_the_relative_motion() -> None:
    # a robot stepping (0,0)->(10,0) and a disc of radius 1 stepping (5,-6)->(5,6): at both
    # samples they are far apart, but they cross mid-step (both at x = 5 at t = 1/2)
    trajectory = np.array([[[0.0, 0.0]], [[10.0, 0.0]]])
    movers = np.zeros(1, dtype=MOVER)
    movers["radius"] = 1.0
    tracks = np.array([[5.0, -6.0], [5.0, 6.0]])
    bends = np.zeros(0, dtype=BEND)
    assert shapes.mover_clearance(trajectory, 0, 0, movers, tracks, bends, 0) == -1.0
    # against the disc's samples alone (as if it stood still at each) the step is clear
    for centre in tracks:
        d = geometry.point_segment_distance(0.0, 0.0, 10.0, 0.0, *centre)
        assert d - 1.0 == 5.0


def _shapes_scene(radius: float = 0.0) -> Any:
    # a square and a triangle, and a disc of radius 0.5 moving from (5, 5) at (1, 0) a step
    from apfnav import parse_scenario

    return parse_scenario(
        {
            "name": "shapes",
            "iterations": 3,
            "dt": 1.0,
            "side": "right",
            "forces": {"k_r": 100.0, "epsilon": 1e-3},
            "goal": {"position": [40.0, 40.0]},
            "robots": [{"name": "r", "role": "leader", "start": [5.0, -3.0], "radius": radius}],
            "obstacles": [
                {"vertices": SQUARE},
                {"vertices": [[10.0, 0.0], [12.0, 0.0], [11.0, 2.0]]},
                {"position": [5.0, 5.0], "radius": 0.5, "velocity": [1.0, 0.0]},
            ],
        }
    )


def test_the_shapes_sum_polygons_then_movers_as_their_own_laws() -> None:
    from apfnav.laws import attraction, total_force

    s = _shapes_scene()
    q = np.array([5.0, -3.0])
    kw = {"k_r": 100.0, "safety_distance": 0.0, "epsilon": 1e-3, "influence_radius": math.inf}
    for k in range(3):
        shaped = total_force(s, [q], step=k) - attraction(q, [40.0, 40.0], k_a=1.0)
        expected = (
            polygon_force(q, np.array(SQUARE), side="right", **kw)
            + polygon_force(q, [[10.0, 0.0], [12.0, 0.0], [11.0, 2.0]], side="right", **kw)
            + obstacle_force(q, (5.0 + k, 5.0), radius=0.5, side="right", **kw)
        )
        np.testing.assert_allclose(shaped, expected, rtol=1e-12, atol=1e-15)
    polygons = np.zeros(1, dtype=POLYGON)
    polygons["count"] = 4
    clearance = shapes.polygon_clearance(
        np.array([[[3.0, 1.0]], [[4.0, 1.0]]]), 0, 0, polygons, np.array(SQUARE), 0
    )
    assert clearance == 1.0


def test_the_shapes_take_the_robot_radius_off_every_boundary() -> None:
    # a robot disc of radius 0.3 feels a polygon as a point feels its nearest boundary point
    # grown to a disc of 0.3, and a mover of radius 0.5 as a point feels one of 0.8
    from apfnav.laws import attraction, total_force

    s = _shapes_scene(radius=0.3)
    q = np.array([5.0, -3.0])
    kw = {"k_r": 100.0, "safety_distance": 0.0, "epsilon": 1e-3, "influence_radius": math.inf}
    shaped = total_force(s, [q]) - attraction(q, [40.0, 40.0], k_a=1.0)
    expected = (  # the nearest boundary points: the square's corner (2, 0), the triangle's (10, 0)
        obstacle_force(q, (2.0, 0.0), radius=0.3, side="right", **kw)
        + obstacle_force(q, (10.0, 0.0), radius=0.3, side="right", **kw)
        + obstacle_force(q, (5.0, 5.0), radius=0.8, side="right", **kw)
    )
    np.testing.assert_allclose(shaped, expected, rtol=1e-12, atol=1e-15)
