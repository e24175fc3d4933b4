"""Figures of a run: paths (figures 2–4 of the paper) and distances (figures 5 and 6).

matplotlib is imported inside the functions only, so the rest of apfnav never needs it. Every
``plot_*`` function draws on the axes it is given (a new figure if ``ax`` is ``None``),
returns the artists it drew, and never calls ``show()``. :func:`figure` makes a figure that
belongs to no pyplot state (an Agg canvas), and :func:`save_figure` writes one atomically
(both from :mod:`apfnav.viz.canvas`); the scene under the paths and the robots' colours are
:mod:`apfnav.viz.scene`'s. Every name of those two is importable from here too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from apfnav.viz.canvas import FIGURE_SUFFIXES, check_figure_path, figure, save_figure
from apfnav.viz.scene import (
    GOAL_COLOUR,
    OBSTACLE_COLOUR,
    ROBOT_COLOURS,
    SceneArtists,
    outside_legend,
    plot_scene,
    robot_colour,
    scene_axes,
    scene_marker,
)

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.legend import Legend
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    from apfnav.analysis.result import Result

__all__ = [
    "FIGURE_SUFFIXES",
    "GOAL_COLOUR",
    "OBSTACLE_COLOUR",
    "ROBOT_COLOURS",
    "DistanceArtists",
    "PathArtists",
    "SceneArtists",
    "check_figure_path",
    "figure",
    "outside_legend",
    "plot_follower_distance",
    "plot_goal_distance",
    "plot_paths",
    "plot_scene",
    "robot_colour",
    "save_figure",
    "save_paths_figure",
]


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
        safety_distance`` centred on the obstacle (a moving one: at its start), a point
        marker (``Line2D``) when that radius is 0, or a ``Polygon`` patch of a polygon's
        vertices (its safety distance is not drawn).
    tracks : dict of int to Line2D
        The track of each moving obstacle, by its index: its centre at every step.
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
    tracks: dict[int, Line2D] = field(default_factory=dict)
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


def _hline(ax: Axes, y: float, colour: str, linestyle: str, label: str) -> Line2D:
    return ax.axhline(y, color=colour, linestyle=linestyle, linewidth=1.0, label=label)


def plot_paths(
    result: Result,
    ax: Axes | None = None,
    *,
    title: str | None = None,
    legend: bool = True,
) -> PathArtists:
    """Draw every robot's path with its start and end, the obstacles and the goal (figs 2–4).

    The scene is drawn by :func:`plot_scene`; robots take the colours of
    :func:`robot_colour`. The axes have equal aspect, and the legend sits outside them
    (:func:`outside_legend`), so it never covers an obstacle or a path.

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
    ax = scene_axes(ax)
    out = PathArtists(ax=ax)
    s = result.scenario
    scene = plot_scene(ax, s, positions=result.trajectory.shape[0])
    out.obstacles, out.goal, out.tolerance = scene.obstacles, scene.goal, scene.tolerance
    out.tracks = scene.tracks
    for i, robot in enumerate(s.robots):
        colour = robot_colour(i)
        path = result.trajectory[:, i, :]
        (out.paths[robot.name],) = ax.plot(
            path[:, 0],
            path[:, 1],
            color=colour,
            linewidth=1.6,
            marker=".",
            markersize=3,
            label=f"{robot.name} path",
            zorder=4,
        )
        out.starts[robot.name] = scene_marker(ax, path[0], "s", 7, colour, f"{robot.name} start", 6)
        out.ends[robot.name] = scene_marker(ax, path[-1], "X", 8, colour, f"{robot.name} end", 6)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    side = "" if result.side is None else f", {result.side}"
    ax.set_title(title if title is not None else f"{s.name}: {result.method}{side}")
    if legend:
        out.legend = outside_legend(ax)
    return out


def _distance_axes(ax: Axes | None) -> tuple[Axes, DistanceArtists]:
    ax = scene_axes(ax)
    return ax, DistanceArtists(ax=ax)


def _distance_line(ax: Axes, distance: Any, colour: str, label: str) -> Line2D:
    (line,) = ax.plot(np.arange(len(distance)), distance, color=colour, label=label)
    return line


def _finish_distance_axes(
    out: DistanceArtists, iterations: int, title: str, legend: bool
) -> DistanceArtists:
    ax = out.ax
    ax.set_xlabel("iteration")
    ax.set_ylabel("distance")
    ax.set_xlim(0, max(iterations, 1))
    ax.set_ylim(bottom=0)
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.set_title(title)
    out.legend = ax.legend(loc="best", fontsize="small") if legend else None
    return out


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
    ax, out = _distance_axes(ax)
    s = result.scenario
    colour = robot_colour(s.leader_index)
    out.lines[s.leader.name] = _distance_line(ax, result.goal_distance, colour, "leader–goal")
    tol = s.goal.tolerance
    out.thresholds.append(_hline(ax, tol, GOAL_COLOUR, "--", f"tolerance ({tol:g})"))
    title = title or f"{s.name}: distance between leader and goal"
    return _finish_distance_axes(out, result.iterations, title, legend)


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
    :func:`apfnav.analysis.follow.settling_iteration`).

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
    ax, out = _distance_axes(ax)
    robots = {r.name: (i, r) for i, r in enumerate(s.robots)}
    drawn: set[tuple[str, float]] = set()
    for name, distance in distances.items():
        i, robot = robots[name]
        colour = robot_colour(i)
        out.lines[name] = _distance_line(ax, distance, colour, f"{robot.follows}–{name}")
        l_s = robot.min_distance
        if ("l_s", l_s) not in drawn:
            drawn.add(("l_s", l_s))
            out.thresholds.append(_hline(ax, l_s, "k", "--", f"$l_s$ = {l_s:g}"))
        edge = l_s + s.dt * robot.k_a
        if settling_band and ("band", edge) not in drawn:
            drawn.add(("band", edge))
            label = f"$l_s$ + one step = {edge:g} (settling band)"
            out.bands.append(_hline(ax, edge, "0.4", ":", label))
    title = title or f"{s.name}: distance between leader and follower"
    return _finish_distance_axes(out, result.iterations, title, legend)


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
