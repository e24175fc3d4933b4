"""The scene of a scenario on matplotlib axes: obstacles, goal, tracks, and the colours.

:func:`plot_scene` draws what every figure of apfnav shows under its runs (the paths, the
field, the animation); :func:`robot_colour` gives each robot its colour, the same in every
figure; :func:`method_colour` gives each method family its colour, the same in every figure
that compares methods; :func:`outside_legend` puts a legend where it hides nothing.
matplotlib is imported inside the functions that draw.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.legend import Legend
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    from apfnav.world.scenario import Scenario

__all__ = [
    "FAMILY_COLOURS",
    "FAMILY_LABELS",
    "GOAL_COLOUR",
    "OBSTACLE_COLOUR",
    "ROBOT_COLOURS",
    "SceneArtists",
    "family_legend",
    "method_colour",
    "method_family",
    "outside_legend",
    "plot_scene",
    "robot_colour",
]

#: Colour of the goal and its tolerance circle (matplotlib's green, ``C2``).
GOAL_COLOUR = "C2"
#: Colour of the obstacles (a grey).
OBSTACLE_COLOUR = "0.35"
#: Colours of the robots, in scenario order, leader first: matplotlib's default cycle without
#: the goal's green (``C2``) and the grey of ``C7``, so no robot looks like the goal or an
#: obstacle, however many robots there are.
ROBOT_COLOURS = ("C0", "C1", "C3", "C4", "C5", "C6", "C8", "C9")
#: One colour per method family, in every figure that compares methods (the bench's bars, the
#: report's): the paper's methods blue, the literature's baselines grey, apfnav's own green.
FAMILY_COLOURS = {"paper": "#4c72b0", "baseline": "#8c8c8c", "apfnav": "#55a868"}
#: How a figure's legend names each family.
FAMILY_LABELS = {"paper": "the paper", "baseline": "baselines", "apfnav": "apfnav"}
_PAPER = ("classic", "perpendicular", "perpendicular-right", "perpendicular-left")
_BASELINES = ("tangential", "khatib", "random-escape")


def method_family(method: str) -> str:
    """The family of a method, by its name or a figure's label of it.

    Parameters
    ----------
    method : str
        A method name (``"apfnav-local"``) or a label that starts with one
        (``"perpendicular (right)"``).

    Returns
    -------
    str
        ``"paper"``, ``"baseline"`` or ``"apfnav"`` (any other name: apfnav's options),
        as the ``origin`` of :data:`apfnav.bench.methods.METHODS` says for its methods.

    Examples
    --------
    >>> method_family("perpendicular (left)"), method_family("khatib"), method_family("auto")
    ('paper', 'baseline', 'apfnav')
    """
    name = method.split(" ", 1)[0]
    if name in _PAPER:
        return "paper"
    return "baseline" if name in _BASELINES else "apfnav"


def method_colour(method: str) -> str:
    """The colour of a method's family (:data:`FAMILY_COLOURS`).

    Parameters
    ----------
    method : str
        A method name or label (see :func:`method_family`).

    Returns
    -------
    str
        A hex colour.

    Examples
    --------
    >>> method_colour("classic") == FAMILY_COLOURS["paper"]
    True
    """
    return FAMILY_COLOURS[method_family(method)]


def family_legend(ax: Axes, families: Iterable[str]) -> Legend:
    """A legend of the method families drawn, one patch of its colour each.

    Parameters
    ----------
    ax : Axes
        The axes of the bars.
    families : iterable of str
        The family of each bar (keys of :data:`FAMILY_COLOURS`).

    Returns
    -------
    Legend
        Its entries in the order paper, baselines, apfnav.
    """
    from matplotlib.patches import Patch

    present = set(families)
    handles = [
        Patch(facecolor=FAMILY_COLOURS[f], edgecolor="k", label=FAMILY_LABELS[f])
        for f in FAMILY_COLOURS
        if f in present
    ]
    return ax.legend(handles=handles, loc="upper left", fontsize="small", framealpha=0.9)


def robot_colour(i: int) -> str:
    """Colour of robot ``i`` (scenario order): :data:`ROBOT_COLOURS`, cycled.

    Parameters
    ----------
    i : int
        Index of the robot in the scenario.

    Returns
    -------
    str
        A matplotlib colour, never :data:`GOAL_COLOUR` nor :data:`OBSTACLE_COLOUR`.

    Examples
    --------
    >>> robot_colour(0), robot_colour(2), robot_colour(8)
    ('C0', 'C3', 'C0')
    """
    return ROBOT_COLOURS[i % len(ROBOT_COLOURS)]


def scene_axes(ax: Axes | None) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, new = plt.subplots()
    return new


def scene_marker(
    ax: Axes, xy: Any, marker: str, size: float, colour: str, label: str, zorder: float
) -> Line2D:
    """One point marker with a thin dark edge."""
    (line,) = ax.plot(
        [xy[0]],
        [xy[1]],
        linestyle="none",
        marker=marker,
        markersize=size,
        color=colour,
        markeredgecolor="k",
        markeredgewidth=0.5,
        label=label,
        zorder=zorder,
    )
    return line


@dataclass
class SceneArtists:
    """What :func:`plot_scene` drew: the obstacles and the goal.

    Attributes
    ----------
    obstacles : list of Artist
        One per obstacle, in scenario order: a ``Circle`` of radius ``radius +
        safety_distance`` centred on the obstacle (a moving one: where it starts), a point
        marker (``Line2D``) when that radius is 0, or a ``Polygon`` patch of a polygon's
        vertices (its safety distance is not drawn).
    goal : Line2D
        The goal marker.
    tolerance : Circle
        The goal's tolerance circle.
    tracks : dict of int to Line2D
        The track of each moving obstacle, by its index: its centre at every position.
    """

    obstacles: list[Artist]
    goal: Line2D
    tolerance: Circle
    tracks: dict[int, Line2D] = field(default_factory=dict)


def plot_scene(
    ax: Axes, scenario: Scenario, *, zorder: float = 2.0, positions: int | None = None
) -> SceneArtists:
    """Draw a scenario's obstacles and its goal with the tolerance circle.

    Obstacles are discs of radius ``radius + safety_distance`` (the region a robot must not
    enter), or point markers when that radius is 0 (the paper's point obstacles); polygons
    are drawn as patches, and a moving disc where it starts, with its track dotted.

    Parameters
    ----------
    ax : Axes
        Where to draw.
    scenario : Scenario
        The scenario.
    zorder : float, optional
        Drawing order of the obstacles; the goal is drawn above the paths.
    positions : int, optional
        Positions of the run, for the moving obstacles' tracks (at times ``k·dt``); default
        ``iterations + 1``.

    Returns
    -------
    SceneArtists
        The artists drawn.
    """
    from matplotlib.patches import Circle, Polygon

    d_s = scenario.forces.safety_distance
    obstacles: list[Artist] = []
    tracks: dict[int, Line2D] = {}
    n = scenario.iterations + 1 if positions is None else positions
    times = np.arange(n, dtype=np.float64) * scenario.dt
    for j, o in enumerate(scenario.obstacles):
        label = "obstacle" if j == 0 else "_nolegend_"
        r = o.radius + d_s
        artist: Artist
        if o.vertices is not None:
            artist = Polygon(
                o.vertices,
                closed=True,
                facecolor=OBSTACLE_COLOUR,
                edgecolor="0.1",
                alpha=0.6,
                label=label,
                zorder=zorder,
            )
            ax.add_patch(artist)
            obstacles.append(artist)
            continue
        track = o.track(times[:1] if o.kind == "disc" else times)
        if o.kind == "moving":
            (tracks[j],) = ax.plot(
                track[:, 0],
                track[:, 1],
                color=OBSTACLE_COLOUR,
                linestyle=":",
                linewidth=1.2,
                label="obstacle track" if not tracks else "_nolegend_",
                zorder=zorder,
            )
        centre = (float(track[0, 0]), float(track[0, 1]))
        if r > 0.0:
            artist = Circle(
                centre,
                r,
                facecolor=OBSTACLE_COLOUR,
                edgecolor="0.1",
                alpha=0.6,
                label=label,
                zorder=zorder,
            )
            ax.add_patch(artist)
        else:
            artist = scene_marker(ax, centre, "o", 7, OBSTACLE_COLOUR, label, zorder)
        obstacles.append(artist)
    goal = scenario.goal
    tolerance = Circle(
        goal.position,
        goal.tolerance,
        fill=False,
        edgecolor=GOAL_COLOUR,
        linestyle="--",
        label=f"goal tolerance ({goal.tolerance:g})",
        zorder=3,
    )
    ax.add_patch(tolerance)
    star = scene_marker(ax, goal.position, "*", 13, GOAL_COLOUR, "goal", 5)
    return SceneArtists(obstacles=obstacles, goal=star, tolerance=tolerance, tracks=tracks)


def outside_legend(ax: Axes) -> Legend:
    """Put the legend of ``ax`` to the right of the axes, where it hides no data.

    Parameters
    ----------
    ax : Axes
        The axes, with labelled artists.

    Returns
    -------
    Legend
        The legend, anchored at the top right corner of the axes, outside them.
    """
    return ax.legend(
        loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize="small"
    )
