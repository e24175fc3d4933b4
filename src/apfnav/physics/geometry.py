"""Compiled planar geometry: points, segments and polygons, written once.

The simulation loop (the repulsion of a polygon obstacle comes from the nearest point of its
boundary) and the metrics (the clearance of a path segment from an obstacle, the least
distance between two moving robots) use these same scalar functions, so a distance is never
computed two ways.

A polygon is given by its vertices ``(n, 2)``, counter-clockwise, the first not repeated at
the end (the scenario model validates and normalises them with shapely on load). Its boundary
is the closed chain of edges ``v[e] -> v[(e + 1) % n]``.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = [
    "point_segment_distance",
    "polygon_boundary_offset",
    "polygon_contains",
    "polygon_distance",
    "segment_pair_distance",
    "segment_polygon_distance",
    "segment_segment_distance",
]

_inline = numba.njit(cache=True, nogil=True, inline="always")
_jit = numba.njit(cache=True, nogil=True)

_EPS = float(np.finfo(np.float64).eps)


@_inline
def _segment_offset(
    ax: float, ay: float, bx: float, by: float, cx: float, cy: float
) -> tuple[float, float]:
    # c minus its nearest point of the segment a-b (equal ends: c - a)
    ex = bx - ax
    ey = by - ay
    wx = cx - ax
    wy = cy - ay
    ee = ex * ex + ey * ey
    t = 0.0
    if ee > 0.0:
        t = (wx * ex + wy * ey) / ee
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
    return wx - t * ex, wy - t * ey


@_inline
def _point_segment_d2(
    ax: float, ay: float, bx: float, by: float, cx: float, cy: float, start: bool
) -> float:
    # Squared distance from c to the segment a-b, never above the end b's own (nor, with
    # `start`, the end a's). Along a path the end a of a segment is the end b of the one
    # before, with the very same bits, so only the first segment needs `start`.
    dx, dy = _segment_offset(ax, ay, bx, by, cx, cy)
    vx = cx - bx
    vy = cy - by
    d2 = dx * dx + dy * dy
    b2 = vx * vx + vy * vy
    d2 = b2 if b2 < d2 else d2
    if start:
        wx = cx - ax
        wy = cy - ay
        a2 = wx * wx + wy * wy
        d2 = a2 if a2 < d2 else d2
    return d2


@_inline
def point_segment_distance(
    ax: float, ay: float, bx: float, by: float, cx: float, cy: float
) -> float:
    """Least distance from point ``c`` to the segment ``a``–``b`` (compiled scalar).

    Never larger than the distance from ``c`` to either endpoint computed directly as
    ``sqrt(dx * dx + dy * dy)``, rounding included: the least of the squared distances to
    the nearest interior point and to both endpoints is taken before the square root.

    Parameters
    ----------
    ax, ay, bx, by : float
        The segment's ends ``a`` and ``b`` (equal ends: the distance to that point).
    cx, cy : float
        The point ``c``.

    Returns
    -------
    float
        The distance.
    """
    return float(math.sqrt(_point_segment_d2(ax, ay, bx, by, cx, cy, True)))


@_inline
def segment_pair_distance(
    a0x: float,
    a0y: float,
    a1x: float,
    a1y: float,
    b0x: float,
    b0y: float,
    b1x: float,
    b1y: float,
) -> float:
    """Least distance between two points moving at the same time along ``a0→a1``, ``b0→b1``.

    Both move linearly over the same step, so their difference moves along the segment
    ``(a0 - b0) → (a1 - b1)``; the answer is that segment's distance to the origin. This is
    the check of two robots, and of a robot against a moving obstacle (relative motion).

    Parameters
    ----------
    a0x, a0y, a1x, a1y : float
        Start and end of the first point's step.
    b0x, b0y, b1x, b1y : float
        Start and end of the second point's step.

    Returns
    -------
    float
        The least distance during the step.
    """
    return float(point_segment_distance(a0x - b0x, a0y - b0y, a1x - b1x, a1y - b1y, 0.0, 0.0))


@_inline
def _orient(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    # twice the signed area of a, b, c: > 0 counter-clockwise
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@_inline
def segment_segment_distance(
    ax: float,
    ay: float,
    bx: float,
    by: float,
    cx: float,
    cy: float,
    dx: float,
    dy: float,
) -> float:
    """Least distance between the segments ``a``–``b`` and ``c``–``d`` (compiled scalar).

    Zero when they cross or touch (exact orientation signs), else the least of the four
    endpoint-to-segment distances.

    Parameters
    ----------
    ax, ay, bx, by : float
        The first segment.
    cx, cy, dx, dy : float
        The second segment.

    Returns
    -------
    float
        The distance.
    """
    o1 = _orient(ax, ay, bx, by, cx, cy)
    o2 = _orient(ax, ay, bx, by, dx, dy)
    o3 = _orient(cx, cy, dx, dy, ax, ay)
    o4 = _orient(cx, cy, dx, dy, bx, by)
    if ((o1 > 0.0 and o2 < 0.0) or (o1 < 0.0 and o2 > 0.0)) and (
        (o3 > 0.0 and o4 < 0.0) or (o3 < 0.0 and o4 > 0.0)
    ):
        return 0.0
    d2 = _point_segment_d2(cx, cy, dx, dy, ax, ay, True)
    d2 = min(d2, _point_segment_d2(cx, cy, dx, dy, bx, by, True))
    d2 = min(d2, _point_segment_d2(ax, ay, bx, by, cx, cy, True))
    d2 = min(d2, _point_segment_d2(ax, ay, bx, by, dx, dy, True))
    return float(math.sqrt(d2))


@_inline
def polygon_contains(vertices: NDArray[np.float64], lo: int, hi: int, x: float, y: float) -> bool:
    """Whether ``(x, y)`` lies strictly inside the polygon ``vertices[lo:hi]`` (crossing rule).

    Parameters
    ----------
    vertices : ndarray, shape (V, 2)
        A table of vertices; the polygon is rows ``lo`` to ``hi - 1``.
    lo, hi : int
        Its rows.
    x, y : float
        The point.

    Returns
    -------
    bool
        True inside (a point on the boundary may count either way; its distance is 0).
    """
    inside = False
    j = hi - 1
    for i in range(lo, hi):
        xi = vertices[i, 0]
        yi = vertices[i, 1]
        xj = vertices[j, 0]
        yj = vertices[j, 1]
        if (yi > y) != (yj > y):
            xc = xi + (y - yi) * (xj - xi) / (yj - yi)
            if x < xc:
                inside = not inside
        j = i
    return inside


@_inline
def polygon_boundary_offset(
    vertices: NDArray[np.float64], lo: int, hi: int, x: float, y: float
) -> tuple[float, float]:
    """``(x, y)`` minus its nearest point of the polygon's boundary (compiled scalar).

    The edges are visited in order and the first nearest one wins a tie, so the answer is
    deterministic. Its length is the distance to the boundary.

    Parameters
    ----------
    vertices : ndarray, shape (V, 2)
        A table of vertices; the polygon is rows ``lo`` to ``hi - 1``.
    lo, hi : int
        Its rows (at least 3).
    x, y : float
        The point.

    Returns
    -------
    tuple of float
        ``(rx, ry)``, pointing from the boundary to the point.
    """
    best = math.inf
    rx = 0.0
    ry = 0.0
    j = hi - 1
    for i in range(lo, hi):
        ox, oy = _segment_offset(
            vertices[j, 0], vertices[j, 1], vertices[i, 0], vertices[i, 1], x, y
        )
        d2 = ox * ox + oy * oy
        if d2 < best:
            best = d2
            rx = ox
            ry = oy
        j = i
    return rx, ry


@_jit
def polygon_distance(vertices: NDArray[np.float64], x: float, y: float) -> float:
    """Distance from ``(x, y)`` to the boundary of a polygon ``vertices`` ``(n, 2)``.

    Compiled; the same code as the repulsion and the clearance use.

    Parameters
    ----------
    vertices : ndarray, shape (n, 2)
        The polygon.
    x, y : float
        The point.

    Returns
    -------
    float
        The distance to the nearest boundary point (inside or outside).

    Examples
    --------
    >>> import numpy as np
    >>> square = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    >>> float(polygon_distance(square, 3.0, 1.0)), float(polygon_distance(square, 1.0, 0.5))
    (1.0, 0.5)
    """
    rx, ry = polygon_boundary_offset(vertices, 0, vertices.shape[0], x, y)
    return float(math.sqrt(rx * rx + ry * ry))


#: A segment computed nearer a polygon than this many units of rounding of its coordinates
#: touches it: rounding cannot tell a touch from a miss there (a step through a vertex, along
#: an edge), and a touch is a collision.
_TOUCH_ULPS = 64.0


@_inline
def segment_polygon_distance(
    vertices: NDArray[np.float64],
    lo: int,
    hi: int,
    ax: float,
    ay: float,
    bx: float,
    by: float,
) -> float:
    """Least distance from the segment ``a``–``b`` to the polygon ``vertices[lo:hi]``.

    Zero when the segment touches the closed polygon: it crosses or touches the boundary
    (through a vertex or along an edge included), or starts or ends inside. A distance within
    rounding of zero (:data:`_TOUCH_ULPS` units of rounding of the largest coordinate) is
    taken as a touch, since the rounded orientation of a point on the segment has either
    sign; a nearer miss than that is reported as a touch, never a touch as a miss.

    Parameters
    ----------
    vertices : ndarray, shape (V, 2)
        A table of vertices; the polygon is rows ``lo`` to ``hi - 1``.
    lo, hi : int
        Its rows.
    ax, ay, bx, by : float
        The segment.

    Returns
    -------
    float
        The distance (0 on contact or inside).
    """
    if polygon_contains(vertices, lo, hi, ax, ay) or polygon_contains(vertices, lo, hi, bx, by):
        return 0.0
    best = math.inf
    scale = max(abs(ax), abs(ay), abs(bx), abs(by))
    j = hi - 1
    for i in range(lo, hi):
        d = segment_segment_distance(
            ax, ay, bx, by, vertices[j, 0], vertices[j, 1], vertices[i, 0], vertices[i, 1]
        )
        best = min(best, d)
        scale = max(scale, abs(vertices[i, 0]), abs(vertices[i, 1]))
        j = i
    if best <= _TOUCH_ULPS * _EPS * (1.0 + scale):
        return 0.0
    return best
