"""The force of the time loop at any point: a robot placed anywhere while its team stands still.

What :func:`apfnav.laws.total_force` and the field figures evaluate: the very compiled
composition of one robot's force in :func:`apfnav.physics.kernel.run` (``_force_on`` of
:mod:`apfnav.physics.force`), over many points of one snapshot, with the obstacle layout built
once per call.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401
from apfnav.physics.escape import PLACE
from apfnav.physics.force import _force_on
from apfnav.physics.grid import obstacle_layout
from apfnav.physics.kernel import _fresh_state, _reach
from apfnav.physics.laws import _lit
from apfnav.physics.structs import Obstacles

__all__ = ["field_forces"]

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")

Table = NDArray[Any]  # a structured array of apfnav.physics.structs


@_jit
def field_forces(
    i: int,
    k: int,
    positions: NDArray[np.floating],
    heading: NDArray[np.floating],
    points: NDArray[np.floating],
    robots: Table,
    obstacles: Obstacles,
    scalars: Table,
    out: NDArray[np.floating],
) -> None:
    """Total force on robot ``i`` at step ``k`` with ``i`` placed at each of ``points``.

    The team stands at ``positions`` with ``heading`` (the frames of followers' offsets);
    moving discs are where they are at step ``k``. The force is that of the time loop's own
    composition (the same compiled code as one robot's force in :func:`run`), with a fresh
    method state: no escape under way, a guide route aimed at from its start. Compiled.

    Parameters
    ----------
    i, k : int
        The robot and the step (``0 <= k``; movers' tracks must have row ``k``).
    positions : ndarray, shape (R, 2)
        The snapshot; its type is the precision of the evaluation.
    heading : ndarray, shape (R,)
        Every robot's heading (radians).
    points : ndarray, shape (P, 2)
        Where robot ``i`` is placed in turn (its row of ``positions`` is not read).
    robots, obstacles, scalars
        As in :func:`run` (the robots' ``start`` is not read).
    out : ndarray, shape (P, 2)
        Written: the force at each point.

    Returns
    -------
    None
        The forces are written into ``out``.
    """
    s = scalars[0]  # the scenario's record
    n_robots = positions.shape[0]
    work, cells, grid = obstacle_layout(
        obstacles.discs, _reach(robots, s, positions), _lit(0.0, positions)
    )
    snapshot = np.empty((k + 1, n_robots, 2), dtype=positions.dtype)  # row k is read
    h = np.empty((k + 1, n_robots), dtype=positions.dtype)
    for r in range(n_robots):
        snapshot[k, r, 0] = positions[r, 0]
        snapshot[k, r, 1] = positions[r, 1]
        h[k, r] = heading[r]
    state = _fresh_state(n_robots)
    for p in range(points.shape[0]):
        snapshot[k, i, 0] = points[p, 0]
        snapshot[k, i, 1] = points[p, 1]
        state[i, PLACE] = -1.0  # every point aims at the route afresh
        fx, fy = _force_on(i, k, snapshot, h, robots, obstacles, state, work, cells, grid, s)
        out[p, 0] = fx
        out[p, 1] = fy
