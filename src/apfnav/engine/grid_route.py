"""The grid guide (``guide = "grid"``, beyond the paper): a coarse global route for the APF.

Real navigation stacks use a potential field as the *local* planner that tracks a route from
a global planner. :func:`grid_path` computes that route once per run:

1. an occupancy grid over the scene (the box around the start, the goal and every obstacle,
   with a border of a few cells), cell size ``options.guide_cell`` (default: the scene's
   larger side over :data:`DEFAULT_CELLS`);
2. a cell is blocked when its centre lies within ``obstacle radius + robot radius + safety
   distance + options.guide_margin`` of an obstacle's centre (the obstacles inflated by the
   robot, as a costmap does);
3. the shortest 8-connected path from the goal's cell to the start's cell (Dijkstra, by
   :func:`scipy.sparse.csgraph.dijkstra`), each edge's length weighted by
   ``1 + CLEARANCE_WEIGHT * max(0, 1 - clearance / reach)`` with ``clearance`` the Euclidean
   distance of the cell to the nearest blocked cell (from
   :func:`scipy.ndimage.distance_transform_edt`) and ``reach`` the larger of
   :data:`CLEARANCE_REACH` cells and the distance at which the leader's attraction balances
   an obstacle's repulsion (``sqrt(k_r / k_a) - epsilon``, at most the influence radius), so
   that the route keeps to the middle of passages and, where it can, out of the region where
   the repulsion overpowers the attraction (a route through it could not be tracked).

What is on the map: static discs and polygons (a cell is blocked when its centre lies
inside the polygon or within the inflation of its boundary, by :func:`shapely.distance`). A
moving disc is not: the route is a static map computed once, and the moving disc's own
repulsion keeps the leader off it.

The route is handed to the compiled loop as an array of way points (start first, the goal
last); there the leader's attraction aims at a look-ahead point on it (see
:mod:`apfnav.physics.guide`). A start or goal cell that is blocked is replaced by the nearest
free cell. When no route exists (the start or the goal walled in, every cell blocked, or a
grid of more than :data:`MAX_CELLS` cells), the outcome says so (``no_route``) and the run
has no route: the leader follows the plain goal attraction, as without a guide.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from apfnav.analysis.status import GuideOutcome
from apfnav.world.scenario import Scenario

__all__ = [
    "CLEARANCE_REACH",
    "CLEARANCE_WEIGHT",
    "DEFAULT_CELLS",
    "MAX_CELLS",
    "GuideRoute",
    "grid_path",
    "lookahead",
]

#: Cells along the scene's larger side when ``options.guide_cell`` is 0.
DEFAULT_CELLS = 200
#: Extra cost of an edge next to a blocked cell (a factor ``1 + CLEARANCE_WEIGHT``).
CLEARANCE_WEIGHT = 4.0
#: Clearance, in cells, beyond which an edge costs its length only (at least; see
#: :func:`grid_path`).
CLEARANCE_REACH = 4.0
#: Look-ahead, in cells, when ``options.guide_lookahead`` is 0.
DEFAULT_LOOKAHEAD_CELLS = 4
#: Largest grid the guide builds (cells); a finer one for the scene gives no route.
MAX_CELLS = 4_000_000
_MOVES = ((1, 0), (0, 1), (1, 1), (1, -1))


class GuideRoute(NamedTuple):
    """The guide's route and its outcome.

    Attributes
    ----------
    points : ndarray, shape (P, 2)
        The leader's start, the centres of the route's cells, the goal; no rows without a
        route.
    outcome : GuideOutcome
        ``route`` with the polyline's length, or ``no_route``.
    """

    points: NDArray[np.float64]
    outcome: GuideOutcome


_NO_ROUTE = GuideRoute(np.zeros((0, 2)), GuideOutcome("no_route", None))


def _cell_size(scenario: Scenario, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> float:
    cell = scenario.options.guide_cell
    if cell > 0.0:
        return float(cell)
    side = float(np.max(hi - lo))
    return side / DEFAULT_CELLS if side > 0.0 else 1.0


def _static_extent(scenario: Scenario) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    # the box around what is on the map: the static discs and the polygons (a moving disc
    # is not on it); None when nothing is
    lows, highs = [], []
    for o in scenario.obstacles:
        if o.vertices is not None:
            v = np.asarray(o.vertices, dtype=np.float64)
            lows.append(v.min(axis=0))
            highs.append(v.max(axis=0))
        elif o.kind == "disc":
            assert o.position is not None
            c = np.asarray(o.position, dtype=np.float64)
            lows.append(c - o.radius)
            highs.append(c + o.radius)
    if not lows:
        return None
    return np.min(lows, axis=0), np.max(highs, axis=0)


def _bounds(scenario: Scenario) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    points = [np.asarray(r.start, dtype=np.float64) for r in scenario.robots]
    points.append(np.asarray(scenario.goal.position, dtype=np.float64))
    lo = np.min(points, axis=0)
    hi = np.max(points, axis=0)
    extent = _static_extent(scenario)
    if extent is not None:
        lo = np.minimum(lo, extent[0])
        hi = np.maximum(hi, extent[1])
    h = _cell_size(scenario, lo, hi)
    border = 3 * h + _inflation(scenario)
    return lo - border, hi + border, h


def _inflation(scenario: Scenario) -> float:
    return float(
        scenario.leader.radius + scenario.forces.safety_distance + scenario.options.guide_margin
    )


def _blocked(
    scenario: Scenario, xs: NDArray[np.float64], ys: NDArray[np.float64]
) -> NDArray[np.bool_]:
    # cell (iy, ix) is blocked when its centre is within an inflated obstacle
    blocked = np.zeros((ys.size, xs.size), dtype=bool)
    grow = _inflation(scenario)
    h = xs[1] - xs[0] if xs.size > 1 else 1.0
    for o in scenario.obstacles:
        if o.vertices is not None:  # a polygon: the cells within `grow` of it (or inside)
            blocked |= _polygon_blocked(o.vertices, grow, xs, ys)
            continue
        if o.kind == "moving":
            continue  # the route is a static map: a moving disc is left to the local field
        assert o.position is not None
        reach = o.radius + grow
        ox, oy = o.position
        ix0, ix1 = np.searchsorted(xs, [ox - reach - h, ox + reach + h])
        iy0, iy1 = np.searchsorted(ys, [oy - reach - h, oy + reach + h])
        gx, gy = np.meshgrid(xs[ix0:ix1] - ox, ys[iy0:iy1] - oy)
        blocked[iy0:iy1, ix0:ix1] |= np.hypot(gx, gy) <= reach
    return blocked


def _polygon_blocked(
    vertices: Any, grow: float, xs: NDArray[np.float64], ys: NDArray[np.float64]
) -> NDArray[np.bool_]:
    # the cells whose centre lies inside the polygon or within `grow` of it (shapely), looked
    # at only in the polygon's box grown by `grow`
    import shapely

    v = np.asarray(vertices, dtype=np.float64)
    (x0, y0), (x1, y1) = v.min(axis=0) - grow, v.max(axis=0) + grow
    ix0 = int(np.searchsorted(xs, x0, side="left"))
    ix1 = int(np.searchsorted(xs, x1, side="right"))
    iy0 = int(np.searchsorted(ys, y0, side="left"))
    iy1 = int(np.searchsorted(ys, y1, side="right"))
    out = np.zeros((ys.size, xs.size), dtype=bool)
    if ix0 < ix1 and iy0 < iy1:
        gx, gy = np.meshgrid(xs[ix0:ix1], ys[iy0:iy1])
        shape = shapely.Polygon(v)
        out[iy0:iy1, ix0:ix1] = shapely.distance(shape, shapely.points(gx, gy)) <= grow
    return out


def _balance(scenario: Scenario) -> float:
    # the gap at which the leader's attraction k_a balances eq (7)'s repulsion
    f = scenario.forces
    gap = math.sqrt(f.k_r / scenario.leader.k_a) - f.epsilon
    return float(max(0.0, min(gap, f.influence_radius)))


def _nearest_free(blocked: NDArray[np.bool_], cell: tuple[int, int]) -> tuple[int, int] | None:
    if not blocked[cell]:
        return cell
    free = np.argwhere(~blocked)
    if free.size == 0:
        return None
    j = int(np.argmin(np.sum((free - np.asarray(cell)) ** 2, axis=1)))
    return int(free[j, 0]), int(free[j, 1])


def grid_path(scenario: Scenario) -> GuideRoute:
    """The guide's route for the leader of ``scenario``, start first, goal last, and its outcome.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario (its ``options.guide_*`` shape the grid).

    Returns
    -------
    GuideRoute
        The way points (the leader's start, the centres of the route's cells, the goal) and
        the outcome: ``route`` with the polyline's length, or ``no_route`` and no way points.

    Examples
    --------
    >>> from apfnav.world.scenario import parse_scenario
    >>> s = parse_scenario({"name": "wall", "goal": {"position": [10.0, 0.0]},
    ...     "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0]}],
    ...     "obstacles": [{"position": [5.0, 0.0], "radius": 2.0}]})
    >>> path, outcome = grid_path(s)
    >>> path[0].tolist(), path[-1].tolist(), outcome.status
    ([0.0, 0.0], [10.0, 0.0], 'route')
    >>> bool(np.all(np.hypot(*(path - [5.0, 0.0]).T) > 2.0))  # it goes round the disc
    True
    >>> bool(outcome.route_length > 10.0)
    True
    """
    start = np.asarray(scenario.leader.start, dtype=np.float64)
    goal = np.asarray(scenario.goal.position, dtype=np.float64)
    lo, hi, h = _bounds(scenario)
    nx = max(2, math.ceil((hi[0] - lo[0]) / h) + 1)
    ny = max(2, math.ceil((hi[1] - lo[1]) / h) + 1)
    if nx * ny > MAX_CELLS:
        return _NO_ROUTE  # too fine a grid for the scene
    xs = lo[0] + h * np.arange(nx)
    ys = lo[1] + h * np.arange(ny)
    blocked = _blocked(scenario, xs, ys)

    def cell_of(p: NDArray[np.float64]) -> tuple[int, int]:
        ix = int(np.clip(round((p[0] - lo[0]) / h), 0, nx - 1))
        iy = int(np.clip(round((p[1] - lo[1]) / h), 0, ny - 1))
        return iy, ix

    a = _nearest_free(blocked, cell_of(start))
    b = _nearest_free(blocked, cell_of(goal))
    if a is None or b is None:
        return _NO_ROUTE
    clearance = h * ndimage.distance_transform_edt(~blocked)
    reach = max(CLEARANCE_REACH * h, _balance(scenario))
    penalty = 1.0 + CLEARANCE_WEIGHT * np.clip(1.0 - clearance / reach, 0.0, 1.0)
    index = np.arange(nx * ny).reshape(ny, nx)
    rows, cols, weights = [], [], []
    for dx, dy in _MOVES:
        y0, y1 = max(0, -dy), ny - max(0, dy)
        x0, x1 = max(0, -dx), nx - max(0, dx)
        u = index[y0:y1, x0:x1]
        v = index[y0 + dy : y1 + dy, x0 + dx : x1 + dx]
        ok = ~blocked[y0:y1, x0:x1] & ~blocked[y0 + dy : y1 + dy, x0 + dx : x1 + dx]
        if dx and dy:  # no corner cutting between two blocked cells
            ok &= ~blocked[y0 + dy : y1 + dy, x0:x1] & ~blocked[y0:y1, x0 + dx : x1 + dx]
        cost = 0.5 * (penalty[y0:y1, x0:x1] + penalty[y0 + dy : y1 + dy, x0 + dx : x1 + dx])
        rows.append(u[ok])
        cols.append(v[ok])
        weights.append(h * math.hypot(dx, dy) * cost[ok])
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    w = np.concatenate(weights)
    graph = coo_matrix((w, (r, c)), shape=(nx * ny, nx * ny)).tocsr()
    source = int(index[b])
    _, pred = dijkstra(graph, directed=False, indices=source, return_predecessors=True)
    node = int(index[a])
    if node != source and pred[node] < 0:
        return _NO_ROUTE  # the start and the goal are not connected
    cells = [node]
    while node != source:
        node = int(pred[node])
        cells.append(node)
    iy, ix = np.divmod(np.asarray(cells), nx)
    way = np.vstack([start, np.column_stack([xs[ix], ys[iy]]), goal])
    length = float(np.sum(np.hypot(*np.diff(way, axis=0).T)))
    return GuideRoute(way, GuideOutcome("route", length))


def lookahead(scenario: Scenario) -> float:
    """The guide's look-ahead distance along the route (``options.guide_lookahead``).

    Parameters
    ----------
    scenario : Scenario
        The scenario.

    Returns
    -------
    float
        The look-ahead distance; default :data:`DEFAULT_LOOKAHEAD_CELLS` cells.
    """
    if scenario.options.guide_lookahead > 0.0:
        return float(scenario.options.guide_lookahead)
    h = _bounds(scenario)[2]
    return DEFAULT_LOOKAHEAD_CELLS * h
