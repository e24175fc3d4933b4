"""The total force on a robot, by the time loop's own compiled composition, over many points.

:func:`total_force` is the public view of the force the simulation applies (public as
``apfnav.laws.total_force``): the attraction, every obstacle of every kind with every
per-obstacle option of the scenario (side, gate, goal scaling, the baseline laws, the robot's
radius) and the teammates, for a robot placed anywhere while its team stands still. The field
figures draw it and nothing else, so a figure cannot disagree with the run it shows.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from apfnav.engine.args import as_scenario
from apfnav.engine.direct import Direct
from apfnav.engine.scenario_tables import to_arrays
from apfnav.physics import probe

if TYPE_CHECKING:  # pragma: no cover
    from apfnav.world.scenario import Scenario

__all__ = ["robot_index", "total_force"]

_FIELD_FORCES = Direct(probe.field_forces)


def robot_index(scenario: Scenario, robot: str | int | None) -> int:
    """Index of a robot given by name or index (``None``: the leader).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    robot : str, int or None
        A robot name, an index, or ``None`` for the leader.

    Returns
    -------
    int
        The index in ``scenario.robots``.

    Raises
    ------
    ValueError
        If there is no such robot.
    TypeError
        If ``robot`` is neither a name nor an integer.
    """
    if robot is None:
        return scenario.leader_index
    names = scenario.robot_names
    if isinstance(robot, str):
        if robot not in names:
            raise ValueError(f"no robot named {robot!r}; robots: {', '.join(names)}")
        return names.index(robot)
    if isinstance(robot, bool) or not isinstance(robot, int | np.integer):
        raise TypeError(f"robot must be a robot's name or index, not {type(robot).__name__}")
    if not 0 <= int(robot) < len(names):
        raise ValueError(f"robot index {robot} out of range (0..{len(names) - 1})")
    return int(robot)


def _finite(value: ArrayLike, name: str, shape: tuple[int, ...] | None) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=np.float64)
    if shape is not None and array.shape != shape:
        raise ValueError(f"{name} must be shaped {shape}, not {array.shape}")
    if shape is None and (array.ndim < 1 or array.shape[-1] != 2):
        raise ValueError(f"{name} must be shaped (..., 2), not {array.shape}")
    if not np.isfinite(array).all():
        raise ValueError(f"{name} must be finite")
    return array


def total_force(
    scenario: Scenario,
    positions: ArrayLike,
    *,
    robot: str | int | None = 0,
    step: int = 0,
    points: ArrayLike | None = None,
    headings: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """The total force on ``robot`` when the team stands at ``positions`` at step ``step``.

    The same compiled composition as the time loop of :func:`apfnav.simulate`: the
    attraction (to the goal, or to the followed robot's offset point), every obstacle of
    every kind (discs, polygons, moving discs where they are at step ``step``) with the
    scenario's side, gate, goal scaling, law and the robots' radii, and the teammates'
    repulsion. For the memoryless methods (the paper's, classic, the automatic side, the gate,
    goal scaling, the tangential and Khatib baselines) it equals ``Result.force[step, robot]``
    bit for bit, given the run's positions (and headings) at that step, wherever the robot is
    not held at the goal (a held robot's recorded force is 0). Methods with a memory see a
    fresh state: no escape under way, no random push, the guide's route aimed at from its
    start.

    Parameters
    ----------
    scenario : Scenario
        The scenario, as it runs (its method, side and options).
    positions : array_like, shape (R, 2)
        Every robot's position.
    robot : str, int or None, optional
        The robot, by name or index (default 0; ``None``: the leader).
    step : int, optional
        The step, ``0 <= step <= iterations``: where moving discs are (default 0).
    points : array_like, shape (..., 2), optional
        Positions of ``robot`` that replace its row of ``positions``, one force each (what a
        field figure draws). Default: its row of ``positions``.
    headings : array_like, shape (R,), optional
        Every robot's heading (radians): the frame of a follower's offset. Default: each
        robot's initial heading (``Result.heading[step]`` reproduces a run).

    Returns
    -------
    ndarray, shape (2,) or (..., 2)
        The force, one per point when ``points`` is given.

    Raises
    ------
    ValueError
        On a shape, a non-finite value, a robot or a step out of range.
    TypeError
        If ``scenario`` is not a scenario or ``step`` not an integer.

    Examples
    --------
    >>> import apfnav
    >>> s = apfnav.builtin("paper-1")
    >>> r = apfnav.simulate(s)
    >>> f = total_force(s, r.trajectory[10], robot=0, step=10)
    >>> bool((f == r.force[10, 0]).all())
    True
    """
    scenario = as_scenario(scenario)
    arrays = to_arrays(scenario)
    n_robots = len(scenario.robots)
    i = robot_index(scenario, robot)
    if isinstance(step, bool) or not isinstance(step, int | np.integer):
        raise TypeError(f"step must be an integer, not {type(step).__name__}")
    if not 0 <= int(step) <= scenario.iterations:
        raise ValueError(f"step must be in 0..{scenario.iterations}, not {step}")
    snap = np.ascontiguousarray(_finite(positions, "positions", (n_robots, 2)))
    if headings is None:
        heading = np.ascontiguousarray(arrays.robots["heading"], dtype=np.float64)
    else:
        heading = np.ascontiguousarray(_finite(headings, "headings", (n_robots,)))
    if points is None:
        where = snap[i : i + 1].copy()
        shape: tuple[int, ...] = (2,)
    else:
        q = _finite(points, "points", None)
        shape = q.shape
        where = np.ascontiguousarray(q.reshape(-1, 2))
    out = np.empty_like(where)
    _FIELD_FORCES(  # the other arguments are always C-ordered float64 arrays and ints
        arrays.type_key,
        i,
        int(step),
        snap,
        heading,
        where,
        arrays.robots,
        arrays.obstacles,
        arrays.scalars,
        out,
    )
    return out.reshape(shape)
