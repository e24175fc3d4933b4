"""Figures of a run: paths (figures 2–4 of the paper) and distances (figures 5 and 6).

matplotlib is imported inside the functions only, so the rest of apfnav never needs it. Every
``plot_*`` function draws on the axes it is given (a new figure if ``ax`` is ``None``),
returns the artists it drew, and never calls ``show()``. :func:`figure` makes a figure that
belongs to no pyplot state (an Agg canvas), and :func:`save_figure` writes one atomically.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from apfnav.atomic import atomic_path

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.legend import Legend
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    from apfnav.result import Result

__all__ = [
    "DistanceArtists",
    "PathArtists",
    "figure",
    "plot_follower_distance",
    "plot_goal_distance",
    "plot_paths",
    "save_figure",
    "save_paths_figure",
]

#: Colours of the robots, in scenario order (matplotlib's default cycle, leader first).
_COLOURS = ("C0", "C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8", "C9")
_OBSTACLE_COLOUR = "0.35"
_GOAL_COLOUR = "C2"


@dataclass
class PathArtists:
    """What :func:`plot_paths` drew.

    Attributes
    ----------
    ax : Axes
        The axes.
    paths : dict of str to Line2D
        Path of each robot, by name; its data are the robot's trajectory.
    starts, ends : dict of str to Line2D
        Start and end markers of each robot, by name.
    obstacles : list of Artist
        One per obstacle, in scenario order: a ``Circle`` of radius ``radius +
        safety_distance`` centred on the obstacle, or a point marker (``Line2D``) when that
        radius is 0.
    goal : Line2D
        The goal marker.
    tolerance : Circle
        The goal's tolerance circle.
    legend : Legend or None
        The legend, if one was drawn.
    """

    ax: Axes
    paths: dict[str, Line2D] = field(default_factory=dict)
    starts: dict[str, Line2D] = field(default_factory=dict)
    ends: dict[str, Line2D] = field(default_factory=dict)
    obstacles: list[Artist] = field(default_factory=list)
    goal: Line2D | None = None
    tolerance: Circle | None = None
    legend: Legend | None = None


@dataclass
class DistanceArtists:
    """What :func:`plot_goal_distance` or :func:`plot_follower_distance` drew.

    Attributes
    ----------
    ax : Axes
        The axes.
    lines : dict of str to Line2D
        Distance per iteration, by robot name (x: iteration, y: distance).
    thresholds : list of Line2D
        Horizontal reference lines (the goal tolerance, or each distinct ``l_s``).
    bands : list of Line2D
        Upper edges of the followers' settling bands, ``l_s + dt * k_a2``, if drawn.
    legend : Legend or None
        The legend, if one was drawn.
    """

    ax: Axes
    lines: dict[str, Line2D] = field(default_factory=dict)
    thresholds: list[Line2D] = field(default_factory=list)
    bands: list[Line2D] = field(default_factory=list)
    legend: Legend | None = None


def figure(*, figsize: tuple[float, float] = (6.4, 5.6), dpi: float = 120.0) -> Figure:
    """Return a new figure on an Agg canvas, outside pyplot (nothing to close, no display).

    Parameters
    ----------
    figsize : tuple of float, optional
        Size in inches.
    dpi : float, optional
        Resolution used when saving.

    Returns
    -------
    Figure
        The figure, with no axes yet.

    Examples
    --------
    >>> fig = figure()
    >>> type(fig.canvas).__name__, len(fig.axes)
    ('FigureCanvasAgg', 0)
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Write a figure to ``path`` atomically; the format follows the suffix (PNG if none).

    Parameters
    ----------
    fig : Figure
        The figure.
    path : str or Path
        Output file, for example ``out/fig2.png``.

    Returns
    -------
    Path
        The file written.
    """
    final = Path(path)
    fmt = final.suffix.lstrip(".").lower() or "png"
    with atomic_path(final) as tmp:
        fig.savefig(tmp, format=fmt)
    return final


def _axes(ax: Axes | None) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, new = plt.subplots()
    return new


def plot_paths(
    result: Result,
    ax: Axes | None = None,
    *,
    title: str | None = None,
    legend: bool = True,
) -> PathArtists:
    """Draw every robot's path with its start and end, the obstacles and the goal (figs 2–4).

    Obstacles are drawn as discs of radius ``radius + safety_distance`` (the region a robot
    must not enter), or as point markers when that radius is 0 (the paper's point obstacles);
    the goal is drawn with its tolerance circle. The axes have equal aspect.

    Parameters
    ----------
    result : Result
        A simulation result.
    ax : Axes, optional
        Where to draw; a new pyplot figure if ``None``.
    title : str, optional
        Axes title; by default the scenario name, method and side.
    legend : bool, optional
        Draw a legend. Default ``True``.

    Returns
    -------
    PathArtists
        The artists drawn.
    """
    from matplotlib.patches import Circle

    ax = _axes(ax)
    out = PathArtists(ax=ax)
    s = result.scenario
    d_s = s.forces.safety_distance
    for j, o in enumerate(s.obstacles):
        label = "obstacle" if j == 0 else "_nolegend_"
        r = o.radius + d_s
        artist: Artist
        if r > 0.0:
            artist = ax.add_patch(
                Circle(
                    o.position,
                    r,
                    facecolor=_OBSTACLE_COLOUR,
                    edgecolor="0.1",
                    alpha=0.6,
                    label=label,
                    zorder=2,
                )
            )
        else:
            (artist,) = ax.plot(
                [o.position[0]],
                [o.position[1]],
                linestyle="none",
                marker="o",
                markersize=7,
                color=_OBSTACLE_COLOUR,
                markeredgecolor="0.1",
                label=label,
                zorder=2,
            )
        out.obstacles.append(artist)
    goal = s.goal
    out.tolerance = Circle(
        goal.position,
        goal.tolerance,
        fill=False,
        edgecolor=_GOAL_COLOUR,
        linestyle="--",
        linewidth=1.0,
        label=f"goal tolerance ({goal.tolerance:g})",
        zorder=3,
    )
    ax.add_patch(out.tolerance)
    (out.goal,) = ax.plot(
        [goal.position[0]],
        [goal.position[1]],
        linestyle="none",
        marker="*",
        markersize=13,
        color=_GOAL_COLOUR,
        markeredgecolor="k",
        markeredgewidth=0.5,
        label="goal",
        zorder=5,
    )
    for i, robot in enumerate(s.robots):
        colour = _COLOURS[i % len(_COLOURS)]
        path = result.trajectory[:, i, :]
        (line,) = ax.plot(
            path[:, 0],
            path[:, 1],
            color=colour,
            linewidth=1.6,
            marker=".",
            markersize=3,
            label=f"{robot.name} path",
            zorder=4,
        )
        (start,) = ax.plot(
            [path[0, 0]],
            [path[0, 1]],
            linestyle="none",
            marker="s",
            markersize=7,
            color=colour,
            markeredgecolor="k",
            markeredgewidth=0.5,
            label=f"{robot.name} start",
            zorder=6,
        )
        (end,) = ax.plot(
            [path[-1, 0]],
            [path[-1, 1]],
            linestyle="none",
            marker="X",
            markersize=8,
            color=colour,
            markeredgecolor="k",
            markeredgewidth=0.5,
            label=f"{robot.name} end",
            zorder=6,
        )
        out.paths[robot.name] = line
        out.starts[robot.name] = start
        out.ends[robot.name] = end
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    side = "" if result.side is None else f", {result.side}"
    ax.set_title(title if title is not None else f"{s.name}: {result.method}{side}")
    if legend:
        out.legend = ax.legend(loc="best", fontsize="small", framealpha=0.9)
    return out


def _finish_distance_axes(
    ax: Axes, iterations: int, title: str, ylabel: str, legend: bool
) -> Legend | None:
    ax.set_xlabel("iteration")
    ax.set_ylabel(ylabel)
    ax.set_xlim(0, max(iterations, 1))
    ax.set_ylim(bottom=0)
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.set_title(title)
    return ax.legend(loc="best", fontsize="small") if legend else None


def plot_goal_distance(
    result: Result,
    ax: Axes | None = None,
    *,
    title: str | None = None,
    legend: bool = True,
) -> DistanceArtists:
    """Draw the leader–goal distance per iteration with the tolerance line (figure 5).

    Parameters
    ----------
    result : Result
        A simulation result.
    ax : Axes, optional
        Where to draw; a new pyplot figure if ``None``.
    title : str, optional
        Axes title; a default names the scenario.
    legend : bool, optional
        Draw a legend. Default ``True``.

    Returns
    -------
    DistanceArtists
        ``lines`` holds the leader's distance line; ``thresholds`` the tolerance line.
    """
    ax = _axes(ax)
    out = DistanceArtists(ax=ax)
    s = result.scenario
    distance = result.goal_distance
    (out.lines[s.leader.name],) = ax.plot(
        np.arange(distance.size), distance, color=_COLOURS[s.leader_index], label="leader–goal"
    )
    out.thresholds.append(
        ax.axhline(
            s.goal.tolerance,
            color=_GOAL_COLOUR,
            linestyle="--",
            linewidth=1.0,
            label=f"tolerance ({s.goal.tolerance:g})",
        )
    )
    out.legend = _finish_distance_axes(
        ax,
        result.iterations,
        title or f"{s.name}: distance between leader and goal",
        "distance",
        legend,
    )
    return out


def plot_follower_distance(
    result: Result,
    ax: Axes | None = None,
    *,
    title: str | None = None,
    legend: bool = True,
    settling_band: bool = False,
) -> DistanceArtists:
    """Draw each follower's distance to the robot it follows, with its ``l_s`` line (figure 6).

    With ``settling_band`` a dotted line also marks ``l_s + dt * k_a2``, one follower step
    above ``l_s``: the band within which apfnav counts the follower as settled (see
    :func:`apfnav.follow.settling_iteration`).

    Parameters
    ----------
    result : Result
        A simulation result with at least one follower.
    ax : Axes, optional
        Where to draw; a new pyplot figure if ``None``.
    title : str, optional
        Axes title; a default names the scenario.
    legend : bool, optional
        Draw a legend. Default ``True``.
    settling_band : bool, optional
        Also draw the upper edge of each distinct settling band. Default ``False``.

    Returns
    -------
    DistanceArtists
        ``lines`` holds one line per follower (by name); ``thresholds`` one line per
        distinct ``min_distance``; ``bands`` one line per distinct band edge, if drawn.

    Raises
    ------
    ValueError
        If the scenario has no follower.
    """
    s = result.scenario
    distances = result.leader_follower_distance
    if not distances:
        raise ValueError(f"scenario {s.name!r} has no follower")
    ax = _axes(ax)
    out = DistanceArtists(ax=ax)
    robots = {r.name: (i, r) for i, r in enumerate(s.robots)}
    seen: set[float] = set()
    seen_bands: set[float] = set()
    for name, distance in distances.items():
        i, robot = robots[name]
        (out.lines[name],) = ax.plot(
            np.arange(distance.size),
            distance,
            color=_COLOURS[i % len(_COLOURS)],
            label=f"{robot.follows}–{name}",
        )
        if robot.min_distance not in seen:
            seen.add(robot.min_distance)
            out.thresholds.append(
                ax.axhline(
                    robot.min_distance,
                    color="k",
                    linestyle="--",
                    linewidth=1.0,
                    label=f"$l_s$ = {robot.min_distance:g}",
                )
            )
        edge = robot.min_distance + s.dt * robot.k_a
        if settling_band and edge not in seen_bands:
            seen_bands.add(edge)
            out.bands.append(
                ax.axhline(
                    edge,
                    color="0.4",
                    linestyle=":",
                    linewidth=1.0,
                    label=f"$l_s$ + one step = {edge:g} (settling band)",
                )
            )
    out.legend = _finish_distance_axes(
        ax,
        result.iterations,
        title or f"{s.name}: distance between leader and follower",
        "distance",
        legend,
    )
    return out


def save_paths_figure(result: Result, path: str | Path, **kwargs: Any) -> Path:
    """Plot the paths of a result (:func:`plot_paths`) and write the figure atomically.

    Parameters
    ----------
    result : Result
        A simulation result.
    path : str or Path
        Output file; the format follows the suffix (``.png``, ``.svg``, ``.pdf``...).
    **kwargs
        Passed on to :func:`plot_paths` (``title``, ``legend``).

    Returns
    -------
    Path
        The file written.
    """
    fig = figure()
    plot_paths(result, fig.add_subplot(), **kwargs)
    return save_figure(fig, path)
