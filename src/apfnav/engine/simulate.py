"""Run a scenario: turn it into arrays, call the compiled loop, wrap the result."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from apfnav.analysis.result import Result
from apfnav.engine.args import as_bool, as_choice, as_float, as_int, as_scenario
from apfnav.engine.interrupt import interruptible
from apfnav.engine.memory import check_memory
from apfnav.engine.methods import MethodSetting, method_setting
from apfnav.physics import kernel, metrics, structs
from apfnav.physics.kernel import LAW_CODES
from apfnav.physics.structs import DISC, MOVER, POLYGON, ROBOT, SCALARS, WAYPOINT, Obstacles
from apfnav.world.scenario import Scenario

__all__ = [
    "ScenarioArrays",
    "disc_records",
    "obstacle_tables",
    "resolve",
    "robot_records",
    "run_bytes",
    "scalar_record",
    "shape_tables",
    "simulate",
    "to_arrays",
    "violation_events",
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
    """

    robots: NDArray[Any]
    obstacles: Obstacles
    scalars: NDArray[Any]

    @property
    def iterations(self) -> int:
        """Iterations of the scenario."""
        return int(self.scalars["iterations"][0])


def to_arrays(scenario: Scenario) -> ScenarioArrays:
    """Convert a scenario to the kernels' tables.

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
    """
    m = method_setting(scenario)
    return ScenarioArrays(
        robots=structs.rows(ROBOT, robot_records(scenario)),
        obstacles=obstacle_tables(scenario, m),
        scalars=structs.rows(SCALARS, [scalar_record(scenario, m)]),
    )


def robot_records(scenario: Scenario) -> list[dict[str, Any]]:
    """The rows of :data:`~apfnav.physics.structs.ROBOT` for a scenario's team.

    The one mapping from a scenario to the tables: :func:`to_arrays` builds one scenario's
    tables from these records, :meth:`~apfnav.engine.packing.ScenarioBatch.from_scenarios`
    every scenario's at once.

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
        The run's method setting (:func:`~apfnav.engine.methods.method_setting`).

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
    polygons, vertices, movers, tracks = shape_tables(scenario)
    return Obstacles(
        discs=structs.rows(DISC, disc_records(scenario)),
        polygons=polygons,
        vertices=vertices,
        movers=movers,
        tracks=tracks,
        route=structs.rows(WAYPOINT, route_records(m)),
    )


_NO_SHAPES = Obstacles(np.zeros(0, dtype=DISC))


def shape_tables(
    scenario: Scenario,
) -> tuple[NDArray[Any], NDArray[np.float64], NDArray[Any], NDArray[np.float64]]:
    """The polygon, vertex, moving-disc and track tables of a scenario (beyond the paper).

    Parameters
    ----------
    scenario : Scenario
        The scenario.

    Returns
    -------
    tuple of ndarray
        ``polygons``, ``vertices``, ``movers`` and ``tracks`` of
        :class:`~apfnav.physics.structs.Obstacles` (empty for a world of static discs).
    """
    polygons = [o.vertices for o in scenario.obstacles if o.vertices is not None]
    movers = [o for o in scenario.obstacles if o.kind == "moving"]
    if not polygons and not movers:
        e = _NO_SHAPES
        return e.polygons, e.vertices, e.movers, e.tracks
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
    )


def resolve(
    scenario: Scenario,
    *,
    method: Literal["classic", "perpendicular"] | None = None,
    side: Literal["right", "left", "auto"] | None = None,
    iterations: int | None = None,
    stall_window: int | None = None,
    stall_threshold: float | None = None,
    oscillation_period: int | None = None,
    oscillation_tolerance: float | None = None,
    stop_at_stall: bool | None = None,
) -> Scenario:
    """Apply the overrides of :func:`simulate` to a scenario (``None`` keeps its value).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    method, side, iterations, stall_window, stall_threshold, oscillation_period, \
oscillation_tolerance, stop_at_stall : optional
        As in :func:`simulate`.

    Returns
    -------
    Scenario
        The scenario as it will run: the same object when nothing changes, else a new,
        re-validated one.

    Examples
    --------
    >>> from apfnav import builtin
    >>> s = builtin("paper-1")
    >>> resolve(s) is s, resolve(s, method="classic").method
    (True, 'classic')
    """
    scenario = as_scenario(scenario)
    method = as_choice(method, "method", ("classic", "perpendicular"))
    side = as_choice(side, "side", ("right", "left", "auto"))
    iterations = as_int(iterations, "iterations", minimum=1)
    stall_window = as_int(stall_window, "stall_window")
    stall_threshold = as_float(stall_threshold, "stall_threshold")
    oscillation_period = as_int(oscillation_period, "oscillation_period")
    oscillation_tolerance = as_float(oscillation_tolerance, "oscillation_tolerance")
    stop_at_stall = as_bool(stop_at_stall, "stop_at_stall")
    if (
        method is None
        and side is None
        and iterations is None
        and stall_window is None
        and stall_threshold is None
        and oscillation_period is None
        and oscillation_tolerance is None
        and stop_at_stall is None
    ):
        return scenario  # the common call: nothing to override
    top: dict[str, Any] = {"method": method, "side": side, "iterations": iterations}
    top = {k: v for k, v in top.items() if v is not None and v != getattr(scenario, k)}
    detect = {
        "stall_window": stall_window,
        "stall_threshold": stall_threshold,
        "oscillation_period": oscillation_period,
        "oscillation_tolerance": oscillation_tolerance,
        "stop_at_stall": stop_at_stall,
    }
    detect = {
        k: v for k, v in detect.items() if v is not None and v != getattr(scenario.detection, k)
    }
    if not top and not detect:
        return scenario
    if detect:
        top["detection"] = {**scenario.detection.model_dump(), **detect}
    return scenario.with_overrides(**top)


def simulate(
    scenario: Scenario,
    *,
    method: Literal["classic", "perpendicular"] | None = None,
    side: Literal["right", "left", "auto"] | None = None,
    iterations: int | None = None,
    stall_window: int | None = None,
    stall_threshold: float | None = None,
    oscillation_period: int | None = None,
    oscillation_tolerance: float | None = None,
    stop_at_stall: bool | None = None,
) -> Result:
    """Simulate a scenario with synchronous explicit-Euler steps.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    method : {"classic", "perpendicular"}, optional
        Overrides the scenario's method.
    side : {"right", "left", "auto"}, optional
        Overrides the scenario's perpendicular side.
    iterations : int, optional
        Overrides the scenario's number of iterations.
    stall_window : int, optional
        Window, in iterations, of the stall detector. Default: the scenario's
        ``detection.stall_window`` (10 unless set).
    stall_threshold : float, optional
        A robot whose total displacement over the final window is below this, away from
        its target, is stalled. Default: ``detection.stall_threshold`` (0.01).
    oscillation_period : int, optional
        Longest cycle recognised as an oscillation (2: the two-point oscillation).
        Default: ``detection.oscillation_period`` (4).
    oscillation_tolerance : float, optional
        Distance within which a position repeats the one a period before. Default:
        ``detection.oscillation_tolerance`` (1e-3).
    stop_at_stall : bool, optional
        Stop at the first iteration where some robot is stalled and every robot is stalled
        or at rest; the result then has only the iterations run. Default:
        ``detection.stop_at_stall`` (false).

    Returns
    -------
    Result
        Trajectories, forces, metrics and status.

    Raises
    ------
    TypeError
        If ``scenario`` is not a :class:`~apfnav.Scenario` or an override has the wrong type
        (NumPy integer and float scalars are accepted).
    ValueError
        If an override is out of range (a :class:`~apfnav.ScenarioError`), or the run would
        need more memory than :func:`apfnav.engine.memory.memory_limit` allows
        (:class:`~apfnav.engine.memory.MemoryLimitError`).

    Examples
    --------
    >>> from apfnav import builtin
    >>> r = simulate(builtin("paper-1"), method="classic")
    >>> r.status, r.robots[0].reached_at
    ('stalled', None)
    >>> simulate(builtin("paper-1")).robots[0].reached_at
    64
    """
    scenario = resolve(
        scenario,
        method=method,
        side=side,
        iterations=iterations,
        stall_window=stall_window,
        stall_threshold=stall_threshold,
        oscillation_period=oscillation_period,
        oscillation_tolerance=oscillation_tolerance,
        stop_at_stall=stop_at_stall,
    )
    check_memory(
        run_bytes(scenario),
        f"a run of {len(scenario.robots)} robots x {scenario.iterations} iterations",
        "run fewer iterations, or use apfnav.simulate_batch with record='metrics' or"
        " 'every:K', which keeps a part of the trajectory",
    )
    n_r = len(scenario.robots)
    size = scenario.iterations * n_r * (len(scenario.obstacles) + n_r)
    return interruptible(lambda: _run(scenario), size=size)


def run_bytes(scenario: Scenario) -> int:
    """Memory :func:`simulate` allocates for a scenario: its trajectory and forces.

    Parameters
    ----------
    scenario : Scenario
        The scenario, as it will run.

    Returns
    -------
    int
        Bytes: 16 per robot and position, 16 per robot and iteration (float64 pairs).
    """
    n_robots = len(scenario.robots)
    return 16 * n_robots * (2 * scenario.iterations + 1)


def _run(scenario: Scenario) -> Result:
    a = to_arrays(scenario)
    n_robots = a.robots.shape[0]
    trajectory = np.empty((a.iterations + 1, n_robots, 2), dtype=np.float64)
    force = np.empty((a.iterations, n_robots, 2), dtype=np.float64)
    heading = np.empty((a.iterations + 1, n_robots), dtype=np.float64)
    n = kernel.run(a.robots, a.obstacles, a.scalars, trajectory, force, heading)
    trajectory = trajectory[: n + 1]
    force = force[:n]
    heading = heading[: n + 1]
    table = np.empty((n_robots, len(metrics.METRIC_NAMES)), dtype=np.float64)
    metrics.compute(trajectory, a.robots, a.obstacles, a.scalars, table, heading)
    return Result(
        scenario=scenario,
        trajectory=trajectory,
        force=force,
        metrics=table,
        violations=violation_events(trajectory, heading, a, table),
        heading=heading,
    )


def violation_events(
    trajectory: NDArray[np.floating],
    heading: NDArray[np.floating],
    arrays: ScenarioArrays,
    table: NDArray[np.float64],
) -> NDArray[np.int64]:
    """Every violation episode of a run, or an empty table when its metrics count none.

    Parameters
    ----------
    trajectory : ndarray, shape (iterations + 1, R, 2)
        The positions (float32 positions are checked in float64, as the metrics are).
    heading : ndarray, shape (iterations + 1, R)
        The headings.
    arrays : ScenarioArrays
        The scenario's arrays.
    table : ndarray, shape (R, len(METRIC_NAMES))
        The run's metrics.

    Returns
    -------
    ndarray of int64, shape (n, 3)
        See :func:`apfnav.physics.metrics.violations`.
    """
    if not table[:, metrics.column("n_violations")].any():
        return np.empty((0, 3), dtype=np.int64)
    positions = np.asarray(trajectory, dtype=np.float64)
    return np.asarray(
        metrics.violations(
            positions,
            arrays.robots,
            arrays.obstacles,
            arrays.scalars,
            np.asarray(heading, dtype=np.float64),
        )
    )
