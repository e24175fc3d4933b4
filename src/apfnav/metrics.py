"""Metrics of a run, computed from its trajectory (section 4 of the interpretation).

Compiled with Numba so that the batch engine evaluates exactly the same code as a single run.
Clearances are computed on every *segment* between two consecutive positions, not only at
the sampled points: a step that jumps over an obstacle is caught.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = [
    "METRIC_NAMES",
    "compute",
    "point_segment_distance",
    "segment_pair_distance",
]

#: Columns of the per-robot metrics table returned by :func:`compute`.
METRIC_NAMES = (
    "reached_at",  # first iteration within tolerance of the target (-1: never)
    "at_target",  # 1 if within tolerance at the last iteration
    "min_clearance",  # least (distance to an obstacle's boundary - d_s) over all segments
    "first_violation",  # first iteration whose segment has clearance <= 0 (-1: none)
    "violated_obstacle",  # index of that obstacle (-1: none; -2 - r: robot r)
    "path_length",  # sum of segment lengths
    "final_distance",  # distance to the target at the last position
    "stalled_at",  # start of the final stall (-1: not stalled at the end)
    "min_robot_distance",  # least distance to the robot followed / followers (inf: none)
)
_COL = {name: i for i, name in enumerate(METRIC_NAMES)}

_jit = numba.njit(cache=True, nogil=True)


@numba.njit(cache=True, nogil=True, inline="always")
def point_segment_distance(
    ax: float, ay: float, bx: float, by: float, cx: float, cy: float
) -> float:
    """Least distance from point ``c`` to the segment ``a``–``b`` (compiled scalar)."""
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
    dx = wx - t * ex
    dy = wy - t * ey
    return float(math.sqrt(dx * dx + dy * dy))


@numba.njit(cache=True, nogil=True, inline="always")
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
    """Least distance between two robots moving at the same time along ``a0→a1``, ``b0→b1``.

    Both move linearly over the same step, so their difference moves along the segment
    ``(a0 - b0) → (a1 - b1)``; the answer is that segment's distance to the origin.
    """
    return float(point_segment_distance(a0x - b0x, a0y - b0y, a1x - b1x, a1y - b1y, 0.0, 0.0))


@_jit
def compute(
    trajectory: NDArray[np.float64],
    target: NDArray[np.int64],
    min_distance: NDArray[np.float64],
    obstacles: NDArray[np.float64],
    radius: NDArray[np.float64],
    params: NDArray[np.float64],
    stall_window: int,
    stall_threshold: float,
    out: NDArray[np.float64],
) -> None:
    """Fill ``out`` ``(R, len(METRIC_NAMES))`` with the metrics of one trajectory.

    ``trajectory`` is ``(N + 1, R, 2)``; the other arguments are those of
    :func:`apfnav.kernel.run`. The target of the leader is the goal (tolerance
    ``params[2]``); the target of a follower is the robot it follows, and it is "at target"
    when within ``min_distance`` of it.
    """
    n1 = trajectory.shape[0]
    n_robots = trajectory.shape[1]
    d_s = params[4]
    tol = params[2]
    for i in range(n_robots):
        j = target[i]
        reached_at = -1
        path = 0.0
        min_clear = math.inf
        first_violation = -1
        violated = -1
        min_robot = math.inf
        for k in range(n1):
            x = trajectory[k, i, 0]
            y = trajectory[k, i, 1]
            if j < 0:
                dist = math.hypot(params[0] - x, params[1] - y)
                ok = dist <= tol
            else:
                dist = math.hypot(trajectory[k, j, 0] - x, trajectory[k, j, 1] - y)
                ok = dist <= min_distance[i]
            if ok and reached_at < 0:
                reached_at = k
            if k + 1 == n1:
                out[i, 1] = 1.0 if ok else 0.0
                out[i, 6] = dist
                if n1 == 1:
                    c = math.inf
                    for m in range(obstacles.shape[0]):
                        c = min(
                            c,
                            math.hypot(x - obstacles[m, 0], y - obstacles[m, 1]) - radius[m] - d_s,
                        )
                    min_clear = c
                break
            x1 = trajectory[k + 1, i, 0]
            y1 = trajectory[k + 1, i, 1]
            path += math.hypot(x1 - x, y1 - y)
            for m in range(obstacles.shape[0]):
                c = (
                    point_segment_distance(x, y, x1, y1, obstacles[m, 0], obstacles[m, 1])
                    - radius[m]
                    - d_s
                )
                if c < min_clear:
                    min_clear = c
                if c <= 0.0 and first_violation < 0:
                    first_violation = k
                    violated = m
            for r in range(n_robots):
                if r == i or not (r == j or target[r] == i or (j < 0 and r != i)):
                    continue
                c = segment_pair_distance(
                    x,
                    y,
                    x1,
                    y1,
                    trajectory[k, r, 0],
                    trajectory[k, r, 1],
                    trajectory[k + 1, r, 0],
                    trajectory[k + 1, r, 1],
                )
                if c < min_robot:
                    min_robot = c
                if c <= d_s and first_violation < 0:
                    first_violation = k
                    violated = -2 - r
        # stall: the final window's displacement below the threshold, not at the target
        stalled_at = -1
        if out[i, 1] == 0.0 and n1 > stall_window:
            k = n1 - 1
            while k - stall_window >= 0:
                moved = 0.0
                for q in range(k - stall_window, k):
                    moved += math.hypot(
                        trajectory[q + 1, i, 0] - trajectory[q, i, 0],
                        trajectory[q + 1, i, 1] - trajectory[q, i, 1],
                    )
                if moved >= stall_threshold:
                    break
                stalled_at = k - stall_window
                k -= 1
        out[i, 0] = reached_at
        out[i, 2] = min_clear
        out[i, 3] = first_violation
        out[i, 4] = violated
        out[i, 5] = path
        out[i, 7] = stalled_at
        out[i, 8] = min_robot


def column(name: str) -> int:
    """Index of a metric in :data:`METRIC_NAMES`.

    Parameters
    ----------
    name : str
        Metric name.

    Returns
    -------
    int
        Its column.

    Examples
    --------
    >>> column("min_clearance")
    2
    """
    return _COL[name]
