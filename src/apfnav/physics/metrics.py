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
from apfnav.physics.formation import headings_or_initial, offset_point
from apfnav.physics.geometry import (
    _point_segment_d2,
    point_segment_distance,
    segment_pair_distance,
)
from apfnav.physics.laws import _lit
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
from apfnav.physics.shapes import mover_clearance, polygon_clearance
from apfnav.physics.structs import Obstacles
from apfnav.physics.unicycle import arc_bulge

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
_inline = numba.njit(cache=True, nogil=True, inline="always")

Table = NDArray[Any]  # a structured array of apfnav.physics.structs
Record = Any  # one record of such a table


# --------------------------------------------------------------------------------------------
# Compiled building blocks (shared by compute, violations and the early stop of the kernel)
# --------------------------------------------------------------------------------------------
@_inline
def _interacts(robots: Table, i: int, r: int) -> bool:
    # the leader meets every other robot; a follower meets the robot it follows and its own
    # followers (the robots for which the leader's repulsion or the following acts)
    if r == i:
        return False
    j = robots[i].target
    return bool(j < 0 or r == j or robots[r].target == i)


@_inline
def _meets(robots: Table, scalars: Record, i: int, r: int) -> bool:
    # interacts, or both followers repelling each other (follower_repulsion, beyond the paper)
    if _interacts(robots, i, r):
        return True
    return bool(
        scalars.follower_repulsion and r != i and robots[i].target >= 0 and robots[r].target >= 0
    )


@_inline
def _bulge(
    trajectory: NDArray[np.float64], heading: NDArray[np.float64], k: int, i: int, robots: Table
) -> float:
    # how far a unicycle's arc of step k can stray from its chord (0 for a holonomic robot)
    if not robots[i].unicycle:
        return 0.0
    chord = math.hypot(
        trajectory[k + 1, i, 0] - trajectory[k, i, 0],
        trajectory[k + 1, i, 1] - trajectory[k, i, 1],
    )
    return float(arc_bulge(chord, heading[k + 1, i] - heading[k, i]))


@_inline
def _obstacle_d2(
    trajectory: NDArray[np.float64],
    k: int,
    i: int,
    discs: Table,
    m: int,
) -> float:
    # squared distance of segment k of robot i from the centre of disc m
    return float(
        _point_segment_d2(
            trajectory[k, i, 0],
            trajectory[k, i, 1],
            trajectory[k + 1, i, 0],
            trajectory[k + 1, i, 1],
            discs[m].centre[0],
            discs[m].centre[1],
            k == 0,
        )
    )


#: A pair whose squared distance exceeds ``reach**2 * _SAFE`` is certainly farther than
#: ``reach`` (the margin covers the rounding of the product), so its root is not needed.
_SAFE = 1.0 + 1e-12


@_inline
def _robot_distance(trajectory: NDArray[np.float64], k: int, i: int, r: int) -> float:
    # least distance between robots i and r during step k (both moving)
    return float(
        segment_pair_distance(
            trajectory[k, i, 0],
            trajectory[k, i, 1],
            trajectory[k + 1, i, 0],
            trajectory[k + 1, i, 1],
            trajectory[k, r, 0],
            trajectory[k, r, 1],
            trajectory[k + 1, r, 0],
            trajectory[k + 1, r, 1],
        )
    )


@_inline
def _target_distance(
    trajectory: NDArray[np.float64],
    heading: NDArray[np.float64],
    k: int,
    i: int,
    robots: Table,
    scalars: Record,
) -> tuple[float, bool]:
    # distance of robot i at position k to its target, and whether it is within tolerance
    # (in the trajectory's precision: the early stop of a float32 run reads it); a
    # follower's target is its offset point (the robot followed itself for a zero offset)
    x = trajectory[k, i, 0]
    y = trajectory[k, i, 1]
    j = robots[i].target
    if j < 0:
        dist = math.hypot(_lit(scalars.goal[0], x) - x, _lit(scalars.goal[1], x) - y)
        return dist, dist <= _lit(scalars.tolerance, x)
    px, py = offset_point(
        trajectory[k, j, 0],
        trajectory[k, j, 1],
        heading[k, j],
        _lit(robots[i].offset[0], x),
        _lit(robots[i].offset[1], x),
    )
    dist = math.hypot(px - x, py - y)
    return dist, dist <= _lit(robots[i].min_distance, x)


@_inline
def _window_path(trajectory: NDArray[np.float64], k: int, i: int, window: int) -> float:
    # path length of robot i over the `window` steps ending at position k
    moved = 0.0
    for q in range(k - window, k):
        moved += math.hypot(
            trajectory[q + 1, i, 0] - trajectory[q, i, 0],
            trajectory[q + 1, i, 1] - trajectory[q, i, 1],
        )
    return moved


@_inline
def _repeats(trajectory: NDArray[np.float64], q: int, i: int, p: int, tolerance: float) -> bool:
    # position q of robot i is within tolerance of position q - p
    return bool(
        math.hypot(
            trajectory[q, i, 0] - trajectory[q - p, i, 0],
            trajectory[q, i, 1] - trajectory[q - p, i, 1],
        )
        <= tolerance
    )


@_inline
def _cycle_period(
    trajectory: NDArray[np.float64],
    k: int,
    i: int,
    window: int,
    period: int,
    tolerance: float,
) -> int:
    # smallest p in 2..period such that positions k - window .. k each repeat the one p before
    for p in range(2, period + 1):
        if k - window - p < 0:
            break
        cyclic = True
        for q in range(k - window, k + 1):
            if not _repeats(trajectory, q, i, p, tolerance):
                cyclic = False
                break
        if cyclic:
            return p
    return 0


@_inline
def _no_progress(
    trajectory: NDArray[np.float64],
    heading: NDArray[np.float64],
    k: int,
    i: int,
    robots: Table,
    scalars: Record,
) -> bool:
    # robot i moved at least the progress threshold over the progress window ending at
    # position k, yet came less than that nearer its target (a follower: while its robot rests)
    window = scalars.progress_window
    if window < 1 or k < window:
        return False
    threshold = scalars.progress_threshold
    if _window_path(trajectory, k, i, window) < threshold:
        return False
    now, ok = _target_distance(trajectory, heading, k, i, robots, scalars)
    if ok:
        return False
    x = trajectory[k - window, i, 0]
    y = trajectory[k - window, i, 1]
    j = robots[i].target
    if j < 0:
        then = math.hypot(_lit(scalars.goal[0], x) - x, _lit(scalars.goal[1], x) - y)
    else:
        lx = trajectory[k, j, 0]
        ly = trajectory[k, j, 1]
        moved = math.hypot(lx - trajectory[k - window, j, 0], ly - trajectory[k - window, j, 1])
        if moved >= threshold:
            return False
        px, py = offset_point(
            lx, ly, heading[k, j], _lit(robots[i].offset[0], x), _lit(robots[i].offset[1], x)
        )
        then = math.hypot(px - x, py - y)
    return bool(then - now < threshold)


@_jit
def stall_state(
    trajectory: NDArray[np.float64],
    k: int,
    i: int,
    robots: Table,
    scalars: Table,
    heading: NDArray[np.float64] | None = None,
) -> tuple[int, int, bool]:
    """Whether robot ``i`` is stalled at position ``k`` (see the module docstring).

    Nothing is detected before ``stall_window`` steps have been made. Compiled.

    Parameters
    ----------
    trajectory : ndarray, shape (N + 1, R, 2)
        Positions; only positions ``0 .. k`` are read.
    k, i : int
        The position and the robot.
    robots, scalars
        As in :func:`compute`: the detection is the scalars' ``stall_window`` (below 1:
        nothing is detected), ``stall_threshold`` (least total displacement over the window
        of a moving robot), ``oscillation_period`` (longest cycle recognised) and
        ``oscillation_tolerance`` (distance within which a position repeats the one ``p``
        steps before), and the no-progress test's ``progress_window`` (below 1: off) and
        ``progress_threshold``.
    heading : ndarray, shape (N + 1, R), optional
        The robots' headings (the frames of the followers' offsets), as
        :func:`apfnav.physics.kernel.run` writes them; default: the initial headings.

    Returns
    -------
    kind : int
        0 (not stalled), 1 (standstill), 2 (oscillation) or 3 (no progress).
    p : int
        The oscillation's period (0 unless ``kind == 2``).
    at_rest : bool
        True when the robot moved less than the threshold over the window, stalled or
        resting at its target.
    """
    s = scalars[0]  # the scenario's record
    window = s.stall_window
    if window < 1 or k < window:
        return 0, 0, False
    h = headings_or_initial(heading, robots, trajectory.shape[0], trajectory)
    if _window_path(trajectory, k, i, window) < s.stall_threshold:
        _, ok = _target_distance(trajectory, h, k, i, robots, s)
        return (0 if ok else 1), 0, True
    p = _cycle_period(trajectory, k, i, window, s.oscillation_period, s.oscillation_tolerance)
    if p > 0:
        return 2, p, False
    if _no_progress(trajectory, h, k, i, robots, s):
        return 3, 0, False
    return 0, 0, False


@_jit
def team_settled(
    trajectory: NDArray[np.float64],
    k: int,
    robots: Table,
    scalars: Table,
    heading: NDArray[np.float64] | None = None,
) -> bool:
    """True when, at position ``k``, some robot is stalled and every robot is stalled or at rest.

    This is the early-stop test of :func:`apfnav.physics.kernel.run` (when the scalars'
    ``stop_at_stall`` is set, as from a scenario's ``detection.stop_at_stall``): from then on
    nothing changes but by less than the stall threshold. Compiled.

    Parameters
    ----------
    trajectory, k, robots, scalars, heading
        As in :func:`stall_state`, for every robot.

    Returns
    -------
    bool
        Whether the team has settled at position ``k``.
    """
    any_stalled = False
    h = headings_or_initial(heading, robots, trajectory.shape[0], trajectory)
    for i in range(trajectory.shape[1]):
        kind, _, at_rest = stall_state(trajectory, k, i, robots, scalars, h)
        if kind > 0:
            any_stalled = True
        elif not at_rest:
            return False
    return any_stalled


@_inline
def _scan_violations(
    trajectory: NDArray[np.float64],
    heading: NDArray[np.float64],
    robots: Table,
    obstacles: Obstacles,
    scalars: Record,
    i: int,
    events: NDArray[np.int64],
) -> tuple[int, float, float]:
    # Every segment of robot i against every obstacle and every robot it interacts with.
    # Writes the first events.shape[0] violation episodes (segment, what) into events, with
    # what = obstacle index (discs, then polygons, then movers) or -2 - robot; returns
    # (episodes, min_clearance, min_robot_dist). A unicycle's clearance is its chord's less
    # the arc's bulge.
    d_s = scalars.safety_distance
    discs = obstacles.discs
    polygons = obstacles.polygons
    movers = obstacles.movers
    n_discs = discs.shape[0]
    n_polygons = polygons.shape[0]
    n_episodes = 0
    min_clear = math.inf
    min_robot = math.inf
    size = robots[i].radius
    for k in range(trajectory.shape[0] - 1):
        bulge = _bulge(trajectory, heading, k, i, robots)
        for m in range(n_discs):
            d2 = _obstacle_d2(trajectory, k, i, discs, m)
            radius = discs[m].radius + size
            boundary = radius + d_s + bulge
            reach = max(min_clear, 0.0) + boundary
            if d2 > reach * reach * _SAFE:
                continue  # neither a new least clearance nor a violation: skip the root
            c = math.sqrt(d2) - radius - d_s - bulge
            min_clear = min(min_clear, c)
            if c <= 0.0 and (
                k == 0
                or math.sqrt(_obstacle_d2(trajectory, k - 1, i, discs, m))
                - radius
                - d_s
                - _bulge(trajectory, heading, k - 1, i, robots)
                > 0.0
            ):
                if n_episodes < events.shape[0]:
                    events[n_episodes, 0] = k
                    events[n_episodes, 1] = m
                n_episodes += 1
        for p in range(n_polygons):
            c = (
                polygon_clearance(trajectory, k, i, polygons, obstacles.vertices, p)
                - size
                - d_s
                - bulge
            )
            min_clear = min(min_clear, c)
            if c <= 0.0 and (
                k == 0
                or polygon_clearance(trajectory, k - 1, i, polygons, obstacles.vertices, p)
                - size
                - d_s
                - _bulge(trajectory, heading, k - 1, i, robots)
                > 0.0
            ):
                if n_episodes < events.shape[0]:
                    events[n_episodes, 0] = k
                    events[n_episodes, 1] = n_discs + p
                n_episodes += 1
        for m in range(movers.shape[0]):
            c = mover_clearance(trajectory, k, i, movers, obstacles.tracks, m) - size - d_s - bulge
            min_clear = min(min_clear, c)
            if c <= 0.0 and (
                k == 0
                or mover_clearance(trajectory, k - 1, i, movers, obstacles.tracks, m)
                - size
                - d_s
                - _bulge(trajectory, heading, k - 1, i, robots)
                > 0.0
            ):
                if n_episodes < events.shape[0]:
                    events[n_episodes, 0] = k
                    events[n_episodes, 1] = n_discs + n_polygons + m
                n_episodes += 1
        for r in range(trajectory.shape[1]):
            if not _meets(robots, scalars, i, r):
                continue
            sizes = size + robots[r].radius
            c = (
                _robot_distance(trajectory, k, i, r)
                - sizes
                - bulge
                - _bulge(trajectory, heading, k, r, robots)
            )
            min_robot = min(min_robot, c)
            if c <= d_s and (
                k == 0
                or _robot_distance(trajectory, k - 1, i, r)
                - sizes
                - _bulge(trajectory, heading, k - 1, i, robots)
                - _bulge(trajectory, heading, k - 1, r, robots)
                > d_s
            ):
                if n_episodes < events.shape[0]:
                    events[n_episodes, 0] = k
                    events[n_episodes, 1] = -2 - r
                n_episodes += 1
    return n_episodes, min_clear, min_robot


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
    for i in range(n_robots):
        counts[i], _, _ = _scan_violations(trajectory, h, robots, obstacles, s, i, none)
    out = np.empty((counts.sum(), 3), dtype=np.int64)
    row = 0
    for i in range(n_robots):
        if counts[i] == 0:
            continue
        events = np.empty((counts[i], 2), dtype=np.int64)
        _scan_violations(trajectory, h, robots, obstacles, s, i, events)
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
    n1 = trajectory.shape[0]
    last = n1 - 1
    h = headings_or_initial(heading, robots, n1, trajectory)
    for i in range(trajectory.shape[1]):
        reached_at = -1
        path = 0.0
        for k in range(n1):
            _, ok = _target_distance(trajectory, h, k, i, robots, s)
            if ok:
                reached_at = k
                break
        for k in range(last):
            path += math.hypot(
                trajectory[k + 1, i, 0] - trajectory[k, i, 0],
                trajectory[k + 1, i, 1] - trajectory[k, i, 1],
            )
        final, at_target = _target_distance(trajectory, h, last, i, robots, s)
        # collisions: the first episode, and how many
        first = np.full((1, 2), -1, dtype=np.int64)
        n_episodes, min_clear, min_robot = _scan_violations(
            trajectory, h, robots, obstacles, s, i, first
        )
        # stall at the end, and where it began
        kind, p, _ = stall_state(trajectory, last, i, robots, scalars, h)
        stall_window = s.stall_window
        stall_threshold = s.stall_threshold
        oscillation_tolerance = s.oscillation_tolerance
        stalled_at = -1
        if kind == 1:
            k = last
            while k - 1 >= stall_window and (
                _window_path(trajectory, k - 1, i, stall_window) < stall_threshold
            ):
                k -= 1
            stalled_at = k - stall_window
        elif kind == 2:
            q = last - stall_window
            while q - 1 - p >= 0 and _repeats(trajectory, q - 1, i, p, oscillation_tolerance):
                q -= 1
            stalled_at = q - p
        elif kind == 3:
            window = s.progress_window
            k = last
            while k - 1 >= window and _no_progress(trajectory, h, k - 1, i, robots, s):
                k -= 1
            stalled_at = k - window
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
