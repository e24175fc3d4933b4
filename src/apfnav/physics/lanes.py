"""The scenario-lane layout of the compiled loop: many small scenarios stepped side by side.

:mod:`apfnav.physics.kernel` runs one scenario at a time and vectorises a robot's force over
its obstacles. With a few obstacles per robot (the paper's scenarios have three or four) the
vector lanes are mostly idle and the fixed cost of each robot's step dominates. Here a *block*
of ``W`` scenarios of one shape (the same robots, with the same targets, the same number of
discs and iterations) is stepped together, the block's scenarios being the vector lanes
(structure of arrays, ``(..., W)`` with the lane innermost). It is an evaluation order, not a
method: nothing the paper defines changes, only how many scenarios one pass of the loop steps.

The result of every lane is bit-identical to :func:`apfnav.physics.kernel.run` of that scenario
alone: the laws are the same compiled scalar functions of :mod:`apfnav.physics.scalar`, the
obstacles come from the same :func:`apfnav.physics.grid.obstacle_layout`, and the obstacle sum
keeps the kernel's order (obstacle ``p`` of the layout to partial sum ``p % LANES``, in
increasing ``p``, the partial sums combined pairwise, then the robots in order). The
layout covers the scenarios whose step needs nothing but that (:func:`lane_eligible`): the
paper's law with a fixed side (or the classic one), holonomic robots without offsets, disc
obstacles without the spatial index, no escape, guide, goal scaling, gate or early stop.
What it admits is an allow-list naming every field of the compiled tables
(:data:`LANE_READS`, :data:`LANE_ADMITS`, :data:`LANE_UNUSED`, :data:`LANE_OBSTACLES`): a
field or an obstacle kind added to the tables runs in the kernel's layout until it is listed.
Anything else runs in the kernel's own layout; the batch engine picks per scenario.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401
from apfnav.physics.grid import GRID_MIN_OBSTACLES, LANES, obstacle_layout
from apfnav.physics.kernel import _reach
from apfnav.physics.laws import (
    _attraction_xy,
    _follower_attraction_xy,
    _lit,
    _obstacle_turn_force_xy,
)
from apfnav.physics.structs import DISC, GATE_OFF, ROBOT, SCALARS, Obstacles

__all__ = [
    "LANE_ADMITS",
    "LANE_OBSTACLES",
    "LANE_READS",
    "LANE_TABLES",
    "LANE_UNUSED",
    "Lanes",
    "lane_eligible",
    "lane_run",
    "lane_tables",
    "lane_unlisted",
]

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")
_loop_jit = numba.njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
_inline = numba.njit(cache=True, nogil=True, error_model="numpy", _nrt=False, inline="always")

Table = NDArray[Any]


# --------------------------------------------------------------------------------------------
# What the layout admits: an allow-list over every field of the compiled tables
# --------------------------------------------------------------------------------------------
Rule = Callable[[Table, NDArray[np.int64]], NDArray[np.bool_]]


def _no_grid(s: Table, n_discs: NDArray[np.int64]) -> NDArray[np.bool_]:
    # the kernel's layout without the spatial index (the lanes have none)
    return np.asarray(
        np.isinf(s["influence_radius"])
        | (s["spatial_index"] == 0)
        | ((s["spatial_index"] < 0) & (n_discs < GRID_MIN_OBSTACLES)),
        dtype=np.bool_,
    )


#: The tables whose every field the lists below name, by the name :func:`lane_eligible` reads
#: them under: the robots, the scalars and the one obstacle kind the lane loop steps.
LANE_TABLES: dict[str, np.dtype[Any]] = {"robots": ROBOT, "scalars": SCALARS, "discs": DISC}
#: The obstacle tables (fields of :class:`~apfnav.physics.structs.Obstacles`) the lane loop
#: reads; a scenario with a row in any other one (polygons, moving discs, a guide's route,
#: and any kind added later) runs in the kernel's layout.
LANE_OBSTACLES: frozenset[str] = frozenset({"discs"})
#: The fields the lane loop reads, whatever their value, by table.
LANE_READS: dict[str, frozenset[str]] = {
    "robots": frozenset({"start", "target", "k_a", "min_distance", "max_step", "radius"}),
    "scalars": frozenset(
        {
            "goal",
            "tolerance",
            "k_r",
            "safety_distance",
            "epsilon",
            "influence_radius",
            "dt",
            "iterations",
            "follower_repulsion",
        }
    ),
    "discs": frozenset({"centre", "radius"}),
}
#: The fields the lane loop handles at some values only, each with the rows it admits (a
#: scenario with another value runs in the kernel's layout). Scalars' rules take the table
#: and each scenario's disc count; robots' rules the table (a scenario needs every robot's).
LANE_ADMITS: dict[str, dict[str, Rule]] = {
    "robots": {
        "unicycle": lambda r, _: ~r["unicycle"],
        "offset": lambda r, _: (r["offset"][:, 0] == 0.0) & (r["offset"][:, 1] == 0.0),
    },
    "scalars": {
        "side": lambda s, _: np.abs(s["side"]) <= 1,  # a fixed side or classic, not auto
        "gate_cos": lambda s, _: (s["gate_cos"] <= GATE_OFF) | (s["side"] == 0),
        "goal_scaling": lambda s, _: ~s["goal_scaling"],
        "escape": lambda s, _: s["escape"] == 0,
        "lookahead": lambda s, _: s["lookahead"] <= 0.0,
        "law": lambda s, _: s["law"] == 0,
        "random_steps": lambda s, _: s["random_steps"] <= 0,
        "stop_at_stall": lambda s, _: ~(s["stop_at_stall"] & (s["stall_window"] > 0)),
        "frames": lambda s, _: ~s["frames"],
        "spatial_index": _no_grid,
    },
    "discs": {},
}
#: The fields that do not enter the lane loop's step in the scenarios it admits, and why.
LANE_UNUSED: dict[str, dict[str, str]] = {
    "robots": {
        "heading": "a holonomic robot's heading stays at its start (frames refused)",
        "max_speed": "a unicycle's limit (unicycles refused)",
        "max_turn_rate": "a unicycle's limit (unicycles refused)",
        "max_accel": "a unicycle's limit (unicycles refused)",
    },
    "scalars": {
        "stall_window": "stall detection: the metrics' after the run (the early stop refused)",
        "stall_threshold": "stall detection: the metrics' after the run",
        "oscillation_period": "oscillation detection: the metrics' after the run",
        "oscillation_tolerance": "oscillation detection: the metrics' after the run",
        "progress_window": "no-progress detection: the metrics' after the run",
        "progress_threshold": "no-progress detection: the metrics' after the run",
        "escape_window": "the escape rule's (escape refused)",
        "escape_progress": "the escape rule's (escape refused)",
        "k_t": "the tangential baseline's gain (law other than the paper's refused)",
        "d_star": "Khatib's baseline's distance (law other than the paper's refused)",
        "seed": "the random escape's seed (random steps refused)",
    },
    "discs": {},
}


def lane_unlisted(tables: dict[str, np.dtype[Any]] = LANE_TABLES) -> list[str]:
    """The fields of ``tables`` that the allow-list does not name, as ``table.field``.

    Parameters
    ----------
    tables : dict of str to numpy.dtype, optional
        The tables (default :data:`LANE_TABLES`).

    Returns
    -------
    list of str
        Every field in none of :data:`LANE_READS`, :data:`LANE_ADMITS`,
        :data:`LANE_UNUSED`; empty when the allow-list is complete (while it is not,
        :func:`lane_eligible` admits nothing).

    Examples
    --------
    >>> lane_unlisted()
    []
    """
    out = []
    for name, dtype in tables.items():
        listed = LANE_READS.get(name, frozenset()) | set(LANE_ADMITS.get(name, {}))
        listed |= set(LANE_UNUSED.get(name, {}))
        out += [f"{name}.{f}" for f in dtype.names or () if f not in listed]
    return out


_COMPLETE = not lane_unlisted()


def lane_eligible(
    robots: Table, robot_offsets: NDArray[np.int64], obstacle_offsets: Obstacles, scalars: Table
) -> NDArray[np.bool_]:
    """Which scenarios of a packed batch the scenario-lane layout can run, shape ``(B,)``.

    An allow-list: a scenario is admitted when every field of its tables is one the lane
    loop reads (:data:`LANE_READS`), has a value it handles (:data:`LANE_ADMITS`) or does
    not enter its step (:data:`LANE_UNUSED`), and it has no row in an obstacle table but
    those of :data:`LANE_OBSTACLES`. A field the lists do not name admits nothing.

    Parameters
    ----------
    robots, robot_offsets, obstacle_offsets, scalars
        The packed tables (:class:`apfnav.engine.packing.ScenarioBatch`).

    Returns
    -------
    ndarray of bool
        ``True`` where a scenario needs only what the layout computes (module docstring).
    """
    s = scalars
    n_discs = np.diff(obstacle_offsets.discs)
    ok = np.full(len(s), _COMPLETE, dtype=np.bool_)
    for rule in LANE_ADMITS["scalars"].values():
        ok &= rule(s, n_discs)
    for kind, offsets in zip(Obstacles._fields, obstacle_offsets, strict=True):
        if kind not in LANE_OBSTACLES:
            ok &= np.diff(offsets) == 0
    if robots.shape[0] == 0:
        return np.asarray(ok, dtype=np.bool_)
    plain = np.ones(robots.shape[0], dtype=np.bool_)
    for rule in LANE_ADMITS["robots"].values():
        plain &= rule(robots, n_discs)
    n_r = np.diff(robot_offsets)
    has = n_r > 0
    per = np.ones(len(s), dtype=np.bool_)
    per[has] = np.logical_and.reduceat(plain, robot_offsets[:-1][has])
    return np.asarray(ok & per & has, dtype=np.bool_)


class Lanes(NamedTuple):
    """One block's tables in the scenario-lane layout (lane = the block's scenario).

    Every array is of the run's precision, the lane innermost: per scenario ``(W,)``, per
    robot ``(R, W)``, per obstacle of the layout ``(P, W)``.
    """

    goal_x: NDArray[Any]
    goal_y: NDArray[Any]
    tolerance: NDArray[Any]
    dt: NDArray[Any]
    k_r: NDArray[Any]
    safety: NDArray[Any]
    epsilon: NDArray[Any]
    influence: NDArray[Any]
    side: NDArray[Any]
    k_a: NDArray[Any]
    min_distance: NDArray[Any]
    max_step: NDArray[Any]
    size: NDArray[Any]
    ox: NDArray[Any]
    oy: NDArray[Any]
    orad: NDArray[Any]


@_jit
def lane_tables(
    members: NDArray[np.int64],
    robots: Table,
    robot_offsets: NDArray[np.int64],
    obstacles: Obstacles,
    obstacle_offsets: Obstacles,
    scalars: Table,
    like: NDArray[Any],
) -> Lanes:
    """The block of scenarios ``members`` (one shape) in the scenario-lane layout.

    Parameters
    ----------
    members : ndarray of int64, shape (W,)
        The block's scenarios, rows of the packed tables.
    robots, robot_offsets, obstacles, obstacle_offsets, scalars
        The packed tables (:class:`apfnav.engine.packing.ScenarioBatch`).
    like : ndarray
        An array of the run's precision.

    Returns
    -------
    Lanes
        The tables, each value rounded to the run's precision as the kernel rounds it.
    """
    w = members.shape[0]
    b0 = members[0]
    n_r = robot_offsets[b0 + 1] - robot_offsets[b0]
    n_m = obstacle_offsets.discs[b0 + 1] - obstacle_offsets.discs[b0]
    n_p = (n_m + LANES - 1) // LANES * LANES
    z = _lit(0.0, like)
    per = np.full((9, w), z)
    rob = np.full((4, n_r, w), z)
    obs = np.full((3, n_p, w), z)
    for ln in range(w):
        b = members[ln]
        s = scalars[b]
        team = robots[robot_offsets[b] : robot_offsets[b + 1]]
        per[0, ln] = _lit(s.goal[0], z)
        per[1, ln] = _lit(s.goal[1], z)
        per[2, ln] = _lit(s.tolerance, z)
        per[3, ln] = _lit(s.dt, z)
        per[4, ln] = _lit(s.k_r, z)
        per[5, ln] = _lit(s.safety_distance, z)
        per[6, ln] = _lit(s.epsilon, z)
        per[7, ln] = _lit(s.influence_radius, z)
        per[8, ln] = _lit(s.side, z)
        for i in range(n_r):
            rob[0, i, ln] = _lit(team[i].k_a, z)
            rob[1, i, ln] = _lit(team[i].min_distance, z)
            rob[2, i, ln] = _lit(team[i].max_step, z)
            rob[3, i, ln] = _lit(team[i].radius, z)
        # the kernel's own layout of this scenario's discs (the same order, the same rounding):
        # in their order unless a finite reach sorts them by grid cell
        discs = obstacles.discs[obstacle_offsets.discs[b] : obstacle_offsets.discs[b + 1]]
        reach = _reach(team, s, z)  # the kernel's reach of its layout's grid
        if reach < math.inf and n_m > 1:
            work, _, _ = obstacle_layout(discs, reach, z)
            for p in range(n_p):
                obs[0, p, ln] = work[0, p]
                obs[1, p, ln] = work[1, p]
                obs[2, p, ln] = work[2, p]
        else:
            for p in range(n_m):
                obs[0, p, ln] = discs[p].centre[0]
                obs[1, p, ln] = discs[p].centre[1]
                obs[2, p, ln] = discs[p].radius
    return Lanes(
        per[0], per[1], per[2], per[3], per[4], per[5], per[6], per[7], per[8],
        rob[0], rob[1], rob[2], rob[3], obs[0], obs[1], obs[2],
    )  # fmt: skip


@_inline
def _push(
    qx: NDArray[Any],
    qy: NDArray[Any],
    ox: NDArray[Any],
    oy: NDArray[Any],
    radius: NDArray[Any],
    size: NDArray[Any],
    t: Lanes,
    sum_x: NDArray[Any],
    sum_y: NDArray[Any],
) -> None:
    # One obstacle (a disc, or another robot) in every lane: eq (11)'s F_r + F_p on the
    # robots at (qx, qy) of radius `size`, added to (sum_x, sum_y). The vector lanes.
    for ln in range(qx.shape[0]):
        rx = qx[ln] - ox[ln]
        ry = qy[ln] - oy[ln]
        px, py = _obstacle_turn_force_xy(
            rx,
            ry,
            radius[ln] + size[ln],
            t.k_r[ln],
            t.safety[ln],
            t.epsilon[ln],
            t.influence[ln],
            t.side[ln],
        )
        sum_x[ln] += px
        sum_y[ln] += py


@_loop_jit
def lane_run(
    n_m: int,
    target: NDArray[np.int64],
    follower_repulsion: bool,
    t: Lanes,
    trajectory: NDArray[Any],
    force: NDArray[Any],
    held: NDArray[np.bool_],
    acc: NDArray[Any],
    fx: NDArray[Any],
    fy: NDArray[Any],
) -> None:
    """Step a block of scenarios ``force.shape[0]`` times from ``trajectory[0]``.

    The same synchronous Euler step as :func:`apfnav.physics.kernel.run` for the scenarios
    :func:`lane_eligible` admits, lane by lane: each lane's trajectory and forces are those of
    the kernel run of that scenario, bit for bit.

    Parameters
    ----------
    n_m : int
        Discs per scenario (the layout holds them padded to a multiple of ``LANES``).
    target : ndarray of int64, shape (R,)
        The robot each robot follows (``-1``: a leader), the same in every lane.
    follower_repulsion : bool
        Whether followers are repelled by the other followers (the same in every lane).
    t : Lanes
        The block's tables (:func:`lane_tables`).
    trajectory : ndarray, shape (N + 1, R, 2, W)
        Row 0 the start (given); rows 1.. written.
    force : ndarray, shape (N, R, 2, W)
        Written: the force on every robot at each step.
    held : ndarray of bool, shape (R, W)
        Which leaders hold at the goal; all ``False`` at the start, updated.
    acc : ndarray, shape (2, LANES, W)
        Scratch: the partial sums.
    fx, fy : ndarray, shape (W,)
        Scratch: the force being summed.

    Returns
    -------
    None
        The results are written into ``trajectory``, ``force`` and ``held``.
    """
    n_r = trajectory.shape[1]
    w = trajectory.shape[3]
    n_p = t.ox.shape[0]
    zero = _lit(0.0, trajectory)
    for k in range(force.shape[0]):
        for i in range(n_r):
            qx = trajectory[k, i, 0]
            qy = trajectory[k, i, 1]
            j = target[i]
            k_a = t.k_a[i]
            size = t.size[i]
            # the attraction (eqs 1-5), and a leader at the goal held
            if j < 0:
                for ln in range(w):
                    gx = t.goal_x[ln] - qx[ln]
                    gy = t.goal_y[ln] - qy[ln]
                    if math.sqrt(gx * gx + gy * gy) <= t.tolerance[ln]:
                        held[i, ln] = True
                    fx[ln], fy[ln] = _attraction_xy(gx, gy, k_a[ln])
            else:
                lx = trajectory[k, j, 0]
                ly = trajectory[k, j, 1]
                md = t.min_distance[i]
                for ln in range(w):
                    fx[ln], fy[ln] = _follower_attraction_xy(
                        lx[ln] - qx[ln], ly[ln] - qy[ln], k_a[ln], md[ln]
                    )
            # the obstacle sum, in the kernel's order (obstacle p to partial sum p % LANES)
            acc[:] = zero
            for p0 in range(0, n_p, LANES):
                for lane in range(LANES):
                    p = p0 + lane
                    ax = acc[0, lane]
                    ay = acc[1, lane]
                    if p >= n_m:  # the layout's padding, where the kernel adds an exact zero
                        for ln in range(w):
                            ax[ln] += zero
                            ay[ln] += zero
                        continue
                    _push(qx, qy, t.ox[p], t.oy[p], t.orad[p], size, t, ax, ay)
            sx0 = acc[0]
            sy0 = acc[1]
            for ln in range(w):
                fx[ln] += ((sx0[0, ln] + sx0[1, ln]) + (sx0[2, ln] + sx0[3, ln])) + (
                    (sx0[4, ln] + sx0[5, ln]) + (sx0[6, ln] + sx0[7, ln])
                )
                fy[ln] += ((sy0[0, ln] + sy0[1, ln]) + (sy0[2, ln] + sy0[3, ln])) + (
                    (sy0[4, ln] + sy0[5, ln]) + (sy0[6, ln] + sy0[7, ln])
                )
            # the other robots as moving obstacles (eq 12), in robot order
            if j < 0 or follower_repulsion:
                for r in range(n_r):
                    if r == i or not (j < 0 or target[r] >= 0):
                        continue
                    _push(
                        qx, qy, trajectory[k, r, 0], trajectory[k, r, 1], t.size[r], size, t, fx, fy
                    )
            # the step, limited to max_step; a held leader keeps its place
            lim = t.max_step[i]
            hold = held[i]
            nx = trajectory[k + 1, i, 0]
            ny = trajectory[k + 1, i, 1]
            gx_out = force[k, i, 0]
            gy_out = force[k, i, 1]
            for ln in range(w):
                sx = t.dt[ln] * fx[ln]
                sy = t.dt[ln] * fy[ln]
                n = math.sqrt(sx * sx + sy * sy)
                if n > lim[ln]:
                    sx = sx * (lim[ln] / n)
                    sy = sy * (lim[ln] / n)
                h = hold[ln]
                gx_out[ln] = zero if h else fx[ln]
                gy_out[ln] = zero if h else fy[ln]
                nx[ln] = qx[ln] if h else qx[ln] + sx
                ny[ln] = qy[ln] if h else qy[ln] + sy
