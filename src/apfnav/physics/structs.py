"""The world as the compiled layer reads it: a few named tables, each field defined here once.

The compiled functions take NumPy structured arrays (which Numba compiles: ``robots[i].k_a``
is a field load) and named tuples of them, never positional slots:

* :data:`ROBOT`: one row per robot (start, the robot followed, gains, limits);
* :data:`DISC`: one row per disc obstacle; :class:`Obstacles` holds one table per kind of
  obstacle (today discs only), so another kind joins as a table of its own;
* :data:`SCALARS`: one record per scenario (goal, repulsion, side, step, spatial index,
  detection, iterations).

Every table is float64 (and int64 or bool where a field counts or chooses). A float32 run
reads the same tables and rounds each value to float32 where it enters the physics (in the
obstacle layout, once per run, and in the time loop), so no table is copied per precision; the
precision of a run is that of its output arrays. Compiled with Numba, as the functions that
read these tables (the cache stamp of :mod:`apfnav.physics._cache` covers this module).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any, NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401

# the stall defaults are plain Python, read by the scenario model without the compiler
from apfnav.physics.schema import (
    OSCILLATION_PERIOD,
    OSCILLATION_TOLERANCE,
    PROGRESS_THRESHOLD,
    PROGRESS_WINDOW,
    STALL_THRESHOLD,
    STALL_WINDOW,
)

__all__ = [
    "BEND",
    "DISC",
    "GATE_OFF",
    "MOVER",
    "NO_ROUTE",
    "OSCILLATION_PERIOD",
    "OSCILLATION_TOLERANCE",
    "POLYGON",
    "PROGRESS_THRESHOLD",
    "PROGRESS_WINDOW",
    "ROBOT",
    "SCALARS",
    "STALL_THRESHOLD",
    "STALL_WINDOW",
    "WAYPOINT",
    "Obstacles",
    "obstacles_of",
    "rows",
    "stack",
    "stack_obstacles",
    "table",
]

#: ``gate_cos`` meaning "no gating" (see :mod:`apfnav.physics.steer`).
GATE_OFF = -2.0

_REQUIRED = object()
#: Default of each field that has one, by table dtype (see :func:`table`).
_DEFAULTS: dict[np.dtype[Any], dict[str, Any]] = {}
#: Field names (in order and as a set) and defaults, by table dtype (see :func:`rows`).
_SPEC: dict[np.dtype[Any], tuple[tuple[str, ...], frozenset[str], dict[str, Any]]] = {}


def _define(*fields: tuple[str, Any, tuple[int, ...], Any]) -> np.dtype[Any]:
    # one table: (name, type, shape, default or _REQUIRED) per field
    dtype = np.dtype([(name, kind, shape) for name, kind, shape, _ in fields], align=True)
    _DEFAULTS[dtype] = {name: d for name, _, _, d in fields if d is not _REQUIRED}
    names = tuple(name for name, _, _, _ in fields)
    _SPEC[dtype] = (names, frozenset(names), _DEFAULTS[dtype])
    return dtype


#: One robot: its ``start`` position, the robot it follows (``target``, ``-1`` for the leader,
#: which goes to the goal; an index local to its scenario), its attractive gain ``k_a``, the
#: ``min_distance`` ``l_s`` below which a follower's attraction is off, and its speed limit
#: ``max_step`` (``inf``: none), and (beyond the paper) the ``radius`` of its disc (0: a point).
#: Beyond the paper: ``unicycle`` (``False``: holonomic, the paper's ``q += dt·F``) with its
#: ``max_speed``, ``max_turn_rate`` and ``max_accel`` (``inf``: none; see
#: :mod:`apfnav.physics.unicycle`), the initial ``heading`` (radians: a unicycle's pose, a
#: holonomic robot's frame until it first moves) and the follower's ``offset``
#: ``(forward, left)`` in the frame of the robot it follows (see
#: :mod:`apfnav.physics.formation`).
ROBOT = _define(
    ("start", np.float64, (2,), _REQUIRED),
    ("target", np.int64, (), _REQUIRED),
    ("k_a", np.float64, (), 1.0),
    ("min_distance", np.float64, (), 0.0),
    ("max_step", np.float64, (), math.inf),
    ("radius", np.float64, (), 0.0),
    ("unicycle", np.bool_, (), False),
    ("heading", np.float64, (), 0.0),
    ("max_speed", np.float64, (), math.inf),
    ("max_turn_rate", np.float64, (), math.inf),
    ("max_accel", np.float64, (), math.inf),
    ("offset", np.float64, (2,), 0.0),
)

#: One disc obstacle: its ``centre`` and ``radius``.
DISC = _define(
    ("centre", np.float64, (2,), _REQUIRED),
    ("radius", np.float64, (), 0.0),
)

#: One polygon obstacle (beyond the paper): its vertices are rows ``first`` to
#: ``first + count - 1`` of the ``vertices`` table of :class:`Obstacles` (see
#: :mod:`apfnav.physics.shapes`).
POLYGON = _define(
    ("first", np.int64, (), _REQUIRED),
    ("count", np.int64, (), _REQUIRED),
)

#: One moving disc (beyond the paper): its ``radius``; its centre at every position is in
#: the ``tracks`` table of :class:`Obstacles` (see :mod:`apfnav.physics.shapes`).
MOVER = _define(("radius", np.float64, (), 0.0))

#: One bend of a moving disc inside a step (beyond the paper): a waypoint whose time lies
#: strictly inside the step that starts at row ``row`` of the ``tracks`` table, at
#: ``fraction`` (in (0, 1)) of that step, where the disc's centre is ``point``. The bends of
#: :class:`Obstacles` are in increasing ``row``, then ``fraction``.
BEND = _define(
    ("row", np.int64, (), _REQUIRED),
    ("fraction", np.float64, (), _REQUIRED),
    ("point", np.float64, (2,), _REQUIRED),
)

#: The scalars of one scenario: the ``goal`` and its ``tolerance`` (the leader stops once
#: within it), the repulsion ``k_r``, ``safety_distance``, ``epsilon``, ``influence_radius``
#: (see :func:`apfnav.physics.laws.obstacle_force`), the perpendicular ``side`` (``+1`` right,
#: ``-1`` left, ``0`` classic), the Euler step ``dt``, the ``spatial_index`` choice (``-1``
#: automatic, ``0`` never, ``1`` whenever the influence radius is finite; the results are
#: equal either way), the stall and oscillation detection (see :mod:`apfnav.physics.metrics`;
#: with ``stop_at_stall`` the run stops once the team has settled) and the number of
#: ``iterations`` (read by the batch engine; a single run takes it from its output arrays).
#: Beyond the paper (:mod:`apfnav.physics.steer`, :mod:`apfnav.physics.escape`,
#: :mod:`apfnav.physics.guide`): ``side`` may also be ``SIDE_AUTO`` (2); ``gate_cos`` (the
#: cosine of the gate angle, :data:`GATE_OFF` for none), ``goal_scaling``, the ``escape`` rule
#: (0 none, 1 switch, 2 follow) with its ``escape_window`` and ``escape_progress``, the
#: guide's ``lookahead`` (0: no guide) and the no-progress detector's ``progress_window`` and
#: ``progress_threshold``.
#: Beyond the paper: ``follower_repulsion`` (followers repel each other, and are checked
#: against each other) and ``frames`` (some follower has an offset: the holonomic robots'
#: directions of travel are tracked as their headings; otherwise a holonomic robot's heading
#: stays at its initial value, which nothing reads).
SCALARS = _define(
    ("goal", np.float64, (2,), _REQUIRED),
    ("tolerance", np.float64, (), _REQUIRED),
    ("k_r", np.float64, (), _REQUIRED),
    ("safety_distance", np.float64, (), _REQUIRED),
    ("epsilon", np.float64, (), _REQUIRED),
    ("influence_radius", np.float64, (), _REQUIRED),
    ("side", np.int64, (), _REQUIRED),
    ("dt", np.float64, (), _REQUIRED),
    ("spatial_index", np.int64, (), -1),
    ("stall_window", np.int64, (), STALL_WINDOW),
    ("stall_threshold", np.float64, (), STALL_THRESHOLD),
    ("oscillation_period", np.int64, (), OSCILLATION_PERIOD),
    ("oscillation_tolerance", np.float64, (), OSCILLATION_TOLERANCE),
    ("stop_at_stall", np.bool_, (), False),
    ("iterations", np.int64, (), 0),
    ("gate_cos", np.float64, (), GATE_OFF),
    ("goal_scaling", np.bool_, (), False),
    ("escape", np.int64, (), 0),
    ("escape_window", np.int64, (), 1),
    ("escape_progress", np.float64, (), 0.0),
    ("lookahead", np.float64, (), 0.0),
    ("progress_window", np.int64, (), PROGRESS_WINDOW),
    ("progress_threshold", np.float64, (), PROGRESS_THRESHOLD),
    # the literature's baselines (apfnav.physics.baselines), not the paper's method: the
    # obstacle ``law`` (0 the paper's, 1 tangential field of gain ``k_t``, 2 Khatib's FIRAS
    # with the conic/quadratic attraction turning quadratic within ``d_star`` of the goal)
    # and the random escape (``random_steps`` random steps after a standstill, 0: off; the
    # directions seeded by ``seed``)
    ("law", np.int64, (), 0),
    ("k_t", np.float64, (), 0.0),
    ("d_star", np.float64, (), 1.0),
    ("random_steps", np.int64, (), 0),
    ("seed", np.int64, (), 0),
    ("follower_repulsion", np.bool_, (), False),
    ("frames", np.bool_, (), False),
)


#: One way point of the grid guide's route (beyond the paper, :mod:`apfnav.physics.guide`):
#: not an obstacle, but a per-scenario table packed the same way, so it travels with them.
WAYPOINT = _define(("point", np.float64, (2,), _REQUIRED))
#: The route of a run without a guide.
NO_ROUTE: NDArray[Any] = np.zeros(0, dtype=WAYPOINT)


class Obstacles(NamedTuple):
    """The obstacles of a scenario, one table per kind.

    In a packed batch the same tuple holds every scenario's rows, and another one of the same
    kind holds each table's offsets (``B + 1`` int64 each): scenario ``b``'s discs are rows
    ``offsets.discs[b]:offsets.discs[b + 1]`` (see :func:`obstacles_of`).

    Every kind but the discs is empty unless given.

    Attributes
    ----------
    discs : ndarray of DISC, shape (M,)
        Disc obstacles.
    polygons : ndarray of POLYGON, shape (P,)
        Polygon obstacles; their vertices are rows of ``vertices``.
    vertices : ndarray of float64, shape (V, 2)
        The polygons' vertices, counter-clockwise, each polygon's rows together.
    movers : ndarray of MOVER, shape (Q,)
        Moving discs.
    tracks : ndarray of float64, shape (Q * (N + 1), 2)
        Mover ``m``'s centre at position ``k`` is row ``m * (N + 1) + k``.
    route : ndarray of WAYPOINT, shape (W,)
        The grid guide's route, start first, goal last (beyond the paper; empty without a
        guide). Not an obstacle: it is packed with them because it is a per-scenario table.
    bends : ndarray of BEND, shape (K,)
        The moving discs' waypoints inside a step (see :data:`BEND`): the relative motion of
        a robot and a mover is split there for the clearance.
    """

    discs: NDArray[Any]
    polygons: NDArray[Any] = np.zeros(0, dtype=POLYGON)
    vertices: NDArray[Any] = np.zeros((0, 2))
    movers: NDArray[Any] = np.zeros(0, dtype=MOVER)
    tracks: NDArray[Any] = np.zeros((0, 2))
    route: NDArray[Any] = NO_ROUTE
    bends: NDArray[Any] = np.zeros(0, dtype=BEND)


def table(dtype: np.dtype[Any], n: int, **columns: Any) -> NDArray[Any]:
    """A table of ``n`` rows of ``dtype``, each field given (broadcast) or its default.

    Parameters
    ----------
    dtype : numpy.dtype
        :data:`ROBOT`, :data:`DISC` or :data:`SCALARS`.
    n : int
        Number of rows.
    **columns
        One value or array per field; a field without a default must be given.

    Returns
    -------
    ndarray of dtype, shape (n,)
        The table.

    Examples
    --------
    >>> t = table(DISC, 2, centre=[[0.0, 1.0], [2.0, 3.0]])
    >>> t["centre"].tolist(), t["radius"].tolist()
    ([[0.0, 1.0], [2.0, 3.0]], [0.0, 0.0])
    >>> s = table(SCALARS, 1, goal=(1.0, 2.0), tolerance=2.0, k_r=100.0, safety_distance=0.0,
    ...           epsilon=1e-3, influence_radius=float("inf"), side=1, dt=1.0)[0]
    >>> s["goal"].tolist(), int(s["side"]), int(s["stall_window"])
    ([1.0, 2.0], 1, 10)
    """
    assert dtype.names is not None
    values = _DEFAULTS[dtype] | columns
    missing = set(dtype.names) - set(values)
    unknown = set(values) - set(dtype.names)
    if missing or unknown:
        raise TypeError(f"fields missing {sorted(missing)}, unknown {sorted(unknown)}")
    out = np.zeros(n, dtype=dtype)
    for name, value in values.items():
        out[name] = value
    return out


def rows(dtype: np.dtype[Any], records: Iterable[dict[str, Any]]) -> NDArray[Any]:
    """A table of ``dtype`` from one mapping per row, each field given or its default.

    The fast way to build the few rows of one scenario (:func:`table` is the fast way for
    many rows given as columns).

    Parameters
    ----------
    dtype : numpy.dtype
        :data:`ROBOT`, :data:`DISC` or :data:`SCALARS`.
    records : iterable of dict
        One mapping of field name to value per row; a field without a default must be given.

    Returns
    -------
    ndarray of dtype, shape (len(records),)
        The table.

    Examples
    --------
    >>> rows(DISC, [{"centre": (1.0, 2.0)}, {"centre": (3.0, 4.0), "radius": 0.5}])["radius"]
    array([0. , 0.5])
    """
    names, known, defaults = _SPEC[dtype]
    out = []
    for record in records:
        if not record.keys() <= known:
            raise TypeError(f"fields unknown {sorted(record.keys() - known)}")
        full = defaults | record
        try:
            out.append(tuple([full[n] for n in names]))
        except KeyError:
            raise TypeError(f"fields missing {sorted(known - full.keys())}") from None
    return np.array(out, dtype=dtype)


def stack(tables: Iterable[NDArray[Any]]) -> tuple[NDArray[Any], NDArray[np.int64]]:
    """Tables of one dtype back to back, and the offsets of each (``len + 1`` int64).

    Parameters
    ----------
    tables : iterable of ndarray
        Tables of one structured dtype.

    Returns
    -------
    tuple of ndarray
        The concatenated table and the offsets.
    """
    parts = list(tables)
    offsets = np.zeros(len(parts) + 1, dtype=np.int64)
    np.cumsum([p.shape[0] for p in parts], out=offsets[1:])
    return np.concatenate(parts), offsets


def stack_obstacles(
    parts: Iterable[Obstacles],
) -> tuple[Obstacles, Obstacles]:
    """Every kind's tables back to back, and its offsets, as two :class:`Obstacles`.

    Parameters
    ----------
    parts : iterable of Obstacles
        One scenario's obstacles each.

    Returns
    -------
    tuple of Obstacles
        The packed tables and, of the same kind, their offsets.
    """
    kinds = list(zip(*parts, strict=True))
    packed = [stack(kind) for kind in kinds]
    return Obstacles(*(p[0] for p in packed)), Obstacles(*(p[1] for p in packed))


@numba.njit(cache=True, nogil=True, inline="always")
def obstacles_of(tables: Obstacles, offsets: Obstacles, b: int) -> Obstacles:
    """Scenario ``b``'s rows of every obstacle table (views), in compiled code.

    Parameters
    ----------
    tables, offsets : Obstacles
        Packed tables and their offsets (see :class:`Obstacles`).
    b : int
        The scenario.

    Returns
    -------
    Obstacles
        Views of its rows.
    """
    d = offsets.discs
    p = offsets.polygons
    v = offsets.vertices
    m = offsets.movers
    t = offsets.tracks
    w = offsets.route
    n = offsets.bends
    return Obstacles(
        tables.discs[d[b] : d[b + 1]],
        tables.polygons[p[b] : p[b + 1]],
        tables.vertices[v[b] : v[b + 1]],
        tables.movers[m[b] : m[b + 1]],
        tables.tracks[t[b] : t[b + 1]],
        tables.route[w[b] : w[b + 1]],
        tables.bends[n[b] : n[b + 1]],
    )
