"""Compiled simulation loop: synchronous explicit-Euler stepping of a robot team.

The loop calls the scalar laws of :mod:`apfnav.physics.laws` and nothing else for the physics. It is
the one loop used by :func:`apfnav.simulate` (one scenario) and by the batch engine (many
scenarios, each run by this same function), so a scenario gives bit-identical results
whichever way it is run. The batch engine's scenario-lane layout (:mod:`apfnav.physics.lanes`)
steps many small scenarios side by side with the same laws in the same order, and so gives
them bit for bit too.

What it takes (one scenario, ``R`` robots, ``M`` obstacles, ``N`` iterations): the named tables
of :mod:`apfnav.physics.structs`, never positional slots:

* ``robots``: a :data:`~apfnav.physics.structs.ROBOT` table ``(R,)``;
* ``obstacles``: an :class:`~apfnav.physics.structs.Obstacles`, one table per kind (discs);
* ``scalars``: a :data:`~apfnav.physics.structs.SCALARS` table of one row, the scenario's
  record (a table, not a bare record: an array crosses into compiled code faster);
* outputs ``trajectory`` ``(N + 1, R, 2)`` and ``force`` ``(N, R, 2)``, float64 or float32:
  their type is the precision of the run (the tables are float64 and each value is rounded
  to it where it enters the loop; the laws are written once for both).

How to add a field (a per-robot gain, say ``k_x``):

1. add the line ``("k_x", np.float64, (), 1.0)`` (name, type, shape, default) to
   :data:`~apfnav.physics.structs.ROBOT` with its documentation (or to the scenario's
   :data:`~apfnav.physics.structs.SCALARS`; a new kind of obstacle is a table of its own in
   :class:`~apfnav.physics.structs.Obstacles`);
2. fill it where a scenario is packed (:func:`apfnav.engine.simulate.to_arrays` and, for
   padded arrays, :meth:`apfnav.engine.packing.ScenarioBatch.from_arrays`); tables built
   without it take the default;
3. read it in the law that uses it, here: ``_lit(robots[i].k_x, qx)`` (the rounding to the
   run's precision).

Nothing else changes: the signatures of :func:`run`, :func:`step`, the batch entry and the
metrics take the tables whole, and a batch packs and slices every field alike. A method code
with its gains is a field of :data:`~apfnav.physics.structs.SCALARS`; an obstacle kind is a
field of :class:`~apfnav.physics.structs.Obstacles` (with its packing in
:func:`~apfnav.physics.structs.obstacles_of`) and its sum beside :func:`_obstacle_sum`.

How the obstacle sum is evaluated (the order is part of the result, to the last bit):

* The obstacles are copied once per run into a structure-of-arrays layout padded to a
  multiple of :data:`LANES`, so that the compiler vectorises the law over obstacles.
* Obstacle ``p`` of that layout is added to partial sum ``p % LANES``, in increasing ``p``;
  the partial sums are then combined pairwise, ``((s0 + s1) + (s2 + s3)) + (...)``, and
  added to the attraction. Followers (moving obstacles of the leader) are added after, in
  robot order.
* With a finite influence radius the layout is sorted (stably) by the cell of a uniform grid
  whose cells are at least the influence reach wide, and a robot visits only the cells within
  reach (:mod:`apfnav.physics.grid`). Every skipped obstacle is beyond the influence radius,
  where the law is exactly zero, and the visited ones keep their partial sum and their order, so the
  grid and the all-pairs loop over the same layout give equal results.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401
from apfnav.physics.baselines import (
    _random_unit_xy,
)
from apfnav.physics.escape import LAST, PLACE, RANDOM, STATE_COLUMNS, _update
from apfnav.physics.force import LAW_CODES, _force_on
from apfnav.physics.formation import headings_or_initial
from apfnav.physics.grid import obstacle_layout
from apfnav.physics.laws import (
    _lit,
)
from apfnav.physics.stall import team_settled
from apfnav.physics.structs import Obstacles
from apfnav.physics.unicycle import arc_step, unicycle_command

__all__ = [
    "LAW_CODES",
    "robot_force",
    "run",
    "step",
]

# error_model="numpy": a division by zero gives inf/nan instead of raising, so no check
# (and no branch) is inserted; the laws never divide by zero anyway. The time loop and what
# it inlines allocate nothing, so they are compiled without reference counting (_nrt=False):
# with it, every array handed to an inlined helper costs atomic reference-count updates in
# the innermost loop, more than the physics of a small scenario.
_jit = numba.njit(cache=True, nogil=True, error_model="numpy")
_loop_jit = numba.njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
_inline = numba.njit(cache=True, nogil=True, error_model="numpy", _nrt=False, inline="always")

Table = NDArray[Any]  # a structured array of apfnav.physics.structs
Record = Any  # one record of such a table


@_inline
def _escaping(
    k: int,
    i: int,
    trajectory: NDArray[np.floating],
    state: NDArray[np.float64],
    robots: Table,
    scalars: Record,
) -> bool:
    """The random escape (Barraquand & Latombe, 1991): whether robot ``i`` steps at random.

    On a standstill away from its target (it moved less than ``stall_threshold`` in total
    over the last ``stall_window`` steps; a follower within ``min_distance`` of the robot it
    follows is at its target, a leader at the goal is held and never asks), for the next
    ``random_steps`` steps a push of its free speed ``k_a`` in a seeded random direction
    (:func:`apfnav.physics.baselines.random_direction` of ``seed`` and ``k * R + i``) is
    added to the field's force, then the field alone acts
    again. A baseline, not the paper's method.
    """
    if state[i, RANDOM] == 0.0:
        w = scalars.stall_window
        if w <= 0 or k < w:
            return False
        moved = 0.0
        for m in range(k - w, k):
            dx = trajectory[m + 1, i, 0] - trajectory[m, i, 0]
            dy = trajectory[m + 1, i, 1] - trajectory[m, i, 1]
            moved += math.sqrt(dx * dx + dy * dy)
        if moved >= scalars.stall_threshold:
            return False
        j = robots[i].target
        if j >= 0:
            lx = trajectory[k, j, 0] - trajectory[k, i, 0]
            ly = trajectory[k, j, 1] - trajectory[k, i, 1]
            if math.sqrt(lx * lx + ly * ly) <= robots[i].min_distance:
                return False
        state[i, RANDOM] = float(scalars.random_steps)
    state[i, RANDOM] -= 1.0
    return True


@_inline
def _clipped_step(fx: float, fy: float, dt: float, lim: float) -> tuple[float, float]:
    # a holonomic robot's step: dt·F, scaled down to max_step ``lim`` when longer
    sx = dt * fx
    sy = dt * fy
    if lim < math.inf:
        n = math.sqrt(sx * sx + sy * sy)
        if n > lim:
            sx = sx * (lim / n)
            sy = sy * (lim / n)
    return sx, sy


@_inline
def _advance(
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
    scalars: Record,
) -> None:
    # One synchronous step: trajectory[k] -> trajectory[k + 1], heading[k] -> heading[k + 1],
    # force[k].
    dt = _lit(scalars.dt, trajectory)
    tol = _lit(scalars.tolerance, trajectory)
    goal_x = _lit(scalars.goal[0], trajectory)
    goal_y = _lit(scalars.goal[1], trajectory)
    for i in range(trajectory.shape[1]):
        qx = trajectory[k, i, 0]
        qy = trajectory[k, i, 1]
        theta = heading[k, i]
        heading[k + 1, i] = theta
        if robots[i].target < 0 and not held[i]:
            gx = goal_x - qx
            gy = goal_y - qy
            if math.sqrt(gx * gx + gy * gy) <= tol:
                held[i] = True
        if held[i]:
            force[k, i, 0] = 0.0
            force[k, i, 1] = 0.0
            if robots[i].unicycle and speed[i] > 0.0 and robots[i].max_accel < math.inf:
                # beyond the paper: a unicycle held at the goal is never steered again, but
                # it brakes along its heading within max_accel (no force: no command)
                zero = _lit(0.0, qx)
                v, omega = unicycle_command(
                    zero,
                    zero,
                    theta,
                    speed[i],
                    dt,
                    _lit(robots[i].max_speed, qx),
                    _lit(robots[i].max_turn_rate, qx),
                    _lit(robots[i].max_accel, qx),
                    _lit(robots[i].max_step, qx),
                )
                nx, ny, nth = arc_step(qx, qy, theta, v, omega, dt)
                speed[i] = v
                trajectory[k + 1, i, 0] = nx
                trajectory[k + 1, i, 1] = ny
                heading[k + 1, i] = nth
                continue
            trajectory[k + 1, i, 0] = qx
            trajectory[k + 1, i, 1] = qy
            speed[i] = 0.0
            continue
        if scalars.escape > 0 and robots[i].target < 0:
            _update(
                k,
                i,
                trajectory,
                state,
                goal_x,
                goal_y,
                scalars.escape,
                scalars.escape_window,
                _lit(scalars.escape_progress, qx),
            )
        fx, fy = _force_on(
            i, k, trajectory, heading, robots, obstacles, state, work, cells, grid, scalars
        )
        if scalars.random_steps > 0 and _escaping(k, i, trajectory, state, robots, scalars):
            k_a = _lit(robots[i].k_a, qx)
            ux, uy = _random_unit_xy(scalars.seed, k * trajectory.shape[1] + i)
            fx += k_a * _lit(ux, qx)  # the field still acts: a random push, not a blind step
            fy += k_a * _lit(uy, qx)
        force[k, i, 0] = fx
        force[k, i, 1] = fy
        lim = _lit(robots[i].max_step, qx)
        if robots[i].unicycle:
            # beyond the paper: the controller, then the exact arc (apfnav.physics.unicycle)
            v, omega = unicycle_command(
                fx,
                fy,
                theta,
                speed[i],
                dt,
                _lit(robots[i].max_speed, qx),
                _lit(robots[i].max_turn_rate, qx),
                _lit(robots[i].max_accel, qx),
                lim,
            )
            nx, ny, nth = arc_step(qx, qy, theta, v, omega, dt)
            speed[i] = v
            trajectory[k + 1, i, 0] = nx
            trajectory[k + 1, i, 1] = ny
            heading[k + 1, i] = nth
            continue
        sx, sy = _clipped_step(fx, fy, dt, lim)
        trajectory[k + 1, i, 0] = qx + sx
        trajectory[k + 1, i, 1] = qy + sy
        if scalars.frames and (sx != 0.0 or sy != 0.0):
            heading[k + 1, i] = math.atan2(sy, sx)  # a holonomic robot's direction of travel


@_loop_jit
def _steps(
    k0: int,
    k1: int,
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
    scalars: Record,
) -> None:
    # Iterations k0 .. k1 - 1: the time loop shared by run and step.
    for k in range(k0, k1):
        _advance(
            k,
            trajectory,
            force,
            heading,
            speed,
            held,
            robots,
            obstacles,
            state,
            work,
            cells,
            grid,
            scalars,
        )


@_jit
def _reach(robots: Table, scalars: Record, like: Any) -> float:
    # the influence radius plus the largest robot radius: beyond it from a disc's boundary
    # no robot feels it (the reach of the obstacle layout's grid)
    largest = 0.0
    for i in range(robots.shape[0]):
        largest = max(largest, robots[i].radius)
    return float(_lit(scalars.influence_radius + largest, like))


@_jit
def _fresh_state(n_robots: int) -> NDArray[np.float64]:
    # the state of a single step or force: no escape under way, no place on a route yet
    state = np.zeros((n_robots, len(STATE_COLUMNS)))
    for i in range(n_robots):
        state[i, PLACE] = -1.0
        state[i, LAST] = 0.0
    return state


@_jit
def robot_force(
    i: int,
    positions: NDArray[np.floating],
    robots: Table,
    obstacles: Obstacles,
    scalars: Table,
) -> tuple[float, float]:
    """Total force on robot ``i`` from one snapshot of positions, eqs (8)/(9) or (12)/(13).

    The leader (``target < 0``) is attracted to the goal and repelled by every obstacle
    and by every other robot (a moving obstacle: a disc of that robot's radius); a follower
    is attracted to the robot it follows while at least ``min_distance`` from it, and
    repelled by the obstacles only. Compiled; the same code as inside :func:`run` (which
    builds the obstacle layout once per run instead of once per call).

    Parameters
    ----------
    i : int
        The robot.
    positions : ndarray, shape (R, 2)
        The snapshot; its type is the precision of the evaluation.
    robots, obstacles, scalars
        As in :func:`run` (the robots' ``start`` is not read).

    Returns
    -------
    tuple of float
        ``(fx, fy)``.
    """
    s = scalars[0]  # the scenario's record
    work, cells, grid = obstacle_layout(
        obstacles.discs, _reach(robots, s, positions), _lit(0.0, positions)
    )
    snapshot = positions.copy().reshape((1, positions.shape[0], 2))
    state = _fresh_state(robots.shape[0])
    heading = np.empty((1, positions.shape[0]), dtype=positions.dtype)
    for r in range(positions.shape[0]):
        heading[0, r] = robots[r].heading
    fx, fy = _force_on(i, 0, snapshot, heading, robots, obstacles, state, work, cells, grid, s)
    return fx, fy


@_jit
def step(
    positions: NDArray[np.floating],
    held: NDArray[np.bool_],
    robots: Table,
    obstacles: Obstacles,
    scalars: Table,
    new_positions: NDArray[np.floating],
    force: NDArray[np.floating],
) -> None:
    """One synchronous Euler step: every robot sees the same snapshot ``positions``.

    A leader within the goal tolerance is marked ``held`` and keeps its position (its
    recorded force is zero) from then on. A step longer than the robot's ``max_step`` is
    scaled down to it. The same code as one iteration of :func:`run`; a step has no memory, so
    every robot starts it at the heading of its table row and a unicycle at speed 0. Compiled.

    Parameters
    ----------
    positions : ndarray, shape (R, 2)
        The snapshot; its type is the precision of the step.
    held : ndarray of bool, shape (R,)
        Which robots hold their position; updated in place.
    robots, obstacles, scalars
        As in :func:`run` (the robots' ``start`` is not read).
    new_positions, force : ndarray, shape (R, 2)
        Written: the positions after the step, and the force of each robot.

    Returns
    -------
    None
        The results are written into ``new_positions``, ``force`` and ``held``.
    """
    s = scalars[0]  # the scenario's record
    n_robots = positions.shape[0]
    work, cells, grid = obstacle_layout(
        obstacles.discs, _reach(robots, s, positions), _lit(0.0, positions)
    )
    state = _fresh_state(n_robots)
    pair = np.empty((2, n_robots, 2), dtype=positions.dtype)
    pair[0] = positions
    out = np.empty((1, n_robots, 2), dtype=force.dtype)
    heading = np.empty((2, n_robots), dtype=positions.dtype)
    for r in range(n_robots):
        heading[0, r] = robots[r].heading
    speed = np.zeros(n_robots, dtype=positions.dtype)
    _steps(0, 1, pair, out, heading, speed, held, robots, obstacles, state, work, cells, grid, s)
    new_positions[:] = pair[1]
    force[:] = out[0]


@_jit
def run(
    robots: Table,
    obstacles: Obstacles,
    scalars: Table,
    trajectory: NDArray[np.floating],
    force: NDArray[np.floating],
    heading: NDArray[np.floating] | None = None,
) -> int:
    """Run ``force.shape[0]`` iterations from the robots' start; fill ``trajectory`` and ``force``.

    ``trajectory[0]`` is the start; ``trajectory[k + 1] = trajectory[k] + dt * force[k]``
    (up to holding at the goal and the speed limit). With the scalars' ``stop_at_stall`` the run
    stops early at the first position where :func:`apfnav.physics.stall.team_settled`
    holds. Compiled.

    Parameters
    ----------
    robots : ndarray of ROBOT, shape (R,)
        The team (:data:`apfnav.physics.structs.ROBOT`).
    obstacles : Obstacles
        The obstacles, one table per kind (:class:`apfnav.physics.structs.Obstacles`).
    scalars : ndarray of SCALARS, shape (1,)
        The scenario's scalars (:data:`apfnav.physics.structs.SCALARS`); its ``iterations``
        is not read (the output arrays say how many).
    trajectory : ndarray, shape (N + 1, R, 2)
        Written: the positions, the start first. Its type (float64 or float32) is the
        precision of the run.
    force : ndarray, shape (N, R, 2)
        Written: the total force on every robot at each step.
    heading : ndarray, shape (N + 1, R), optional
        Written (when given): every robot's heading at every position (radians, continuous,
        not wrapped): a unicycle's pose; a holonomic robot's direction of travel when some
        follower has an offset (the scalars' ``frames``), else its initial heading.

    Returns
    -------
    int
        The number of iterations run, ``n``: rows ``trajectory[: n + 1]`` and
        ``force[:n]`` are filled (``n = N`` unless the run stopped early).
    """
    s = scalars[0]  # the scenario's record
    work, cells, grid = obstacle_layout(
        obstacles.discs, _reach(robots, s, trajectory), _lit(0.0, trajectory)
    )
    held = np.zeros(robots.shape[0], dtype=np.bool_)
    state = np.zeros((robots.shape[0], len(STATE_COLUMNS)))  # a run starts on its route
    speed = np.zeros(robots.shape[0], dtype=trajectory.dtype)
    h = headings_or_initial(heading, robots, trajectory.shape[0], trajectory)
    for i in range(robots.shape[0]):
        trajectory[0, i, 0] = robots[i].start[0]
        trajectory[0, i, 1] = robots[i].start[1]
        h[0, i] = robots[i].heading
    n: int = force.shape[0]
    stop = s.stop_at_stall and s.stall_window > 0
    # without an early stop the whole run is one call of the time loop; with one, a call
    # per iteration, each followed by the test
    stride = 1 if stop else max(n, 1)
    for k0 in range(0, n, stride):
        k1 = min(k0 + stride, n)
        _steps(
            k0,
            k1,
            trajectory,
            force,
            h,
            speed,
            held,
            robots,
            obstacles,
            state,
            work,
            cells,
            grid,
            s,
        )
        if stop and team_settled(trajectory, k1, robots, scalars, h):
            return k1
    return n
