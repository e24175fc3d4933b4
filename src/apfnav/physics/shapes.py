"""Obstacles beyond the paper's discs: polygons and moving discs, their forces and clearances.

Two kinds of obstacle, each a table of its own beside the static discs:

* **polygons**: a :data:`POLYGON` row per polygon, ``first`` and ``count`` of its vertices in
  a vertex table ``(V, 2)`` (counter-clockwise, as the scenario model normalises them). The
  force laws see it through :func:`apfnav.physics.polygons.polygon_source` (its nearest
  boundary point), summed in :mod:`apfnav.physics.force`; the clearance of a path segment is its
  distance to the polygon (:func:`apfnav.physics.geometry.segment_polygon_distance`).
* **moving discs**: a :data:`MOVER` row per disc (its ``radius``), and a track table
  ``(n_movers * (N + 1), 2)``: mover ``m``'s centre at position ``k`` is row
  ``m * (N + 1) + k``, computed once per run from the scenario (:meth:`Obstacle.track
  <apfnav.world.model.Obstacle.track>`). At step ``k`` every robot sees every mover at row
  ``k``: the same snapshot rule as for robots. The clearance of a step is checked on the
  *relative* motion of robot and mover over it, so a mover that crosses the robot's path
  between two samples is caught: the robot moves linearly over the step, the mover linearly
  between its waypoints, the step split at every waypoint inside it (a ``bends`` table,
  :data:`apfnav.physics.structs.BEND`).

A unicycle robot moves along arcs; its clearance is the chord's minus the arc's bulge
(:func:`apfnav.physics.unicycle.arc_bulge`), a conservative bound.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from apfnav.physics.geometry import segment_pair_distance, segment_polygon_distance
from apfnav.physics.structs import MOVER, POLYGON

__all__ = ["MOVER", "POLYGON", "mover_clearance", "polygon_clearance"]

_inline = numba.njit(cache=True, nogil=True, error_model="numpy", _nrt=False, inline="always")

Table = NDArray[Any]


@_inline
def polygon_clearance(
    trajectory: NDArray[np.float64],
    k: int,
    i: int,
    polygons: Table,
    vertices: NDArray[np.float64],
    p: int,
) -> float:
    """Distance of robot ``i``'s step ``k`` (position ``k`` to ``k + 1``) from polygon ``p``.

    Parameters
    ----------
    trajectory : ndarray, shape (N + 1, R, 2)
        Positions.
    k, i : int
        The step and the robot.
    polygons, vertices
        The polygon tables.
    p : int
        The polygon.

    Returns
    -------
    float
        The least distance from the segment to the polygon (0 on contact or inside).
    """
    lo = polygons[p].first
    return float(
        segment_polygon_distance(
            vertices,
            lo,
            lo + polygons[p].count,
            trajectory[k, i, 0],
            trajectory[k, i, 1],
            trajectory[k + 1, i, 0],
            trajectory[k + 1, i, 1],
        )
    )


@_inline
def _first_bend(bends: Table, row: int) -> int:
    # the first bend of track row `row` or after it (bends are in increasing row)
    lo = 0
    hi = bends.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if bends[mid].row < row:
            lo = mid + 1
        else:
            hi = mid
    return lo


@_inline
def mover_clearance(
    trajectory: NDArray[np.float64],
    k: int,
    i: int,
    movers: Table,
    tracks: NDArray[np.float64],
    bends: Table,
    m: int,
) -> float:
    """Least distance between robot ``i`` and mover ``m``'s boundary over step ``k``.

    The robot moves linearly over the step; the mover linearly from one waypoint to the next,
    so the step is split at each of the mover's waypoints inside it (its ``bends``) and the
    relative motion checked piece by piece.

    Parameters
    ----------
    trajectory : ndarray, shape (N + 1, R, 2)
        Positions.
    k, i : int
        The step and the robot.
    movers, tracks, bends
        The mover tables (:class:`apfnav.physics.structs.Obstacles`).
    m : int
        The mover.

    Returns
    -------
    float
        The least distance to the disc's boundary during the step (negative inside).
    """
    stride = tracks.shape[0] // movers.shape[0]
    row = m * stride + k
    ax = trajectory[k, i, 0]
    ay = trajectory[k, i, 1]
    bx = trajectory[k + 1, i, 0]
    by = trajectory[k + 1, i, 1]
    # the piece's start: the robot's and the mover's positions
    rx = ax
    ry = ay
    px = tracks[row, 0]
    py = tracks[row, 1]
    best = math.inf
    b = _first_bend(bends, row) if bends.shape[0] else 0
    while b < bends.shape[0] and bends[b].row == row:
        s = bends[b].fraction
        sx = ax + s * (bx - ax)
        sy = ay + s * (by - ay)
        qx = bends[b].point[0]
        qy = bends[b].point[1]
        best = min(best, segment_pair_distance(rx, ry, sx, sy, px, py, qx, qy))
        rx, ry, px, py = sx, sy, qx, qy
        b += 1
    d = segment_pair_distance(rx, ry, bx, by, px, py, tracks[row + 1, 0], tracks[row + 1, 1])
    return float(min(best, d) - movers[m].radius)
