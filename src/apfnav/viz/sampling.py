"""The fields of a scenario sampled on a grid: force, potential, the grid and its bounds.

What :func:`apfnav.viz.field.plot_field` and the animation's background draw: the force is
the simulation's own (:func:`apfnav.laws.total_force`, no second composition of the laws),
the potential the laws' own potentials; matplotlib is not needed here. Every name is
importable from :mod:`apfnav.viz.field` too.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from apfnav.engine.forces import robot_index, total_force
from apfnav.engine.simulate import resolve
from apfnav.physics import laws
from apfnav.physics.geometry import polygon_contains, polygon_distance

if TYPE_CHECKING:  # pragma: no cover
    from apfnav.world.scenario import Scenario
__all__ = ["force_field", "grid_points", "potential_field", "robot_index", "scene_bounds"]


def _snapshot(scenario: Scenario, positions: ArrayLike | None) -> NDArray[np.float64]:
    if positions is None:
        return np.array([r.start for r in scenario.robots], dtype=np.float64)
    snap = np.asarray(positions, dtype=np.float64)
    if snap.shape != (len(scenario.robots), 2):
        raise ValueError(f"positions must be shaped ({len(scenario.robots)}, 2), not {snap.shape}")
    return snap


def force_field(
    scenario: Scenario,
    points: ArrayLike,
    *,
    robot: str | int | None = None,
    positions: ArrayLike | None = None,
    side: str | None = None,
    teammates: bool = True,
    step: int = 0,
) -> NDArray[np.float64]:
    """Total force on a robot placed at each of ``points``, the others held at ``positions``.

    The simulation's own force (:func:`apfnav.laws.total_force`, the compiled composition of
    the time loop), so the figure shows what the run feels: every obstacle kind, the robots'
    radii and the scenario's options (gate, goal scaling, baseline law) included.

    Parameters
    ----------
    scenario : Scenario
        The scenario (gains, obstacles, goal, team, options).
    points : array_like, shape (..., 2)
        Where to evaluate the force.
    robot : str or int, optional
        The robot (name or index); default the leader.
    positions : array_like, shape (R, 2), optional
        Positions of every robot (the one at ``points`` is ignored); default their starts.
    side : {"right", "left", "auto", None}, optional
        The perpendicular force's side; ``None`` (default) is the classic APF.
    teammates : bool, optional
        Include the leader's repulsion by its teammates (default). ``False`` leaves them
        out: the field of the goal and the obstacles alone (the leader's only).
    step : int, optional
        The step: where moving discs are (default 0).

    Returns
    -------
    ndarray, shape (..., 2)
        The force: eqs (8)/(9) for the classic APF, (12)/(13) with a side.

    Raises
    ------
    ValueError
        If there is no such robot, ``positions`` has the wrong shape, or ``teammates=False``
        is asked of a follower.

    Examples
    --------
    >>> from apfnav import builtin
    >>> s = builtin("paper-1")
    >>> force_field(s, [[0.0, 0.0], [50.0, 40.0]], side="right").shape
    (2, 2)
    """
    i = robot_index(scenario, robot)
    snap = _snapshot(scenario, positions)
    if side is None:
        run = resolve(scenario, method="classic")
    else:
        run = resolve(scenario, method="perpendicular", side=side)  # type: ignore[arg-type]
    if not teammates:
        if scenario.robots[i].follows is not None:
            raise ValueError("teammates=False is the leader's field: a follower's needs its team")
        run = run.with_overrides(robots=[run.model_dump()["robots"][i]])
        snap = snap[i : i + 1]
        i = 0
    return total_force(run, snap, robot=i, step=step, points=points)


def potential_field(
    scenario: Scenario,
    points: ArrayLike,
    *,
    robot: str | int | None = None,
    positions: ArrayLike | None = None,
    teammates: bool = True,
) -> NDArray[np.float64] | None:
    """Potential of the classic field at ``points``, NaN where it does not exist.

    ``U = U_a + sum U_r`` with :func:`~apfnav.physics.laws.attraction_potential` and
    :func:`~apfnav.physics.laws.repulsion_potential`, over the same sources as
    :func:`force_field`, so that ``F_classic = -grad U`` wherever ``U`` is defined.

    Parameters
    ----------
    scenario, points, robot, positions, teammates
        As in :func:`force_field`.

    Returns
    -------
    ndarray, shape (...), or None
        The potential, NaN inside a safety distance (or an obstacle) and, for a follower,
        within ``l_s`` of the robot it follows; ``None`` when the influence radius is
        finite (the cut-off field is not the gradient of these potentials).
    """
    f = scenario.forces
    if math.isfinite(f.influence_radius):
        return None
    q = np.asarray(points, dtype=np.float64)
    i = robot_index(scenario, robot)
    snap = _snapshot(scenario, positions)
    me = scenario.robots[i]
    repel = {"k_r": f.k_r, "safety_distance": f.safety_distance, "epsilon": f.epsilon}
    undefined = np.zeros(q.shape[:-1], dtype=bool)
    if me.follows is None:
        total = laws.attraction_potential(q, scenario.goal.position, k_a=me.k_a)
    else:
        leader = snap[scenario.robot_names.index(me.follows)]
        total = laws.attraction_potential(q, leader, k_a=me.k_a)
        undefined |= np.hypot(*np.moveaxis(q - leader, -1, 0)) < me.min_distance
    sources = [
        (tuple(o.track([0.0])[0]), o.radius) for o in scenario.obstacles if o.vertices is None
    ]
    for o in scenario.obstacles:  # beyond the paper: polygons, d from the nearest boundary point
        if o.vertices is not None:
            vertices = np.asarray(o.vertices, dtype=np.float64)
            flat = q.reshape(-1, 2)
            d = np.array([polygon_distance(vertices, x, y) for x, y in flat]).reshape(q.shape[:-1])
            inside = np.array(
                [polygon_contains(vertices, 0, len(vertices), x, y) for x, y in flat]
            ).reshape(q.shape[:-1])
            total = total + f.k_r / (d - f.safety_distance + f.epsilon)
            undefined |= (d <= f.safety_distance) | inside
    if me.follows is None and teammates:
        sources += [(tuple(snap[r]), 0.0) for r in range(len(snap)) if r != i]
    for centre, radius in sources:
        total = total + laws.repulsion_potential(q, centre, radius=radius, **repel)
        gap = np.hypot(*np.moveaxis(q - np.asarray(centre), -1, 0)) - radius
        undefined |= gap <= f.safety_distance
    return np.where(undefined, np.nan, total)


def grid_points(
    bounds: tuple[float, float, float, float], resolution: int = 121
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """A regular grid over ``bounds``.

    Parameters
    ----------
    bounds : tuple of float
        ``(x_min, x_max, y_min, y_max)``.
    resolution : int, optional
        Points along the longer side (the shorter gets as many as keep the cells square).

    Returns
    -------
    x : ndarray, shape (nx,)
    y : ndarray, shape (ny,)
    points : ndarray, shape (ny, nx, 2)
        ``points[j, i] = (x[i], y[j])``.

    Examples
    --------
    >>> x, y, p = grid_points((0.0, 10.0, 0.0, 5.0), resolution=11)
    >>> x.shape, y.shape, p.shape, p[1, 2].tolist()
    ((11,), (6,), (6, 11, 2), [2.0, 1.0])
    """
    x0, x1, y0, y1 = bounds
    step = max(x1 - x0, y1 - y0) / (resolution - 1)
    x = np.linspace(x0, x1, max(round((x1 - x0) / step) + 1, 2))
    y = np.linspace(y0, y1, max(round((y1 - y0) / step) + 1, 2))
    xx, yy = np.meshgrid(x, y)
    return x, y, np.stack([xx, yy], axis=-1)


def scene_bounds(
    scenario: Scenario, paths: list[NDArray[np.float64]]
) -> tuple[float, float, float, float]:
    """A box around the goal, the obstacles and the given paths, padded by 8% (at least 1).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    paths : list of ndarray
        Arrays of positions, any shape ``(..., 2)``.

    Returns
    -------
    tuple of float
        ``(x_min, x_max, y_min, y_max)``.
    """
    pts = [np.asarray(scenario.goal.position)[None, :]]
    pts += [
        np.asarray(o.vertices) if o.vertices is not None else o.track([0.0])
        for o in scenario.obstacles
    ]
    pts += [p.reshape(-1, 2) for p in paths]
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = max(0.08 * float((hi - lo).max()), 1.0)
    return (float(lo[0] - pad), float(hi[0] + pad), float(lo[1] - pad), float(hi[1] + pad))
