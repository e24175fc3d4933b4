"""The force field and the potential a robot sees, on a grid, and the figure that shows them.

The forces are those of the simulation, evaluated by the public vectorised laws of
:mod:`apfnav.physics.laws` (generalized ufuncs over arrays shaped ``(..., 2)``) at every grid
point at once: the same compiled scalar code the simulation loop calls, so the field at a
robot's position equals the force the run recorded there (to rounding: the loop sums the
obstacles in its own order). Nothing of the physics is written here a second time; this
module only chooses which laws act on which robot, as :func:`apfnav.physics.kernel.robot_force`
does: a leader is attracted to the goal and repelled by the obstacles and by every other
robot (a moving point obstacle), a follower is attracted to the robot it follows and
repelled by the obstacles.

The potential exists for the classic part of the field only (the perpendicular force is
the repulsion turned by 90°: it has no potential), and only where the laws are gradients of
:func:`~apfnav.physics.laws.attraction_potential` and
:func:`~apfnav.physics.laws.repulsion_potential`: with an infinite influence radius, outside
every safety distance and, for a follower, farther than ``l_s`` from the robot it follows.
Elsewhere it is left undefined (NaN, drawn blank). With a finite influence radius the
figure shows the force's magnitude instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from apfnav.physics import laws
from apfnav.physics.geometry import polygon_contains, polygon_distance
from apfnav.physics.polygons import polygon_force
from apfnav.viz.plotting import figure, plot_scene, robot_colour, save_figure

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.contour import QuadContourSet
    from matplotlib.figure import Figure
    from matplotlib.image import AxesImage
    from matplotlib.lines import Line2D
    from matplotlib.streamplot import StreamplotSet

    from apfnav.analysis.result import Result
    from apfnav.world.scenario import Scenario

__all__ = [
    "FieldArtists",
    "FieldPanel",
    "force_field",
    "grid_points",
    "plot_field",
    "potential_field",
    "robot_index",
    "save_field_figure",
    "scene_bounds",
]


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
    """
    if robot is None:
        return scenario.leader_index
    names = scenario.robot_names
    if isinstance(robot, int):
        if not 0 <= robot < len(names):
            raise ValueError(f"robot index {robot} out of range (0..{len(names) - 1})")
        return robot
    if robot not in names:
        raise ValueError(f"no robot named {robot!r}; robots: {', '.join(names)}")
    return names.index(robot)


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
) -> NDArray[np.float64]:
    """Total force on a robot placed at each of ``points``, the others held at ``positions``.

    Parameters
    ----------
    scenario : Scenario
        The scenario (gains, obstacles, goal, team).
    points : array_like, shape (..., 2)
        Where to evaluate the force.
    robot : str or int, optional
        The robot (name or index); default the leader.
    positions : array_like, shape (R, 2), optional
        Positions of every robot (the one at ``points`` is ignored); default their starts.
    side : {"right", "left", None}, optional
        Perpendicular side; ``None`` is the classic APF.
    teammates : bool, optional
        Include the leader's repulsion by its teammates (default). ``False`` leaves them
        out: the field of the goal and the obstacles alone.

    Returns
    -------
    ndarray, shape (..., 2)
        The force: eqs (8)/(9) for the classic APF, (12)/(13) with a side.

    Examples
    --------
    >>> from apfnav import builtin
    >>> s = builtin("paper-1")
    >>> force_field(s, [[0.0, 0.0], [50.0, 40.0]], side="right").shape
    (2, 2)
    """
    q = np.asarray(points, dtype=np.float64)
    i = robot_index(scenario, robot)
    snap = _snapshot(scenario, positions)
    me = scenario.robots[i]
    f = scenario.forces
    repel: dict[str, Any] = {
        "k_r": f.k_r,
        "side": side,
        "safety_distance": f.safety_distance,
        "epsilon": f.epsilon,
        "influence_radius": f.influence_radius,
    }
    if me.follows is None:
        total = laws.attraction(q, scenario.goal.position, k_a=me.k_a)
    else:
        leader = snap[scenario.robot_names.index(me.follows)]
        total = laws.follower_attraction(q, leader, k_a=me.k_a, min_distance=me.min_distance)
    for o in scenario.obstacles:
        if o.vertices is not None:  # beyond the paper: a polygon
            total = total + polygon_force(q, o.vertices, **repel)
        else:  # a disc; a moving one where it is at time 0
            centre = o.track([0.0])[0]
            total = total + laws.obstacle_force(q, centre, radius=o.radius, **repel)
    if me.follows is None and teammates:  # the leader is repelled by its teammates too
        for r in range(len(scenario.robots)):
            if r != i:
                total = total + laws.obstacle_force(q, snap[r], **repel)
    return np.asarray(total)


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


@dataclass
class FieldPanel:
    """One panel of :func:`plot_field`: one method's field and run.

    Attributes
    ----------
    ax : Axes
        The axes.
    method, side : str
        The method (``"classic"`` or ``"perpendicular"``) and side (``None`` if classic).
    result : Result
        The run of the scenario with that method.
    force : ndarray, shape (ny, nx, 2)
        The total force at the grid points.
    image : AxesImage
        The heat map: log10 of the potential, or of the force magnitude (see ``shows``).
    shows : {"potential", "force"}
        What the heat map shows.
    contours : QuadContourSet or None
        Contour lines of the heat map.
    streams : StreamplotSet
        Streamlines of the force.
    path : Line2D
        The robot's path in that run (its data are the trajectory).
    end : Line2D
        The robot's last position; labelled a local minimum when the run stalls there.
    """

    ax: Axes
    method: str
    side: str | None
    result: Result
    force: NDArray[np.float64]
    image: AxesImage
    shows: str
    contours: QuadContourSet | None
    streams: StreamplotSet
    path: Line2D
    end: Line2D


@dataclass
class FieldArtists:
    """What :func:`plot_field` drew.

    Attributes
    ----------
    figure : Figure
        The figure.
    robot : str
        The robot whose field is shown.
    at : int
        The iteration of the snapshot of the other robots.
    x, y : ndarray
        The grid.
    potential : ndarray or None
        The classic potential on the grid (NaN where undefined) with the other robots as in
        the first panel, ``None`` if it does not exist.
    panels : list of FieldPanel
        One per method, left to right.
    """

    figure: Figure
    robot: str
    at: int
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    potential: NDArray[np.float64] | None
    panels: list[FieldPanel] = field(default_factory=list)


#: The panels drawn by default: the classic APF and the perpendicular force.
DEFAULT_METHODS: tuple[str, ...] = ("classic", "perpendicular")


def plot_field(
    scenario: Scenario,
    *,
    robot: str | int | None = None,
    at: int = 0,
    methods: tuple[str, ...] = DEFAULT_METHODS,
    side: str | None = None,
    resolution: int = 121,
) -> FieldArtists:
    """Draw a robot's field for each method, side by side, with the path it takes.

    Each panel runs the scenario with its method, then evaluates :func:`force_field` over a
    grid with the other robots where that run had them at iteration ``at``. The heat map is
    the classic potential (:func:`potential_field`, log-scaled) with its contours, or the
    force magnitude (log-scaled) when no potential exists; the streamlines follow the
    panel's total force. The robot's path is drawn on top, and its end is marked: in the
    paper's scenario 1 the classic path ends in the trap in front of the first obstacle,
    where the streamlines meet, and the perpendicular path leaves the diagonal and escapes.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    robot : str or int, optional
        The robot whose field is drawn; default the leader.
    at : int, optional
        Iteration of the other robots' positions (clipped to the run's end). Default 0.
    methods : tuple of str, optional
        ``"classic"`` and/or ``"perpendicular"``, one panel each.
    side : {"right", "left"}, optional
        Side of the perpendicular panel; default the scenario's.
    resolution : int, optional
        Grid points along the longer side.

    Returns
    -------
    FieldArtists
        The figure and the artists of every panel.
    """
    from matplotlib.colors import LogNorm

    from apfnav.engine.simulate import simulate

    i = robot_index(scenario, robot)
    name = scenario.robot_names[i]
    runs = []
    for method in methods:
        if method not in DEFAULT_METHODS:
            raise ValueError(f"method must be 'classic' or 'perpendicular', not {method!r}")
        run_side = None if method == "classic" else (side or scenario.side)
        runs.append((method, run_side, simulate(scenario, method=method, side=run_side)))  # type: ignore[arg-type]
    x, y, pts = grid_points(scene_bounds(scenario, [r.trajectory for *_, r in runs]), resolution)
    fig = figure(figsize=(4.6 * len(runs) + 1.4, 5.6))
    out = FieldArtists(figure=fig, robot=name, at=at, x=x, y=y, potential=None)
    axes = fig.subplots(1, len(runs), squeeze=False, sharex=True, sharey=True)[0]
    extent = (x[0], x[-1], y[0], y[-1])
    fields = []
    for _method, run_side, result in runs:
        snap = result.trajectory[min(at, result.iterations)]
        force = force_field(scenario, pts, robot=i, positions=snap, side=run_side)
        potential = potential_field(scenario, pts, robot=i, positions=snap)
        if potential is not None and out.potential is None:
            out.potential = potential  # of the first panel's snapshot
        heat = np.hypot(force[..., 0], force[..., 1]) if potential is None else potential
        fields.append((snap, force, np.where(heat > 0, heat, np.nan)))
    finite = np.concatenate([h[np.isfinite(h)] for *_, h in fields])
    lo, hi = (float(v) for v in np.percentile(finite, [1.0, 97.0])) if finite.size else (1e-3, 1.0)
    hi = max(hi, lo * 10.0)
    norm = LogNorm(vmin=lo, vmax=hi)  # one scale for every panel
    shows = "force" if math.isfinite(scenario.forces.influence_radius) else "potential"
    for ax, (method, run_side, result), (snap, force, heat) in zip(axes, runs, fields, strict=True):
        k = min(at, result.iterations)
        image = ax.imshow(
            heat,
            origin="lower",
            extent=extent,
            norm=norm,
            cmap="viridis",
            interpolation="nearest",
            alpha=0.85,
            zorder=0,
        )
        levels = np.geomspace(lo, hi, 12)
        contours = ax.contour(x, y, heat, levels=levels, colors="w", linewidths=0.5, zorder=1)
        direction = laws.unit(force)
        streams = ax.streamplot(
            x,
            y,
            direction[..., 0],
            direction[..., 1],
            color="0.95",
            linewidth=0.6,
            density=1.3,
            arrowsize=0.7,
            zorder=1.5,
        )
        plot_scene(ax, scenario)
        colour = robot_colour(i)
        path_xy = result.trajectory[:, i, :]
        (path,) = ax.plot(
            path_xy[:, 0],
            path_xy[:, 1],
            color=colour,
            linewidth=1.8,
            label=f"{name} path",
            zorder=4,
        )
        status = result.robots[i].status
        end_label = {"stalled": "stalled (local minimum)", "reached": "reached"}.get(status, status)
        (end,) = ax.plot(
            [path_xy[-1, 0]],
            [path_xy[-1, 1]],
            linestyle="none",
            marker="X" if status != "reached" else "o",
            markersize=10,
            color="r" if status == "stalled" else colour,
            markeredgecolor="k",
            label=f"end: {end_label}",
            zorder=6,
        )
        for r in range(len(scenario.robots)):
            if r != i:
                ax.plot(
                    *snap[r],
                    "o",
                    color=robot_colour(r),
                    markeredgecolor="k",
                    zorder=5,
                    label=f"{scenario.robot_names[r]} at iteration {k}",
                )
        label = method if run_side is None else f"{method} ({run_side})"
        ax.set_title(f"{scenario.name}, {name}: {label}")
        ax.set_xlim(x[0], x[-1])
        ax.set_ylim(y[0], y[-1])
        ax.set_aspect("equal")
        ax.set_xlabel("x")
        out.panels.append(
            FieldPanel(
                ax, method, run_side, result, force, image, shows, contours, streams, path, end
            )
        )
    axes[0].set_ylabel("y")
    what = "classic potential U (log scale)" if out.panels[0].shows == "potential" else "|F| (log)"
    fig.colorbar(out.panels[-1].image, ax=list(axes), label=what, shrink=0.8)
    handles: dict[str, Any] = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    fig.legend(
        list(handles.values()),
        list(handles),
        loc="outside lower center",
        ncols=min(len(handles), 4),
        fontsize="small",
    )
    fig.suptitle(
        f"Field of {name}: heat map {what}, streamlines the total force", fontsize="medium"
    )
    return out


def save_field_figure(scenario: Scenario, path: str | Path, **kwargs: Any) -> Path:
    """Draw :func:`plot_field` and write it atomically (``.png``, ``.svg`` or ``.pdf``).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    path : str or Path
        Output file; the format follows the suffix.
    **kwargs
        Passed on to :func:`plot_field`.

    Returns
    -------
    Path
        The file written.
    """
    return save_figure(plot_field(scenario, **kwargs).figure, path)
