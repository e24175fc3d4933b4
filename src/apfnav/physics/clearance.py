"""Clearances and violation episodes of a run (see :mod:`apfnav.physics.metrics`).

Every segment of a robot's path is checked against every obstacle and every robot it
interacts with, as the metrics define it, but the discs that cannot matter are not visited:
the scan keeps, per robot, the list of discs that may come within the least clearance so far
of the path (or violate it) before the robot has moved a *budget* of path, and rebuilds it,
from the spatial grid of :func:`apfnav.physics.grid.disc_cells`, when that budget is spent.
A disc left out is provably (with a margin for rounding) farther than the least clearance
found so far and than zero, so it would change neither the least clearance nor the episodes:
the results equal the all-pairs scan's exactly. Polygons, moving discs and robots are
checked on every segment.

Compiled with Numba.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401
from apfnav.physics.geometry import _point_segment_d2, segment_pair_distance
from apfnav.physics.grid import GRID_MIN_OBSTACLES, cell_range, disc_cells
from apfnav.physics.shapes import mover_clearance, polygon_clearance
from apfnav.physics.structs import Obstacles
from apfnav.physics.unicycle import arc_bulge

__all__ = ["DISC", "MOVER", "POLYGON", "ROBOT", "disc_index", "scan"]

_jit = numba.njit(cache=True, nogil=True)
# the scan allocates nothing, so it is compiled without reference counting: with it, every
# array handed to an inlined helper costs atomic reference-count updates per segment, more
# than the geometry (as in the kernel's time loop)
_scan_jit = numba.njit(cache=True, nogil=True, _nrt=False)
_inline = numba.njit(cache=True, nogil=True, inline="always")

Table = NDArray[Any]  # a structured array of apfnav.physics.structs
Record = Any  # one record of such a table

#: What a clearance is measured from: a disc, a polygon, a moving disc, another robot.
DISC, POLYGON, MOVER, ROBOT = 0, 1, 2, 3

#: A pair whose squared distance exceeds ``reach**2 * _SAFE`` is certainly farther than
#: ``reach`` (the margin covers the rounding of the product), so its root is not needed.
_SAFE = 1.0 + 1e-12
#: The budget of path between two rebuilds of the list of near discs, in lengths of the
#: segment where it is built (more: fewer rebuilds, longer lists).
_BUDGET_STEPS = 8.0
#: A list holds longer than its budget while no disc left out can be reached, up to this
#: many times the budget (longer: fewer rebuilds, but its gaps grow stale).
_EXTEND = 4.0
#: Relative margin of the bounds that leave a disc out (far above any rounding error).
_MARGIN = 1e-8


@_inline
def _interacts(robots: Table, i: int, r: int) -> bool:
    # the leader meets every other robot and every robot meets the leader; a follower meets
    # the robot it follows and its own followers (the robots for which the leader's
    # repulsion or the following acts). Symmetric: a pair is checked from both of its sides.
    if r == i:
        return False
    return bool(
        robots[i].target < 0
        or robots[r].target < 0
        or r == robots[i].target
        or robots[r].target == i
    )


@_inline
def _meets(robots: Table, scalars: Record, i: int, r: int) -> bool:
    # interacts, or both followers repelling each other (follower_repulsion, beyond the paper)
    if _interacts(robots, i, r):
        return True
    return bool(
        scalars.follower_repulsion and r != i and robots[i].target >= 0 and robots[r].target >= 0
    )


@_inline
def _bulge(
    trajectory: NDArray[np.float64], heading: NDArray[np.float64], k: int, i: int, robots: Table
) -> float:
    # how far a unicycle's arc of step k can stray from its chord (0 for a holonomic robot)
    if not robots[i].unicycle:
        return 0.0
    chord = math.hypot(
        trajectory[k + 1, i, 0] - trajectory[k, i, 0],
        trajectory[k + 1, i, 1] - trajectory[k, i, 1],
    )
    return float(arc_bulge(chord, heading[k + 1, i] - heading[k, i]))


@_inline
def _disc_d2(trajectory: NDArray[np.float64], k: int, i: int, discs: Table, m: int) -> float:
    # squared distance of segment k of robot i from the centre of disc m
    return float(
        _point_segment_d2(
            trajectory[k, i, 0],
            trajectory[k, i, 1],
            trajectory[k + 1, i, 0],
            trajectory[k + 1, i, 1],
            discs[m].centre[0],
            discs[m].centre[1],
            k == 0,
        )
    )


@_inline
def _disc_clearance(d2: float, radius: float, size: float, d_s: float, bulge: float) -> float:
    # clearance of a segment whose squared distance from a disc's centre is d2
    return math.sqrt(d2) - (radius + size) - d_s - bulge


@_scan_jit
def _clearance(
    kind: int,
    k: int,
    i: int,
    j: int,
    trajectory: NDArray[np.float64],
    heading: NDArray[np.float64],
    robots: Table,
    obstacles: Obstacles,
    d_s: float,
) -> float:
    # Clearance of segment k of robot i from obstacle j of a kind (less d_s: <= 0 violates),
    # compiled once, not inlined (the scan calls it for every kind and every episode),
    # or from robot j (ROBOT: the least distance between their discs, <= d_s violates); a
    # unicycle's clearance is its chord's less the arc's bulge
    size = robots[i].radius
    bulge = _bulge(trajectory, heading, k, i, robots)
    if kind == DISC:
        d2 = _disc_d2(trajectory, k, i, obstacles.discs, j)
        return float(_disc_clearance(d2, obstacles.discs[j].radius, size, d_s, bulge))
    if kind == POLYGON:
        c = polygon_clearance(trajectory, k, i, obstacles.polygons, obstacles.vertices, j)
        return float(c - size - d_s - bulge)
    if kind == MOVER:
        c = mover_clearance(
            trajectory, k, i, obstacles.movers, obstacles.tracks, obstacles.bends, j
        )
        return float(c - size - d_s - bulge)
    return float(_robot_clearance(k, i, j, trajectory, heading, robots, bulge))


@_inline
def _robot_clearance(
    k: int,
    i: int,
    j: int,
    trajectory: NDArray[np.float64],
    heading: NDArray[np.float64],
    robots: Table,
    bulge: float,
) -> float:
    # least distance between the discs of robots i and j over step k (i's bulge given),
    # inlined where the scan visits every robot pair of every segment
    distance = segment_pair_distance(
        trajectory[k, i, 0],
        trajectory[k, i, 1],
        trajectory[k + 1, i, 0],
        trajectory[k + 1, i, 1],
        trajectory[k, j, 0],
        trajectory[k, j, 1],
        trajectory[k + 1, j, 0],
        trajectory[k + 1, j, 1],
    )
    return float(
        distance
        - (robots[i].radius + robots[j].radius)
        - bulge
        - _bulge(trajectory, heading, k, j, robots)
    )


@_inline
def _record(
    c: float,
    limit: float,
    kind: int,
    k: int,
    i: int,
    j: int,
    what: int,
    trajectory: NDArray[np.float64],
    heading: NDArray[np.float64],
    robots: Table,
    obstacles: Obstacles,
    d_s: float,
    events: NDArray[np.int64],
    n_episodes: int,
) -> int:
    # The one rule of an episode, for every kind: a new one begins at segment k when its
    # clearance c is at most the limit and segment k - 1's was above it. Writes the first
    # events.shape[0] episodes (segment, what); returns the count so far.
    if c <= limit and (
        k == 0 or _clearance(kind, k - 1, i, j, trajectory, heading, robots, obstacles, d_s) > limit
    ):
        if n_episodes < events.shape[0]:
            events[n_episodes, 0] = k
            events[n_episodes, 1] = what
        n_episodes += 1
    return n_episodes


@_jit
def disc_index(discs: Table) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """The grid of the discs that :func:`scan` searches (one cell below the grid's threshold).

    About one disc per cell (:func:`apfnav.physics.grid.disc_cells` with no least width), in
    float64. Compiled.

    Parameters
    ----------
    discs : ndarray of DISC, shape (M,)
        The disc obstacles.

    Returns
    -------
    tuple of ndarray
        ``(order, cells, grid)`` as :func:`apfnav.physics.grid.disc_cells` returns them.
    """
    reach = 0.0 if discs.shape[0] >= GRID_MIN_OBSTACLES else math.inf
    return disc_cells(discs, reach, 0.0)  # type: ignore[no-any-return]


@_inline
def _near_discs(
    trajectory: NDArray[np.float64],
    k: int,
    i: int,
    discs: Table,
    index: tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]],
    largest: float,
    extra: float,
    budget: float,
    span: float,
    min_clear: float,
    bulge: float,
    near: NDArray[np.int64],
    gaps: NDArray[np.float64],
) -> tuple[int, float]:
    # Writes into near[:n], in increasing index, every disc that may come within
    # max(min_clear, 0) of robot i's path (its clearance less d_s) from position k on,
    # before the robot has moved `budget` (less the margin and the bulge), and into
    # gaps[:n] each one's gap from position k (distance less its radius and `extra`);
    # returns n and the budget the list holds for (at least `budget`). `largest` is the
    # largest disc radius, `extra` the robot's radius plus d_s, `span` a bound of the
    # coordinates.
    order, cells, grid = index
    px = trajectory[k, i, 0]
    py = trajectory[k, i, 1]
    nx = int(grid[4])
    ny = int(grid[5])
    margin = _MARGIN * (1.0 + abs(px) + abs(py) + span + budget)
    query = 1.0 / grid[2] if grid[2] > 0.0 else math.inf  # one cell around the robot first
    while True:
        ix0, ix1 = cell_range(px, grid[0], grid[2], query, nx)
        iy0, iy1 = cell_range(py, grid[1], grid[2], query, ny)
        everything = ix0 == 0 and iy0 == 0 and ix1 == nx - 1 and iy1 == ny - 1
        n = 0
        upper = min_clear  # an upper bound of the least clearance after segment k
        for iy in range(iy0, iy1 + 1):
            if ix0 > ix1:
                break
            for at in range(cells[iy * nx + ix0], cells[iy * nx + ix1 + 1]):
                m = order[at]
                disc = discs[m]
                dx = disc.centre[0] - px
                dy = disc.centre[1] - py
                gap = math.sqrt(dx * dx + dy * dy) - disc.radius - extra
                near[n] = m
                gaps[n] = gap
                n += 1
                upper = min(upper, gap - bulge)
        within = max(upper + margin, 0.0) + budget
        need = within + largest + extra + margin
        if everything or need <= query:
            break
        query = max(need, 2.0 * query)
    kept = 0
    # the least gap left out: the nearest disc of the cells not searched is beyond `query`
    nearest = math.inf if everything else query - largest - extra - margin
    for t in range(n):  # leave out what is certainly beyond `within` (NaN is kept)
        if not (gaps[t] > within):
            near[kept] = near[t]
            gaps[kept] = gaps[t]
            kept += 1
        else:
            nearest = min(nearest, gaps[t])
    if nx * ny > 1:  # one cell holds the discs in index order already
        _heapsort(near, gaps, kept)
    # the list holds until the path may reach the nearest disc left out (the invariant of
    # `within` with this budget), up to _EXTEND times the budget asked for
    longer = nearest - max(upper + margin, 0.0) - margin
    return kept, max(budget, min(longer, _EXTEND * budget))


@_inline
def _sift(a: NDArray[np.int64], g: NDArray[np.float64], root: int, end: int) -> None:
    # move a[root] down the max-heap a[:end], and g[root] along with it
    while 2 * root + 1 < end:
        child = 2 * root + 1
        if child + 1 < end and a[child] < a[child + 1]:
            child += 1
        if a[root] >= a[child]:
            return
        a[root], a[child] = a[child], a[root]
        g[root], g[child] = g[child], g[root]
        root = child


@_inline
def _heapsort(a: NDArray[np.int64], g: NDArray[np.float64], n: int) -> None:
    # sort a[:n] in place, g[:n] along with it, allocating nothing (NumPy's sort needs the
    # reference counting)
    for start in range(n // 2 - 1, -1, -1):
        _sift(a, g, start, n)
    for end in range(n - 1, 0, -1):
        a[0], a[end] = a[end], a[0]
        g[0], g[end] = g[end], g[0]
        _sift(a, g, 0, end)


@_scan_jit
def scan(
    trajectory: NDArray[np.float64],
    heading: NDArray[np.float64],
    robots: Table,
    obstacles: Obstacles,
    scalars: Record,
    i: int,
    events: NDArray[np.int64],
    index: tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]],
    near: NDArray[np.int64],
    gaps: NDArray[np.float64],
) -> tuple[int, float, float]:
    """Every segment of robot ``i`` against every obstacle and every robot it interacts with.

    Compiled (without reference counting: it allocates nothing).

    Parameters
    ----------
    trajectory, heading : ndarray
        Positions ``(N + 1, R, 2)`` and headings ``(N + 1, R)``, float64.
    robots, obstacles : tables
        As in :func:`apfnav.physics.metrics.compute`.
    scalars : record of SCALARS
        The scenario's record.
    i : int
        The robot.
    events : ndarray of int64, shape (E, 2)
        Written: the first ``E`` violation episodes, rows ``(segment, what)`` with ``what``
        the obstacle index (discs, then polygons, then movers) or ``-2 - r`` for robot ``r``.
    index : tuple of ndarray
        The discs' grid, :func:`disc_index`.
    near, gaps : ndarray, shape (M,)
        Scratch of one entry per disc.

    Returns
    -------
    tuple
        ``(episodes, min_clearance, min_robot_distance)``.
    """
    d_s = scalars.safety_distance
    discs = obstacles.discs
    n_discs = discs.shape[0]
    n_polygons = obstacles.polygons.shape[0]
    n_movers = obstacles.movers.shape[0]
    n_episodes = 0
    min_clear = math.inf
    min_robot = math.inf
    size = robots[i].radius
    largest = 0.0
    span = d_s + size
    for m in range(n_discs):
        largest = max(largest, discs[m].radius)
        span = max(span, abs(discs[m].centre[0]) + abs(discs[m].centre[1]) + discs[m].radius)
    budget = -math.inf  # rebuild at the first segment
    path = 0.0  # moved since the list was built, to the end of this segment
    margin = 0.0
    n_near = 0
    for k in range(trajectory.shape[0] - 1):
        bulge = _bulge(trajectory, heading, k, i, robots)
        if n_discs > 0:
            chord = math.sqrt(
                (trajectory[k + 1, i, 0] - trajectory[k, i, 0]) ** 2
                + (trajectory[k + 1, i, 1] - trajectory[k, i, 1]) ** 2
            )
            path += chord
            if not (path + bulge + margin < budget):  # spent (or NaN): build the list again
                scale = 1.0 + abs(trajectory[k, i, 0]) + abs(trajectory[k, i, 1]) + span
                margin = _MARGIN * (scale + _BUDGET_STEPS * chord)
                budget = _BUDGET_STEPS * chord + 2.0 * bulge + 4.0 * margin
                path = chord
                n_near, budget = _near_discs(
                    trajectory,
                    k,
                    i,
                    discs,
                    index,
                    largest,
                    size + d_s,
                    budget,
                    span,
                    min_clear,
                    bulge,
                    near,
                    gaps,
                )
        floor = max(min_clear, 0.0)
        moved = path + bulge + 2.0 * margin
        for t in range(n_near):
            if gaps[t] - moved > floor:
                # the disc was `gaps[t]` away where the list was built and the robot has moved
                # `path` since: certainly farther than the least clearance and than zero
                continue
            m = near[t]
            boundary = discs[m].radius + size + d_s + bulge
            bound = floor + boundary
            wx = discs[m].centre[0] - trajectory[k, i, 0]
            wy = discs[m].centre[1] - trajectory[k, i, 1]
            reach = bound + chord
            if wx * wx + wy * wy > reach * reach * _SAFE:
                continue  # the segment's start is farther than `bound` plus its length
            d2 = _disc_d2(trajectory, k, i, discs, m)
            if d2 > bound * bound * _SAFE:
                continue  # neither a new least clearance nor a violation: skip the root
            c = _disc_clearance(d2, discs[m].radius, size, d_s, bulge)
            min_clear = min(min_clear, c)
            floor = max(min_clear, 0.0)  # the next discs of this segment against the new least
            n_episodes = _record(
                c,
                0.0,
                DISC,
                k,
                i,
                m,
                m,
                trajectory,
                heading,
                robots,
                obstacles,
                d_s,
                events,
                n_episodes,
            )
        for j in range(n_polygons + n_movers):  # the polygons, then the moving discs
            kind = POLYGON if j < n_polygons else MOVER
            at = j if j < n_polygons else j - n_polygons
            c = _clearance(kind, k, i, at, trajectory, heading, robots, obstacles, d_s)
            min_clear = min(min_clear, c)
            n_episodes = _record(
                c,
                0.0,
                kind,
                k,
                i,
                at,
                n_discs + j,
                trajectory,
                heading,
                robots,
                obstacles,
                d_s,
                events,
                n_episodes,
            )
        for r in range(trajectory.shape[1]):
            if not _meets(robots, scalars, i, r):
                continue
            c = _robot_clearance(k, i, r, trajectory, heading, robots, bulge)
            min_robot = min(min_robot, c)
            n_episodes = _record(
                c,
                d_s,
                ROBOT,
                k,
                i,
                r,
                -2 - r,
                trajectory,
                heading,
                robots,
                obstacles,
                d_s,
                events,
                n_episodes,
            )
    return n_episodes, min_clear, min_robot
