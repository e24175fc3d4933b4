"""A run's record, from its metrics table: each robot's fields, the run's status and head.

:class:`apfnav.analysis.result.Result` and a batch's summaries
(:meth:`apfnav.engine.results.BatchResult.summary`) both build their records here, so the
two stay the same field for field.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from apfnav._version import __version__
from apfnav.analysis.follow import settling_iteration
from apfnav.analysis.status import NOT_GUIDED, STATUSES, GuideOutcome, Status
from apfnav.physics.schema import METRIC_NAMES, STALL_KINDS, column
from apfnav.world.cache import ScenarioCache
from apfnav.world.scenario import Robot, Scenario

__all__ = ["leader_of", "record_head", "robot_fields", "run_status", "side"]


# the metrics row of a robot, unpacked in this order by robot_fields (one unpacking, not a
# lookup per column: the records of a batch's summaries are built a robot at a time)
_ROW = (
    "reached_at",
    "at_target",
    "min_clearance",
    "first_violation",
    "violated_obstacle",
    "path_length",
    "final_distance",
    "stalled_at",
    "min_robot_distance",
    "n_violations",
    "stall_kind",
    "oscillation_period",
)
if tuple(METRIC_NAMES) != _ROW:  # the metrics table changed: unpack the new one
    raise ImportError(f"robot_fields unpacks the metrics columns {_ROW}, not {METRIC_NAMES}")
_REACHED = column("reached_at")


class _Info(NamedTuple):
    # what a result reads of its scenario, derived once per scenario object
    leader: int
    moving: bool
    #: what is violated, by the metrics' index v: ``labels[v]`` (``obstacles[j]`` for an
    #: obstacle v >= 0, the robot's name for a robot, v = -2 - i)
    labels: _Labels
    #: each robot, its name, role, target and straight start-goal distance (None: a follower)
    robots: list[tuple[Robot, str, str, str, float | None]]
    dt: float


class _Labels:
    # labels[v] of a violated index v: an obstacle (v >= 0) or a robot (v = -2 - i)
    __slots__ = ("obstacles", "robots")

    def __init__(self, obstacles: list[str], robots: list[str]) -> None:
        self.obstacles, self.robots = obstacles, robots

    def __getitem__(self, v: int) -> str:
        return self.obstacles[v] if v >= 0 else self.robots[-2 - v]


_INFO: ScenarioCache[_Info] = ScenarioCache()


def _info(s: Scenario) -> _Info:
    return _INFO.get(s, _derive)


def leader_of(s: Scenario) -> int:
    """Index of the leader of ``s`` (:attr:`~apfnav.Scenario.leader_index`), kept per object.

    Parameters
    ----------
    s : Scenario
        The scenario.

    Returns
    -------
    int
        The index.
    """
    return _info(s).leader


def _derive(s: Scenario) -> _Info:
    moving = any(o.kind == "moving" for o in s.obstacles)
    goal = s.goal.position
    robots: list[tuple[Robot, str, str, str, float | None]] = [
        (
            r,
            r.name,
            r.role,
            "goal" if r.follows is None else r.follows,
            math.dist(goal, r.start) if r.follows is None else None,
        )
        for r in s.robots
    ]
    labels = _Labels([f"obstacles[{j}]" for j in s.obstacle_order], s.robot_names)
    return _Info(s.leader_index, moving, labels, robots, s.dt)


def _opt_int(v: float) -> int | None:
    return None if v < 0 else int(v)


def _formation_summary(error: NDArray[np.float64] | None, arrived: int | None) -> dict[str, Any]:
    # the formation error of one follower, and its mean and maximum from the leader's arrival
    if error is None:
        return {}
    if arrived is None:
        return {"formation_error": error}
    after = error[arrived:]
    return {
        "formation_error": error,
        "formation_error_mean": float(np.mean(after)),
        "formation_error_max": float(np.max(after)),
    }


def robot_fields(
    s: Scenario,
    table: list[list[float]],
    codes: list[int],
    trajectory: NDArray[np.float64] | None,
    *,
    violations: NDArray[np.int64] | None = None,
    heading: NDArray[np.float64] | None = None,
    follow: dict[str, NDArray[np.float64]] | None = None,
    formation: dict[str, NDArray[np.float64]] | None = None,
    info: _Info | None = None,
) -> list[dict[str, Any]]:
    """Each robot's :class:`RobotResult` fields, from its metrics row and status code.

    The one place a robot's outcome is read from the metrics table: :class:`Result` and a
    batch's summaries (:meth:`apfnav.engine.results.BatchResult.summary`) both use it.

    Parameters
    ----------
    s : Scenario
        The scenario as run.
    table : list of list of float
        Its metrics rows (``metrics.tolist()``), one per robot.
    codes : list of int
        Each robot's :func:`~apfnav.analysis.status.status_codes`.
    trajectory : ndarray, shape (positions, R, 2), or None
        The kept positions (``None``: none kept, a batch's ``record="metrics"``).
    violations : ndarray, shape (K, 3), optional
        Every violation episode; if ``None``, each robot's first one (from the table).
    heading : ndarray, shape (positions, R), optional
        The headings, when kept.
    follow : dict, optional
        :attr:`Result.leader_follower_distance` of a complete trajectory (``None``: no
        ``settled_at``).
    formation : dict, optional
        :attr:`Result.formation_error` of a complete trajectory.
    info : _Info, optional
        What the records read of ``s``, derived once per scenario object, when the caller
        keeps it (a batch's summaries do); looked up otherwise.

    Returns
    -------
    list of dict
        The keyword arguments of each robot's :class:`RobotResult`, in scenario order,
        each in the order of its attributes (that of its JSON record).
    """
    out = []
    if info is None:
        info = _info(s)
    labels, leader, dt = info.labels, info.leader, info.dt
    arrived = _opt_int(table[leader][_REACHED]) if formation else None
    events = None if violations is None else violations.tolist()
    keep_heading = (
        heading is not None and trajectory is not None and heading.shape[0] == trajectory.shape[0]
    )
    for i, (robot, name, role, target, line) in enumerate(info.robots):
        (
            reached,
            _,
            min_clearance,
            first,
            violated_at,
            path_length,
            final_distance,
            stalled,
            min_robot_distance,
            _,
            kind,
            _,
        ) = table[i]
        path_ratio = settled_at = None
        if line is not None:
            path_ratio = path_length / line if line > 0.0 else None
        elif follow is not None:
            step = dt * robot.k_a
            settled_at = settling_iteration(follow[name], robot.min_distance, step)
        violation = None if first < 0 else int(first)
        violated = None if violation is None else labels[int(violated_at)]
        mine: list[tuple[int, str]]
        if events is not None:
            mine = [(k, labels[w]) for r, k, w in events if r == i]
        elif violation is not None and violated is not None:
            mine = [(violation, violated)]
        else:
            mine = []
        reached_at = None if reached < 0 else int(reached)
        fields = {
            "name": name,
            "role": role,
            "target": target,
            "trajectory": None if trajectory is None else trajectory[:, i, :],
            "status": STATUSES[codes[i]],
            "reached_at": reached_at,
            "min_clearance": min_clearance,
            "first_violation": violation,
            "violated": violated,
            "path_length": path_length,
            "final_distance": final_distance,
            "stalled_at": None if stalled < 0 else int(stalled),
            "min_robot_distance": min_robot_distance,
            "violations": mine,
            "stall_kind": STALL_KINDS[int(kind)],
            "path_ratio": path_ratio,
            "settled_at": settled_at,
            "reached_at_time": None if reached_at is None else reached_at * dt,
            "heading": (
                heading[:, i]  # type: ignore[index]
                if keep_heading and robot.kinematics == "unicycle"
                else None
            ),
        }
        if formation:
            fields.update(_formation_summary(formation.get(name), arrived))
        out.append(fields)
    return out


def run_status(codes: list[int], leader: int) -> Status:
    """A run's status from its robots' status codes, as :attr:`Result.status`.

    ``collided`` if any robot collided, else ``stalled`` if any robot ends stalled (a
    stalled follower is never hidden behind a leader that reached its goal), else the
    leader's status (:func:`~apfnav.analysis.status.run_status_codes` for many runs at once).

    Parameters
    ----------
    codes : list of int
        Each robot's :func:`~apfnav.analysis.status.status_codes`.
    leader : int
        Index of the leader.

    Returns
    -------
    {"reached", "stalled", "collided", "max_iterations"}
        The status.
    """
    worst = min(codes)
    return STATUSES[worst if worst <= 1 else codes[leader]]


def record_head(
    s: Scenario,
    parameters: dict[str, Any],
    iterations: int,
    status: Status,
    robots: list[dict[str, Any]],
    guide: GuideOutcome = NOT_GUIDED,
) -> dict[str, Any]:
    """The fields every result record starts with, in the contract's order.

    Parameters
    ----------
    s : Scenario
        The scenario as run.
    parameters : dict
        Its :meth:`~apfnav.Scenario.parameters` (put in as given).
    iterations : int
        Iterations run.
    status : str
        The run's status.
    robots : list of dict
        Each robot's JSON record.
    guide : GuideOutcome, optional
        What the grid guide found, for a scenario with ``guide = "grid"``.

    Returns
    -------
    dict
        ``apfnav_version``, ``parameters``, ``scenario``, ``method``, ``side``,
        ``iterations``, ``dt``, ``status``, ``robots`` and, only for a scenario with a guide
        (beyond the paper), ``guide_status`` and ``guide_route_length``.
    """
    head = {
        "apfnav_version": __version__,
        "parameters": parameters,
        "scenario": s.name,
        "method": s.method,
        "side": side(s),
        "iterations": iterations,
        "dt": s.dt,
        "status": status,
        "robots": robots,
    }
    if s.guide != "none":
        head["guide_status"] = guide.status
        head["guide_route_length"] = guide.route_length
    return head


def side(s: Scenario) -> str | None:
    """The perpendicular side of a scenario's method, or ``None`` for the classic method.

    Parameters
    ----------
    s : Scenario
        The scenario.

    Returns
    -------
    str or None
        ``s.side``, or ``None`` when ``s.method`` is ``"classic"``.
    """
    return None if s.method == "classic" else s.side
