"""Formations (beyond the paper): a follower's target point in the frame of the robot it follows.

A follower with ``offset = (forward, left)`` aims at the point ``forward`` ahead of and
``left`` to the left of the robot it follows, in that robot's frame: its heading ``θ`` (a
unicycle's pose, or a holonomic robot's direction of travel, see
:mod:`apfnav.physics.kernel`). The paper's follower has offset ``(0, 0)``: the robot itself,
and then the point is exactly that robot's position.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numba.extending
import numpy as np
from numpy.typing import NDArray

__all__ = ["formation_error", "headings_or_initial", "offset_point"]

_inline = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
_jit = numba.njit(cache=True, nogil=True, error_model="numpy")


@_inline
def offset_point(
    x: float, y: float, theta: float, forward: float, left: float
) -> tuple[float, float]:
    """The point ``forward`` ahead and ``left`` to the left of a robot at ``(x, y)``, heading ``θ``.

    Parameters
    ----------
    x, y, theta : float
        The robot's position and heading.
    forward, left : float
        The offset in its frame.

    Returns
    -------
    tuple of float
        The point; exactly ``(x, y)`` for a zero offset.
    """
    if forward == 0.0 and left == 0.0:
        return x, y
    c = math.cos(theta)
    s = math.sin(theta)
    return x + forward * c - left * s, y + forward * s + left * c


@_jit
def formation_error(
    trajectory: NDArray[np.float64],
    heading: NDArray[np.float64],
    target: NDArray[np.int64],
    offset: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:
    """Each follower's distance to its offset point, at every position (compiled).

    Parameters
    ----------
    trajectory : ndarray, shape (N + 1, R, 2)
        Positions.
    heading : ndarray, shape (N + 1, R)
        The frame heading of every robot at every position.
    target : ndarray of int64, shape (R,)
        The robot each one follows (``-1``: the leader).
    offset : ndarray, shape (R, 2)
        ``(forward, left)`` per robot.
    out : ndarray, shape (N + 1, R)
        Written: the distance (0 for the leader).

    Returns
    -------
    None
        The errors are written into ``out``.
    """
    for k in range(trajectory.shape[0]):
        for i in range(trajectory.shape[1]):
            j = target[i]
            if j < 0:
                out[k, i] = 0.0
                continue
            px, py = offset_point(
                trajectory[k, j, 0],
                trajectory[k, j, 1],
                heading[k, j],
                offset[i, 0],
                offset[i, 1],
            )
            out[k, i] = math.hypot(trajectory[k, i, 0] - px, trajectory[k, i, 1] - py)


def headings_or_initial(
    heading: NDArray[np.floating] | None, robots: Any, positions: int, like: NDArray[np.floating]
) -> NDArray[np.floating]:
    """``heading`` itself, or (``None``) every robot's initial heading at every position.

    Compiled code calls it so that ``heading`` may be left out: a run or a measure of holonomic
    robots without offsets never reads anything but the initial headings.

    Parameters
    ----------
    heading : ndarray, shape (positions, R), or None
        The headings.
    robots : ndarray of ROBOT
        The team (its ``heading`` field).
    positions : int
        Number of positions.
    like : ndarray
        An array of the precision wanted.

    Returns
    -------
    ndarray, shape (positions, R)
        The headings.
    """
    if heading is not None:
        return heading
    out = np.empty((positions, robots.shape[0]), dtype=like.dtype)
    for k in range(positions):
        for r in range(robots.shape[0]):
            out[k, r] = robots[r].heading
    return out


@numba.extending.overload(headings_or_initial, inline="always")
def _headings_overload(heading: Any, robots: Any, positions: Any, like: Any) -> Any:
    if isinstance(heading, numba.types.NoneType | numba.types.Omitted):

        def initial(heading: Any, robots: Any, positions: Any, like: Any) -> Any:
            out = np.empty((positions, robots.shape[0]), dtype=like.dtype)
            for k in range(positions):
                for r in range(robots.shape[0]):
                    out[k, r] = robots[r].heading
            return out

        return initial

    def given(heading: Any, robots: Any, positions: Any, like: Any) -> Any:
        return heading

    return given
