"""The total force on one robot at one step: the attraction, the obstacle sum, the robots.

The part of the compiled loop of :mod:`apfnav.physics.kernel` that evaluates the laws of
:mod:`apfnav.physics.laws` (and, beyond the paper, the baselines, the shapes and the escape
modes) for one robot in one snapshot of the team; the order of the obstacle sum is the one the
kernel's docstring defines. Compiled with Numba, inlined into the loop.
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
    _conic_quadratic_xy,
    _firas_xy,
    _tangential_xy,
)
from apfnav.physics.codes import LAW_CODES as LAW_CODES
from apfnav.physics.escape import MODE, PLACE
from apfnav.physics.formation import offset_point
from apfnav.physics.grid import GRID_MIN_OBSTACLES, LANES, cell_range
from apfnav.physics.guide import _aim
from apfnav.physics.laws import (
    _attraction_xy,
    _follower_attraction_xy,
    _lit,
    _obstacle_turn_force_xy,
)
from apfnav.physics.polygons import polygon_source
from apfnav.physics.steer import SIDE_AUTO, _follow_xy, _goal_scale, _turn
from apfnav.physics.structs import GATE_OFF, Obstacles

__all__ = ["LAW_CODES"]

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


# --------------------------------------------------------------------------------------------
# The obstacle sum
# --------------------------------------------------------------------------------------------
# The codes of the obstacle law (``scalars.law``, LAW_CODES of apfnav.physics.codes): the
# paper's ``F_r + F_p`` (eqs 7, 11), the classic repulsion plus a tangential field, Khatib's
# FIRAS (:mod:`apfnav.physics.baselines`).


@_inline
def _law_xy(
    rx: float,
    ry: float,
    radius: float,
    k_r: float,
    d_s: float,
    eps: float,
    infl: float,
    side: int,
    turn: float,
    law: int,
    k_t: float,
) -> tuple[float, float]:
    """One obstacle's force by the scenario's law (the paper's unless a baseline is chosen).

    The paper's law takes the ``turn`` of :func:`apfnav.physics.steer._turn` (``side`` itself
    for the paper's fixed sides); the tangential baseline turns to ``side``.
    """
    if law == 0:
        px, py = _obstacle_turn_force_xy(rx, ry, radius, k_r, d_s, eps, infl, turn)
        return px, py
    if law == 1:
        fx, fy = _obstacle_turn_force_xy(rx, ry, radius, k_r, d_s, eps, infl, _lit(0.0, rx))
        tx, ty = _tangential_xy(rx, ry, radius, k_t, d_s, infl, side)
        return fx + tx, fy + ty
    hx, hy = _firas_xy(rx, ry, radius, k_r, d_s, eps, infl)
    return hx, hy


@_inline
def _steered_xy(
    rx: float,
    ry: float,
    radius: float,
    ax: float,
    ay: float,
    rho_g: float,
    side: int,
    gate_cos: float,
    scaled: bool,
    law: int,
    k_r: float,
    d_s: float,
    eps: float,
    infl: float,
    k_t: float,
) -> tuple[float, float]:
    """One obstacle's force with every per-obstacle option: its turn, law and goal scaling.

    The one place the options act, for every obstacle kind: a kind only gives the offset
    ``(rx, ry)`` from its nearest source point to the robot and the radius left around that
    point (a disc's centre and its radius plus the robot's; a polygon's nearest boundary
    point and the robot's radius), and this applies the side (:func:`.steer._turn`: fixed,
    automatic, gated), the scenario's law (:func:`_law_xy`) and the goal scaling
    (:func:`.steer._goal_scale`) to it. ``(ax, ay)`` is the way to the robot's target and
    ``rho_g`` its length.
    """
    t = _turn(ax, ay, rx, ry, radius, side, gate_cos)
    fx, fy = _law_xy(rx, ry, radius, k_r, d_s, eps, infl, side, t, law, k_t)
    if scaled:
        f = _goal_scale(rho_g, math.sqrt(rx * rx + ry * ry) - radius)
        fx = fx * f
        fy = fy * f
    return fx, fy


@_inline
def _obstacle_sum(
    qx: float,
    qy: float,
    ax: float,
    ay: float,
    size: float,
    side: int,
    gate_cos: float,
    scaled: bool,
    work: NDArray[np.floating],
    cells: NDArray[np.int64],
    grid: NDArray[np.float64],
    scalars: Record,
) -> tuple[float, float]:
    """Sum of the obstacle forces (F_r + turn F_p) on a robot at ``(qx, qy)``, in lane order.

    ``(ax, ay)`` is the way to the robot's target and ``size`` its radius; ``side``,
    ``gate_cos`` and ``scaled`` choose the turn and the goal scaling (:mod:`.steer`). For the
    paper's methods (a fixed side, no gate, no scaling, radius 0) this is eq (8)'s sum exactly.
    """
    k_r = _lit(scalars.k_r, qx)
    d_s = _lit(scalars.safety_distance, qx)
    eps = _lit(scalars.epsilon, qx)
    infl = _lit(scalars.influence_radius, qx)
    rho_g = math.sqrt(ax * ax + ay * ay)
    law = scalars.law
    k_t = _lit(scalars.k_t, qx)
    zero = _lit(0.0, qx)  # a zero of the run's precision
    x0 = x1 = x2 = x3 = x4 = x5 = x6 = x7 = zero
    y0 = y1 = y2 = y3 = y4 = y5 = y6 = y7 = zero
    nx = int(grid[4])
    ny = int(grid[5])
    choice = scalars.spatial_index  # -1 automatic, 0 never, 1 always
    use_grid = nx * ny > 1 and (choice > 0 or (choice < 0 and cells[-1] >= GRID_MIN_OBSTACLES))
    # the paper's law with a fixed side and no gate or scaling: every obstacle's turn is the
    # side, and the loop below needs none of the other laws' branches (chosen here, once per
    # robot, the compiler vectorises the law alone: the same values, a third of the work)
    plain = law == 0 and side != SIDE_AUTO and (gate_cos <= GATE_OFF or side == 0) and not scaled
    turn = _lit(side, qx)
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
        if plain:
            for t in range(span):  # the paper's law over obstacles: vectorised
                p = start + t
                rx = qx - work[0, p]
                ry = qy - work[1, p]
                rad = work[2, p] + size
                fx, fy = _obstacle_turn_force_xy(rx, ry, rad, k_r, d_s, eps, infl, turn)
                keep = (p >= a) & (p < b)
                work[3, p] = fx if keep else zero
                work[4, p] = fy if keep else zero
        else:
            for t in range(span):  # the law over obstacles: vectorised
                p = start + t
                rx = qx - work[0, p]
                ry = qy - work[1, p]
                rad = work[2, p] + size
                fx, fy = _steered_xy(
                    rx, ry, rad, ax, ay, rho_g, side, gate_cos, scaled, law, k_r, d_s, eps, infl,
                    k_t,
                )  # fmt: skip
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


@_inline
def _shapes_sum(
    qx: float,
    qy: float,
    k: int,
    ax: float,
    ay: float,
    size: float,
    side: int,
    gate_cos: float,
    scaled: bool,
    obstacles: Obstacles,
    scalars: Record,
) -> tuple[float, float]:
    """Sum of the forces of every polygon, then every moving disc at position ``k``, in order.

    Beyond the paper (its obstacles are static points). Each kind gives its source point and
    radius (:func:`apfnav.physics.polygons.polygon_source`; a mover's centre at step ``k``
    and its radius plus the robot's) to :func:`_steered_xy`, so the side, the gate, the goal
    scaling and the law act on them exactly as on a disc. A polygon's geometry and force are
    evaluated in float64 (its vertices' precision), each force rounded to the run's.
    """
    law = scalars.law
    k_r = scalars.k_r
    d_s = scalars.safety_distance
    eps = scalars.epsilon
    infl = scalars.influence_radius
    k_t = scalars.k_t
    fx = _lit(0.0, qx)
    fy = _lit(0.0, qx)
    polygons = obstacles.polygons
    if polygons.shape[0] > 0:
        x = float(qx)
        y = float(qy)
        gx = float(ax)
        gy = float(ay)
        rho = math.sqrt(gx * gx + gy * gy)
        gate = float(gate_cos)
        for p in range(polygons.shape[0]):
            lo = polygons[p].first
            rx, ry, rad = polygon_source(
                obstacles.vertices, lo, lo + polygons[p].count, x, y, float(size)
            )
            ox, oy = _steered_xy(
                rx, ry, rad, gx, gy, rho, side, gate, scaled, law, k_r, d_s, eps, infl, k_t
            )
            fx += _lit(ox, qx)
            fy += _lit(oy, qx)
    movers = obstacles.movers
    n_movers = movers.shape[0]
    if n_movers:
        tracks = obstacles.tracks
        stride = tracks.shape[0] // n_movers
        rho_g = math.sqrt(ax * ax + ay * ay)
        k_rq = _lit(k_r, qx)
        d_sq = _lit(d_s, qx)
        epsq = _lit(eps, qx)
        inflq = _lit(infl, qx)
        k_tq = _lit(k_t, qx)
        for m in range(n_movers):
            row = m * stride + k
            rx = qx - _lit(tracks[row, 0], qx)
            ry = qy - _lit(tracks[row, 1], qx)
            rad = _lit(movers[m].radius, qx) + size
            ox, oy = _steered_xy(
                rx, ry, rad, ax, ay, rho_g, side, gate_cos, scaled, law, k_rq, d_sq, epsq, inflq,
                k_tq,
            )  # fmt: skip
            fx += ox
            fy += oy
    return fx, fy


# --------------------------------------------------------------------------------------------
# One robot, one step, one run
# --------------------------------------------------------------------------------------------
@_inline
def _force_on(
    i: int,
    k: int,
    trajectory: NDArray[np.floating],
    heading: NDArray[np.floating],
    robots: Table,
    obstacles: Obstacles,
    state: NDArray[np.float64],
    work: NDArray[np.floating],
    cells: NDArray[np.int64],
    grid: NDArray[np.float64],
    scalars: Record,
) -> tuple[float, float]:
    # Total force on robot i from the snapshot trajectory[k], eqs (8)/(9) or (12)/(13); beyond
    # the paper, the leader may aim at a guide route and escape (state[i], .escape).
    qx = trajectory[k, i, 0]
    qy = trajectory[k, i, 1]
    robot = robots[i]
    j = robot.target
    k_a = _lit(robot.k_a, qx)
    size = _lit(robot.radius, qx)
    if j < 0:
        tx = _lit(scalars.goal[0], qx)
        ty = _lit(scalars.goal[1], qx)
        route = obstacles.route
        if scalars.lookahead > 0.0 and route.shape[0] > 0:
            px, py, place = _aim(qx, qy, route, int(state[i, PLACE]), scalars.lookahead)
            state[i, PLACE] = place
            tx = _lit(px, qx)
            ty = _lit(py, qx)
        if scalars.law == 2:  # Khatib's baseline: the conic/quadratic attraction
            fx, fy = _conic_quadratic_xy(tx - qx, ty - qy, k_a, _lit(scalars.d_star, qx))
        else:
            fx, fy = _attraction_xy(tx - qx, ty - qy, k_a)
    else:
        # the offset point in the frame of the robot followed (itself for a zero offset)
        tx, ty = offset_point(
            trajectory[k, j, 0],
            trajectory[k, j, 1],
            heading[k, j],
            _lit(robot.offset[0], qx),
            _lit(robot.offset[1], qx),
        )
        fx, fy = _follower_attraction_xy(tx - qx, ty - qy, k_a, _lit(robot.min_distance, qx))
    side = scalars.side
    gate_cos = _lit(scalars.gate_cos, qx)
    scaled = scalars.goal_scaling
    mode = int(state[i, MODE])
    if mode != 0 and scalars.escape == 1:  # switching: the paper's force, side `mode`
        side = mode
        gate_cos = _lit(GATE_OFF, qx)
    elif mode != 0:  # following: the repulsion alone, the boundary's tangent for a pull
        side = 0
        scaled = False
    ax = tx - qx
    ay = ty - qy
    ox, oy = _obstacle_sum(qx, qy, ax, ay, size, side, gate_cos, scaled, work, cells, grid, scalars)
    shaped = obstacles.polygons.shape[0] > 0 or obstacles.movers.shape[0] > 0
    if shaped:
        # beyond the paper: polygons and moving discs, with the same options as the discs
        sx, sy = _shapes_sum(qx, qy, k, ax, ay, size, side, gate_cos, scaled, obstacles, scalars)
    else:
        sx = sy = _lit(0.0, qx)
    if mode != 0 and scalars.escape == 2:
        # following: the pull along the boundary of every obstacle kind's summed repulsion
        bx = ox + sx if shaped else ox
        by = oy + sy if shaped else oy
        if bx != 0.0 or by != 0.0:
            fx, fy = _follow_xy(bx, by, k_a, mode)
    fx += ox
    fy += oy
    if shaped:
        fx += sx
        fy += sy
    if j < 0 or scalars.follower_repulsion:
        k_r = _lit(scalars.k_r, qx)
        d_s = _lit(scalars.safety_distance, qx)
        eps = _lit(scalars.epsilon, qx)
        infl = _lit(scalars.influence_radius, qx)
        k_t = _lit(scalars.k_t, qx)
        law = scalars.law
        zero = _lit(0.0, qx)
        for r in range(trajectory.shape[1]):
            # the leader: every other robot (eq 12); a follower, with follower_repulsion
            # (beyond the paper): every other follower
            if r != i and (j < 0 or robots[r].target >= 0):
                rx = qx - trajectory[k, r, 0]
                ry = qy - trajectory[k, r, 1]
                rad = size + _lit(robots[r].radius, qx)
                # a teammate's repulsion: the obstacle law, never goal-scaled (eq 12)
                ox, oy = _steered_xy(
                    rx, ry, rad, ax, ay, zero, side, gate_cos, False, law, k_r, d_s, eps, infl, k_t
                )
                fx += ox
                fy += oy
    return fx, fy
