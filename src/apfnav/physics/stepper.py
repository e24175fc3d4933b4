"""One iteration of the time loop on state the caller holds: the compiled half of the navigator.

:func:`advance` runs exactly one ``_advance`` of :mod:`apfnav.physics.kernel` (the loop's own
step, inlined: the same code, not a copy) at iteration ``k`` on arrays the caller keeps from
call to call (the positions so far, the headings, the unicycles' speeds, the held flags, the
methods' state), then writes the command that step amounts to for every robot: the velocity of
a holonomic robot, the speed and turn rate of a unicycle (the loop's controller,
:func:`apfnav.physics.unicycle.unicycle_command`, evaluated again on the same inputs). A
caller that feeds the command back through the loop's own update gets the loop's trajectory
to the last bit. :class:`apfnav.engine.navigator.Navigator` is that caller.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401
from apfnav.physics.grid import obstacle_layout
from apfnav.physics.kernel import _advance, _clipped_step, _reach
from apfnav.physics.laws import _lit
from apfnav.physics.structs import Obstacles
from apfnav.physics.unicycle import unicycle_command

__all__ = ["COMMAND_COLUMNS", "advance", "layout"]

#: Columns of the command table :func:`advance` writes, one row per robot: the velocity
#: ``(vx, vy)`` (a unicycle's: its mean over the step), the unicycle's speed ``v`` and turn
#: rate ``omega`` (NaN for a holonomic robot), and the step ``(dx, dy)`` the loop takes.
COMMAND_COLUMNS = ("vx", "vy", "v", "omega", "dx", "dy")

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")
_loop_jit = numba.njit(cache=True, nogil=True, error_model="numpy", _nrt=False)

Table = NDArray[Any]  # a structured array of apfnav.physics.structs


@_jit
def layout(
    robots: Table, discs: Table, scalars: Table, like: NDArray[np.floating]
) -> tuple[NDArray[np.floating], NDArray[np.int64], NDArray[np.float64]]:
    """The obstacle layout :func:`apfnav.physics.kernel.run` builds once per run. Compiled.

    Parameters
    ----------
    robots : ndarray of ROBOT, shape (R,)
        The team.
    discs : ndarray of DISC, shape (M,)
        The static discs.
    scalars : ndarray of SCALARS, shape (1,)
        The scenario's scalars.
    like : ndarray
        An array of the run's precision.

    Returns
    -------
    tuple of ndarray
        ``work``, ``cells``, ``grid`` of :func:`apfnav.physics.grid.obstacle_layout`.
    """
    s = scalars[0]
    work, cells, grid = obstacle_layout(discs, _reach(robots, s, like), _lit(0.0, like))
    return work, cells, grid


@_loop_jit
def advance(
    k: int,
    trajectory: NDArray[np.floating],
    force: NDArray[np.floating],
    heading: NDArray[np.floating],
    speed: NDArray[np.floating],
    held: NDArray[np.bool_],
    robots: Table,
    obstacles: Obstacles,
    state: NDArray[np.float64],
    work: NDArray[np.floating],
    cells: NDArray[np.int64],
    grid: NDArray[np.float64],
    scalars: Table,
    command: NDArray[np.floating],
) -> None:
    """Iteration ``k`` of the time loop, and the command it amounts to. Compiled.

    Reads row ``k`` of ``trajectory`` and ``heading`` (and the rows before it that the
    methods' windows look back on), writes row ``k + 1`` of both and row ``k`` of
    ``force``, updates ``speed``, ``held`` and ``state`` in place, exactly as iteration ``k``
    of :func:`apfnav.physics.kernel.run` does with the same arrays.

    Parameters
    ----------
    k : int
        The iteration.
    trajectory : ndarray, shape (K, R, 2)
        The positions, ``K > k + 1``.
    force : ndarray, shape (K', R, 2)
        The forces, ``K' > k``.
    heading : ndarray, shape (K, R)
        The headings.
    speed : ndarray, shape (R,)
        The unicycles' speeds (the previous step's; 0 at the start).
    held : ndarray of bool, shape (R,)
        Which robots hold at the goal.
    robots, obstacles, scalars
        As in :func:`apfnav.physics.kernel.run`; moving discs' tracks must have row ``k``.
    state : ndarray, shape (R, len(STATE_COLUMNS))
        The methods' state (:mod:`apfnav.physics.escape`).
    work, cells, grid : ndarray
        The obstacle layout (:func:`layout`).
    command : ndarray, shape (R, len(COMMAND_COLUMNS))
        Written: one row per robot (:data:`COMMAND_COLUMNS`).

    Returns
    -------
    None
        The results are written into the arrays.
    """
    s = scalars[0]
    n_robots = trajectory.shape[1]
    for i in range(n_robots):
        command[i, 2] = speed[i]  # the speed before the step, which the controller reads
    _advance(
        k, trajectory, force, heading, speed, held, robots, obstacles, state, work, cells, grid, s
    )
    dt = _lit(s.dt, trajectory)
    nan = _lit(math.nan, trajectory)
    for i in range(n_robots):
        robot = robots[i]
        qx = trajectory[k, i, 0]
        qy = trajectory[k, i, 1]
        fx = force[k, i, 0]
        fy = force[k, i, 1]
        v_prev = command[i, 2]
        lim = _lit(robot.max_step, qx)
        if robot.unicycle:
            if held[i] and not (v_prev > 0.0 and robot.max_accel < math.inf):
                v = _lit(0.0, qx)
                omega = _lit(0.0, qx)
            else:  # steered, or braking at the goal (a zero force)
                v, omega = unicycle_command(
                    fx,
                    fy,
                    heading[k, i],
                    v_prev,
                    dt,
                    _lit(robot.max_speed, qx),
                    _lit(robot.max_turn_rate, qx),
                    _lit(robot.max_accel, qx),
                    lim,
                )
            dx = trajectory[k + 1, i, 0] - qx
            dy = trajectory[k + 1, i, 1] - qy
            command[i, 0] = dx / dt
            command[i, 1] = dy / dt
            command[i, 2] = v
            command[i, 3] = omega
            command[i, 4] = dx
            command[i, 5] = dy
            continue
        sx, sy = _clipped_step(fx, fy, dt, lim)
        if sx == dt * fx and sy == dt * fy:
            # not clipped: the velocity is the force itself, so q + dt·velocity is the step
            command[i, 0] = fx
            command[i, 1] = fy
        else:
            command[i, 0] = sx / dt
            command[i, 1] = sy / dt
        command[i, 2] = nan
        command[i, 3] = nan
        command[i, 4] = sx
        command[i, 5] = sy
