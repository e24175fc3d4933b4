"""A scenario as the tables of the compiled kernels, built once per scenario object.

The one mapping from a :class:`~apfnav.Scenario` to the tables of
:mod:`apfnav.physics.structs`: the records of each table (:func:`robot_records`,
:func:`scalar_record`, ...), :func:`to_arrays` for one scenario, and the cache that keeps a
scenario's tables while it lives (:class:`~apfnav.world.cache.ScenarioCache`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from apfnav.analysis.status import NOT_GUIDED, GuideOutcome
from apfnav.engine.direct import type_key
from apfnav.engine.method_setup import MethodSetting, method_setting
from apfnav.physics import structs
from apfnav.physics.codes import LAW_CODES
from apfnav.physics.structs import (
    BEND,
    DISC,
    MOVER,
    POLYGON,
    ROBOT,
    SCALARS,
    WAYPOINT,
    Obstacles,
)
from apfnav.world.cache import ScenarioCache
from apfnav.world.scenario import Obstacle, Scenario

__all__ = [
    "ScenarioArrays",
    "bend_table",
    "disc_records",
    "obstacle_tables",
    "robot_records",
    "route_records",
    "scalar_record",
    "shape_tables",
    "to_arrays",
]


@dataclass(frozen=True)
class ScenarioArrays:
    """A scenario as the tables the compiled kernels take (see :mod:`apfnav.physics.structs`).

    Attributes
    ----------
    robots : ndarray of ROBOT, shape (R,)
        The team.
    obstacles : Obstacles
        The obstacles, one table per kind.
    scalars : ndarray of SCALARS, shape (1,)
        The scenario's scalars, a table of one row.
    guide : GuideOutcome
        What the grid guide found (beyond the paper; ``not_used`` without a guide): not a
        table, the run's record reads it.
    """

    robots: NDArray[Any]
    obstacles: Obstacles
    scalars: NDArray[Any]
    guide: GuideOutcome = NOT_GUIDED

    @property
    def iterations(self) -> int:
        """Iterations of the scenario."""
        return int(self.scalars["iterations"][0])

    @cached_property
    def parts(self) -> tuple[bytes, ...]:
        """Each table's rows, as the bytes of int64 numbers, then each table's bytes (the
        robots, each obstacle kind, the scalars): what packing joins, derived once."""
        tables = (self.robots, *self.obstacles, self.scalars)
        rows = np.array([len(t) for t in tables], dtype=np.int64).tobytes()
        return (rows, *(t.tobytes() for t in tables))

    @cached_property
    def type_key(self) -> int:
        """What decides the tables' compiled types (see :func:`apfnav.engine.direct.type_key`)."""
        return type_key((self.robots, self.obstacles, self.scalars))


def to_arrays(scenario: Scenario) -> ScenarioArrays:
    """Convert a scenario to the kernels' tables (built once per scenario object).

    Scenarios are frozen, so a scenario's tables are built the first time they are asked for
    and kept while the scenario lives (:class:`~apfnav.world.cache.ScenarioCache`):
    :func:`apfnav.simulate`,
    :meth:`~apfnav.engine.packing.ScenarioBatch.from_scenarios` and the batch results read
    the same tables again without rebuilding them. They are shared: read them, do not
    modify them.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario; its ``method`` and ``side`` choose the perpendicular side.

    Returns
    -------
    ScenarioArrays
        The tables.

    Examples
    --------
    >>> from apfnav import builtin
    >>> a = to_arrays(builtin("paper-2"))
    >>> a.robots["target"].tolist(), a.obstacles.discs.shape, int(a.scalars["side"][0])
    ([-1, 0], (4,), 1)
    >>> s = builtin("paper-1")
    >>> to_arrays(s) is to_arrays(s)
    True
    """
    return _ARRAYS.get(scenario, _build)


def _build(scenario: Scenario) -> ScenarioArrays:
    m = method_setting(scenario)
    return ScenarioArrays(
        robots=structs.rows(ROBOT, robot_records(scenario)),
        obstacles=obstacle_tables(scenario, m),
        scalars=structs.rows(SCALARS, [scalar_record(scenario, m)]),
        guide=m.guide,
    )


def robot_records(scenario: Scenario) -> list[dict[str, Any]]:
    """The rows of :data:`~apfnav.physics.structs.ROBOT` for a scenario's team.

    The one mapping from a scenario to the tables: :func:`to_arrays` builds a scenario's
    tables from these records, and
    :meth:`~apfnav.engine.packing.ScenarioBatch.from_scenarios` packs those tables.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.

    Returns
    -------
    list of dict
        One record per robot, in order.
    """
    index = {r.name: i for i, r in enumerate(scenario.robots)}
    return [
        {
            "start": r.start,
            "target": -1 if r.follows is None else index[r.follows],
            "k_a": r.k_a,
            "min_distance": r.min_distance,
            "max_step": r.max_step,
            "radius": r.radius,
            "unicycle": r.kinematics == "unicycle",
            "heading": heading,
            "max_speed": r.max_speed,
            "max_turn_rate": r.max_turn_rate,
            "max_accel": r.max_accel,
            "offset": r.offset,
        }
        for r, heading in zip(scenario.robots, scenario.initial_headings(), strict=True)
    ]


def disc_records(scenario: Scenario) -> list[dict[str, Any]]:
    """The rows of :data:`~apfnav.physics.structs.DISC` for a scenario's static discs.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.

    Returns
    -------
    list of dict
        One record per static disc, in scenario order.
    """
    return [
        {"centre": o.position, "radius": o.radius} for o in scenario.obstacles if o.kind == "disc"
    ]


def route_records(setting: MethodSetting) -> list[dict[str, Any]]:
    """The rows of :data:`~apfnav.physics.structs.WAYPOINT` of a run's guide route.

    Parameters
    ----------
    setting : MethodSetting
        The run's method setting (:func:`~apfnav.engine.method_setup.method_setting`).

    Returns
    -------
    list of dict
        One record per way point (none without a guide).
    """
    return [{"point": p} for p in setting.route]


def scalar_record(scenario: Scenario, setting: MethodSetting | None = None) -> dict[str, Any]:
    """The row of :data:`~apfnav.physics.structs.SCALARS` of a scenario.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario; its ``method`` and ``side`` choose the perpendicular side.
    setting : MethodSetting, optional
        Its method setting, when the caller has it already (computed here otherwise).

    Returns
    -------
    dict
        The record.
    """
    f = scenario.forces
    det = scenario.detection
    m = method_setting(scenario) if setting is None else setting
    return {
        "goal": scenario.goal.position,
        "tolerance": scenario.goal.tolerance,
        "k_r": f.k_r,
        "safety_distance": f.safety_distance,
        "epsilon": f.epsilon,
        "influence_radius": f.influence_radius,
        "side": m.side,
        "dt": scenario.dt,
        "stall_window": det.stall_window,
        "stall_threshold": det.stall_threshold,
        "oscillation_period": det.oscillation_period,
        "oscillation_tolerance": det.oscillation_tolerance,
        "stop_at_stall": det.stop_at_stall,
        "iterations": scenario.iterations,
        "gate_cos": m.gate_cos,
        "goal_scaling": m.goal_scaling,
        "escape": m.escape,
        "escape_window": m.escape_window,
        "escape_progress": m.escape_progress,
        "lookahead": m.lookahead,
        "progress_window": det.progress_window,
        "progress_threshold": det.progress_threshold,
        "law": LAW_CODES[scenario.baseline.law],
        "k_t": scenario.baseline.tangential_gain,
        "d_star": scenario.baseline.quadratic_radius,
        "random_steps": scenario.baseline.random_steps,
        "seed": scenario.baseline.seed,
        "follower_repulsion": scenario.team.follower_repulsion,
        "frames": any(r.offset != (0.0, 0.0) for r in scenario.robots),
    }


def obstacle_tables(scenario: Scenario, setting: MethodSetting | None = None) -> Obstacles:
    """A scenario's obstacles as the compiled tables, one per kind, and its guide route.

    Static discs (:func:`disc_records`), polygons (with their vertex table) and moving discs
    (with their tracks over every position ``k`` at time ``k·dt``), each in scenario order
    (see :attr:`apfnav.world.model.Scenario.obstacle_order`), and the guide's route
    (:func:`route_records`).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    setting : MethodSetting, optional
        Its method setting, when the caller has it already (computed here otherwise).

    Returns
    -------
    Obstacles
        The tables.
    """
    m = method_setting(scenario) if setting is None else setting
    polygons, vertices, movers, tracks, bends = shape_tables(scenario)
    return Obstacles(
        discs=structs.rows(DISC, disc_records(scenario)),
        polygons=polygons,
        vertices=vertices,
        movers=movers,
        tracks=tracks,
        route=structs.rows(WAYPOINT, route) if (route := route_records(m)) else structs.NO_ROUTE,
        bends=bends,
    )


_NO_SHAPES = Obstacles(np.zeros(0, dtype=DISC))


def shape_tables(
    scenario: Scenario,
) -> tuple[NDArray[Any], NDArray[np.float64], NDArray[Any], NDArray[np.float64], NDArray[Any]]:
    """The polygon, vertex, moving-disc, track and bend tables of a scenario (beyond the paper).

    Parameters
    ----------
    scenario : Scenario
        The scenario.

    Returns
    -------
    tuple of ndarray
        ``polygons``, ``vertices``, ``movers``, ``tracks`` and ``bends`` of
        :class:`~apfnav.physics.structs.Obstacles` (empty for a world of static discs).
    """
    polygons = [o.vertices for o in scenario.obstacles if o.vertices is not None]
    movers = [o for o in scenario.obstacles if o.kind == "moving"]
    if not polygons and not movers:
        e = _NO_SHAPES
        return e.polygons, e.vertices, e.movers, e.tracks, e.bends
    counts = [len(v) for v in polygons]
    first = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    times = np.arange(scenario.iterations + 1, dtype=np.float64) * scenario.dt
    return (
        structs.table(POLYGON, len(polygons), first=first, count=counts),
        np.array([p for v in polygons for p in v], dtype=np.float64).reshape(-1, 2),
        structs.table(MOVER, len(movers), radius=[o.radius for o in movers]),
        np.concatenate([o.track(times) for o in movers]).reshape(-1, 2)
        if movers
        else np.zeros((0, 2)),
        bend_table(movers, times),
    )


def bend_table(movers: list[Obstacle], times: NDArray[np.float64]) -> NDArray[Any]:
    """The :data:`~apfnav.physics.structs.BEND` rows of moving discs: their waypoints inside a step.

    A waypoint at time ``t`` with ``times[k] < t < times[k + 1]`` is a bend of step ``k``
    of its disc, at ``(t - times[k]) / (times[k + 1] - times[k])`` of it; one at a sampled
    time, before the first or after the last is none (the track holds it, or the disc is
    at rest there).

    Parameters
    ----------
    movers : list of Obstacle
        The moving discs, in the order of the mover table.
    times : ndarray, shape (N + 1,)
        The time of every position.

    Returns
    -------
    ndarray of BEND
        In increasing row, then fraction (the track's rows: ``m * (N + 1) + k``).
    """
    rows: list[int] = []
    fractions: list[float] = []
    points: list[tuple[float, float]] = []
    n1 = times.shape[0]
    for m, o in enumerate(movers):
        if o.waypoints is None:
            continue
        w = np.array(o.waypoints, dtype=np.float64).reshape(-1, 3)
        ks = np.searchsorted(times, w[:, 0], side="right") - 1  # times[k] <= t < times[k + 1]
        for (t, x, y), k in zip(w.tolist(), ks.tolist(), strict=True):
            if 0 <= k < n1 - 1 and t > times[k]:
                rows.append(m * n1 + k)
                fractions.append((t - times[k]) / (times[k + 1] - times[k]))
                points.append((x, y))
    return structs.table(
        BEND,
        len(rows),
        row=np.array(rows, dtype=np.int64),
        fraction=np.array(fractions, dtype=np.float64),
        point=np.array(points, dtype=np.float64).reshape(-1, 2),
    )


_ARRAYS: ScenarioCache[ScenarioArrays] = ScenarioCache()
