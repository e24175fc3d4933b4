"""The repulsion of a polygon obstacle (beyond the paper: its obstacles are points).

The paper's laws (eqs 6, 7, 10, 11) take the distance ``d`` and the direction ``d_o`` from an
obstacle to the robot. For a polygon both come from the nearest point ``p`` of its boundary
(:func:`apfnav.physics.geometry.polygon_boundary_offset`): ``d = |q - p|`` and
``d_o = unit(q - p)``, and the perpendicular force rotates that direction exactly as for a
disc. The law is the disc law of :mod:`apfnav.physics.laws` applied to ``q - p`` with
radius 0, so nothing of the physics is written twice.

Inside a polygon (a collision) the direction is reversed, toward the nearest boundary point,
and ``d = 0``: the largest push ``k_r / eps**2``, outward.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from apfnav.physics.geometry import polygon_boundary_offset, polygon_contains
from apfnav.physics.laws import _lit, _obstacle_force_xy, side_code

__all__ = ["polygon_force", "polygon_source"]

_inline = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
_jit = numba.njit(cache=True, nogil=True, error_model="numpy")


@_inline
def polygon_source(
    vertices: NDArray[np.floating], lo: int, hi: int, qx: float, qy: float, size: float
) -> tuple[float, float, float]:
    """A polygon as the force laws see it: the offset from its nearest point, and a radius.

    The offset ``(rx, ry)`` points from the nearest boundary point of ``vertices[lo:hi]`` to
    the robot at ``(qx, qy)``; the radius is the robot's ``size``, so the laws' ``d`` is the
    gap between the robot's disc and the boundary. Inside the polygon (a collision) the
    offset is reversed, toward the nearest boundary point, and the radius is its length:
    ``d = 0`` exactly, the largest push. Every per-obstacle option (side, gate, goal scaling,
    each law) takes a polygon through this (compiled scalar).

    Parameters
    ----------
    vertices : ndarray, shape (V, 2)
        A table of vertices; the polygon is rows ``lo`` to ``hi - 1``, counter-clockwise.
    lo, hi : int
        Its rows.
    qx, qy : float
        The robot.
    size : float
        The robot's radius (0: a point).

    Returns
    -------
    tuple of float
        ``(rx, ry, radius)``.
    """
    rx, ry = polygon_boundary_offset(vertices, lo, hi, qx, qy)
    radius = _lit(size, qx)
    if polygon_contains(vertices, lo, hi, qx, qy):
        rx = -rx
        ry = -ry
        radius = math.sqrt(rx * rx + ry * ry)  # the law's own c: d = c - radius = 0 exactly
    return rx, ry, radius


@_inline
def _polygon_force_xy(
    vertices: NDArray[np.floating],
    lo: int,
    hi: int,
    qx: float,
    qy: float,
    k_r: float,
    safety_distance: float,
    epsilon: float,
    influence_radius: float,
    side: int,
    size: float = 0.0,
) -> tuple[float, float]:
    # F_r + F_p of the polygon vertices[lo:hi] on a robot at (qx, qy) whose disc has radius
    # `size` (beyond the paper; 0: a point): the boundary is `size` nearer
    rx, ry, radius = polygon_source(vertices, lo, hi, qx, qy, size)
    fx, fy = _obstacle_force_xy(
        rx, ry, radius, k_r, safety_distance, epsilon, influence_radius, side
    )
    return fx, fy


@_jit
def _polygon_force_rows(
    q: NDArray[np.float64],
    vertices: NDArray[np.float64],
    k_r: float,
    safety_distance: float,
    epsilon: float,
    influence_radius: float,
    side: int,
    out: NDArray[np.float64],
) -> None:
    n = vertices.shape[0]
    for i in range(q.shape[0]):
        fx, fy = _polygon_force_xy(
            vertices, 0, n, q[i, 0], q[i, 1], k_r, safety_distance, epsilon, influence_radius, side
        )
        out[i, 0] = fx
        out[i, 1] = fy


def polygon_force(
    q: ArrayLike,
    vertices: ArrayLike,
    *,
    k_r: float = 100.0,
    side: str | None = None,
    safety_distance: float = 0.0,
    epsilon: float = 1e-3,
    influence_radius: float = math.inf,
) -> NDArray[np.float64]:
    """Force of one polygon obstacle on robots at ``q``: ``F_r + F_p`` from its boundary.

    Beyond the paper (its obstacles are points). ``d`` is the distance to the nearest point
    of the boundary and ``d_o`` the direction from that point to the robot; otherwise as
    :func:`apfnav.physics.laws.obstacle_force`.

    Parameters
    ----------
    q : array_like, shape (..., 2)
        Robot positions.
    vertices : array_like, shape (n, 2)
        The polygon, counter-clockwise, ``n >= 3`` (as the scenario model normalises it).
    k_r, side, safety_distance, epsilon, influence_radius
        As in :func:`apfnav.physics.laws.obstacle_force`.

    Returns
    -------
    ndarray, shape (..., 2)
        The force. Inside the polygon it points to the nearest boundary point with the
        largest magnitude ``k_r / eps**2``; on the boundary it is zero (``unit(0) = 0``).

    Examples
    --------
    A unit square, the robot 1 to its right: pushed along +x with ``k_r / (1 + eps)^2``.

    >>> square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    >>> polygon_force([2.0, 0.5], square, k_r=1.0, epsilon=0.0)
    array([1., 0.])
    >>> polygon_force([2.0, 0.5], square, k_r=1.0, epsilon=0.0, side="right")
    array([1., 1.])
    """
    points = np.asarray(q, dtype=np.float64)
    poly = np.ascontiguousarray(vertices, dtype=np.float64)
    if poly.ndim != 2 or poly.shape[0] < 3 or poly.shape[1] != 2:
        raise ValueError("vertices must have shape (n, 2) with n >= 3")
    flat = np.ascontiguousarray(points.reshape(-1, 2))
    out = np.empty_like(flat)
    _polygon_force_rows(
        flat,
        poly,
        float(k_r),
        float(safety_distance),
        float(epsilon),
        float(influence_radius),
        side_code(side),
        out,
    )
    return out.reshape(points.shape)
