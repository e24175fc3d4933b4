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
from apfnav.world.scenario import Scenario

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.container import BarContainer

__all__ = ["GalleryRun", "plot_run", "plot_success", "save_gallery", "save_success_figure"]

_BAR = {"paper": "#4c72b0", "baseline": "#8c8c8c", "apfnav": "#55a868"}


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
        green); all blue without it.

    Returns
    -------
    BarContainer
        The bars (heights are the success rates in percent).
    """
    names = [r["method"] for r in rows]
    rate = np.array([100 * r["success_rate"] for r in rows])
    low = rate - np.array([100 * r["success_low"] for r in rows])
    high = np.array([100 * r["success_high"] for r in rows]) - rate
    colours = [_BAR[(origins or {}).get(name, "paper")] for name in names]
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
            PatchCollection(discs, facecolor="0.55", edgecolor="0.2", alpha=0.6, linewidth=0.3)
        )
        points = np.array(
            [o.position for o in s.obstacles if o.radius + d_s == 0.0 and o.vertices is None]
        )
        if points.size:
            ax.plot(points[:, 0], points[:, 1], "o", color="0.4", markersize=4)
    g = s.goal
    ax.add_patch(Circle(g.position, g.tolerance, fill=False, edgecolor="#c44e52", linestyle="--"))
    ax.plot(*g.position, "*", color="#c44e52", markersize=10)
    lines = []
    for i in range(run.path.shape[1]):
        (line,) = ax.plot(run.path[:, i, 0], run.path[:, i, 1], linewidth=1.2)
        ax.plot(*run.path[0, i], "s", color=line.get_color(), markersize=4)
        ax.plot(*run.path[-1, i], "X", color=line.get_color(), markersize=6)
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
    n_rows = (len(runs) + columns - 1) // columns
    cols = min(columns, len(runs))
    fig = figure(figsize=(3.4 * cols, 3.4 * n_rows))
    for k, run in enumerate(runs):
        plot_run(run, fig.add_subplot(n_rows, cols, k + 1))
    return save_figure(fig, path)
