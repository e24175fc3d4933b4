"""The obstacle layout of the force loop, and its spatial index (a uniform grid).

:func:`obstacle_layout` copies a scenario's disc obstacles once per run into the padded
structure-of-arrays layout that :mod:`apfnav.physics.kernel` reads, sorted (stably) by the cell of a
uniform grid when the influence radius is finite. A robot then visits only the cells within
reach (:func:`cell_range`). Every obstacle it skips is beyond the influence radius, where the
law is exactly zero, and the ones it visits keep their place in the layout, so the grid and
the all-pairs loop over the same layout give equal results.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401
from apfnav.physics.laws import _lit

__all__ = ["GRID_MIN_OBSTACLES", "LANES", "cell_range", "disc_cells", "obstacle_layout"]

#: Number of partial sums of the obstacle loop (the vector width it is written for); the
#: layout is padded to a multiple of it.
LANES = 8
#: With ``spatial_index = -1`` (automatic) the grid is used from this many obstacles on,
#: when the influence radius is finite (see the benchmark for where it starts to pay).
GRID_MIN_OBSTACLES = 64

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")
_inline = numba.njit(cache=True, nogil=True, error_model="numpy", _nrt=False, inline="always")


@_jit
def disc_cells(
    discs: NDArray[Any], reach: float, like: float
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """Sort the discs (stably) by the cell of a uniform grid whose cells are ``reach`` wide or more.

    The one binning of the package: the force loop's layout (:func:`obstacle_layout`) and
    the metrics' search for the obstacles near a path (:mod:`apfnav.physics.clearance`)
    both read it.

    Parameters
    ----------
    discs : ndarray of DISC, shape (M,)
        The disc obstacles (:data:`apfnav.physics.structs.DISC`).
    reach : float
        Least cell width; ``inf`` (or fewer than two discs) means one cell.
    like : float
        A number of the precision the centres are rounded to before they are binned.

    Returns
    -------
    order : ndarray of int64, shape (M,)
        The disc indices in grid order (within a cell, in increasing index).
    cells : ndarray of int64, shape (nx * ny + 1,)
        Cell ``c`` holds the grid positions ``cells[c]:cells[c + 1]``; cells are row-major,
        ``c = iy * nx + ix``.
    grid : ndarray of float64, shape (6,)
        ``x0, y0, 1 / h, reach, nx, ny``: origin, inverse cell size, ``reach`` and the grid
        size.
    """
    n = discs.shape[0]
    grid = np.zeros(6, dtype=np.float64)
    grid[3] = reach
    grid[4] = 1.0
    grid[5] = 1.0
    x0 = math.inf
    y0 = math.inf
    x1 = -math.inf
    y1 = -math.inf
    for m in range(n):
        x = float(_lit(discs[m].centre[0], like))
        y = float(_lit(discs[m].centre[1], like))
        x0 = min(x0, x)
        y0 = min(y0, y)
        x1 = max(x1, x)
        y1 = max(y1, y)
    order = np.arange(n)
    cells = np.zeros(2, dtype=np.int64)
    cells[1] = n
    if not (reach < math.inf and n > 1 and math.isfinite(x1 - x0) and math.isfinite(y1 - y0)):
        return order, cells, grid
    # Cells at least `reach` wide (a query spans at most 3 x 3 of them), but never more
    # than about 3 n cells in all, however spread out the obstacles are.
    w = x1 - x0
    h = y1 - y0
    size = max(reach, math.sqrt(w * h / n), max(w, h) / n)
    inv = 1.0 / size if size > 0.0 else 0.0
    nx = int(np.floor(w * inv)) + 1
    ny = int(np.floor(h * inv)) + 1
    cell = np.empty(n, dtype=np.int64)
    cells = np.zeros(nx * ny + 1, dtype=np.int64)
    for m in range(n):
        ix = min(int(np.floor((float(_lit(discs[m].centre[0], like)) - x0) * inv)), nx - 1)
        iy = min(int(np.floor((float(_lit(discs[m].centre[1], like)) - y0) * inv)), ny - 1)
        cell[m] = iy * nx + ix
        cells[cell[m] + 1] += 1
    for c in range(nx * ny):
        cells[c + 1] += cells[c]
    fill = cells[:-1].copy()
    for m in range(n):  # a stable counting sort: the original order within each cell
        order[fill[cell[m]]] = m
        fill[cell[m]] += 1
    grid[0] = x0
    grid[1] = y0
    grid[2] = inv
    grid[4] = nx
    grid[5] = ny
    return order, cells, grid


@_jit
def obstacle_layout(
    discs: NDArray[Any], influence_radius: float, like: float
) -> tuple[NDArray[np.floating], NDArray[np.int64], NDArray[np.float64]]:
    """Copy the obstacles into the padded, grid-sorted layout the force loop reads.

    Parameters
    ----------
    discs : ndarray of DISC, shape (M,)
        The disc obstacles (:data:`apfnav.physics.structs.DISC`).
    influence_radius : float
        Beyond it an obstacle exerts no force; ``inf`` means no grid (one cell).
    like : float
        A number of the run's precision: the layout holds the obstacles rounded to it, and
        the grid is built from those rounded values.

    Returns
    -------
    work : ndarray, shape (5, P)
        Rows ``x``, ``y``, ``radius`` of the obstacles in grid order (``P`` is ``M``
        rounded up to :data:`LANES`, the padding is zero), and two rows of scratch.
    cells : ndarray of int64, shape (nx * ny + 1,)
        Cell ``c`` holds the layout positions ``cells[c]:cells[c + 1]``; cells are
        row-major, ``c = iy * nx + ix``.
    grid : ndarray of float64, shape (6,)
        ``x0, y0, 1 / h, reach, nx, ny``: origin, inverse cell size, the centre distance
        beyond which no obstacle acts (influence radius plus the largest radius), and the
        grid size.
    """
    n = discs.shape[0]
    padded = (n + LANES - 1) // LANES * LANES
    # every value is rounded to the run's precision first: the grid is built from the
    # obstacles as the loop will see them
    work = np.full((5, padded), _lit(0.0, like))  # zeros of the run's precision
    reach = math.inf
    if n > 0:
        max_radius = 0.0
        for m in range(n):
            max_radius = max(max_radius, float(_lit(discs[m].radius, like)))
        reach = float(influence_radius) + max_radius
    order, cells, grid = disc_cells(discs, reach, like)
    for p in range(n):
        m = order[p]
        work[0, p] = discs[m].centre[0]
        work[1, p] = discs[m].centre[1]
        work[2, p] = discs[m].radius
    return work, cells, grid


@_inline
def cell_range(q: float, origin: float, inv: float, reach: float, n: int) -> tuple[int, int]:
    """Cells along one axis that hold every obstacle whose coordinate is within ``reach``.

    The slack covers the rounding of this computation and of the law's own distance, so
    that no acting obstacle is ever left out. Compiled, inlined.

    Parameters
    ----------
    q : float
        The robot's coordinate.
    origin, inv, reach : float
        The grid's origin, inverse cell size and reach on this axis (see
        :func:`obstacle_layout`).
    n : int
        Number of cells along the axis.

    Returns
    -------
    tuple of int
        ``(lo, hi)``, clamped to ``[0, n - 1]`` (``lo > hi`` if none); every cell when ``q``
        is not finite, as the all-pairs loop.
    """
    slack = 1e-5 * (abs(q) + abs(origin) + reach)
    lo = np.floor((q - reach - slack - origin) * inv)
    hi = np.floor((q + reach + slack - origin) * inv)
    if not (math.isfinite(lo) and math.isfinite(hi)):  # NaN or inf: every cell, as all pairs
        return 0, n - 1
    return int(max(lo, 0.0)), int(min(hi, n - 1.0))
