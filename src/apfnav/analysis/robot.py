"""The outcome of one robot of a run, and its JSON record."""

from __future__ import annotations

from dataclasses import dataclass, field
from math import isfinite
from typing import Any

import numpy as np
from numpy.typing import NDArray

from apfnav.analysis.status import Status

__all__ = ["RobotResult"]


@dataclass(frozen=True)
class RobotResult:
    """Outcome of one robot.

    Attributes
    ----------
    name, role : str
        As in the scenario.
    target : str
        ``"goal"`` for the leader, otherwise the name of the robot followed.
    trajectory : ndarray, shape (iterations + 1, 2)
        Positions, the start first.
    status : {"reached", "stalled", "collided", "max_iterations"}
        ``collided`` if any segment of the path violates a safety distance; else
        ``stalled`` if it ends in a standstill away from its target or in an oscillation
        (see :mod:`apfnav.physics.metrics`); else ``reached`` if within tolerance of the target at
        the last iteration (for a follower: within ``min_distance`` of the robot followed);
        else ``max_iterations``.
    reached_at : int or None
        First iteration within tolerance of the target.
    min_clearance : float
        Least distance to any obstacle's boundary, minus ``d_s``, over every segment.
    first_violation : int or None
        First iteration whose segment violates a safety distance.
    violated : str or None
        What it violated: ``obstacles[j]`` or a robot name.
    path_length : float
        Length of the path.
    final_distance : float
        Distance to the target at the last iteration.
    stalled_at : int or None
        Iteration at which the final stall (or oscillation) began.
    min_robot_distance : float
        Least distance to a teammate it interacts with (``inf`` if none).
    violations : list of (int, str)
        Every violation episode: its first step ``k`` (from position ``k`` to ``k + 1``)
        and what was violated (``obstacles[j]`` or a robot name).
    stall_kind : {"standstill", "oscillation"} or None
        How the final stall of ``stalled_at`` looks (``None`` if the robot does not end
        stalled; a robot that collided may also end stalled).
    path_ratio : float or None
        Leader only: ``path_length`` over the straight start–goal distance (``None`` for a
        follower, or when the leader starts at the goal).
    reached_at_time : float or None
        ``reached_at * dt``, in seconds (beyond the paper). It is in the JSON of a run whose
        scenario gives ``duration``; the paper's result JSON stays as it was.
    heading : ndarray or None
        Unicycles only (beyond the paper): the heading at every position, radians,
        continuous (not wrapped); ``None`` for a holonomic robot.
    formation_error : ndarray or None
        Followers with an offset only: the distance to the offset point at every position.
    formation_error_mean, formation_error_max : float or None
        Its mean and largest value from the leader's first arrival at the goal on (``None``
        if the leader never arrives, or without an offset).
    settled_at : int or None
        Followers only: the iteration from which the distance to the robot followed has
        settled at ``min_distance``, within one follower step (``dt * k_a``) above it, see
        :func:`apfnav.analysis.follow.settling_iteration`; ``None`` for the leader, if it never
        settles, or when the result keeps only part of the trajectory (a batch recorded
        with ``record="metrics"`` or ``"every:K"``).
    """

    name: str
    role: str
    target: str
    trajectory: NDArray[np.float64]
    status: Status
    reached_at: int | None
    min_clearance: float
    first_violation: int | None
    violated: str | None
    path_length: float
    final_distance: float
    stalled_at: int | None
    min_robot_distance: float
    violations: list[tuple[int, str]] = field(default_factory=list)
    stall_kind: str | None = None
    path_ratio: float | None = None
    settled_at: int | None = None
    reached_at_time: float | None = None
    heading: NDArray[np.float64] | None = None
    formation_error: NDArray[np.float64] | None = None
    formation_error_mean: float | None = None
    formation_error_max: float | None = None

    def to_dict(self, *, times: bool = False) -> dict[str, Any]:
        """Return the JSON-ready dictionary of the result contract.

        Parameters
        ----------
        times : bool, optional
            Also give ``reached_at_time`` (default: not, as the paper's results).

        Returns
        -------
        dict
            The attributes above by name, the trajectory as a list of ``[x, y]``, an
            infinite ``min_clearance`` or ``min_robot_distance`` as ``None``, and each
            violation as ``[step, what]``; ``heading`` only for a unicycle and the
            ``formation_error`` keys only for a follower with an offset.
        """
        return _robot_json(self.__dict__, times)


def _robot_json(f: dict[str, Any], times: bool) -> dict[str, Any]:
    # RobotResult.to_dict of a robot's fields (a RobotResult's, or those Result computes)
    return _robots_json([dict(f)], times, own=False)[0]


def _robots_json(
    robots: list[dict[str, Any]], times: bool, own: bool = True
) -> list[dict[str, Any]]:
    # each robot's fields made its JSON record in place (a batch's summaries: fields of their
    # own). The fields come in the order of RobotResult's attributes, which is the JSON's:
    # each key keeps its place, converted, or goes. ``own``: the violations list is the
    # caller's too (not a RobotResult's), kept when empty.
    for out in robots:
        trajectory = out["trajectory"]
        if trajectory is None:  # none kept (only a batch's summaries have none)
            del out["trajectory"]
        else:
            out["trajectory"] = trajectory.tolist()
        if not isfinite(out["min_clearance"]):
            out["min_clearance"] = None
        if not isfinite(out["min_robot_distance"]):
            out["min_robot_distance"] = None
        if (violations := out["violations"]) or not own:
            out["violations"] = [list(v) for v in violations]
        if not times:
            del out["reached_at_time"]
        if (heading := out["heading"]) is None:
            del out["heading"]
        else:
            out["heading"] = heading.tolist()
        if (error := out.get("formation_error")) is not None:
            out["formation_error"] = error.tolist()
            out.setdefault("formation_error_mean", None)
            out.setdefault("formation_error_max", None)
        elif "formation_error" in out:  # a RobotResult's, without one
            del out["formation_error"], out["formation_error_mean"], out["formation_error_max"]
    return robots
