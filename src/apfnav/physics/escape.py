"""Escape rules for a leader stuck despite the perpendicular force (beyond the paper).

A run keeps, per robot, a small state (:data:`STATE_COLUMNS`): its place on a guide route,
the mode (``0``: the scenario's own method; ``+1``/``-1``: escaping, turning right/left), the
goal distance where the escape began, and the side of the last escape. Every
``escape_window`` iterations the leader's approach to the goal over the last window is
checked against ``escape_progress``:

* **switch** (``escape = "switch"``, apfnav's own rule: side switching, one of the escapes
  the methods issue names): a leader without progress turns the paper's perpendicular force
  on at full strength (the gate off), to the side of its last escape (right the first time);
  if it is still without progress a window later, to the other side.
* **follow** (``escape = "follow"``): boundary following, the Bug family's rule (Lumelsky &
  Stepanov, "Path-planning strategies for a point mobile automaton moving amidst unknown
  obstacles of arbitrary shape", Algorithmica 2, 1987): a leader without progress stops
  pulling toward the goal and follows the obstacles' boundary, its pull ``k_a`` along the
  summed repulsion turned to the side (leaning 30° toward the boundary, so it neither drifts
  off nor presses on); if it hardly moves over a window (less than a quarter of
  ``escape_progress``) it turns to the other side.

Either way the escape ends, and the scenario's own method resumes, once the leader is nearer
the goal than where the escape began by ``escape_progress`` (Bug2's leave condition, with
distance in place of the line). Nothing of this changes what a result means: a run that
escapes and reaches is ``reached``; one that does not ends ``stalled`` or ``max_iterations``
by the same detectors as every run.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401
from apfnav.physics.codes import ESCAPE_FOLLOW

__all__ = ["LAST", "MODE", "PLACE", "RANDOM", "SINCE", "STATE_COLUMNS", "new_state"]

#: Columns of the per-robot state of a run.
STATE_COLUMNS = ("place", "mode", "since", "last", "random")
#: The guide: the robot's place on the route (a way point index).
PLACE = 0
#: 0, or the side (+1 right, -1 left) of the escape under way.
MODE = 1
#: Goal distance where the escape under way began.
SINCE = 2
#: Side of the last escape (0: none yet).
LAST = 3
#: Steps the random-escape baseline has still to take (see the kernel's ``_escaping``).
RANDOM = 4

_inline = numba.njit(cache=True, nogil=True, inline="always", error_model="numpy")


def new_state(n_robots: int) -> NDArray[np.float64]:
    """A fresh per-robot state (every column 0).

    Parameters
    ----------
    n_robots : int
        Robots of the run.

    Returns
    -------
    ndarray, shape (n_robots, len(STATE_COLUMNS))
        Zeros.
    """
    return np.zeros((n_robots, len(STATE_COLUMNS)))


@_inline
def _update(
    k: int,
    i: int,
    trajectory: NDArray[np.floating],
    state: NDArray[np.float64],
    gx: float,
    gy: float,
    kind: int,
    window: int,
    least: float,
) -> None:
    # the escape rule for leader i before step k (see the module docstring)
    qx = trajectory[k, i, 0]
    qy = trajectory[k, i, 1]
    dist = math.sqrt((gx - qx) * (gx - qx) + (gy - qy) * (gy - qy))
    mode = int(state[i, MODE])
    if mode != 0 and dist < state[i, SINCE] - least:
        state[i, MODE] = 0.0  # progress resumed past the point where the escape began
        state[i, LAST] = float(mode)
        return
    if k < window or k % window != 0:
        return
    px = trajectory[k - window, i, 0]
    py = trajectory[k - window, i, 1]
    if mode != 0 and kind == ESCAPE_FOLLOW:
        if math.sqrt((qx - px) * (qx - px) + (qy - py) * (qy - py)) < 0.25 * least:
            state[i, MODE] = float(-mode)  # stuck while following: the other side
        return
    then = math.sqrt((gx - px) * (gx - px) + (gy - py) * (gy - py))
    if then - dist >= least:
        return
    if mode != 0:
        state[i, MODE] = float(-mode)  # no progress with this side: the other one
        return
    last = int(state[i, LAST])
    state[i, MODE] = float(last if last != 0 else 1)
    state[i, SINCE] = dist
