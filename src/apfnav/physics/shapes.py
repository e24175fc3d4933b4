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
  *relative* motion of robot and mover over it (both move linearly between samples), so a
  mover that crosses the robot's path between two samples is caught.

A unicycle robot moves along arcs; its clearance is the chord's minus the arc's bulge
(:func:`apfnav.physics.unicycle.arc_bulge`), a conservative bound.
"""

from __future__ import annotations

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
def mover_clearance(
    trajectory: NDArray[np.float64],
    k: int,
    i: int,
    movers: Table,
    tracks: NDArray[np.float64],
    m: int,
) -> float:
    """Least distance between robot ``i`` and mover ``m``'s boundary over step ``k``.

    Both move linearly between their samples; the check is on the relative motion.

    Parameters
    ----------
    trajectory : ndarray, shape (N + 1, R, 2)
        Positions.
    k, i : int
        The step and the robot.
    movers, tracks
        The mover tables.
    m : int
        The mover.

    Returns
    -------
    float
        The least distance to the disc's boundary during the step (negative inside).
    """
    stride = tracks.shape[0] // movers.shape[0]
    row = m * stride + k
    return float(
        segment_pair_distance(
            trajectory[k, i, 0],
            trajectory[k, i, 1],
            trajectory[k + 1, i, 0],
            trajectory[k + 1, i, 1],
            tracks[row, 0],
            tracks[row, 1],
            tracks[row + 1, 0],
            tracks[row + 1, 1],
        )
        - movers[m].radius
    )
