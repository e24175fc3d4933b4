"""What the compiled measures report, and their defaults, in plain Python.

The columns of the per-robot metrics table, the kinds of stall and the default stall
detection settings (see :mod:`apfnav.physics.metrics` for what they mean). Nothing here is
compiled, so the scenario model and the result objects read them without loading the
compiler; the compiled measures read them from here too (one source).
"""

from __future__ import annotations

# the kinds of stall, by the code in the ``stall_kind`` column, are named with every other code
from apfnav.physics.codes import STALL_KINDS as STALL_KINDS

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
]

#: Default stall window, in iterations.
STALL_WINDOW = 10
#: Default stall threshold: least total displacement over the window of a moving robot.
STALL_THRESHOLD = 1e-2
#: Default longest cycle, in iterations, recognised as an oscillation (2 = two-point).
OSCILLATION_PERIOD = 4
#: Default distance within which a position counts as a repeat of one ``p`` steps before.
OSCILLATION_TOLERANCE = 1e-3
#: Default progress window, in iterations: 0, the no-progress test is off (it would relabel
#: paper scenario 2's classic run, whose leader is pushed away from the goal, as stalled).
PROGRESS_WINDOW = 0
#: Default progress threshold: least net approach to the target over the progress window.
PROGRESS_THRESHOLD = 0.1


#: Columns of the per-robot metrics table returned by :func:`apfnav.physics.metrics.compute`.
METRIC_NAMES = (
    "reached_at",  # first iteration within tolerance of the target (-1: never)
    "at_target",  # 1 if within tolerance at the last iteration
    "min_clearance",  # least (distance to an obstacle's boundary - d_s) over all segments
    "first_violation",  # first iteration whose segment has clearance <= 0 (-1: none)
    "violated_obstacle",  # index of that obstacle (-1: none; -2 - r: robot r)
    "path_length",  # sum of segment lengths
    "final_distance",  # distance to the target at the last position
    "stalled_at",  # start of the final stall or oscillation (-1: not stalled at the end)
    "min_robot_distance",  # least distance to the robot followed / followers (inf: none)
    "n_violations",  # number of violation episodes (obstacles and robots)
    "stall_kind",  # 0 none, 1 standstill, 2 oscillation, 3 no progress (see STALL_KINDS)
    "oscillation_period",  # period of the final oscillation (0: none)
)
_COL = {name: i for i, name in enumerate(METRIC_NAMES)}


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
