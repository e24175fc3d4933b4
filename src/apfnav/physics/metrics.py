"""Metrics of a run, computed from its trajectory (section 4 of the interpretation).

Compiled with Numba so that the batch engine evaluates exactly the same code as a single run.

Collisions are checked on every *segment* between two consecutive positions, not only at the
sampled points, so a step that jumps over an obstacle is caught:

* against every obstacle's disc of radius ``radius + r + d_s``, with ``r`` the robot's own
  radius (0 for the paper's point robots; clearance ``distance(segment, centre) - radius -
  r - d_s <= 0`` is a violation);
* between robots that interact (the leader and every follower, a follower and the robot it
  follows), both moving at the same time along their segments (least distance between their
  discs ``<= d_s`` is a violation).

A *violation episode* is a maximal run of consecutive violating segments against the same
obstacle or robot; each episode is reported with its first segment ``k`` (the step from
position ``k`` to position ``k + 1``).

A robot is *stalled* at position ``k`` (window ``W``, threshold ``T``) when either

* **standstill**: it moved less than ``T`` in total over the last ``W`` steps and is not at
  its target (the goal for the leader, within ``min_distance`` of the robot followed for a
  follower), or
* **oscillation** (the two-point oscillation of Lee, Nam & Hong, 2010, generalised to short
  cycles): it moved at least ``T`` over the last ``W`` steps, yet for some period
  ``2 <= p <= P`` every one of its last ``W + 1`` positions lies within ``tolerance`` of the
  position ``p`` steps before it, or
* **no progress** (beyond the paper; window ``W_p``, threshold ``T_p``, off by default): over
  the last ``W_p`` steps it moved at least ``T_p``, yet the distance to its target shrank by
  less than ``T_p``; a follower counts only while the robot it follows moved less than
  ``T_p`` over the window (chasing a moving robot at a constant distance is not a stall).
  A steady approach, however slow, is never taken for it: its progress equals its path.

Defaults: :data:`STALL_WINDOW`, :data:`STALL_THRESHOLD`, :data:`OSCILLATION_PERIOD`,
:data:`OSCILLATION_TOLERANCE`. With ``tolerance < 2 T / W`` (the defaults) a robot drifting
along a straight line is never taken for an oscillating one.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401
from apfnav.physics.clearance import disc_index, scan
from apfnav.physics.formation import headings_or_initial
from apfnav.physics.geometry import point_segment_distance, segment_pair_distance
from apfnav.physics.schema import (
    METRIC_NAMES,
    OSCILLATION_PERIOD,
    OSCILLATION_TOLERANCE,
    PROGRESS_THRESHOLD,
    PROGRESS_WINDOW,
    STALL_KINDS,
    STALL_THRESHOLD,
    STALL_WINDOW,
    column,
)
from apfnav.physics.stall import (
    reaches,
    stall_kind,
    stall_onset,
    stall_state,
    target_distance,
    team_settled,
)
from apfnav.physics.structs import Obstacles

__all__ = [
    "METRIC_NAMES",
    "OSCILLATION_PERIOD",
    "OSCILLATION_TOLERANCE",
    "PROGRESS_THRESHOLD",
    "PROGRESS_WINDOW",
    "STALL_KINDS",
    "STALL_THRESHOLD",
    "STALL_WINDOW",
    "column",
    "compute",
    "point_segment_distance",
    "segment_pair_distance",
    "stall_state",
    "team_settled",
    "violations",
]


_jit = numba.njit(cache=True, nogil=True)

Table = NDArray[Any]  # a structured array of apfnav.physics.structs


@_jit
def violations(
    trajectory: NDArray[np.float64],
    robots: Table,
    obstacles: Obstacles,
    scalars: Table,
    heading: NDArray[np.float64] | None = None,
) -> NDArray[np.int64]:
    """Every violation episode of every robot, as rows ``(robot, segment, what)``.

    Compiled.

    Parameters
    ----------
    trajectory, robots, obstacles, scalars, heading
        As in :func:`compute`.

    Returns
    -------
    ndarray of int64, shape (n, 3)
        One row per episode: the robot, the episode's first segment ``k`` and ``what``, the
        obstacle index or ``-2 - r`` for robot ``r``; ordered by robot, then segment, then
        obstacles before robots.
    """
    s = scalars[0]  # the scenario's record
    n_robots = trajectory.shape[1]
    counts = np.zeros(n_robots, dtype=np.int64)
    none = np.empty((0, 2), dtype=np.int64)
    h = headings_or_initial(heading, robots, trajectory.shape[0], trajectory)
    index = disc_index(obstacles.discs)
    near = np.empty(obstacles.discs.shape[0], dtype=np.int64)
    gaps = np.empty(obstacles.discs.shape[0])
    for i in range(n_robots):
        counts[i], _, _ = scan(trajectory, h, robots, obstacles, s, i, none, index, near, gaps)
    out = np.empty((counts.sum(), 3), dtype=np.int64)
    row = 0
    for i in range(n_robots):
        if counts[i] == 0:
            continue
        events = np.empty((counts[i], 2), dtype=np.int64)
        scan(trajectory, h, robots, obstacles, s, i, events, index, near, gaps)
        for e in range(counts[i]):
            out[row, 0] = i
            out[row, 1] = events[e, 0]
            out[row, 2] = events[e, 1]
            row += 1
    return out


@_jit
def compute(
    trajectory: NDArray[np.float64],
    robots: Table,
    obstacles: Obstacles,
    scalars: Table,
    out: NDArray[np.float64],
    heading: NDArray[np.float64] | None = None,
) -> None:
    """Fill ``out`` with the metrics of one trajectory, a row per robot.

    The target of the leader is the goal (within the scalars' ``tolerance``); the target of a
    follower is the robot it follows, and it is "at target" when within its ``min_distance``
    of it. Clearances are measured against ``radius + safety_distance``. The stall detector
    reads the scalars' ``stall_window``, ``stall_threshold``, ``oscillation_period`` and
    ``oscillation_tolerance`` (see the module docstring). Compiled; safe to call from a
    parallel loop (no Python objects).

    Parameters
    ----------
    trajectory : ndarray of float64, shape (N + 1, R, 2)
        Positions, the start first, ``N >= 1``.
    robots, obstacles, scalars
        As in :func:`apfnav.physics.kernel.run`.
    out : ndarray of float64, shape (R, len(METRIC_NAMES))
        Written: the metrics, columns :data:`METRIC_NAMES`.
    heading : ndarray of float64, shape (N + 1, R), optional
        Headings, as :func:`apfnav.physics.kernel.run` writes them (the unicycles' arcs and
        the followers' offset points need them); default: the initial headings.

    Returns
    -------
    None
        The metrics are written into ``out``.
    """
    s = scalars[0]  # the scenario's record
    h = headings_or_initial(heading, robots, trajectory.shape[0], trajectory)
    near = np.empty(obstacles.discs.shape[0], dtype=np.int64)
    gaps = np.empty(obstacles.discs.shape[0])
    first = np.full((1, 2), -1, dtype=np.int64)
    _measure(
        trajectory, h, robots, obstacles, s, out, disc_index(obstacles.discs), near, gaps, first
    )


# the measures allocate nothing: compiled without reference counting (see clearance)
@numba.njit(cache=True, nogil=True, _nrt=False)
def _measure(
    trajectory: NDArray[np.float64],
    h: NDArray[np.float64],
    robots: Table,
    obstacles: Obstacles,
    s: Any,
    out: NDArray[np.float64],
    index: tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]],
    near: NDArray[np.int64],
    gaps: NDArray[np.float64],
    first: NDArray[np.int64],
) -> None:
    # compute's work, a robot at a time, on the scratch compute allocates
    n1 = trajectory.shape[0]
    last = n1 - 1
    for i in range(trajectory.shape[1]):
        reached_at = -1
        path = 0.0
        for k in range(n1):
            if reaches(trajectory, h, k, i, robots, s):
                reached_at = k
                break
        for k in range(last):
            path += math.hypot(
                trajectory[k + 1, i, 0] - trajectory[k, i, 0],
                trajectory[k + 1, i, 1] - trajectory[k, i, 1],
            )
        final, at_target = target_distance(trajectory, h, last, i, robots, s)
        # collisions: the first episode, and how many
        first[0, 0] = -1
        first[0, 1] = -1
        n_episodes, min_clear, min_robot = scan(
            trajectory, h, robots, obstacles, s, i, first, index, near, gaps
        )
        # stall at the end, and where it began
        kind, p, _ = stall_kind(trajectory, h, last, i, robots, s)
        stalled_at = stall_onset(trajectory, h, i, robots, s, kind, p)
        out[i, 0] = reached_at
        out[i, 1] = 1.0 if at_target else 0.0
        out[i, 2] = min_clear
        out[i, 3] = first[0, 0]
        out[i, 4] = first[0, 1]
        out[i, 5] = path
        out[i, 6] = final
        out[i, 7] = stalled_at
        out[i, 8] = min_robot
        out[i, 9] = n_episodes
        out[i, 10] = kind
        out[i, 11] = p
