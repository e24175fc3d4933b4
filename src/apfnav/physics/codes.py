"""Every integer code of the compiled loop and its tables, by name, in plain Python.

The scenario's record (:data:`apfnav.physics.structs.SCALARS`), the per-robot state
(:mod:`apfnav.physics.escape`) and the metrics table carry choices and outcomes as small
integers; each is named here once, and every module that writes or reads one (the compiled
laws, the engine's tables, the sweeps' design, the results) takes it from here. Nothing here
imports NumPy or Numba, so the scenario model, the results and the command line read the codes
without loading the compiler; the compiled code reads them as constants (a module's globals
are compiled in), so a name and its number give the same machine code.

Examples
--------
>>> SIDE_CODES["right"], STEER_SIDE_CODES["auto"], LAW_CODES["khatib"], ESCAPE_CODES["follow"]
(1, 2, 2, 2)
>>> STALL_KINDS[STALL_OSCILLATION], STATUSES[STATUS_REACHED]
('oscillation', 'reached')
"""

from __future__ import annotations

from typing import Literal

__all__ = [
    "ESCAPE_CODES",
    "ESCAPE_FOLLOW",
    "ESCAPE_NONE",
    "ESCAPE_SWITCH",
    "GUIDE_STATUSES",
    "LAW_CODES",
    "LAW_KHATIB",
    "LAW_PAPER",
    "LAW_TANGENTIAL",
    "NO_VIOLATION",
    "OBSTACLE_KINDS",
    "ROBOT_VIOLATION",
    "SIDE_AUTO",
    "SIDE_CLASSIC",
    "SIDE_CODES",
    "SIDE_LEFT",
    "SIDE_RIGHT",
    "STALL_KINDS",
    "STALL_NONE",
    "STALL_NO_PROGRESS",
    "STALL_OSCILLATION",
    "STALL_STANDSTILL",
    "STATUSES",
    "STATUS_COLLIDED",
    "STATUS_MAX_ITERATIONS",
    "STATUS_REACHED",
    "STATUS_STALLED",
    "STEER_SIDE_CODES",
    "GuideStatus",
    "Status",
]

# --- the perpendicular side (the record's ``side``; an escape's mode in the robot state) ----
#: Turn right (eq 10, first case).
SIDE_RIGHT = 1
#: Turn left.
SIDE_LEFT = -1
#: No perpendicular force: the classic APF.
SIDE_CLASSIC = 0
#: The automatic side per obstacle (beyond the paper, :mod:`apfnav.physics.steer`).
SIDE_AUTO = 2
#: The paper's sides by name (:func:`apfnav.physics.laws.side_code`).
SIDE_CODES: dict[str | None, int] = {
    "right": SIDE_RIGHT,
    "left": SIDE_LEFT,
    None: SIDE_CLASSIC,
    "classic": SIDE_CLASSIC,
}
#: Every side by name, the automatic one included.
STEER_SIDE_CODES: dict[str | None, int] = {**SIDE_CODES, "auto": SIDE_AUTO}

# --- the obstacle law (the record's ``law``: the paper's, or a baseline of the literature) --
LAW_PAPER = 0
LAW_TANGENTIAL = 1
LAW_KHATIB = 2
#: The laws by the name of ``baseline.law``.
LAW_CODES = {"paper": LAW_PAPER, "tangential": LAW_TANGENTIAL, "khatib": LAW_KHATIB}

# --- the escape rule (the record's ``escape``, :mod:`apfnav.physics.escape`) ---------------
ESCAPE_NONE = 0
ESCAPE_SWITCH = 1
ESCAPE_FOLLOW = 2
#: The escape rules by the name of ``escape``.
ESCAPE_CODES = {"none": ESCAPE_NONE, "switch": ESCAPE_SWITCH, "follow": ESCAPE_FOLLOW}

# --- the kinds of obstacle: the tables of :class:`apfnav.physics.structs.Obstacles` --------
#: The kinds, in the order of their tables and of a scenario's obstacle indices.
OBSTACLE_KINDS = ("disc", "polygon", "moving")
#: The metrics' ``violated_obstacle`` without a violation; ``ROBOT_VIOLATION - r`` is robot r.
NO_VIOLATION = -1
ROBOT_VIOLATION = -2

# --- the kind of stall (the metrics' ``stall_kind`` column) --------------------------------
STALL_NONE = 0
STALL_STANDSTILL = 1
STALL_OSCILLATION = 2
STALL_NO_PROGRESS = 3
#: The kinds of stall, by their code.
STALL_KINDS = (None, "standstill", "oscillation", "no_progress")

# --- the end status of a robot and of a run (:mod:`apfnav.analysis.status`) ---------------
Status = Literal["reached", "stalled", "collided", "max_iterations"]
STATUS_COLLIDED = 0
STATUS_STALLED = 1
STATUS_REACHED = 2
STATUS_MAX_ITERATIONS = 3
#: Every end status by its code, in order of precedence (a collision outranks everything; an
#: oscillation that passes through the target is a stall, never a success).
STATUSES: tuple[Status, ...] = ("collided", "stalled", "reached", "max_iterations")

# --- the grid guide's outcome of a run (beyond the paper) ----------------------------------
GuideStatus = Literal["route", "no_route", "not_used"]
#: A route was found and tracked, none exists (the leader then follows the plain goal
#: attraction), or the run has no guide. (In the record, ``lookahead`` 0 is no guide.)
GUIDE_STATUSES: tuple[GuideStatus, ...] = ("route", "no_route", "not_used")
