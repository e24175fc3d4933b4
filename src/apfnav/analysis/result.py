"""The result of a run: named arrays, per-robot metrics, an honest end status."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from apfnav.analysis.follow import settling_iteration
from apfnav.analysis.robot import RobotResult, _robot_json
from apfnav.analysis.status import STATUSES, Status, run_status_codes, status_codes
from apfnav.io.atomic import atomic_write_text
from apfnav.physics.schema import STALL_KINDS, column
from apfnav.world.cache import ScenarioCache
from apfnav.world.scenario import Scenario

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

__all__ = ["STATUSES", "Result", "RobotResult", "Status", "run_status_codes", "status_codes"]


# the metrics columns a robot's result reads
_REACHED, _PATH_LENGTH, _FIRST_VIOLATION, _VIOLATED, _STALLED_AT = (
    column(name)
    for name in ("reached_at", "path_length", "first_violation", "violated_obstacle", "stalled_at")
)
_MIN_CLEARANCE, _FINAL_DISTANCE, _MIN_ROBOT_DISTANCE, _STALL_KIND = (
    column(name) for name in ("min_clearance", "final_distance", "min_robot_distance", "stall_kind")
)


class _Info(NamedTuple):
    # what a result reads of its scenario, derived once per scenario object
    names: list[str]
    order: list[int]
    leader: int
    moving: bool


_INFO: ScenarioCache[_Info] = ScenarioCache()


def _info(s: Scenario) -> _Info:
    return _INFO.get(s, _derive)


def _derive(s: Scenario) -> _Info:
    moving = any(o.kind == "moving" for o in s.obstacles)
    return _Info(s.robot_names, s.obstacle_order, s.leader_index, moving)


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


@dataclass(frozen=True)
class Result:
    """Everything a run produced.

    Attributes
    ----------
    scenario : Scenario
        The scenario as run (overrides applied).
    trajectory : ndarray, shape (iterations + 1, R, 2)
        Positions of every robot, the start first.
    force : ndarray, shape (iterations, R, 2)
        Total force on every robot at each step (zero once the leader holds at the goal).
    metrics : ndarray, shape (R, len(METRIC_NAMES))
        The raw metrics table of :func:`apfnav.physics.metrics.compute`.
    violations : ndarray, shape (K, 3), optional
        Every violation episode, rows ``(robot, step, what)`` of
        :func:`apfnav.physics.metrics.violations`; if ``None``, only the first one of each robot
        (from the table) is listed.
    heading : ndarray, shape (iterations + 1, R), optional
        Every robot's heading per position, as :func:`apfnav.physics.kernel.run` writes it
        (``None`` when not kept).
    """

    scenario: Scenario
    trajectory: NDArray[np.float64]
    force: NDArray[np.float64]
    metrics: NDArray[np.float64]
    violations: NDArray[np.int64] | None = None
    heading: NDArray[np.float64] | None = None
    #: The robots' :func:`~apfnav.analysis.status.status_codes` when the caller has them
    #: (a batch computes every robot's at once); computed from :attr:`metrics` otherwise.
    codes: NDArray[np.int8] | None = field(default=None, repr=False, compare=False)

    @property
    def method(self) -> str:
        """``"classic"`` or ``"perpendicular"``."""
        return self.scenario.method

    @property
    def side(self) -> str | None:
        """The perpendicular side, or ``None`` for the classic method."""
        return None if self.scenario.method == "classic" else self.scenario.side

    @property
    def iterations(self) -> int:
        """Number of iterations run."""
        return int(self.force.shape[0])

    @cached_property
    def robots(self) -> list[RobotResult]:
        """One :class:`RobotResult` per robot, in scenario order."""
        return [RobotResult(**fields) for fields in self._fields]

    @cached_property
    def _fields(self) -> list[dict[str, Any]]:
        # each robot's RobotResult fields, computed once (to_dict reads them without the objects)
        out = []
        names, order, leader, _ = _info(self.scenario)
        complete = self.iterations > 0 and self.trajectory.shape[0] == self.iterations + 1
        follow = self.leader_follower_distance if complete else {}
        formation = self.formation_error if complete else {}
        table = self.metrics.tolist()  # plain floats: one conversion for every field
        codes = (status_codes(self.metrics) if self.codes is None else self.codes).tolist()
        arrived = _opt_int(table[leader][_REACHED])
        for i, robot in enumerate(self.scenario.robots):
            row = table[i]
            path_length = row[_PATH_LENGTH]
            path_ratio = settled_at = None
            if robot.follows is None:
                straight = math.dist(self.scenario.goal.position, robot.start)
                path_ratio = path_length / straight if straight > 0.0 else None
            elif complete:
                settled_at = settling_iteration(
                    follow[robot.name], robot.min_distance, self.scenario.dt * robot.k_a
                )
            violation = _opt_int(row[_FIRST_VIOLATION])
            v = int(row[_VIOLATED])
            violated = (
                None
                if violation is None
                else (f"obstacles[{order[v]}]" if v >= 0 else names[-2 - v])
            )
            stalled_at = _opt_int(row[_STALLED_AT])
            status = STATUSES[codes[i]]
            events = (
                [(k, w) for r, k, w in self.violations.tolist() if r == i]
                if self.violations is not None
                else ([] if violation is None else [(violation, v)])
            )
            reached_at = _opt_int(row[_REACHED])
            out.append(
                dict(
                    name=robot.name,
                    role=robot.role,
                    target="goal" if robot.follows is None else robot.follows,
                    trajectory=self.trajectory[:, i, :],
                    status=status,
                    reached_at=reached_at,
                    reached_at_time=None if reached_at is None else reached_at * self.scenario.dt,
                    min_clearance=row[_MIN_CLEARANCE],
                    first_violation=violation,
                    violated=violated,
                    path_length=path_length,
                    final_distance=row[_FINAL_DISTANCE],
                    stalled_at=stalled_at,
                    min_robot_distance=row[_MIN_ROBOT_DISTANCE],
                    violations=[
                        (k, f"obstacles[{order[w]}]" if w >= 0 else names[-2 - w])
                        for k, w in events
                    ],
                    stall_kind=STALL_KINDS[int(row[_STALL_KIND])],
                    path_ratio=path_ratio,
                    settled_at=settled_at,
                    heading=(
                        self.heading[:, i]
                        if self.heading is not None
                        and robot.kinematics == "unicycle"
                        and self.heading.shape[0] == self.trajectory.shape[0]
                        else None
                    ),
                    **_formation_summary(formation.get(robot.name), arrived),
                )
            )
        return out

    @property
    def leader(self) -> RobotResult:
        """The leader's result."""
        return self.robots[self.scenario.leader_index]

    @property
    def status(self) -> Status:
        """The run's status: the worst of any robot's failures, else the leader's.

        ``collided`` if any robot collided, else ``stalled`` if any robot ends stalled (a
        stalled follower is never hidden behind a leader that reached its goal), else the
        leader's status.
        """
        statuses = [f["status"] for f in self._fields]
        for failure in ("collided", "stalled"):
            if failure in statuses:
                return failure
        return statuses[_info(self.scenario).leader]  # type: ignore[no-any-return]

    @property
    def goal_distance(self) -> NDArray[np.float64]:
        """Leader–goal distance per position, shape ``(iterations + 1,)``."""
        d = self.leader.trajectory - np.asarray(self.scenario.goal.position)
        return np.asarray(np.hypot(d[:, 0], d[:, 1]))

    @property
    def leader_follower_distance(self) -> dict[str, NDArray[np.float64]]:
        """For each follower, its distance to the robot it follows, per position."""
        index = {n: i for i, n in enumerate(self.scenario.robot_names)}
        out = {}
        for i, robot in enumerate(self.scenario.robots):
            if robot.follows is None:
                continue
            d = self.trajectory[:, i, :] - self.trajectory[:, index[robot.follows], :]
            out[robot.name] = np.asarray(np.hypot(d[:, 0], d[:, 1]))
        return out

    @property
    def formation_error(self) -> dict[str, NDArray[np.float64]]:
        """For each follower with an offset, its distance to the offset point, per position.

        Beyond the paper; computed by :func:`apfnav.physics.formation.formation_error` from
        the trajectory and the headings (empty when no follower has an offset or the
        headings were not kept).
        """
        s = self.scenario
        if self.heading is None or all(r.offset == (0.0, 0.0) for r in s.robots):
            return {}
        from apfnav.physics.formation import formation_error

        index = {n: i for i, n in enumerate(s.robot_names)}
        target = np.array([-1 if r.follows is None else index[r.follows] for r in s.robots])
        offset = np.array([r.offset for r in s.robots], dtype=np.float64)
        out = np.empty(self.heading.shape, dtype=np.float64)
        formation_error(
            np.ascontiguousarray(self.trajectory, dtype=np.float64),
            np.ascontiguousarray(self.heading, dtype=np.float64),
            target.astype(np.int64),
            offset,
            out,
        )
        return {r.name: out[:, i] for i, r in enumerate(s.robots) if r.offset != (0.0, 0.0)}

    @property
    def obstacle_positions(self) -> dict[str, NDArray[np.float64]]:
        """Each moving obstacle's centre per position, by ``obstacles[j]`` (beyond the paper).

        The same tracks the run saw (:meth:`apfnav.world.model.Obstacle.track` at the times
        ``k·dt``); empty when no obstacle moves or only part of the run was kept.
        """
        s = self.scenario
        if not _info(s).moving or self.trajectory.shape[0] != self.iterations + 1:
            return {}  # nothing moves, or only part of the run kept
        times = np.arange(self.trajectory.shape[0], dtype=np.float64) * s.dt
        return {
            f"obstacles[{j}]": o.track(times)
            for j, o in enumerate(s.obstacles)
            if o.kind == "moving"
        }

    @property
    def obstacle_trajectory(self) -> NDArray[np.float64] | None:
        """Every obstacle's centre per position, ``(positions, M, 2)``, when any moves.

        Static discs stay where they are; a polygon's row is the mean of its vertices. ``None``
        when no obstacle moves (or only part of the run was kept).
        """
        moving = self.obstacle_positions
        if not moving:
            return None
        n = self.trajectory.shape[0]
        rows = []
        for j, o in enumerate(self.scenario.obstacles):
            if o.vertices is not None:
                rows.append(np.tile(np.mean(np.asarray(o.vertices), axis=0), (n, 1)))
            else:
                rows.append(moving.get(f"obstacles[{j}]", o.track(np.zeros(n))))
        return np.stack(rows, axis=1)

    def to_dict(self, *, parameters: dict[str, Any] | None = None) -> dict[str, Any]:
        """Return the result as a JSON-ready dictionary (the result contract of the README).

        Parameters
        ----------
        parameters : dict, optional
            The scenario's :meth:`~apfnav.Scenario.parameters` when the caller has them
            (put in as given, not copied); computed here otherwise.

        Returns
        -------
        dict
            ``apfnav_version``, ``parameters`` (:meth:`apfnav.Scenario.parameters`),
            ``scenario``, ``method``, ``side``, ``iterations``, ``dt``, ``status``,
            ``robots`` (:meth:`RobotResult.to_dict` each) and, when the whole trajectory is
            kept, ``leader_follower_distance``.
        """
        from apfnav._version import __version__

        return {
            "apfnav_version": __version__,
            "parameters": self.scenario.parameters() if parameters is None else parameters,
            "scenario": self.scenario.name,
            "method": self.method,
            "side": self.side,
            "iterations": self.iterations,
            "dt": self.scenario.dt,
            "status": self.status,
            "robots": [_robot_json(f, self.scenario.duration is not None) for f in self._fields],
            **(
                {
                    "leader_follower_distance": {
                        k: v.tolist() for k, v in self.leader_follower_distance.items()
                    }
                }
                if self.trajectory.shape[0] == self.iterations + 1
                else {}  # a result that keeps part of the trajectory (a batch's) has none
            ),
            **(
                {"obstacle_positions": {k: v.tolist() for k, v in moving.items()}}
                if (moving := self.obstacle_positions)
                else {}
            ),
        }

    def to_json(self) -> str:
        """Return :meth:`to_dict` as strict JSON text (no NaN or infinity).

        Returns
        -------
        str
            The JSON text, indented by one space, ending in a newline.
        """
        return json.dumps(self.to_dict(), allow_nan=False, indent=1) + "\n"

    def save(self, path: str | Path) -> Path:
        """Write :meth:`to_json` to ``path`` atomically (temporary file, then rename).

        Parameters
        ----------
        path : str or Path
            Output file.

        Returns
        -------
        Path
            The file written.
        """
        return atomic_write_text(path, self.to_json())

    def plot(self, ax: Axes | None = None, **kwargs: Any) -> Any:
        """Plot the paths; delegates to :func:`apfnav.viz.plotting.plot_paths`.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; a new figure if ``None``.
        **kwargs
            Passed on to :func:`apfnav.viz.plotting.plot_paths`.

        Returns
        -------
        Any
            What the plotting function returns (the artists it drew).
        """
        from apfnav.viz.plotting import plot_paths

        return plot_paths(self, ax=ax, **kwargs)

    def animate(self, path: str | Path | None = None, **kwargs: Any) -> Any:
        """Animate the run; delegates to :mod:`apfnav.viz.animate`.

        Parameters
        ----------
        path : str or Path, optional
            Write the animation there (``.gif``, or ``.mp4`` when ffmpeg is installed) with
            :func:`apfnav.viz.animate.save_animation`; if ``None``, build it only
            (:func:`apfnav.viz.animate.animation`).
        **kwargs
            Passed on (``every``, ``trail``, ``fps``, ``field``, ``forces``...).

        Returns
        -------
        Any
            The file written, or the animation's artists when ``path`` is ``None``.
        """
        from apfnav.viz import animate

        if path is None:
            return animate.animation(self, **kwargs)
        return animate.save_animation(self, path, **kwargs)
