"""The result of a run: named arrays, per-robot metrics, an honest end status."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from apfnav.analysis.fields import _info, record_head, robot_fields, run_status, side
from apfnav.analysis.robot import RobotResult, _robot_json
from apfnav.analysis.status import (
    NOT_GUIDED,
    STATUSES,
    GuideOutcome,
    GuideStatus,
    Status,
    run_status_codes,
    status_codes,
)
from apfnav.io.atomic import atomic_write_text
from apfnav.world.scenario import Scenario

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

__all__ = ["STATUSES", "Result", "RobotResult", "Status", "run_status_codes", "status_codes"]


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
    guide : GuideOutcome, optional
        What the grid guide found (beyond the paper): required for a scenario with
        ``guide = "grid"`` (the engine gives it), ``not_used`` otherwise.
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
    guide: GuideOutcome | None = None

    def __post_init__(self) -> None:
        guided = self.scenario.guide != "none"
        if guided and (self.guide is None or self.guide.status == "not_used"):
            raise TypeError("a guided run's Result needs the guide's outcome (guide=...)")
        if not guided and self.guide is not None and self.guide != NOT_GUIDED:
            raise TypeError("a run without a guide has the guide outcome 'not_used'")

    @property
    def guide_status(self) -> GuideStatus:
        """The grid guide's outcome: ``route``, ``no_route`` or ``not_used`` (beyond the paper).

        ``no_route``: no route joins the leader's start to the goal on the guide's map (one
        of them walled in); the leader then followed the plain goal attraction.
        """
        return (self.guide or NOT_GUIDED).status

    @property
    def guide_route_length(self) -> float | None:
        """Length of the guide's route, start to goal (``None`` without a route)."""
        return (self.guide or NOT_GUIDED).route_length

    @property
    def method(self) -> str:
        """``"classic"`` or ``"perpendicular"``."""
        return self.scenario.method

    @property
    def side(self) -> str | None:
        """The perpendicular side, or ``None`` for the classic method."""
        return side(self.scenario)

    @property
    def iterations(self) -> int:
        """Number of iterations run."""
        return int(self.force.shape[0])

    @cached_property
    def robots(self) -> list[RobotResult]:
        """One :class:`RobotResult` per robot, in scenario order."""
        return [RobotResult(**fields) for fields in self._fields]

    @cached_property
    def _codes(self) -> list[int]:
        # each robot's status code (given by a batch, or from the metrics table)
        codes = status_codes(self.metrics) if self.codes is None else self.codes
        out: list[int] = codes.tolist()
        return out

    @cached_property
    def _fields(self) -> list[dict[str, Any]]:
        # each robot's RobotResult fields, computed once (to_dict reads them without the objects)
        complete = self.iterations > 0 and self.trajectory.shape[0] == self.iterations + 1
        return robot_fields(
            self.scenario,
            self.metrics.tolist(),  # plain floats: one conversion for every field
            self._codes,
            self.trajectory,
            violations=self.violations,
            heading=self.heading,
            follow=self.leader_follower_distance if complete else None,
            formation=self.formation_error if complete else {},
        )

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
        return run_status(self._codes, _info(self.scenario).leader)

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
            ``robots`` (:meth:`RobotResult.to_dict` each), with a guide ``guide_status``
            and ``guide_route_length``, and, when the whole trajectory is kept,
            ``leader_follower_distance``.
        """
        out = record_head(
            self.scenario,
            self.scenario.parameters() if parameters is None else parameters,
            self.iterations,
            self.status,
            [_robot_json(f, self.scenario.duration is not None) for f in self._fields],
            self.guide or NOT_GUIDED,
        )
        if self.trajectory.shape[0] == self.iterations + 1:
            # a result that keeps part of the trajectory (a batch's) has none
            out["leader_follower_distance"] = {
                k: v.tolist() for k, v in self.leader_follower_distance.items()
            }
        if moving := self.obstacle_positions:
            out["obstacle_positions"] = {k: v.tolist() for k, v in moving.items()}
        return out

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
