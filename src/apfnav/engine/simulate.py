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
from apfnav.physics import kernel, metrics, structs
from apfnav.physics.kernel import LAW_CODES
from apfnav.physics.laws import side_code
from apfnav.physics.structs import DISC, MOVER, POLYGON, ROBOT, SCALARS, Obstacles
from apfnav.world.scenario import Scenario

__all__ = [
    "ScenarioArrays",
    "obstacle_tables",
    "resolve",
    "run_bytes",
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
    index = {r.name: i for i, r in enumerate(scenario.robots)}
    robots = scenario.robots
    f = scenario.forces
    det = scenario.detection
    return ScenarioArrays(
        robots=structs.rows(
            ROBOT,
            (
                {
                    "start": r.start,
                    "target": -1 if r.follows is None else index[r.follows],
                    "k_a": r.k_a,
                    "min_distance": r.min_distance,
                    "max_step": r.max_step,
                    "unicycle": r.kinematics == "unicycle",
                    "heading": heading,
                    "max_speed": r.max_speed,
                    "max_turn_rate": r.max_turn_rate,
                    "max_accel": r.max_accel,
                    "offset": r.offset,
                }
                for r, heading in zip(robots, scenario.initial_headings(), strict=True)
            ),
        ),
        obstacles=obstacle_tables(scenario),
        scalars=structs.rows(
            SCALARS,
            [
                {
                    "goal": scenario.goal.position,
                    "tolerance": scenario.goal.tolerance,
                    "k_r": f.k_r,
                    "safety_distance": f.safety_distance,
                    "epsilon": f.epsilon,
                    "influence_radius": f.influence_radius,
                    "side": 0 if scenario.method == "classic" else side_code(scenario.side),
                    "dt": scenario.dt,
                    "stall_window": det.stall_window,
                    "stall_threshold": det.stall_threshold,
                    "oscillation_period": det.oscillation_period,
                    "oscillation_tolerance": det.oscillation_tolerance,
                    "stop_at_stall": det.stop_at_stall,
                    "iterations": scenario.iterations,
                    "law": LAW_CODES[scenario.baseline.law],
                    "k_t": scenario.baseline.tangential_gain,
                    "d_star": scenario.baseline.quadratic_radius,
                    "random_steps": scenario.baseline.random_steps,
                    "seed": scenario.baseline.seed,
                    "follower_repulsion": scenario.team.follower_repulsion,
                    "frames": any(r.offset != (0.0, 0.0) for r in robots),
                }
            ],
        ),
    )


def obstacle_tables(scenario: Scenario) -> Obstacles:
    """A scenario's obstacles as the compiled tables, one per kind.

    Static discs, polygons (with their vertex table) and moving discs (with their tracks
    over every position ``k`` at time ``k·dt``), each in scenario order; see
    :attr:`apfnav.world.model.Scenario.obstacle_order`.

    Parameters
    ----------
    scenario : Scenario
        The scenario.

    Returns
    -------
    Obstacles
        The tables.
    """
    discs = [o for o in scenario.obstacles if o.kind == "disc"]
    polygons = [o.vertices for o in scenario.obstacles if o.vertices is not None]
    movers = [o for o in scenario.obstacles if o.kind == "moving"]
    counts = [len(v) for v in polygons]
    first = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    times = np.arange(scenario.iterations + 1, dtype=np.float64) * scenario.dt
    return Obstacles(
        discs=structs.table(
            DISC,
            len(discs),
            centre=np.array([o.position for o in discs], dtype=np.float64).reshape(-1, 2),
            radius=[o.radius for o in discs],
        ),
        polygons=structs.table(POLYGON, len(polygons), first=first, count=counts),
        vertices=np.array([p for v in polygons for p in v], dtype=np.float64).reshape(-1, 2),
        movers=structs.table(MOVER, len(movers), radius=[o.radius for o in movers]),
        tracks=np.concatenate([o.track(times) for o in movers]).reshape(-1, 2)
        if movers
        else np.zeros((0, 2)),
    )


def resolve(
    scenario: Scenario,
    *,
    method: Literal["classic", "perpendicular"] | None = None,
    side: Literal["right", "left"] | None = None,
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
    side = as_choice(side, "side", ("right", "left"))
    iterations = as_int(iterations, "iterations", minimum=1)
    stall_window = as_int(stall_window, "stall_window")
    stall_threshold = as_float(stall_threshold, "stall_threshold")
    oscillation_period = as_int(oscillation_period, "oscillation_period")
    oscillation_tolerance = as_float(oscillation_tolerance, "oscillation_tolerance")
    stop_at_stall = as_bool(stop_at_stall, "stop_at_stall")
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
    side: Literal["right", "left"] | None = None,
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
    side : {"right", "left"}, optional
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
    return interruptible(lambda: _run(scenario))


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
