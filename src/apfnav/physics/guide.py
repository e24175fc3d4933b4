"""Tracking a guide route in the compiled loop (``guide = "grid"``, beyond the paper).

The route (way points ``path``, shape ``(P, 2)``, start first, goal last) is computed once per
run by :mod:`apfnav.engine.guide`. Each step, the leader's attraction aims at a look-ahead
point on it instead of at the goal:

1. the robot's place on the route is the way point nearest to it among the next
   :data:`SEARCH` way points from its place at the previous step (it never moves back, so a
   route that doubles back on itself is followed in order);
2. the aim is the point ``lookahead`` further along the route from there (the goal once the
   route ends within it).

Only the aim changes: the attraction's law (eq 1), the repulsion and the goal test are the
paper's.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["SEARCH", "aim"]

#: Way points searched ahead of the robot's place on the route, each step.
SEARCH = 64

_inline = numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")


@_inline
def _place(qx: float, qy: float, path: NDArray[np.float64], last: int) -> int:
    # the way point nearest to (qx, qy) among path[last : last + SEARCH]
    best = last
    best_d2 = math.inf
    end = min(path.shape[0], last + SEARCH)
    for p in range(last, end):
        dx = path[p, 0] - qx
        dy = path[p, 1] - qy
        d2 = dx * dx + dy * dy
        if d2 < best_d2:
            best_d2 = d2
            best = p
    return best


@_inline
def _aim_from(path: NDArray[np.float64], place: int, lookahead: float) -> tuple[float, float]:
    # the point `lookahead` along the route from way point `place`
    left = lookahead
    for p in range(place, path.shape[0] - 1):
        ex = path[p + 1, 0] - path[p, 0]
        ey = path[p + 1, 1] - path[p, 1]
        n = math.sqrt(ex * ex + ey * ey)
        if n >= left and n > 0.0:
            t = left / n
            return path[p, 0] + t * ex, path[p, 1] + t * ey
        left -= n
    return path[-1, 0], path[-1, 1]


@numba.njit(cache=True, nogil=True, error_model="numpy")
def aim(
    qx: float, qy: float, path: NDArray[np.float64], last: int, lookahead: float
) -> tuple[float, float, int]:
    """The aim of a robot at ``(qx, qy)`` on a route, and its new place (compiled).

    Parameters
    ----------
    qx, qy : float
        The robot.
    path : ndarray, shape (P, 2)
        The route, ``P >= 1``.
    last : int
        The robot's place at the previous step (0 at the start).
    lookahead : float
        Look-ahead distance along the route.

    Returns
    -------
    tuple
        ``(ax, ay, place)``: the aim and the robot's place on the route.

    Examples
    --------
    >>> path = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0]])
    >>> aim(0.9, 0.1, path, 0, 1.5)
    (2.0, 0.5, 1)
    """
    place = _place(qx, qy, path, last)
    ax, ay = _aim_from(path, place, lookahead)
    return ax, ay, place
