"""Compiled simulation loop: synchronous explicit-Euler stepping of a robot team.

The loop calls the scalar laws of :mod:`apfnav.laws` and nothing else for the physics. It is
the one loop used by :func:`apfnav.simulate` (one scenario) and by the batch engine (many
scenarios, each run by this same function), so a scenario gives bit-identical results
whichever way it is run.

Array conventions (one scenario, ``R`` robots, ``M`` obstacles, ``N`` iterations):

* ``start`` ``(R, 2)``; ``target`` ``(R,)`` int64: ``-1`` for the leader (it goes to the
  goal), otherwise the index of the robot followed;
* ``k_a``, ``min_distance``, ``max_step`` ``(R,)``; ``max_step = inf`` means no speed limit;
* ``obstacles`` ``(M, 2)``, ``radius`` ``(M,)``;
* ``params`` ``(9,)`` float64, see :data:`PARAM_NAMES`;
* outputs ``trajectory`` ``(N + 1, R, 2)`` and ``force`` ``(N, R, 2)``.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from apfnav.laws import _attraction_xy, _follower_attraction_xy, _obstacle_force_xy
from apfnav.metrics import team_settled

__all__ = ["PARAM_NAMES", "pack_params", "robot_force", "run", "step"]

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
)

_jit = numba.njit(cache=True, nogil=True)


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
) -> NDArray[np.float64]:
    """Pack the scalar parameters of one scenario in the order of :data:`PARAM_NAMES`.

    Parameters
    ----------
    goal : tuple of float
        Goal position ``q_g``.
    tolerance : float
        Goal tolerance: the leader stops once within it.
    k_r, safety_distance, epsilon, influence_radius : float
        Repulsion parameters, see :func:`apfnav.laws.obstacle_force`.
    side : int
        ``+1`` right, ``-1`` left, ``0`` classic.
    dt : float
        Euler step, ``q(k+1) = q(k) + dt * F(k)``.

    Returns
    -------
    ndarray, shape (9,)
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
        ],
        dtype=np.float64,
    )


@numba.njit(cache=True, nogil=True, inline="always")
def robot_force(
    i: int,
    positions: NDArray[np.float64],
    target: NDArray[np.int64],
    k_a: NDArray[np.float64],
    min_distance: NDArray[np.float64],
    obstacles: NDArray[np.float64],
    radius: NDArray[np.float64],
    params: NDArray[np.float64],
) -> tuple[float, float]:
    """Total force on robot ``i`` from one snapshot of positions, eqs (8)/(9) or (12)/(13).

    The leader (``target[i] < 0``) is attracted to the goal and repelled by every obstacle
    and by every other robot (a moving obstacle of radius 0); a follower is attracted to the
    robot it follows while at least ``min_distance`` from it, and repelled by the obstacles
    only. Compiled; called from :func:`step`.
    """
    qx = positions[i, 0]
    qy = positions[i, 1]
    k_r = params[3]
    d_s = params[4]
    eps = params[5]
    infl = params[6]
    side = int(params[7])
    j = target[i]
    if j < 0:
        fx, fy = _attraction_xy(params[0] - qx, params[1] - qy, k_a[i])
    else:
        fx, fy = _follower_attraction_xy(
            positions[j, 0] - qx, positions[j, 1] - qy, k_a[i], min_distance[i]
        )
    for m in range(obstacles.shape[0]):
        ox, oy = _obstacle_force_xy(
            qx - obstacles[m, 0], qy - obstacles[m, 1], radius[m], k_r, d_s, eps, infl, side
        )
        fx += ox
        fy += oy
    if j < 0:
        for r in range(positions.shape[0]):
            if r != i:
                ox, oy = _obstacle_force_xy(
                    qx - positions[r, 0], qy - positions[r, 1], 0.0, k_r, d_s, eps, infl, side
                )
                fx += ox
                fy += oy
    return fx, fy


@_jit
def step(
    positions: NDArray[np.float64],
    held: NDArray[np.bool_],
    target: NDArray[np.int64],
    k_a: NDArray[np.float64],
    min_distance: NDArray[np.float64],
    max_step: NDArray[np.float64],
    obstacles: NDArray[np.float64],
    radius: NDArray[np.float64],
    params: NDArray[np.float64],
    new_positions: NDArray[np.float64],
    force: NDArray[np.float64],
) -> None:
    """One synchronous Euler step: every robot sees the same snapshot ``positions``.

    A leader within the goal tolerance is marked ``held`` and keeps its position (its
    recorded force is zero) from then on. A step longer than the robot's ``max_step`` is
    scaled down to it. Writes ``new_positions`` and ``force`` (both ``(R, 2)``).
    """
    dt = params[8]
    tol = params[2]
    for i in range(positions.shape[0]):
        if target[i] < 0 and not held[i]:
            gx = params[0] - positions[i, 0]
            gy = params[1] - positions[i, 1]
            if math.sqrt(gx * gx + gy * gy) <= tol:
                held[i] = True
        if held[i]:
            force[i, 0] = 0.0
            force[i, 1] = 0.0
            new_positions[i, 0] = positions[i, 0]
            new_positions[i, 1] = positions[i, 1]
            continue
        fx, fy = robot_force(i, positions, target, k_a, min_distance, obstacles, radius, params)
        force[i, 0] = fx
        force[i, 1] = fy
        sx = dt * fx
        sy = dt * fy
        lim = max_step[i]
        if lim < math.inf:
            n = math.sqrt(sx * sx + sy * sy)
            if n > lim:
                sx = sx * (lim / n)
                sy = sy * (lim / n)
        new_positions[i, 0] = positions[i, 0] + sx
        new_positions[i, 1] = positions[i, 1] + sy


@_jit
def run(
    start: NDArray[np.float64],
    target: NDArray[np.int64],
    k_a: NDArray[np.float64],
    min_distance: NDArray[np.float64],
    max_step: NDArray[np.float64],
    obstacles: NDArray[np.float64],
    radius: NDArray[np.float64],
    params: NDArray[np.float64],
    trajectory: NDArray[np.float64],
    force: NDArray[np.float64],
    stop_window: int = 0,
    stop_threshold: float = 0.0,
    stop_period: int = 0,
    stop_tolerance: float = 0.0,
) -> int:
    """Run ``force.shape[0]`` iterations from ``start``; fill ``trajectory`` and ``force``.

    ``trajectory[0]`` is ``start``; ``trajectory[k + 1] = trajectory[k] + dt * force[k]``
    (up to holding at the goal and the speed limit). With ``stop_window > 0`` the run stops
    early at the first position where :func:`apfnav.metrics.team_settled` holds for the
    stall window, threshold, oscillation period and tolerance given. Returns the number of
    iterations run (rows of ``force`` filled).
    """
    n_robots = start.shape[0]
    held = np.zeros(n_robots, dtype=np.bool_)
    trajectory[0] = start
    for k in range(force.shape[0]):
        step(
            trajectory[k],
            held,
            target,
            k_a,
            min_distance,
            max_step,
            obstacles,
            radius,
            params,
            trajectory[k + 1],
            force[k],
        )
        if stop_window > 0 and team_settled(
            trajectory,
            k + 1,
            target,
            min_distance,
            params,
            stop_window,
            stop_threshold,
            stop_period,
            stop_tolerance,
        ):
            return k + 1
    return int(force.shape[0])
