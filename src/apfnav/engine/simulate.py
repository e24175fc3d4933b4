"""Run a scenario: turn it into arrays, call the compiled loop, wrap the result."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from apfnav.analysis.result import Result
from apfnav.physics import kernel, metrics
from apfnav.physics.laws import side_code
from apfnav.world.scenario import Detection, Scenario

__all__ = [
    "DETECTION_NAMES",
    "ScenarioArrays",
    "detection_row",
    "resolve",
    "simulate",
    "to_arrays",
    "violation_events",
]

#: Columns of a packed detection row (see :func:`detection_row`).
DETECTION_NAMES = (
    "stall_window",
    "stall_threshold",
    "oscillation_period",
    "oscillation_tolerance",
    "stop_at_stall",
)


@dataclass(frozen=True)
class ScenarioArrays:
    """A scenario as the arrays the compiled kernels take (see :mod:`apfnav.physics.kernel`)."""

    start: NDArray[np.float64]
    target: NDArray[np.int64]
    k_a: NDArray[np.float64]
    min_distance: NDArray[np.float64]
    max_step: NDArray[np.float64]
    obstacles: NDArray[np.float64]
    radius: NDArray[np.float64]
    params: NDArray[np.float64]
    iterations: int


def to_arrays(scenario: Scenario) -> ScenarioArrays:
    """Convert a scenario to kernel arrays.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario; its ``method`` and ``side`` choose the perpendicular side.

    Returns
    -------
    ScenarioArrays
        The arrays.
    """
    index = {r.name: i for i, r in enumerate(scenario.robots)}
    robots = scenario.robots
    side = 0 if scenario.method == "classic" else side_code(scenario.side)
    f = scenario.forces
    return ScenarioArrays(
        start=np.array([r.start for r in robots], dtype=np.float64).reshape(-1, 2),
        target=np.array(
            [-1 if r.follows is None else index[r.follows] for r in robots], dtype=np.int64
        ),
        k_a=np.array([r.k_a for r in robots], dtype=np.float64),
        min_distance=np.array([r.min_distance for r in robots], dtype=np.float64),
        max_step=np.array([r.max_step for r in robots], dtype=np.float64),
        obstacles=np.array([o.position for o in scenario.obstacles], dtype=np.float64).reshape(
            -1, 2
        ),
        radius=np.array([o.radius for o in scenario.obstacles], dtype=np.float64),
        params=kernel.pack_params(
            goal=scenario.goal.position,
            tolerance=scenario.goal.tolerance,
            k_r=f.k_r,
            safety_distance=f.safety_distance,
            epsilon=f.epsilon,
            influence_radius=f.influence_radius,
            side=side,
            dt=scenario.dt,
        ),
        iterations=scenario.iterations,
    )


def detection_row(detection: Detection) -> NDArray[np.float64]:
    """Pack a scenario's detection settings in the order of :data:`DETECTION_NAMES`.

    Parameters
    ----------
    detection : Detection
        The settings.

    Returns
    -------
    ndarray, shape (5,)
        ``stop_at_stall`` as 0 or 1.

    Examples
    --------
    >>> from apfnav.world.scenario import Detection
    >>> detection_row(Detection()).tolist()
    [10.0, 0.01, 4.0, 0.001, 0.0]
    """
    return np.array([float(getattr(detection, name)) for name in DETECTION_NAMES])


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
    det = scenario.detection
    a = to_arrays(scenario)
    n_robots = a.start.shape[0]
    trajectory = np.empty((a.iterations + 1, n_robots, 2), dtype=np.float64)
    force = np.empty((a.iterations, n_robots, 2), dtype=np.float64)
    n = kernel.run(
        a.start,
        a.target,
        a.k_a,
        a.min_distance,
        a.max_step,
        a.obstacles,
        a.radius,
        a.params,
        trajectory,
        force,
        det.stall_window if det.stop_at_stall else 0,
        det.stall_threshold,
        det.oscillation_period,
        det.oscillation_tolerance,
    )
    trajectory = trajectory[: n + 1]
    force = force[:n]
    table = np.empty((n_robots, len(metrics.METRIC_NAMES)), dtype=np.float64)
    metrics.compute(
        trajectory,
        a.target,
        a.min_distance,
        a.obstacles,
        a.radius,
        a.params,
        det.stall_window,
        det.stall_threshold,
        table,
        det.oscillation_period,
        det.oscillation_tolerance,
        det.progress_window,
        det.progress_threshold,
    )
    return Result(
        scenario=scenario,
        trajectory=trajectory,
        force=force,
        metrics=table,
        violations=violation_events(trajectory, a, table),
    )


def violation_events(
    trajectory: NDArray[np.floating], arrays: ScenarioArrays, table: NDArray[np.float64]
) -> NDArray[np.int64]:
    """Every violation episode of a run, or an empty table when its metrics count none.

    Parameters
    ----------
    trajectory : ndarray, shape (iterations + 1, R, 2)
        The positions (float32 positions are checked in float64, as the metrics are).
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
        metrics.violations(positions, arrays.target, arrays.obstacles, arrays.radius, arrays.params)
    )
