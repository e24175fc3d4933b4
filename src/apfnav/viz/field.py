"""The force field and the potential a robot sees, on a grid, and the figure that shows them.

The forces are those of the simulation: :func:`apfnav.laws.total_force`, the time loop's own
compiled composition, at every grid point at once, so the field at a robot's recorded position
equals the force the run recorded there, bit for bit (every obstacle kind, the robot's
radius and the scenario's options included). Nothing of the physics is written here a second
time; this module only draws it.

The potential exists for the classic part of the field only (the perpendicular force is
the repulsion turned by 90°: it has no potential), and only where the laws are gradients of
:func:`~apfnav.physics.laws.attraction_potential` and
:func:`~apfnav.physics.laws.repulsion_potential`: with an infinite influence radius, outside
every safety distance and, for a follower, farther than ``l_s`` from the robot it follows.
Elsewhere it is left undefined (NaN, drawn blank). With a finite influence radius the
figure shows the force's magnitude instead.

The sampling on a grid is :mod:`apfnav.viz.sampling`'s (its names are importable from here
too); this module draws it: :func:`plot_field` and :func:`save_field_figure`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from apfnav.physics import laws
from apfnav.viz.plotting import figure, plot_scene, robot_colour, save_figure
from apfnav.viz.sampling import (
    force_field,
    grid_points,
    potential_field,
    robot_index,
    scene_bounds,
)
from apfnav.world.method_names import with_method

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
#: The named methods (:mod:`apfnav.world.method_names`) whose force depends on the position
#: alone, so that one field shows it: not the escapes or the guide, whose force also depends
#: on the run's past (a stall, a route).
FIELD_METHODS: tuple[str, ...] = (
    "classic",
    "perpendicular-right",
    "perpendicular-left",
    "tangential",
    "khatib",
    "auto",
    "auto-gated",
)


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
        One panel each: ``"classic"``, ``"perpendicular"`` (the scenario's side, or
        ``side``), or a named method of :data:`FIELD_METHODS` (the scenario as that method
        runs it, :func:`apfnav.world.method_names.with_method`).
    side : {"right", "left", "auto"}, optional
        Side of the ``"perpendicular"`` panel; default the scenario's.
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
    panels = []  # the scenario each panel runs
    for method in methods:
        if method in DEFAULT_METHODS:  # the scenario's own, with the method and side given
            run_side = None if method == "classic" else (side or scenario.side)
            runs.append((method, run_side, simulate(scenario, method=method, side=run_side)))  # type: ignore[arg-type]
            panels.append(scenario)
        elif method in FIELD_METHODS:  # as the named method configures it
            configured = with_method(scenario, method)
            run_side = None if configured.method == "classic" else configured.side
            runs.append((method, run_side, simulate(configured)))
            panels.append(configured)
        else:
            known = ", ".join(map(repr, (*DEFAULT_METHODS, *FIELD_METHODS[1:])))
            raise ValueError(f"method must be one of {known}, not {method!r}")
    x, y, pts = grid_points(scene_bounds(scenario, [r.trajectory for *_, r in runs]), resolution)
    fig = figure(figsize=(4.6 * len(runs) + 1.4, 5.6))
    out = FieldArtists(figure=fig, robot=name, at=at, x=x, y=y, potential=None)
    axes = fig.subplots(1, len(runs), squeeze=False, sharex=True, sharey=True)[0]
    extent = (x[0], x[-1], y[0], y[-1])
    fields = []
    for (_method, run_side, result), panel in zip(runs, panels, strict=True):
        k = min(at, result.iterations)
        snap = result.trajectory[k]
        force = force_field(panel, pts, robot=i, positions=snap, side=run_side, step=k)
        potential = potential_field(panel, pts, robot=i, positions=snap)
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
