"""Compiled simulation loop: synchronous explicit-Euler stepping of a robot team.

The loop calls the scalar laws of :mod:`apfnav.physics.laws` and nothing else for the physics. It is
the one loop used by :func:`apfnav.simulate` (one scenario) and by the batch engine (many
scenarios, each run by this same function), so a scenario gives bit-identical results
whichever way it is run.

Array conventions (one scenario, ``R`` robots, ``M`` obstacles, ``N`` iterations):

* ``start`` ``(R, 2)``; ``target`` ``(R,)`` int64: ``-1`` for the leader (it goes to the
  goal), otherwise the index of the robot followed;
* ``k_a``, ``min_distance``, ``max_step`` ``(R,)``; ``max_step = inf`` means no speed limit;
* ``obstacles`` ``(M, 2)``, ``radius`` ``(M,)``;
* ``params`` ``(10,)``, see :data:`PARAM_NAMES`;
* outputs ``trajectory`` ``(N + 1, R, 2)`` and ``force`` ``(N, R, 2)``.

Every array may be float64 or float32 (all of one precision); the laws are written once for
both.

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

from apfnav.physics.grid import GRID_MIN_OBSTACLES, LANES, cell_range, obstacle_layout
from apfnav.physics.laws import _attraction_xy, _follower_attraction_xy, _lit, _obstacle_force_xy
from apfnav.physics.metrics import team_settled

__all__ = [
    "PARAM_NAMES",
    "pack_params",
    "robot_force",
    "run",
    "step",
]

#: Order of the scalar parameters in the ``params`` vector of the kernels.
PARAM_NAMES = (
    "goal_x",
    "goal_y",
    "tolerance",
    "k_r",
    "safety_distance",
    "epsilon",
    "influence_radius",
    "side",
    "dt",
    "spatial_index",
)

# error_model="numpy": a division by zero gives inf/nan instead of raising, so no check
# (and no branch) is inserted; the laws never divide by zero anyway. The time loop and what
# it inlines allocate nothing, so they are compiled without reference counting (_nrt=False):
# with it, every array handed to an inlined helper costs atomic reference-count updates in
# the innermost loop, more than the physics of a small scenario.
_jit = numba.njit(cache=True, nogil=True, error_model="numpy")
_loop_jit = numba.njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
_inline = numba.njit(cache=True, nogil=True, error_model="numpy", _nrt=False, inline="always")


def pack_params(
    *,
    goal: tuple[float, float],
    tolerance: float,
    k_r: float,
    safety_distance: float,
    epsilon: float,
    influence_radius: float,
    side: int,
    dt: float,
    spatial_index: int = -1,
    dtype: type[np.floating] | np.dtype[np.floating] = np.float64,
) -> NDArray[Any]:
    """Pack the scalar parameters of one scenario in the order of :data:`PARAM_NAMES`.

    Parameters
    ----------
    goal : tuple of float
        Goal position ``q_g``.
    tolerance : float
        Goal tolerance: the leader stops once within it.
    k_r, safety_distance, epsilon, influence_radius : float
        Repulsion parameters, see :func:`apfnav.physics.laws.obstacle_force`.
    side : int
        ``+1`` right, ``-1`` left, ``0`` classic.
    dt : float
        Euler step, ``q(k+1) = q(k) + dt * F(k)``.
    spatial_index : int, optional
        ``-1`` (default) uses the grid when the influence radius is finite and there are at
        least :data:`GRID_MIN_OBSTACLES` obstacles, ``0`` never, ``1`` whenever the radius
        is finite. The results are equal either way; only the time differs.
    dtype : numpy floating type, optional
        Precision of the run (float64 by default).

    Returns
    -------
    ndarray, shape (10,)
        The parameter vector.

    Examples
    --------
    >>> pack_params(goal=(1.0, 2.0), tolerance=2.0, k_r=100.0, safety_distance=0.0,
    ...             epsilon=1e-3, influence_radius=float("inf"), side=1, dt=1.0)[:3]
    array([1., 2., 2.])
    """
    return np.array(
        [
            goal[0],
            goal[1],
            tolerance,
            k_r,
            safety_distance,
            epsilon,
            influence_radius,
            float(side),
            dt,
            float(spatial_index),
        ],
        dtype=dtype,
    )


# --------------------------------------------------------------------------------------------
# The obstacle sum
# --------------------------------------------------------------------------------------------
@_inline
def _obstacle_sum(
    qx: float,
    qy: float,
    work: NDArray[np.floating],
    cells: NDArray[np.int64],
    grid: NDArray[np.float64],
    params: NDArray[np.floating],
) -> tuple[float, float]:
    """Sum of the obstacle forces (F_r + F_p) on a robot at ``(qx, qy)``, in lane order."""
    k_r = params[3]
    d_s = params[4]
    eps = params[5]
    infl = params[6]
    side = int(params[7])
    zero = _lit(0.0, qx)  # a zero of the run's precision
    x0 = x1 = x2 = x3 = x4 = x5 = x6 = x7 = zero
    y0 = y1 = y2 = y3 = y4 = y5 = y6 = y7 = zero
    nx = int(grid[4])
    ny = int(grid[5])
    choice = params[9]  # spatial_index: -1 automatic, 0 never, 1 always
    use_grid = nx * ny > 1 and (choice > 0.0 or (choice < 0.0 and cells[-1] >= GRID_MIN_OBSTACLES))
    if use_grid:
        ix0, ix1 = cell_range(float(qx), grid[0], grid[2], grid[3], nx)
        iy0, iy1 = cell_range(float(qy), grid[1], grid[2], grid[3], ny)
    else:
        ix0, ix1, iy0, iy1 = 0, 0, 0, 0
        nx = 1
    for iy in range(iy0, iy1 + 1):
        if ix0 > ix1:
            break
        a = cells[iy * nx + ix0] if use_grid else 0
        b = cells[iy * nx + ix1 + 1] if use_grid else cells[-1]
        if a >= b:
            continue
        # whole blocks of LANES around [a, b); counting t from 0 (and the max) lets the
        # compiler see that every index is non-negative, which it needs to vectorise
        start = max(a - a % LANES, 0)
        span = (b - start + LANES - 1) // LANES * LANES
        for t in range(span):  # the law over obstacles: vectorised
            p = start + t
            fx, fy = _obstacle_force_xy(
                qx - work[0, p], qy - work[1, p], work[2, p], k_r, d_s, eps, infl, side
            )
            keep = (p >= a) & (p < b)
            work[3, p] = fx if keep else zero
            work[4, p] = fy if keep else zero
        for t in range(0, span, LANES):  # partial sum p % LANES, in increasing p
            p = start + t
            x0 += work[3, p]
            x1 += work[3, p + 1]
            x2 += work[3, p + 2]
            x3 += work[3, p + 3]
            x4 += work[3, p + 4]
            x5 += work[3, p + 5]
            x6 += work[3, p + 6]
            x7 += work[3, p + 7]
            y0 += work[4, p]
            y1 += work[4, p + 1]
            y2 += work[4, p + 2]
            y3 += work[4, p + 3]
            y4 += work[4, p + 4]
            y5 += work[4, p + 5]
            y6 += work[4, p + 6]
            y7 += work[4, p + 7]
    return ((x0 + x1) + (x2 + x3)) + ((x4 + x5) + (x6 + x7)), (
        ((y0 + y1) + (y2 + y3)) + ((y4 + y5) + (y6 + y7))
    )


# --------------------------------------------------------------------------------------------
# One robot, one step, one run
# --------------------------------------------------------------------------------------------
@_inline
def _force_on(
    i: int,
    k: int,
    trajectory: NDArray[np.floating],
    target: NDArray[np.int64],
    k_a: NDArray[np.floating],
    min_distance: NDArray[np.floating],
    work: NDArray[np.floating],
    cells: NDArray[np.int64],
    grid: NDArray[np.float64],
    params: NDArray[np.floating],
) -> tuple[float, float]:
    # Total force on robot i from the snapshot trajectory[k], eqs (8)/(9) or (12)/(13).
    qx = trajectory[k, i, 0]
    qy = trajectory[k, i, 1]
    j = target[i]
    if j < 0:
        fx, fy = _attraction_xy(params[0] - qx, params[1] - qy, k_a[i])
    else:
        fx, fy = _follower_attraction_xy(
            trajectory[k, j, 0] - qx, trajectory[k, j, 1] - qy, k_a[i], min_distance[i]
        )
    ox, oy = _obstacle_sum(qx, qy, work, cells, grid, params)
    fx += ox
    fy += oy
    if j < 0:
        k_r = params[3]
        d_s = params[4]
        eps = params[5]
        infl = params[6]
        side = int(params[7])
        zero = _lit(0.0, qx)
        for r in range(trajectory.shape[1]):
            if r != i:
                ox, oy = _obstacle_force_xy(
                    qx - trajectory[k, r, 0],
                    qy - trajectory[k, r, 1],
                    zero,
                    k_r,
                    d_s,
                    eps,
                    infl,
                    side,
                )
                fx += ox
                fy += oy
    return fx, fy


@_inline
def _advance(
    k: int,
    trajectory: NDArray[np.floating],
    force: NDArray[np.floating],
    held: NDArray[np.bool_],
    target: NDArray[np.int64],
    k_a: NDArray[np.floating],
    min_distance: NDArray[np.floating],
    max_step: NDArray[np.floating],
    work: NDArray[np.floating],
    cells: NDArray[np.int64],
    grid: NDArray[np.float64],
    params: NDArray[np.floating],
) -> None:
    # One synchronous step: trajectory[k] -> trajectory[k + 1], force[k].
    dt = params[8]
    tol = params[2]
    for i in range(trajectory.shape[1]):
        qx = trajectory[k, i, 0]
        qy = trajectory[k, i, 1]
        if target[i] < 0 and not held[i]:
            gx = params[0] - qx
            gy = params[1] - qy
            if math.sqrt(gx * gx + gy * gy) <= tol:
                held[i] = True
        if held[i]:
            force[k, i, 0] = 0.0
            force[k, i, 1] = 0.0
            trajectory[k + 1, i, 0] = qx
            trajectory[k + 1, i, 1] = qy
            continue
        fx, fy = _force_on(i, k, trajectory, target, k_a, min_distance, work, cells, grid, params)
        force[k, i, 0] = fx
        force[k, i, 1] = fy
        sx = dt * fx
        sy = dt * fy
        lim = max_step[i]
        if lim < math.inf:
            n = math.sqrt(sx * sx + sy * sy)
            if n > lim:
                sx = sx * (lim / n)
                sy = sy * (lim / n)
        trajectory[k + 1, i, 0] = qx + sx
        trajectory[k + 1, i, 1] = qy + sy


@_loop_jit
def _steps(
    k0: int,
    k1: int,
    trajectory: NDArray[np.floating],
    force: NDArray[np.floating],
    held: NDArray[np.bool_],
    target: NDArray[np.int64],
    k_a: NDArray[np.floating],
    min_distance: NDArray[np.floating],
    max_step: NDArray[np.floating],
    work: NDArray[np.floating],
    cells: NDArray[np.int64],
    grid: NDArray[np.float64],
    params: NDArray[np.floating],
) -> None:
    # Iterations k0 .. k1 - 1: the time loop shared by run and step.
    for k in range(k0, k1):
        _advance(
            k,
            trajectory,
            force,
            held,
            target,
            k_a,
            min_distance,
            max_step,
            work,
            cells,
            grid,
            params,
        )


@_jit
def robot_force(
    i: int,
    positions: NDArray[np.floating],
    target: NDArray[np.int64],
    k_a: NDArray[np.floating],
    min_distance: NDArray[np.floating],
    obstacles: NDArray[np.floating],
    radius: NDArray[np.floating],
    params: NDArray[np.floating],
) -> tuple[float, float]:
    """Total force on robot ``i`` from one snapshot of positions, eqs (8)/(9) or (12)/(13).

    The leader (``target[i] < 0``) is attracted to the goal and repelled by every obstacle
    and by every other robot (a moving obstacle of radius 0); a follower is attracted to the
    robot it follows while at least ``min_distance`` from it, and repelled by the obstacles
    only. Compiled; the same code as inside :func:`run` (which builds the obstacle layout
    once per run instead of once per call).

    Parameters
    ----------
    i : int
        The robot.
    positions : ndarray, shape (R, 2)
        The snapshot.
    target, k_a, min_distance, obstacles, radius, params
        As in :func:`run`.

    Returns
    -------
    tuple of float
        ``(fx, fy)``.
    """
    work, cells, grid = obstacle_layout(obstacles, radius, params[6])
    snapshot = positions.copy().reshape((1, positions.shape[0], 2))
    fx, fy = _force_on(i, 0, snapshot, target, k_a, min_distance, work, cells, grid, params)
    return fx, fy


@_jit
def step(
    positions: NDArray[np.floating],
    held: NDArray[np.bool_],
    target: NDArray[np.int64],
    k_a: NDArray[np.floating],
    min_distance: NDArray[np.floating],
    max_step: NDArray[np.floating],
    obstacles: NDArray[np.floating],
    radius: NDArray[np.floating],
    params: NDArray[np.floating],
    new_positions: NDArray[np.floating],
    force: NDArray[np.floating],
) -> None:
    """One synchronous Euler step: every robot sees the same snapshot ``positions``.

    A leader within the goal tolerance is marked ``held`` and keeps its position (its
    recorded force is zero) from then on. A step longer than the robot's ``max_step`` is
    scaled down to it. The same code as one iteration of :func:`run`. Compiled.

    Parameters
    ----------
    positions : ndarray, shape (R, 2)
        The snapshot.
    held : ndarray of bool, shape (R,)
        Which robots hold their position; updated in place.
    target, k_a, min_distance, max_step, obstacles, radius, params
        As in :func:`run`.
    new_positions, force : ndarray, shape (R, 2)
        Written: the positions after the step, and the force of each robot.

    Returns
    -------
    None
        The results are written into ``new_positions``, ``force`` and ``held``.
    """
    n_robots = positions.shape[0]
    work, cells, grid = obstacle_layout(obstacles, radius, params[6])
    pair = np.empty((2, n_robots, 2), dtype=positions.dtype)
    pair[0] = positions
    out = np.empty((1, n_robots, 2), dtype=force.dtype)
    _steps(0, 1, pair, out, held, target, k_a, min_distance, max_step, work, cells, grid, params)
    new_positions[:] = pair[1]
    force[:] = out[0]


@_jit
def run(
    start: NDArray[np.floating],
    target: NDArray[np.int64],
    k_a: NDArray[np.floating],
    min_distance: NDArray[np.floating],
    max_step: NDArray[np.floating],
    obstacles: NDArray[np.floating],
    radius: NDArray[np.floating],
    params: NDArray[np.floating],
    trajectory: NDArray[np.floating],
    force: NDArray[np.floating],
    stop_window: int = 0,
    stop_threshold: float = 0.0,
    stop_period: int = 0,
    stop_tolerance: float = 0.0,
) -> int:
    """Run ``force.shape[0]`` iterations from ``start``; fill ``trajectory`` and ``force``.

    ``trajectory[0]`` is ``start``; ``trajectory[k + 1] = trajectory[k] + dt * force[k]``
    (up to holding at the goal and the speed limit). Compiled.

    Parameters
    ----------
    start : ndarray, shape (R, 2)
        Start positions.
    target : ndarray of int64, shape (R,)
        ``-1`` for the leader, otherwise the index of the robot followed.
    k_a, min_distance, max_step : ndarray, shape (R,)
        Attractive gains, ``l_s`` and speed limits (``inf``: none) per robot.
    obstacles : ndarray, shape (M, 2)
        Obstacle centres.
    radius : ndarray, shape (M,)
        Obstacle radii.
    params : ndarray, shape (10,)
        The scalar parameters, see :data:`PARAM_NAMES` and :func:`pack_params`.
    trajectory : ndarray, shape (N + 1, R, 2)
        Written: the positions, the start first.
    force : ndarray, shape (N, R, 2)
        Written: the total force on every robot at each step.
    stop_window : int, optional
        With ``stop_window > 0`` the run stops early at the first position where
        :func:`apfnav.physics.metrics.team_settled` holds for this stall window and the threshold,
        oscillation period and tolerance below. Default 0: no early stop.
    stop_threshold, stop_period, stop_tolerance : optional
        Stall threshold, longest oscillation period and oscillation tolerance of the early
        stop.

    Returns
    -------
    int
        The number of iterations run, ``n``: rows ``trajectory[: n + 1]`` and
        ``force[:n]`` are filled (``n = N`` unless the run stopped early).
    """
    work, cells, grid = obstacle_layout(obstacles, radius, params[6])
    held = np.zeros(start.shape[0], dtype=np.bool_)
    trajectory[0] = start
    n: int = force.shape[0]
    # without an early stop the whole run is one call of the time loop; with one, a call
    # per iteration, each followed by the test
    stride = 1 if stop_window > 0 else max(n, 1)
    for k0 in range(0, n, stride):
        k1 = min(k0 + stride, n)
        _steps(
            k0,
            k1,
            trajectory,
            force,
            held,
            target,
            k_a,
            min_distance,
            max_step,
            work,
            cells,
            grid,
            params,
        )
        if stop_window > 0 and team_settled(
            trajectory,
            k1,
            target,
            min_distance,
            params,
            stop_window,
            stop_threshold,
            stop_period,
            stop_tolerance,
        ):
            return k1
    return n
