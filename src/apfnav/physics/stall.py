"""The stall detector of the metrics and of the early stop (see :mod:`apfnav.physics.metrics`).

A robot is stalled at position ``k`` when it stands still away from its target, oscillates on
a short cycle, or (beyond the paper, off by default) moves without coming nearer its target;
the module docstring of :mod:`apfnav.physics.metrics` gives the definitions. Compiled with
Numba: the early stop of :func:`apfnav.physics.kernel.run` and the metrics call the same code.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401
from apfnav.physics.codes import (
    STALL_NO_PROGRESS,
    STALL_NONE,
    STALL_OSCILLATION,
    STALL_STANDSTILL,
)
from apfnav.physics.formation import headings_or_initial, offset_point
from apfnav.physics.laws import _lit

__all__ = [
    "reaches",
    "stall_kind",
    "stall_onset",
    "stall_state",
    "target_distance",
    "team_settled",
]

_jit = numba.njit(cache=True, nogil=True)
_inline = numba.njit(cache=True, nogil=True, inline="always")

Table = NDArray[Any]  # a structured array of apfnav.physics.structs
Record = Any  # one record of such a table


@_inline
def target_distance(
    trajectory: NDArray[np.float64],
    heading: NDArray[np.float64],
    k: int,
    i: int,
    robots: Table,
    scalars: Record,
) -> tuple[float, bool]:
    """Distance of robot ``i`` at position ``k`` to its target, and whether it is there.

    The leader's target is the goal (within the scalars' ``tolerance``), a follower's its
    offset point (the robot followed itself for a zero offset, within its ``min_distance``).
    In the trajectory's precision: the early stop of a float32 run reads it. Compiled, inlined.

    Parameters
    ----------
    trajectory, heading : ndarray
        Positions ``(N + 1, R, 2)`` and headings ``(N + 1, R)``.
    k, i : int
        The position and the robot.
    robots : ndarray of ROBOT
        The team.
    scalars : record of SCALARS
        The scenario's record.

    Returns
    -------
    tuple
        ``(distance, at_target)``.
    """
    px, py, limit = _target_point(trajectory, heading, k, i, robots, scalars)
    dist = math.hypot(px - trajectory[k, i, 0], py - trajectory[k, i, 1])
    return dist, dist <= limit


@_inline
def _target_point(
    trajectory: NDArray[np.float64],
    heading: NDArray[np.float64],
    k: int,
    i: int,
    robots: Table,
    scalars: Record,
) -> tuple[float, float, float]:
    # robot i's target at position k and the distance within which it is there, in the
    # trajectory's precision: the goal and the tolerance for the leader, the offset point
    # and the least distance for a follower
    x = trajectory[k, i, 0]
    j = robots[i].target
    if j < 0:
        return _lit(scalars.goal[0], x), _lit(scalars.goal[1], x), _lit(scalars.tolerance, x)
    px, py = offset_point(
        trajectory[k, j, 0],
        trajectory[k, j, 1],
        heading[k, j],
        _lit(robots[i].offset[0], x),
        _lit(robots[i].offset[1], x),
    )
    return px, py, _lit(robots[i].min_distance, x)


#: Squared distances above ``limit**2 * _SCREEN + _FLOOR`` are certainly beyond ``limit``
#: (float64 arithmetic: the margins cover the rounding of the squares and of ``hypot``,
#: subnormal squares included).
_SCREEN = 1.0 + 1e-9
_FLOOR = 1e-300


@_inline
def reaches(
    trajectory: NDArray[np.float64],
    heading: NDArray[np.float64],
    k: int,
    i: int,
    robots: Table,
    scalars: Record,
) -> bool:
    """``target_distance(...)[1]``, without the root where the target is certainly far.

    Float64 trajectories only (the metrics'). Compiled, inlined.

    Parameters
    ----------
    trajectory, heading, k, i, robots, scalars
        As in :func:`target_distance`.

    Returns
    -------
    bool
        Whether robot ``i`` is at its target at position ``k``, exactly as
        :func:`target_distance` decides it.
    """
    px, py, limit = _target_point(trajectory, heading, k, i, robots, scalars)
    dx = px - trajectory[k, i, 0]
    dy = py - trajectory[k, i, 1]
    if dx * dx + dy * dy > limit * limit * _SCREEN + _FLOOR:
        return False
    return bool(math.hypot(dx, dy) <= limit)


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
    now, ok = target_distance(trajectory, heading, k, i, robots, scalars)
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
    if s.stall_window < 1 or k < s.stall_window:
        return 0, 0, False
    h = headings_or_initial(heading, robots, trajectory.shape[0], trajectory)
    kind, p, at_rest = stall_kind(trajectory, h, k, i, robots, s)
    return kind, p, at_rest


@_inline
def stall_kind(
    trajectory: NDArray[np.float64],
    h: NDArray[np.float64],
    k: int,
    i: int,
    robots: Table,
    s: Record,
) -> tuple[int, int, bool]:
    """:func:`stall_state` with the headings given and the scenario's record: no allocation.

    Compiled, inlined.

    Parameters
    ----------
    trajectory, h : ndarray
        Positions ``(N + 1, R, 2)`` and headings ``(N + 1, R)``.
    k, i : int
        The position and the robot.
    robots : ndarray of ROBOT
        The team.
    s : record of SCALARS
        The scenario's record.

    Returns
    -------
    tuple
        ``(kind, p, at_rest)`` as :func:`stall_state` returns them.
    """
    window = s.stall_window
    if window < 1 or k < window:
        return 0, 0, False
    if _window_path(trajectory, k, i, window) < s.stall_threshold:
        _, ok = target_distance(trajectory, h, k, i, robots, s)
        return (STALL_NONE if ok else STALL_STANDSTILL), 0, True
    p = _cycle_period(trajectory, k, i, window, s.oscillation_period, s.oscillation_tolerance)
    if p > 0:
        return STALL_OSCILLATION, p, False
    if _no_progress(trajectory, h, k, i, robots, s):
        return STALL_NO_PROGRESS, 0, False
    return STALL_NONE, 0, False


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
def stall_onset(
    trajectory: NDArray[np.float64],
    heading: NDArray[np.float64],
    i: int,
    robots: Table,
    scalars: Record,
    kind: int,
    p: int,
) -> int:
    """First position of the stall of robot ``i`` that :func:`stall_state` found at the end.

    Compiled, inlined.

    Parameters
    ----------
    trajectory, heading : ndarray
        As in :func:`stall_state` (the headings given).
    i : int
        The robot.
    robots : ndarray of ROBOT
        The team.
    scalars : record of SCALARS
        The scenario's record.
    kind, p : int
        What :func:`stall_state` returned for the last position.

    Returns
    -------
    int
        The position where the stall began, or -1 (not stalled).
    """
    last = trajectory.shape[0] - 1
    if kind == STALL_STANDSTILL:
        window = scalars.stall_window
        k = last
        while k - 1 >= window and (
            _window_path(trajectory, k - 1, i, window) < scalars.stall_threshold
        ):
            k -= 1
        return int(k - window)
    if kind == STALL_OSCILLATION:
        q = last - scalars.stall_window
        while q - 1 - p >= 0 and _repeats(trajectory, q - 1, i, p, scalars.oscillation_tolerance):
            q -= 1
        return int(q - p)
    if kind == STALL_NO_PROGRESS:
        window = scalars.progress_window
        k = last
        while k - 1 >= window and _no_progress(trajectory, heading, k - 1, i, robots, scalars):
            k -= 1
        return int(k - window)
    return -1
