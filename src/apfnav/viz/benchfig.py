"""Figures of a benchmark: success rate per method, and a gallery of the worst runs.

matplotlib is imported inside the functions only. The functions take plain data (summary
rows; a run's scenario and kept path), so that they need nothing above this layer.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from apfnav.viz.canvas import figure, save_figure
from apfnav.viz.scene import (
    FAMILY_COLOURS,
    family_legend,
    method_colour,
    method_family,
    robot_colour,
)
from apfnav.world.scenario import Scenario

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.container import BarContainer
    from matplotlib.figure import Figure

__all__ = [
    "GalleryRun",
    "gallery_figure",
    "plot_run",
    "plot_success",
    "save_gallery",
    "save_success_figure",
]


#: The legend's name of the discs of an obstacle's radius plus the safety distance.
_DISCS = "obstacle (radius + safety distance)"


class _Case(Protocol):
    @property
    def case(self) -> str: ...
    @property
    def scenario(self) -> Scenario: ...


class GalleryRun(Protocol):
    """What the gallery needs of a run (:class:`apfnav.bench.runner.Run` has it)."""

    @property
    def case(self) -> _Case: ...
    @property
    def method(self) -> str: ...
    @property
    def record(self) -> dict[str, Any]: ...
    @property
    def path(self) -> NDArray[np.float64]: ...


def plot_success(
    rows: Sequence[dict[str, Any]], ax: Axes, origins: Mapping[str, str] | None = None
) -> BarContainer:
    """Bars of the success rate per method, with the 95% Wilson interval as error bars.

    Parameters
    ----------
    rows : sequence of dict
        Summary rows of one suite (``method``, ``success_rate``, ``success_low``,
        ``success_high``, ``cases``).
    ax : Axes
        Where to draw.
    origins : dict, optional
        Method -> ``"paper"``, ``"baseline"`` or ``"apfnav"``: the bar's colour (blue, grey,
        green, :data:`apfnav.viz.scene.FAMILY_COLOURS`); without it, or for a method it
        leaves out, the family of the name (:func:`apfnav.viz.scene.method_family`). A
        legend names the families drawn.

    Returns
    -------
    BarContainer
        The bars (heights are the success rates in percent).
    """
    names = [r["method"] for r in rows]
    rate = np.array([100 * r["success_rate"] for r in rows])
    low = rate - np.array([100 * r["success_low"] for r in rows])
    high = np.array([100 * r["success_high"] for r in rows]) - rate
    given = origins or {}
    colours = [FAMILY_COLOURS[given[n]] if n in given else method_colour(n) for n in names]
    bars = ax.bar(names, rate, yerr=np.vstack([low, high]), capsize=4, color=colours, edgecolor="k")
    for bar, value in zip(bars, rate, strict=True):
        ax.annotate(
            f"{value:.0f}%",
            (bar.get_x() + bar.get_width() / 2, value),
            xytext=(0, 3),
            textcoords="offset points",
            ha="center",
            va="bottom",
            fontsize="small",
        )
    ax.set_ylim(0, 105)
    ax.set_ylabel("success rate, % (95% Wilson interval)")
    suite = rows[0]["suite"] if rows else ""
    cases = rows[0]["cases"] if rows else 0
    ax.set_title(f"{suite}: {cases} cases per method")
    ax.tick_params(axis="x", labelrotation=30)
    ax.grid(True, axis="y", linewidth=0.4, alpha=0.5)
    family_legend(ax, [given.get(n) or method_family(n) for n in names])
    return bars


def save_success_figure(
    rows: Sequence[dict[str, Any]], path: str | Path, origins: Mapping[str, str] | None = None
) -> Path:
    """Write the success-rate figure of one suite (PNG, atomically).

    Parameters
    ----------
    rows : sequence of dict
        Summary rows of the suite.
    path : str or Path
        Output file.
    origins : dict, optional
        Method -> origin, for the bars' colours (see :func:`plot_success`).

    Returns
    -------
    Path
        The file written.
    """
    fig = figure(figsize=(1.2 * len(rows) + 3.0, 4.2))
    plot_success(rows, fig.add_subplot(), origins)
    return save_figure(fig, path)


def plot_run(run: GalleryRun, ax: Axes) -> list[Any]:
    """One run's paths over its obstacles (discs of radius + safety distance) and goal.

    Parameters
    ----------
    run : GalleryRun
        The run.
    ax : Axes
        Where to draw.

    Returns
    -------
    list
        The path lines, one per robot.
    """
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    s = run.case.scenario
    d_s = s.forces.safety_distance
    discs = [
        Circle(tuple(o.track([0.0])[0]), max(o.radius + d_s, 1e-9))
        for o in s.obstacles
        if o.vertices is None
    ]
    if discs:
        ax.add_collection(
            PatchCollection(
                discs,
                facecolor="0.55",
                edgecolor="0.2",
                alpha=0.6,
                linewidth=0.3,
                label=_DISCS if any(d.get_radius() > 1e-9 for d in discs) else "_nolegend_",
            )
        )
        points = np.array(
            [o.position for o in s.obstacles if o.radius + d_s == 0.0 and o.vertices is None]
        )
        if points.size:
            ax.plot(points[:, 0], points[:, 1], "o", color="0.4", markersize=4, label="obstacle")
    g = s.goal
    ax.add_patch(
        Circle(
            g.position,
            g.tolerance,
            fill=False,
            edgecolor="#c44e52",
            linestyle="--",
            label="goal tolerance",
        )
    )
    ax.plot(*g.position, "*", color="#c44e52", markersize=10, label="goal")
    lines = []
    for i, robot in enumerate(s.robots[: run.path.shape[1]]):
        colour = robot_colour(i)
        (line,) = ax.plot(
            run.path[:, i, 0], run.path[:, i, 1], linewidth=1.2, color=colour, label=robot.name
        )
        ax.plot(*run.path[0, i], "s", color=colour, markersize=4, label="start")
        ax.plot(*run.path[-1, i], "X", color=colour, markersize=6, label="end")
        lines.append(line)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    r = run.record
    ax.set_title(f"{run.case.case}\n{run.method}: {r['status']}", fontsize="small")
    ax.tick_params(labelsize="x-small")
    return lines


def save_gallery(runs: Sequence[GalleryRun], path: str | Path, *, columns: int = 3) -> Path:
    """Write a gallery of runs (the worst of a suite), one panel each (PNG, atomically).

    Parameters
    ----------
    runs : sequence of GalleryRun
        At least one run.
    path : str or Path
        Output file.
    columns : int, optional
        Panels per row (default 3).

    Returns
    -------
    Path
        The file written.
    """
    return save_figure(gallery_figure(runs, columns=columns), path)


def gallery_figure(runs: Sequence[GalleryRun], *, columns: int = 3) -> Figure:
    """The gallery of runs, one panel each, and one legend for every panel (right of them).

    Parameters
    ----------
    runs : sequence of GalleryRun
        At least one run.
    columns : int, optional
        Panels per row (default 3).

    Returns
    -------
    Figure
        The figure (its legend: each robot's path, start and end, the goal and its
        tolerance, the obstacles).
    """
    n_rows = (len(runs) + columns - 1) // columns
    cols = min(columns, len(runs))
    fig = figure(figsize=(3.4 * cols + 2.2, 3.4 * n_rows))
    axes = [fig.add_subplot(n_rows, cols, k + 1) for k in range(len(runs))]
    for run, ax in zip(runs, axes, strict=True):
        plot_run(run, ax)
    entries: dict[str, Any] = {}
    for ax in axes:
        handles, labels = ax.get_legend_handles_labels()
        for handle, label in zip(handles, labels, strict=True):
            entries.setdefault(label, handle)
    fig.legend(
        list(entries.values()),
        list(entries),
        loc="outside right center",
        fontsize="small",
        frameon=False,
    )
    return fig
