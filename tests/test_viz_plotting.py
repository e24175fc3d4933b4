"""Figures: formats by suffix, robot colours apart from the goal's and the obstacles', legend
outside the data (issue 11, item 3). Tested through artists and file headers, not pixels."""

from __future__ import annotations

import itertools
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import pytest
from matplotlib.colors import to_rgba

from apfnav import builtin, parse_scenario, simulate
from apfnav.cli import main
from apfnav.viz.plotting import (
    GOAL_COLOUR,
    OBSTACLE_COLOUR,
    figure,
    plot_paths,
    robot_colour,
    save_figure,
)

#: The PythonRobotics APF example scene (issue 8): its legend used to sit on the obstacles.
PYTHONROBOTICS = {
    "name": "pythonrobotics",
    "iterations": 60,
    "goal": {"position": [30.0, 30.0]},
    "robots": [{"name": "robot", "role": "leader", "start": [0.0, 10.0]}],
    "obstacles": [
        {"position": [15.0, 25.0]},
        {"position": [5.0, 15.0]},
        {"position": [20.0, 26.0]},
        {"position": [25.0, 25.0]},
    ],
}


def _team(n: int) -> dict[str, object]:
    robots = [{"name": "r0", "role": "leader", "start": [0.0, 0.0]}]
    robots += [
        {
            "name": f"r{i}",
            "role": "follower",
            "follows": f"r{i - 1}",
            "start": [-3.0 * i, 0.0],
            "min_distance": 2.0,
        }
        for i in range(1, n)
    ]
    return {"name": "team", "iterations": 20, "goal": {"position": [30.0, 5.0]}, "robots": robots}


def test_no_robot_takes_the_goal_or_obstacle_colour() -> None:
    result = simulate(parse_scenario(_team(10)))
    fig = figure()
    art = plot_paths(result, fig.add_subplot())
    reserved = {to_rgba(GOAL_COLOUR), to_rgba(OBSTACLE_COLOUR)}
    colours = [to_rgba(line.get_color()) for line in art.paths.values()]
    assert len(colours) == 10
    assert not reserved & set(colours)
    assert to_rgba(art.goal.get_color()) == to_rgba(GOAL_COLOUR)  # type: ignore[union-attr]
    # neighbours in the team never share a colour (the cycle has 8)
    assert all(a != b for a, b in itertools.pairwise(colours))
    assert robot_colour(2) != GOAL_COLOUR  # the third robot, drawn green before


def test_legend_sits_outside_the_axes() -> None:
    result = simulate(parse_scenario(PYTHONROBOTICS), method="classic")
    fig = figure()
    ax = fig.add_subplot()
    art = plot_paths(result, ax)
    fig.canvas.draw()
    assert art.legend is not None
    legend_box = art.legend.get_window_extent()
    axes_box = ax.get_window_extent()
    assert legend_box.x0 >= axes_box.x1  # entirely right of the axes: it covers no data
    assert fig.bbox.contains(legend_box.x1 - 1, legend_box.y0 + 1)  # and inside the figure


@pytest.mark.parametrize(("suffix", "check"), [(".png", b"\x89PNG"), (".pdf", b"%PDF")])
def test_figures_by_suffix(tmp_path: Path, suffix: str, check: bytes) -> None:
    fig = figure()
    fig.add_subplot().plot([0, 1], [0, 1])
    out = save_figure(fig, tmp_path / f"f{suffix.upper()}")
    assert out.read_bytes().startswith(check)
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_svg_is_valid_xml(tmp_path: Path) -> None:
    fig = figure()
    fig.add_subplot().plot([0, 1], [0, 1])
    root = ET.parse(save_figure(fig, tmp_path / "f.svg")).getroot()
    assert root.tag == "{http://www.w3.org/2000/svg}svg"


def test_other_suffixes_are_refused_and_nothing_is_written(tmp_path: Path) -> None:
    fig = figure()
    with pytest.raises(ValueError, match=r"not a \.png, \.svg or \.pdf file"):
        save_figure(fig, tmp_path / "f.jpg")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("suffix", [".svg", ".pdf", ".png"])
def test_run_plot_writes_each_format(tmp_path: Path, suffix: str) -> None:
    out = tmp_path / f"paths{suffix}"
    assert main(["run", "paper-1", "--plot", str(out)]) == 0
    head = out.read_bytes()[:200]
    assert {".svg": b"<svg", ".pdf": b"%PDF", ".png": b"\x89PNG"}[suffix] in head


def test_reproduce_writes_vector_figures(tmp_path: Path) -> None:
    assert main(["reproduce", "--out", str(tmp_path), "--format", "svg"]) == 0
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["claims.csv", "claims.md", *(f"fig{i}.svg" for i in range(2, 7))]
    for i in range(2, 7):
        assert ET.parse(tmp_path / f"fig{i}.svg").getroot().tag.endswith("svg")


# --- a scenario name is text, never mathtext: every figure that titles it draws it as is ---

#: Names that are not valid mathtext (each used to stop the figure with a parse error).
NOT_MATH = ["cost $x^_$ run", r"a \frac b $\nosuch$", "$$", r"two $\$ signs$ and \\"]


def _titles(fig: Any) -> list[Any]:
    from matplotlib.text import Text

    return [t for t in fig.findobj(Text) if t.get_text()]


def _assert_drawn_plain(fig: Any, name: str, tmp_path: Path) -> None:
    for suffix in (".png", ".svg"):
        save_figure(fig, tmp_path / f"f{suffix}")
    # every title naming it draws it as it is (other texts: no crash, valid mathtext kept)
    titles = [ax.title for ax in fig.axes] + ([fig._suptitle] if fig._suptitle else [])
    shown = [t for t in titles if name in t.get_text()]
    assert shown, "the name is in no title of the figure"
    assert all(not t.get_parse_math() for t in shown)


def _named(name: str) -> Any:
    from apfnav import builtin

    return builtin("paper-2").with_overrides(name=name, iterations=20)


@pytest.mark.parametrize("name", NOT_MATH)
def test_a_name_that_is_not_mathtext_is_plain_in_the_paths_and_distance_figures(
    name: str, tmp_path: Path
) -> None:
    from apfnav.viz.plotting import plot_follower_distance, plot_goal_distance

    result = simulate(_named(name))
    for draw in (plot_paths, plot_goal_distance, plot_follower_distance):
        fig = figure()
        draw(result, fig.add_subplot())
        _assert_drawn_plain(fig, name, tmp_path)
    # the library's own mathtext is still mathtext
    fig = figure()
    plot_follower_distance(result, fig.add_subplot())
    save_figure(fig, tmp_path / "l.png")
    assert any(t.get_text().startswith("$l_s$") and t.get_parse_math() for t in _titles(fig))


@pytest.mark.parametrize("name", NOT_MATH)
def test_a_name_that_is_not_mathtext_is_plain_in_the_field_and_the_animation(
    name: str, tmp_path: Path
) -> None:
    from PIL import Image

    from apfnav.viz.animate import animation, save_animation
    from apfnav.viz.field import plot_field

    scenario = _named(name)
    _assert_drawn_plain(plot_field(scenario, resolution=21).figure, name, tmp_path)
    result = simulate(scenario)
    _assert_drawn_plain(animation(result, dpi=30.0).figure, name, tmp_path)
    with Image.open(save_animation(result, tmp_path / "a.gif", every=10, dpi=30.0)) as gif:
        assert gif.n_frames == 3


@pytest.mark.parametrize("name", NOT_MATH)
def test_a_name_that_is_not_mathtext_is_plain_in_the_bench_and_report_figures(
    name: str, tmp_path: Path
) -> None:
    from apfnav.bench.runner import Run
    from apfnav.viz import benchfig
    from apfnav.viz.report import build_report

    result = simulate(_named(name))
    rows = [
        {
            "suite": name,
            "method": name,
            "cases": 4,
            "success_rate": 0.5,
            "success_low": 0.1,
            "success_high": 0.9,
        }
    ]
    fig = figure()
    benchfig.plot_success(rows, fig.add_subplot())
    _assert_drawn_plain(fig, name, tmp_path)
    from apfnav.bench.cases import Case

    case = Case(name, name, 0, result.scenario, None)
    record = {"status": result.status, "final_distance": 1.0, "collided": False}
    run = Run(case, name, record, result.trajectory)
    fig = figure()
    benchfig.plot_run(run, fig.add_subplot())
    _assert_drawn_plain(fig, name, tmp_path)
    # the report's success and worst-path figures, from a batch of two named runs
    lines = tmp_path / "b.jsonl"
    lines.write_text(
        result.to_json().replace("\n", "") + "\n" + result.to_json().replace("\n", "") + "\n"
    )
    report = build_report([lines])
    assert {f.id for f in report.figures} == {"run-success", "worst-paths"}


def test_one_colour_per_method_family_in_the_bench_and_report_bars() -> None:
    from matplotlib.colors import to_hex

    from apfnav.bench.methods import METHODS
    from apfnav.viz import benchfig
    from apfnav.viz.report import _success_figure
    from apfnav.viz.scene import FAMILY_COLOURS, method_family

    # the family of every registered method is its origin, by name and by label
    for name, method in METHODS.items():
        assert method_family(name) == method.origin, name
    assert method_family("perpendicular (left)") == "paper"
    names = ["classic", "khatib", "apfnav-local", "perpendicular-right"]
    expected = [FAMILY_COLOURS[METHODS[n].origin] for n in names]
    rows = [
        {"suite": "s", "method": n, "cases": 2, "success_rate": 0.5}
        | {"success_low": 0.1, "success_high": 0.9}
        for n in names
    ]
    fig = figure()
    bars = benchfig.plot_success(rows, ax := fig.add_subplot())
    assert [to_hex(b.get_facecolor()) for b in bars] == expected
    legend = ax.get_legend()
    assert [t.get_text() for t in legend.get_texts()] == ["the paper", "baselines", "apfnav"]
    report = _success_figure({"s": {n: (1, 2) for n in names}}, "runs")
    drawn = [p for p in report.axes[0].patches if p.get_height() > 0]
    assert [to_hex(p.get_facecolor()) for p in drawn] == expected
    assert report.axes[0].get_legend() is not None


def test_the_gallery_has_one_legend_for_its_panels() -> None:
    from apfnav.bench.cases import Case
    from apfnav.bench.runner import Run
    from apfnav.viz import benchfig

    result = simulate(builtin("paper-2"))
    case = Case("peers", "paper-2", 0, result.scenario, None)
    record = {"status": result.status, "final_distance": 1.0, "collided": False}
    runs = [Run(case, m, record, result.trajectory) for m in ("classic", "auto")]
    fig = benchfig.gallery_figure(runs)
    assert len(fig.legends) == 1
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert sorted(labels) == sorted(
        ["leader", "follower", "start", "end", "goal tolerance", "goal", "obstacle"]
    )
    # each robot's path has its colour in every panel, as in every other figure
    for ax in fig.axes:
        paths = [line for line in ax.get_lines() if line.get_label() in ("leader", "follower")]
        assert [line.get_color() for line in paths] == ["C0", "C1"]
    wide = result.scenario.model_copy(
        update={
            "obstacles": [o.model_copy(update={"radius": 1.0}) for o in result.scenario.obstacles]
        }
    )
    disc_run = Run(Case("peers", "wide", 0, wide, None), "classic", record, result.trajectory)
    labels = [t.get_text() for t in benchfig.gallery_figure([disc_run]).legends[0].get_texts()]
    assert "obstacle (radius + safety distance)" in labels and "obstacle" not in labels
