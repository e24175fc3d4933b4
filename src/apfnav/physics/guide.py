"""Tracking a guide route in the compiled loop (``guide = "grid"``, beyond the paper).

The route (a table of way points, :data:`apfnav.physics.structs.WAYPOINT`, start first, goal
last) is computed once per run by :mod:`apfnav.engine.grid_route`. Each step, the leader's
attraction aims at a look-ahead point on it instead of at the goal:

1. the robot's place on the route is the way point nearest to it among the next
   :data:`SEARCH` way points from its place at the previous step (it never moves back, so a
   route that doubles back on itself is followed in order); without a previous place (a
   single step, place ``-1``) among all of them;
2. the aim is the point ``lookahead`` further along the route from there (the goal once the
   route ends within it).

Only the aim changes: the attraction's law (eq 1), the repulsion and the goal test are the
paper's.
"""

from __future__ import annotations

import math
from typing import Any

import numba
from numpy.typing import NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401

__all__ = ["SEARCH", "aim"]

#: Way points searched ahead of the robot's place on the route, each step.
SEARCH = 64

_inline = numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")


@_inline
def _place(qx: float, qy: float, route: NDArray[Any], last: int) -> int:
    # the way point nearest to (qx, qy) among route[last : last + SEARCH] (all if last < 0)
    first = max(last, 0)
    end = route.shape[0] if last < 0 else min(route.shape[0], last + SEARCH)
    best = first
    best_d2 = math.inf
    for p in range(first, end):
        dx = route[p].point[0] - qx
        dy = route[p].point[1] - qy
        d2 = dx * dx + dy * dy
        if d2 < best_d2:
            best_d2 = d2
            best = p
    return best


@_inline
def _aim_from(route: NDArray[Any], place: int, lookahead: float) -> tuple[float, float]:
    # the point `lookahead` along the route from way point `place`
    left = lookahead
    for p in range(place, route.shape[0] - 1):
        ax = route[p].point[0]
        ay = route[p].point[1]
        ex = route[p + 1].point[0] - ax
        ey = route[p + 1].point[1] - ay
        n = math.sqrt(ex * ex + ey * ey)
        if n >= left and n > 0.0:
            t = left / n
            return ax + t * ex, ay + t * ey
        left -= n
    return route[route.shape[0] - 1].point[0], route[route.shape[0] - 1].point[1]


@_inline
def _aim(
    qx: float, qy: float, route: NDArray[Any], last: int, lookahead: float
) -> tuple[float, float, int]:
    place = _place(qx, qy, route, last)
    ax, ay = _aim_from(route, place, lookahead)
    return ax, ay, place


@numba.njit(cache=True, nogil=True, error_model="numpy")
def aim(
    qx: float, qy: float, route: NDArray[Any], last: int, lookahead: float
) -> tuple[float, float, int]:
    """The aim of a robot at ``(qx, qy)`` on a route, and its new place (compiled).

    Parameters
    ----------
    qx, qy : float
        The robot.
    route : ndarray of WAYPOINT, shape (P,)
        The route, ``P >= 1``.
    last : int
        The robot's place at the previous step (0 at the start; -1: none, search all).
    lookahead : float
        Look-ahead distance along the route.

    Returns
    -------
    tuple
        ``(ax, ay, place)``: the aim and the robot's place on the route.

    Examples
    --------
    >>> from apfnav.physics.structs import WAYPOINT, table
    >>> route = table(WAYPOINT, 4, point=[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0]])
    >>> aim(0.9, 0.1, route, 0, 1.5)
    (2.0, 0.5, 1)
    """
    ax, ay, place = _aim(qx, qy, route, last, lookahead)
    return ax, ay, place
