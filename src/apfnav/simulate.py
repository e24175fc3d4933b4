"""Run a scenario: turn it into arrays, call the compiled loop, wrap the result."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from apfnav import kernel, metrics
from apfnav.laws import side_code
from apfnav.result import Result
from apfnav.scenario import Scenario

__all__ = ["STALL_THRESHOLD", "STALL_WINDOW", "ScenarioArrays", "simulate", "to_arrays"]

#: Default stall window (iterations) and threshold (total displacement over the window).
STALL_WINDOW = 10
STALL_THRESHOLD = 1e-2


@dataclass(frozen=True)
class ScenarioArrays:
    """A scenario as the arrays the compiled kernels take (see :mod:`apfnav.kernel`)."""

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


def simulate(
    scenario: Scenario,
    *,
    method: Literal["classic", "perpendicular"] | None = None,
    side: Literal["right", "left"] | None = None,
    iterations: int | None = None,
    stall_window: int = STALL_WINDOW,
    stall_threshold: float = STALL_THRESHOLD,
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
        Window, in iterations, of the stall detector. Default 10.
    stall_threshold : float, optional
        A robot whose total displacement over the final window is below this, away from
        its target, is stalled. Default 0.01.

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
    scenario = scenario.with_overrides(method=method, side=side, iterations=iterations)
    a = to_arrays(scenario)
    n_robots = a.start.shape[0]
    trajectory = np.empty((a.iterations + 1, n_robots, 2), dtype=np.float64)
    force = np.empty((a.iterations, n_robots, 2), dtype=np.float64)
    kernel.run(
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
    )
    table = np.empty((n_robots, len(metrics.METRIC_NAMES)), dtype=np.float64)
    metrics.compute(
        trajectory,
        a.target,
        a.min_distance,
        a.obstacles,
        a.radius,
        a.params,
        int(stall_window),
        float(stall_threshold),
        table,
    )
    return Result(scenario=scenario, trajectory=trajectory, force=force, metrics=table)
