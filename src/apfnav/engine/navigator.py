"""A scenario's methods one step at a time, for robots apfnav does not simulate.

:class:`Navigator` holds what the time loop carries from step to step (the positions so far,
which the methods' windows look back on, the headings, the unicycles' speeds, the held flags,
the escape state and the guide's place on its route) and, given the latest observation, runs
one iteration of the loop on it (:func:`apfnav.physics.stepper.advance`: the loop's own step,
compiled once) and returns the :class:`Command` for every robot. Fed back through the loop's
own update (:meth:`Command.apply`), the commands give :func:`apfnav.simulate`'s trajectory
and forces to the last bit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from apfnav.engine.direct import Direct, type_key
from apfnav.engine.messages import Odometry, Twist, Vector3
from apfnav.engine.scenario_tables import shape_tables, to_arrays
from apfnav.engine.simulate import resolve
from apfnav.physics import stepper, structs
from apfnav.physics.escape import STATE_COLUMNS, new_state
from apfnav.physics.unicycle import arc_step
from apfnav.world.scenario import Scenario

__all__ = ["STATE_COLUMNS", "Command", "Navigator"]

_ADVANCE = Direct(stepper.advance)
_CAPACITY = 64  # rows of history kept at first (doubled when full)


@dataclass(frozen=True)
class Command:
    """The command of one step for every robot, and what it was computed from.

    Attributes
    ----------
    k : int
        The loop's iteration (time ``t = k * dt``).
    dt : float
        The scenario's step.
    velocity : ndarray, shape (R, 2)
        A holonomic robot's velocity command, world frame: ``dt * F`` limited to
        ``max_step``, per unit time (``F`` itself when not limited). A unicycle's row is its
        mean velocity over the step.
    v, omega : ndarray, shape (R,)
        A unicycle's speed and turn rate (the loop's controller); NaN for a holonomic robot.
    step : ndarray, shape (R, 2)
        The displacement the loop makes this step (``dt * velocity`` for a holonomic robot,
        to the last bit unless ``max_step`` limits it; then within a unit in the last place).
    force : ndarray, shape (R, 2)
        The total force on every robot (zero for a robot held at the goal).
    heading : ndarray, shape (R,)
        The headings the step was computed at (radians).
    unicycle, held : ndarray of bool, shape (R,)
        Which robots are unicycles; which hold at the goal (reached).
    state : ndarray, shape (R, len(STATE_COLUMNS))
        The methods' state after the step (:mod:`apfnav.physics.escape`: the guide's place on
        its route, the escape's mode, ...), columns :data:`STATE_COLUMNS`.
    """

    k: int
    dt: float
    velocity: NDArray[np.float64]
    v: NDArray[np.float64]
    omega: NDArray[np.float64]
    step: NDArray[np.float64]
    force: NDArray[np.float64]
    heading: NDArray[np.float64]
    unicycle: NDArray[np.bool_]
    held: NDArray[np.bool_]
    state: NDArray[np.float64]

    @property
    def t(self) -> float:
        """The time of the step, ``k * dt``."""
        return self.k * self.dt

    def apply(
        self, positions: ArrayLike, headings: ArrayLike | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The loop's own update: where the robots are after the command, and their headings.

        A holonomic robot moves by :attr:`step` (its heading is unchanged: the navigator keeps
        its direction of travel itself); a unicycle drives the exact arc of ``(v, omega)``
        for ``dt`` (:func:`apfnav.physics.unicycle.arc_step`).

        Parameters
        ----------
        positions : array_like, shape (R, 2)
            The positions the command was computed at.
        headings : array_like, shape (R,), optional
            Their headings (default: :attr:`heading`).

        Returns
        -------
        tuple of ndarray
            The positions ``(R, 2)`` and headings ``(R,)`` after the step.
        """
        q = np.array(positions, dtype=np.float64)
        h = np.array(self.heading if headings is None else headings, dtype=np.float64)
        nq = q + self.step
        for i in np.flatnonzero(self.unicycle):
            x, y, th = arc_step(q[i, 0], q[i, 1], h[i], self.v[i], self.omega[i], self.dt)
            nq[i] = (x, y)
            h[i] = th
        return nq, h

    def to_twists(self, frame: Literal["body", "world"] = "body") -> list[Twist]:
        """Each robot's command as a ``geometry_msgs/Twist`` (a ``cmd_vel``).

        Parameters
        ----------
        frame : {"body", "world"}
            A unicycle's twist is always in its own frame (``linear.x = v``,
            ``angular.z = omega``). A holonomic robot's velocity is turned into its frame by
            :attr:`heading` (``"body"``, ROS's convention for ``cmd_vel``: give the robot's
            real headings to :meth:`Navigator.step`) or left in the world frame.

        Returns
        -------
        list of Twist
            One per robot.
        """
        if frame not in ("body", "world"):
            raise ValueError(f"frame must be 'body' or 'world', not {frame!r}")
        twists = []
        for i in range(self.velocity.shape[0]):
            if self.unicycle[i]:
                lin = Vector3(x=float(self.v[i]))
                twists.append(Twist(linear=lin, angular=Vector3(z=float(self.omega[i]))))
                continue
            vx, vy = float(self.velocity[i, 0]), float(self.velocity[i, 1])
            if frame == "body":
                c, s = np.cos(self.heading[i]), np.sin(self.heading[i])
                vx, vy = float(c * vx + s * vy), float(c * vy - s * vx)
            twists.append(Twist(linear=Vector3(x=vx, y=vy)))
        return twists


class Navigator:
    """The step-by-step navigator of a scenario: its forces, methods, team and map.

    Parameters
    ----------
    scenario : Scenario
        The scenario (its robots' starts are not read: each step's positions are).
    method : str, optional
        Run it as this method runs it (as in :func:`apfnav.simulate`).

    Examples
    --------
    >>> from apfnav import builtin, simulate
    >>> nav = Navigator(builtin("paper-1"))
    >>> q = [[0.0, 0.0]]
    >>> for _ in range(100):
    ...     cmd = nav.step(q)
    ...     q, _h = cmd.apply(q)
    >>> bool((q == simulate(builtin("paper-1")).trajectory[-1]).all())
    True
    """

    def __init__(self, scenario: Scenario, *, method: str | None = None) -> None:
        self.scenario = resolve(scenario, method=method)
        a = to_arrays(self.scenario)
        self._robots = a.robots
        self._scalars = a.scalars
        self._base = a.obstacles
        self.dt = float(a.scalars["dt"][0])
        self.n_robots = int(a.robots.shape[0])
        self._unicycle = a.robots["unicycle"].copy()
        self.reset()

    def reset(self) -> None:
        """Start over: no history, no escape under way, the guide at the start of its route."""
        n = self.n_robots
        self._traj = np.zeros((_CAPACITY, n, 2))
        self._heading = np.zeros((_CAPACITY, n))
        self._heading[0] = self._robots["heading"]
        self._force = np.zeros((_CAPACITY, n, 2))
        self._speed = np.zeros(n)
        self._held = np.zeros(n, dtype=np.bool_)
        self._state = new_state(n)
        self._obstacles = self._base
        movers = self._base.movers.shape[0]
        self._horizon = self._base.tracks.shape[0] // movers if movers else None
        self._discs = self._base.discs
        self._layout = stepper.layout(self._robots, self._discs, self._scalars, self._traj)
        self._k = 0
        self._key = type_key(self._args(np.empty((n, len(stepper.COMMAND_COLUMNS)))))

    @property
    def k(self) -> int:
        """The iteration the next :meth:`step` runs (unless its ``t`` says another)."""
        return self._k

    def _args(self, command: NDArray[np.float64]) -> tuple[Any, ...]:
        work, cells, grid = self._layout
        return (
            self._traj,
            self._force,
            self._heading,
            self._speed,
            self._held,
            self._robots,
            self._obstacles,
            self._state,
            work,
            cells,
            grid,
            self._scalars,
            command,
        )

    def step(
        self,
        positions: ArrayLike,
        headings: ArrayLike | None = None,
        velocities: ArrayLike | None = None,
        obstacles: ArrayLike | None = None,
        t: float | None = None,
    ) -> Command:
        """The command for every robot from the latest observation.

        Parameters
        ----------
        positions : array_like, shape (R, 2)
            Every robot's position, world frame.
        headings : array_like, shape (R,), optional
            Headings (radians); NaN or none: the navigator's own (a unicycle's from its
            commands, a holonomic robot's direction of travel, which followers' offset frames
            use).
        velocities : array_like, shape (R, 2), optional
            World-frame velocities: a unicycle's speed becomes its component along its
            heading (the controller limits the change of speed from it); a holonomic robot's
            is not read (the loop's holonomic robots have no inertia).
        obstacles : array_like, shape (M, 2) or (M, 3), optional
            The static discs as observed from now on: ``M`` centres of the scenario's discs
            (their radii kept), or ``M`` rows ``x, y, radius``. Moving discs stay where the
            scenario's motion puts them at time ``t``.
        t : float, optional
            The time; the step is iteration ``round(t / dt)``, later than the last one (the
            iterations skipped see the robots where they are now). Default: the next one.

        Returns
        -------
        Command
            The command and what it was computed from.

        Raises
        ------
        ValueError
            If an array has the wrong shape, or ``t`` is not later than the last step.
        """
        speeds = None
        if velocities is not None:
            vel = self._rows(velocities, "velocities")
            h = self._heading[self._k] if headings is None else np.asarray(headings, float)
            speeds = vel[:, 0] * np.cos(h) + vel[:, 1] * np.sin(h)
        return self._step(positions, headings, speeds, obstacles, t)

    def step_odometry(
        self, odometry: Sequence[Odometry], obstacles: ArrayLike | None = None,
        t: float | None = None,
    ) -> Command:  # fmt: skip
        """The command from one ``nav_msgs/Odometry`` per robot (see :meth:`step`).

        The pose gives the position and, for a unicycle, the heading (the yaw of its
        orientation) and the speed (its twist's ``linear.x``); a holonomic robot's yaw is not
        its direction of travel, so the navigator keeps its own. The stamps are not read:
        give ``t`` to say the time.

        Parameters
        ----------
        odometry : sequence of Odometry, length R
            In the scenario's robot order.
        obstacles, t : optional
            As in :meth:`step`.

        Returns
        -------
        Command
            As :meth:`step`; :meth:`Command.to_twists` turns it into ``cmd_vel`` messages.
        """
        if len(odometry) != self.n_robots:
            raise ValueError(f"odometry: {len(odometry)} messages for {self.n_robots} robots")
        q = [(o.pose.pose.position.x, o.pose.pose.position.y) for o in odometry]
        pairs = list(zip(odometry, self._unicycle.tolist(), strict=True))
        h = [o.pose.pose.orientation.yaw() if u else float("nan") for o, u in pairs]
        v = np.array([o.twist.twist.linear.x if u else 0.0 for o, u in pairs])
        return self._step(q, h, v, obstacles, t)

    def _rows(self, value: ArrayLike, name: str) -> NDArray[np.float64]:
        a = np.asarray(value, dtype=np.float64)
        if a.shape != (self.n_robots, 2):
            raise ValueError(f"{name}: shape {a.shape}, expected ({self.n_robots}, 2)")
        return a

    def _step(
        self,
        positions: ArrayLike,
        headings: ArrayLike | None,
        speeds: NDArray[np.float64] | None,
        obstacles: ArrayLike | None,
        t: float | None,
    ) -> Command:
        q = self._rows(positions, "positions")
        k = self._k
        if t is not None:
            k = round(t / self.dt)
            if k < self._k:
                raise ValueError(
                    f"t={t}: not later than the last step (t={(self._k - 1) * self.dt})"
                )
        self._reserve(k)
        if k > self._k:  # iterations skipped: the robots stood where they are now
            self._traj[self._k : k] = q
            self._heading[self._k + 1 : k + 1] = self._heading[self._k]
        self._traj[k] = q
        if headings is not None:
            h = np.asarray(headings, dtype=np.float64)
            if h.shape != (self.n_robots,):
                raise ValueError(f"headings: shape {h.shape}, expected ({self.n_robots},)")
            self._heading[k] = np.where(np.isnan(h), self._heading[k], h)
        if speeds is not None:
            self._speed[self._unicycle] = speeds[self._unicycle]
        if obstacles is not None:
            self._observe(obstacles)
        command = np.empty((self.n_robots, len(stepper.COMMAND_COLUMNS)))
        _ADVANCE(self._key, k, *self._args(command))
        self._k = k + 1
        return Command(
            k=k,
            dt=self.dt,
            velocity=command[:, 0:2],
            v=command[:, 2],
            omega=command[:, 3],
            step=command[:, 4:6],
            force=self._force[k].copy(),
            heading=self._heading[k].copy(),
            unicycle=self._unicycle,
            held=self._held.copy(),
            state=self._state.copy(),
        )

    def _reserve(self, k: int) -> None:
        # rows k + 1 of the history, and row k of the moving discs' tracks
        rows = self._traj.shape[0]
        if k + 2 > rows:
            size = max(2 * rows, k + 2)
            for name in ("_traj", "_heading", "_force"):
                old = getattr(self, name)
                new = np.zeros((size, *old.shape[1:]))
                new[:rows] = old
                setattr(self, name, new)
        if self._horizon is not None and k >= self._horizon:
            n = max(2 * self._horizon, k + 1)
            longer = self.scenario.with_overrides(iterations=n - 1)
            _p, _v, movers, tracks, bends = shape_tables(longer)
            self._obstacles = self._obstacles._replace(movers=movers, tracks=tracks, bends=bends)
            self._horizon = n

    def _observe(self, obstacles: ArrayLike) -> None:
        o = np.asarray(obstacles, dtype=np.float64)
        m = self._base.discs.shape[0]
        if o.ndim == 2 and o.shape[1] == 3:
            discs = structs.table(structs.DISC, o.shape[0], centre=o[:, :2], radius=o[:, 2])
        elif o.shape == (m, 2):
            discs = structs.table(structs.DISC, m, centre=o, radius=self._base.discs["radius"])
        else:
            raise ValueError(
                f"obstacles: shape {o.shape}, expected ({m}, 2) centres of the scenario's"
                " discs or (M, 3) rows x, y, radius"
            )
        self._obstacles = self._obstacles._replace(discs=discs)
        self._layout = stepper.layout(self._robots, discs, self._scalars, self._traj)
