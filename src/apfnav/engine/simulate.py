"""Run a scenario: turn it into arrays, call the compiled loop, wrap the result."""

from __future__ import annotations

from typing import Any, Unpack

import numpy as np
from numpy.typing import NDArray

from apfnav.analysis.result import Result
from apfnav.engine.args import as_bool, as_choice, as_float, as_int, as_scenario
from apfnav.engine.direct import Direct
from apfnav.engine.interrupt import interruptible
from apfnav.engine.memory import check_memory
from apfnav.engine.options import RunOptions, RunOverrides, run_options
from apfnav.engine.scenario_tables import (
    ScenarioArrays,
    disc_records,
    obstacle_tables,
    robot_records,
    route_records,
    scalar_record,
    shape_tables,
    to_arrays,
)
from apfnav.physics import kernel, metrics
from apfnav.world import method_names
from apfnav.world.scenario import Scenario, ScenarioError

__all__ = [
    "ScenarioArrays",
    "disc_records",
    "obstacle_tables",
    "resolve",
    "robot_records",
    "route_records",
    "run_bytes",
    "scalar_record",
    "shape_tables",
    "simulate",
    "to_arrays",
    "violation_events",
]


def resolve(
    scenario: Scenario,
    *,
    options: RunOptions | None = None,
    **overrides: Unpack[RunOverrides],
) -> Scenario:
    """Apply the overrides of :func:`simulate` to a scenario (``None`` keeps its value).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    options : RunOptions, optional
        What to override (:class:`~apfnav.RunOptions`; ``None`` keeps the scenario's value).
    **overrides
        The fields of :class:`~apfnav.RunOptions` as keywords (``method="classic"``, ...),
        each replacing the field of ``options``.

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
    run = run_options(options, overrides)
    if not run.given():
        return scenario  # the common call: nothing to override (and nothing to check)
    method = as_choice(run.method, "method", (*method_names.NAMES, *method_names.ALIASES))
    side = as_choice(run.side, "side", ("right", "left", "auto"))
    if side is not None and method is not None and method not in method_names.SIDED:
        raise ScenarioError(
            f"method {method!r} sets its own side; give a side with 'perpendicular' only",
            source=scenario.name,
            field="side",
        )
    if method is not None and method not in ("classic", "perpendicular"):
        scenario = method_names.with_method(scenario, method)
        method = None
    iterations = as_int(run.iterations, "iterations", minimum=1)
    stall_window = as_int(run.stall_window, "stall_window")
    stall_threshold = as_float(run.stall_threshold, "stall_threshold")
    oscillation_period = as_int(run.oscillation_period, "oscillation_period")
    oscillation_tolerance = as_float(run.oscillation_tolerance, "oscillation_tolerance")
    stop_at_stall = as_bool(run.stop_at_stall, "stop_at_stall")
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
    options: RunOptions | None = None,
    **overrides: Unpack[RunOverrides],
) -> Result:
    """Simulate a scenario with synchronous explicit-Euler steps.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    options : RunOptions, optional
        The overrides below, bundled (:class:`~apfnav.RunOptions`); a keyword among them
        replaces its field.
    **overrides
        Each field of :class:`~apfnav.RunOptions` as a keyword (``None`` keeps the
        scenario's value):

        method : str, optional
            Runs the scenario as this method runs it: ``classic``, ``perpendicular`` (the
            scenario's side, or ``side``) or any named method of
            :data:`apfnav.world.method_names.NAMES` (``perpendicular-right``, ``auto``,
            ``apfnav-local``, ``random-escape``, ..., as ``apfnav bench`` runs them).
        side : {"right", "left", "auto"}, optional
            Overrides the scenario's perpendicular side (with no method, ``classic`` or
            ``perpendicular``: the other methods set their own).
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
        If ``scenario`` is not a :class:`~apfnav.Scenario`, an override has the wrong type
        (NumPy integer and float scalars are accepted) or a keyword names no override.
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
    scenario = resolve(scenario, options=run_options(options, overrides))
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


# the two compiled calls of a run; the outputs are always new C-ordered float64 arrays, so the
# scenario's tables alone decide the argument types (apfnav.engine.direct)
_KERNEL_RUN = Direct(kernel.run)
_METRICS_COMPUTE = Direct(metrics.compute)
_N_METRICS = len(metrics.METRIC_NAMES)


def _run(scenario: Scenario) -> Result:
    a = to_arrays(scenario)
    key = a.type_key
    n_robots = a.robots.shape[0]
    iterations = scenario.iterations  # the scalars' iterations (scalar_record)
    trajectory = np.empty((iterations + 1, n_robots, 2), dtype=np.float64)
    force = np.empty((iterations, n_robots, 2), dtype=np.float64)
    heading = np.empty((iterations + 1, n_robots), dtype=np.float64)
    n = _KERNEL_RUN(key, a.robots, a.obstacles, a.scalars, trajectory, force, heading)
    if n < iterations:  # stopped early: the rows run
        trajectory = trajectory[: n + 1]
        force = force[:n]
        heading = heading[: n + 1]
    table = np.empty((n_robots, _N_METRICS), dtype=np.float64)
    _METRICS_COMPUTE(key, trajectory, a.robots, a.obstacles, a.scalars, table, heading)
    return Result(
        scenario=scenario,
        trajectory=trajectory,
        force=force,
        metrics=table,
        violations=violation_events(trajectory, heading, a, table),
        heading=heading,
        guide=a.guide,
    )


_N_VIOLATIONS = metrics.column("n_violations")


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
    if not np.count_nonzero(table[:, _N_VIOLATIONS]):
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
