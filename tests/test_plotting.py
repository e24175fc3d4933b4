"""Figures, tested through the data of their artists (not pixels)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless, before pyplot is imported anywhere

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.lines import Line2D
from matplotlib.patches import Circle

from apfnav import Result, builtin, parse_scenario, simulate
from apfnav.viz.plotting import (
    PathArtists,
    figure,
    plot_follower_distance,
    plot_goal_distance,
    plot_paths,
    save_figure,
    save_paths_figure,
)


@pytest.fixture(autouse=True)
def _close_figures() -> Iterator[None]:
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def s2() -> Result:
    return simulate(builtin("paper-2"))


@pytest.fixture(scope="module")
def discs() -> Result:
    """Obstacles with a radius, one without, and a safety distance of 0.5."""
    return simulate(
        parse_scenario(
            {
                "name": "discs",
                "iterations": 40,
                "forces": {"safety_distance": 0.5},
                "goal": {"position": [30.0, 0.0], "tolerance": 1.5},
                "robots": [{"name": "solo", "role": "leader", "start": [0.0, 0.0]}],
                "obstacles": [
                    {"position": [10.0, 1.0], "radius": 2.0},
                    {"position": [20.0, -3.0]},
                ],
            }
        )
    )


@pytest.fixture(scope="module")
def points() -> Result:
    """Point obstacles and no safety distance: drawn as markers."""
    return simulate(builtin("paper-1"), method="classic")


def test_paths_are_the_trajectories(s2: Result) -> None:
    fig = figure()
    ax = fig.add_subplot()
    art = plot_paths(s2, ax)
    assert art.ax is ax
    assert list(art.paths) == ["leader", "follower"]
    for i, name in enumerate(["leader", "follower"]):
        np.testing.assert_array_equal(art.paths[name].get_xydata(), s2.trajectory[:, i, :])
        np.testing.assert_array_equal(art.starts[name].get_xydata(), [s2.trajectory[0, i]])
        np.testing.assert_array_equal(art.ends[name].get_xydata(), [s2.trajectory[-1, i]])
    assert art.paths["leader"].get_color() != art.paths["follower"].get_color()


def test_point_obstacles_goal_and_tolerance(points: Result) -> None:
    art = plot_paths(points, figure().add_subplot())
    assert len(art.obstacles) == 3
    for artist, xy in zip(art.obstacles, [(30, 30), (50, 50), (70, 70)], strict=True):
        assert isinstance(artist, Line2D)  # radius + d_s == 0: a point marker
        np.testing.assert_array_equal(artist.get_xydata(), [xy])
    assert art.goal is not None
    np.testing.assert_array_equal(art.goal.get_xydata(), [(100.0, 100.0)])
    assert isinstance(art.tolerance, Circle)
    assert art.tolerance.center == (100.0, 100.0)
    assert art.tolerance.get_radius() == 2.0


def test_obstacle_discs_include_the_safety_distance(discs: Result) -> None:
    art = plot_paths(discs, figure().add_subplot())
    first, second = art.obstacles
    assert isinstance(first, Circle) and isinstance(second, Circle)
    assert first.center == (10.0, 1.0)
    assert first.get_radius() == 2.5  # radius 2 + d_s 0.5
    assert second.center == (20.0, -3.0)
    assert second.get_radius() == 0.5  # a point obstacle, its safety disc only
    assert art.tolerance is not None and art.tolerance.get_radius() == 1.5


def test_paths_axes_legend_and_title(s2: Result) -> None:
    art = plot_paths(s2, figure().add_subplot(), title="Fig. 4")
    ax = art.ax
    assert ax.get_aspect() == 1.0
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x", "y")
    assert ax.get_title() == "Fig. 4"
    assert art.legend is not None
    labels = [t.get_text() for t in art.legend.get_texts()]
    # one "obstacle" entry for the four obstacles
    assert labels.count("obstacle") == 1
    assert {"goal", "leader path", "follower path", "leader start", "follower start"} <= set(labels)
    assert plot_paths(s2, figure().add_subplot(), legend=False).legend is None
    default = plot_paths(s2, figure().add_subplot()).ax.get_title()
    assert default == "paper-2: perpendicular, right"


def test_goal_distance_figure(s2: Result) -> None:
    art = plot_goal_distance(s2, figure().add_subplot())
    (line,) = art.lines.values()
    np.testing.assert_array_equal(line.get_xdata(), np.arange(101))
    np.testing.assert_array_equal(line.get_ydata(), s2.goal_distance)
    (tolerance,) = art.thresholds
    np.testing.assert_array_equal(tolerance.get_ydata(), [2.0, 2.0])  # the tolerance line
    assert art.ax.get_xlabel() == "iteration"
    assert art.ax.get_xlim() == (0.0, 100.0)


def test_follower_distance_figure(s2: Result) -> None:
    art = plot_follower_distance(s2, figure().add_subplot())
    assert list(art.lines) == ["follower"]
    line = art.lines["follower"]
    np.testing.assert_array_equal(line.get_xdata(), np.arange(101))
    np.testing.assert_array_equal(line.get_ydata(), s2.leader_follower_distance["follower"])
    (l_s,) = art.thresholds
    np.testing.assert_array_equal(l_s.get_ydata(), [2.0, 2.0])  # the l_s line
    assert art.legend is not None
    assert "$l_s$ = 2" in [t.get_text() for t in art.legend.get_texts()]
    assert art.bands == []  # the settling band only on request
    banded = plot_follower_distance(s2, figure().add_subplot(), settling_band=True)
    (edge,) = banded.bands
    np.testing.assert_array_equal(edge.get_ydata(), [3.0, 3.0])  # l_s + dt * k_a2 = 2 + 1


def test_follower_distance_needs_a_follower(points: Result) -> None:
    with pytest.raises(ValueError, match="no follower"):
        plot_follower_distance(points, figure().add_subplot())


def test_ax_none_makes_a_new_pyplot_figure_and_result_plot_delegates(s2: Result) -> None:
    before = len(plt.get_fignums())
    art = plot_goal_distance(s2)
    assert len(plt.get_fignums()) == before + 1
    assert art.ax.figure is plt.gcf()
    delegated = s2.plot()
    assert isinstance(delegated, PathArtists)
    np.testing.assert_array_equal(delegated.paths["follower"].get_xydata(), s2.trajectory[:, 1, :])


def test_save_paths_figure_writes_a_png_atomically(s2: Result, tmp_path: Path) -> None:
    out = save_paths_figure(s2, tmp_path / "sub" / "paths.png")
    assert out == tmp_path / "sub" / "paths.png"
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in out.parent.iterdir()] == ["paths.png"]  # no temporary file left
    svg = save_paths_figure(s2, tmp_path / "paths.svg", title="svg")
    assert b"<svg" in svg.read_bytes()[:400]


def test_failed_save_leaves_nothing(s2: Result, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"is not a \.png, \.svg or \.pdf file"):
        save_paths_figure(s2, tmp_path / "paths.notaformat")
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(TypeError):
        save_paths_figure(s2, tmp_path / "x.png", colour="red")  # unknown keyword
    assert list(tmp_path.iterdir()) == []


def test_save_figure_of_a_pyplot_figure(s2: Result, tmp_path: Path) -> None:
    art = plot_paths(s2)
    out = save_figure(art.ax.figure, tmp_path / "p.png")
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_polygons_and_moving_obstacles_are_drawn_from_the_run() -> None:
    from matplotlib.patches import Polygon

    corridor = simulate(builtin("polygon-corridor"))
    art = plot_paths(corridor, figure().add_subplot())
    assert all(isinstance(a, Polygon) for a in art.obstacles)
    for artist, obstacle in zip(art.obstacles, corridor.scenario.obstacles, strict=True):
        assert isinstance(artist, Polygon) and obstacle.vertices is not None
        np.testing.assert_array_equal(artist.get_xy()[: len(obstacle.vertices)], obstacle.vertices)
    crossing = simulate(builtin("moving-crossing"))
    art = plot_paths(crossing, figure().add_subplot())
    assert sorted(art.tracks) == [0, 1]
    for j, line in art.tracks.items():
        np.testing.assert_array_equal(
            np.column_stack(line.get_data()), crossing.obstacle_positions[f"obstacles[{j}]"]
        )
    # each disc is drawn where it starts
    for artist, track in zip(art.obstacles, crossing.obstacle_positions.values(), strict=True):
        assert isinstance(artist, Circle)
        assert tuple(artist.center) == tuple(track[0])
