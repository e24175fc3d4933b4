"""The batch engine's second layout: blocks of same-shaped small scenarios as vector lanes.

:func:`plan` picks, per call, which scenarios of a batch run in the scenario-lane layout of
:mod:`apfnav.physics.lanes` (groups of at least :data:`MIN_WIDTH` scenarios of one shape that
the layout admits) and splits each group into blocks the threads share; :func:`run_lanes`
runs the blocks and hands every scenario to the same :func:`apfnav.engine.outputs.finish` as
the kernel's layout. Either way a scenario's trajectory, forces and metrics are those of
:func:`apfnav.simulate`, bit for bit.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from apfnav.engine.outputs import Outputs, finish, place, scratch
from apfnav.engine.results import _FULL, _METRICS
from apfnav.physics import structs
from apfnav.physics.grid import LANES
from apfnav.physics.lanes import lane_eligible, lane_run, lane_tables

__all__ = [
    "BLOCK_NUMBERS",
    "KERNEL_DISCS",
    "MAX_WIDTH",
    "MIN_FILL",
    "MIN_WIDTH",
    "VECTOR",
    "plan",
    "run_lanes",
]

#: Scenarios per block at most (the lanes of one thread's task).
MAX_WIDTH = 64
#: Scenarios of one shape a group needs at least to run in lanes (fewer fill the vector
#: registers too little); split so that every thread has a block, a block keeps 4 or more.
MIN_WIDTH = 8
#: A block runs a multiple of this many lanes (a vector register of float64 numbers on
#: AVX-512): a loop over lanes with a remainder runs that remainder one lane at a time.
VECTOR = 8
#: A group whose blocks would give less than this share of their lanes to its own scenarios
#: (the others run copies, whose results are dropped; in a block of one vector each scenario
#: counts 0.8, its loops being slower), with at least :data:`KERNEL_DISCS` discs a scenario,
#: runs in the kernel's layout instead: ten scenarios of 10,000 discs fill 62.5 % of their
#: lanes on one thread (one block of 16) and 50 % on two (two blocks of 5 of 8, weighed), and
#: the kernel's loop over each robot's discs runs them 1.3x (one thread) to 1.6x (two)
#: faster. With fewer discs the kernel's fixed cost per robot step weighs more than the copies.
MIN_FILL = 0.75
#: See :data:`MIN_FILL`.
KERNEL_DISCS = 256
#: Numbers a block keeps while it runs (its trajectories and forces) at most; scenarios
#: with longer runs keep the kernel's layout, which needs one scenario's at a time.
BLOCK_NUMBERS = 1 << 22


def plan(
    robots: NDArray[Any],
    robot_offsets: NDArray[np.int64],
    obstacle_offsets: structs.Obstacles,
    scalars: NDArray[Any],
    b0: int,
    b1: int,
    threads: int,
    min_width: int = MIN_WIDTH,
    min_fill: float = MIN_FILL,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Split scenarios ``b0 .. b1 - 1`` between the two layouts.

    Parameters
    ----------
    robots, robot_offsets, obstacle_offsets, scalars
        The packed tables (:class:`apfnav.engine.packing.ScenarioBatch`).
    b0, b1 : int
        The scenarios of this call.
    threads : int
        Threads that share the blocks.
    min_width : int, optional
        Scenarios of one shape a group needs at least (:data:`MIN_WIDTH`; 1 puts every
        scenario the layout admits in a block, however few share its shape). ``0``: none.
    min_fill : float, optional
        Least share of a group's lanes its own scenarios must fill, for groups of many discs
        (:data:`MIN_FILL`; ``0`` puts every group in blocks).

    Returns
    -------
    which : ndarray of int64
        The scenarios the kernel's layout runs, in increasing order.
    members : ndarray of int64, shape (blocks, MAX_WIDTH)
        Each block's scenarios, then copies of its first (a block runs a whole number of
        vectors, :data:`VECTOR` lanes each; the copies' results are dropped).
    widths : ndarray of int64, shape (blocks,)
        Scenarios per block.
    """
    every = np.arange(b0, b1, dtype=np.int64)
    none = np.zeros((0, MAX_WIDTH), dtype=np.int64)
    if min_width <= 0 or b1 - b0 < min_width:
        return every, none, np.zeros(0, dtype=np.int64)
    offsets = structs.Obstacles(*(o[b0 : b1 + 1] for o in obstacle_offsets))
    ok = lane_eligible(robots, robot_offsets[b0 : b1 + 1], offsets, scalars[b0:b1])
    # this call's counts, indexed from b0 (never the whole batch's: a call is one chunk)
    n_r = np.diff(robot_offsets[b0 : b1 + 1])
    n_m = np.diff(offsets.discs)
    n = scalars["iterations"][b0:b1]
    ok &= (n + 1) * n_r * min(min_width, MIN_WIDTH) * 4 <= BLOCK_NUMBERS
    rows: list[NDArray[np.int64]] = []  # each group's blocks, as rows of members_out
    sizes: list[NDArray[np.int64]] = []
    laned = np.zeros(b1 - b0, dtype=np.bool_)
    for r in np.unique(n_r[ok]):
        idx = every[ok & (n_r == r)]
        if idx.shape[0] < min_width:
            continue
        targets = robots["target"][robot_offsets[idx][:, None] + np.arange(r)]
        key = np.column_stack(
            (n_m[idx - b0], n[idx - b0], scalars["follower_repulsion"][idx], targets)
        )
        group = _groups(key)
        for g in range(int(group.max()) + 1):
            members = idx[group == g]
            size = members.shape[0]
            if size < min_width:
                continue
            steps = int(n[members[0] - b0]) + 1
            widest = max(1, min(MAX_WIDTH, BLOCK_NUMBERS // (steps * int(r) * 4)))
            count = -(-size // widest)
            if count < 8 * threads:  # few blocks: as many per thread, so none waits
                count = max(count, min(-(-count // threads) * threads, size // 4))
            # count blocks of consecutive members, as np.array_split cuts them: the first
            # size % count one longer
            width = np.full(count, size // count, dtype=np.int64)
            width[: size % count] += 1
            if n_m[members[0] - b0] >= KERNEL_DISCS and _fill(width) < min_fill:
                continue  # mostly copies: the kernel's layout runs them faster
            assert int(width.max()) <= MAX_WIDTH  # widest is at most MAX_WIDTH
            first = np.cumsum(width) - width
            lane = np.arange(MAX_WIDTH)
            # the lanes past a block's own: copies of its first
            at = first[:, None] + np.where(lane < width[:, None], lane, 0)
            rows.append(members[at])
            sizes.append(width)
            laned[members - b0] = True
    if not rows:
        return every, none, np.zeros(0, dtype=np.int64)
    return every[~laned], np.concatenate(rows), np.concatenate(sizes)


def _fill(widths: NDArray[np.int64]) -> float:
    # the share of the blocks' lanes that run their own scenarios (see MIN_FILL), from their
    # scenario counts
    lanes = -(-widths // VECTOR) * VECTOR
    weighed = np.where(lanes == VECTOR, lanes / 0.8, lanes)
    return float(widths.sum() / weighed.sum())


def _groups(key: NDArray[np.int64]) -> NDArray[np.int64]:
    # the group of each row of `key` (equal rows, equal groups), numbered from 0; one
    # column at a time (a row-wise unique sorts whole rows, ten times slower)
    if bool(np.all(key == key[0])):  # the usual batch: one shape
        return np.zeros(key.shape[0], dtype=np.int64)
    group = np.zeros(key.shape[0], dtype=np.int64)
    for column in key.T:
        _, code = np.unique(column, return_inverse=True)
        _, group = np.unique(group * (int(code.max()) + 1) + code.ravel(), return_inverse=True)
        group = group.ravel()
    return group


@numba.njit(cache=True, nogil=True, parallel=True)
def run_lanes(
    members: NDArray[np.int64],
    widths: NDArray[np.int64],
    robots: NDArray[Any],
    robot_offsets: NDArray[np.int64],
    obstacles: structs.Obstacles,
    obstacle_offsets: structs.Obstacles,
    scalars: NDArray[Any],
    out: Outputs,
    shares: int,
) -> None:
    """Run the blocks of :func:`plan` in the scenario-lane layout and finish every scenario.

    Parameters
    ----------
    members, widths
        The blocks (:func:`plan`).
    robots, robot_offsets, obstacles, obstacle_offsets, scalars
        The packed tables (:class:`apfnav.engine.packing.ScenarioBatch`).
    out : Outputs
        Where the results go (as for the kernel's layout).
    shares : int
        How many shares the blocks are dealt to (a few per thread).

    Returns
    -------
    None
        The results are written into ``out``.
    """
    # Numba (0.68) loses writes through a named tuple's array inside a prange loop: every
    # output is taken out of `out` before it
    (mode, stride, with_metrics, traj_out, traj_off, force_out, force_off, head_out, head_off,
     table, n_run) = out  # fmt: skip
    # The blocks are dealt to the shares (a few per thread), block c to share c % shares, the
    # shares to the threads as they come free; a share allocates its buffers once, for its
    # largest block (allocated per block, fresh memory costs page faults, which the threads
    # take in turn)
    n_blocks = widths.shape[0]
    shares = min(n_blocks, max(shares, 1))
    keep = mode != _FULL and (with_metrics or mode != _METRICS)
    own_h = mode == _FULL and head_out.shape[0] > 0  # headings kept in place
    for share in numba.prange(shares):
        need_t = 0
        need_one = 0
        for c_at in range(share, n_blocks, shares):
            first = members[c_at, 0]
            n_r = robot_offsets[first + 1] - robot_offsets[first]
            size = (scalars[first].iterations + 1) * n_r * 2
            need_t = max(need_t, size * ((widths[c_at] + VECTOR - 1) // VECTOR * VECTOR))
            need_one = max(need_one, size)
        buf_t = np.empty(need_t, dtype=traj_out.dtype)
        buf_f = np.empty(need_t, dtype=traj_out.dtype)
        scratch_t, scratch_f, scratch_h, scratch_64, scratch_h64 = scratch(
            need_one, keep, not own_h and (keep or mode == _FULL), traj_out
        )
        for c_at in range(share, n_blocks, shares):
            real = widths[c_at]
            w = (real + VECTOR - 1) // VECTOR * VECTOR
            block = members[c_at, :w]
            first = block[0]
            r0 = robot_offsets[first]
            n_r = robot_offsets[first + 1] - r0
            n = scalars[first].iterations
            n_m = obstacle_offsets.discs[first + 1] - obstacle_offsets.discs[first]
            tables = lane_tables(
                block, robots, robot_offsets, obstacles, obstacle_offsets, scalars, traj_out
            )
            trajectory = buf_t[: (n + 1) * n_r * 2 * w].reshape((n + 1, n_r, 2, w))
            force = buf_f[: n * n_r * 2 * w].reshape((n, n_r, 2, w))
            target = np.empty(n_r, dtype=np.int64)
            for i in range(n_r):
                target[i] = robots[r0 + i].target
            for ln in range(w):
                for i in range(n_r):
                    robot = robots[robot_offsets[block[ln]] + i]
                    trajectory[0, i, 0, ln] = robot.start[0]
                    trajectory[0, i, 1, ln] = robot.start[1]
            held = np.zeros((n_r, w), dtype=np.bool_)
            acc = np.empty((2, LANES, w), dtype=traj_out.dtype)
            fx = np.empty(w, dtype=traj_out.dtype)
            fy = np.empty(w, dtype=traj_out.dtype)
            lane_run(
                n_m, target, scalars[first].follower_repulsion, tables, trajectory, force,
                held, acc, fx, fy,
            )  # fmt: skip
            for ln in range(real):
                n_run[block[ln]] = n
            if mode == _METRICS and not with_metrics:
                continue  # nothing to keep or measure
            # each lane as the kernel's layout leaves a scenario: its rows, then finish
            for ln in range(real):
                b = block[ln]
                rb = robot_offsets[b]
                one_t, one_f, one_h, t0, f0, h0 = place(
                    b,
                    n,
                    n_r,
                    mode,
                    own_h,
                    (traj_out, traj_off, force_out, force_off, head_out, head_off),
                    (scratch_t, scratch_f, scratch_h),
                )
                for i in range(n_r):
                    theta = robots[rb + i].heading  # a holonomic robot's, all along
                    for k in range(n + 1):
                        one_t[k, i, 0] = trajectory[k, i, 0, ln]
                        one_t[k, i, 1] = trajectory[k, i, 1, ln]
                        one_h[k, i] = theta
                if mode != _METRICS:  # the metrics read no forces
                    for k in range(n):
                        for i in range(n_r):
                            one_f[k, i, 0] = force[k, i, 0, ln]
                            one_f[k, i, 1] = force[k, i, 1, ln]
                sc = scalars[b : b + 1]
                team = robots[rb : robot_offsets[b + 1]]
                world = structs.obstacles_of(obstacles, obstacle_offsets, b)
                finish(
                    mode, stride, with_metrics, n, one_t, one_f, one_h,
                    traj_out, t0, force_out, f0, head_out, h0,
                    team, world, sc, table[rb : rb + n_r], scratch_64, scratch_h64,
                )  # fmt: skip
