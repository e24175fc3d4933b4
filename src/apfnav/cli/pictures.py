"""``apfnav animate``, ``field`` and ``report``: pictures of runs (the work is in apfnav.viz)."""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from apfnav.cli.common import (
    InputError,
    bad_input,
    check_outputs,
    output_option,
    override_options,
    progress,
    simulating,
    writing,
)
from apfnav.cli.scenarios import check_scenario_args, resolve_scenario

if TYPE_CHECKING:
    from apfnav.analysis.result import Result

#: The named methods that ``apfnav field`` draws (:data:`apfnav.viz.field.FIELD_METHODS`;
#: written here so that the options are parsed without loading the plotting code).
FIELD_METHODS = (
    "classic",
    "perpendicular-right",
    "perpendicular-left",
    "tangential",
    "khatib",
    "auto",
    "auto-gated",
)

__all__ = ["animate_cmd", "field_cmd", "report_cmd"]


def _load_run(source: str, **overrides: Any) -> Result:
    """SOURCE as a run: a result JSON replayed, else a scenario simulated with overrides."""
    from apfnav.engine.simulate import simulate
    from apfnav.viz.replay import replay

    with bad_input():  # ScenarioError included
        if _is_result_json(source):
            if any(v is not None for v in overrides.values()):
                raise InputError(f"{source}: a result JSON replays as recorded; drop the overrides")
            return replay(source)
        scenario = resolve_scenario(source)
    with simulating():  # an engine's error other than a refusal of the input is a bug
        return simulate(scenario, **overrides)


def _is_result_json(source: str) -> bool:
    import json

    from apfnav.world.model import MAX_DOCUMENT_BYTES

    path = Path(source)
    try:
        info = os.stat(path)
    except OSError:
        return False  # resolve_scenario reports it
    if path.suffix.lower() != ".json" or not stat.S_ISREG(info.st_mode):
        return False
    if info.st_size > MAX_DOCUMENT_BYTES:
        return False  # too large to read whole: its parameters are run (apfnav.world.files)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return False  # resolve_scenario reports it
    return isinstance(data, dict) and "parameters" in data


@click.command("animate")
@click.argument("source", metavar="SCENARIO|RESULT.json")
@output_option(
    "out_path",
    "animation",
    metavar="OUT.gif|.mp4",
    help="The animation (.gif with pillow; .mp4 needs ffmpeg).",
)
@click.option("--fps", type=click.IntRange(1, 100), default=10, show_default=True)
@click.option(
    "--every",
    type=click.IntRange(min=1),
    default=1,
    show_default=True,
    help="One frame per EVERY iterations (the last position is always shown).",
)
@click.option(
    "--trail", type=click.IntRange(min=1), default=None, help="Trail length (default: all)."
)
@click.option("--field", is_flag=True, help="Draw the classic potential as a background.")
@click.option("--forces", is_flag=True, help="Draw each robot's force (as dt * F).")
@click.option(
    "--dpi", type=click.IntRange(20, 400), default=80, show_default=True, help="Frame resolution."
)
@override_options()
def animate_cmd(
    source: str,
    out_path: str,
    fps: int,
    every: int,
    trail: int | None,
    field: bool,
    forces: bool,
    dpi: int,
    method: str | None,
    side: str | None,
    iterations: int | None,
) -> None:
    """Animate a run of SCENARIO (or replay RESULT.json): robots, trails, goal, counter."""
    check_scenario_args([source])  # before the engine is imported
    check_outputs([out_path], inputs=[source])
    from apfnav.viz.animate import frame_indices

    result = _load_run(source, method=method, side=side, iterations=iterations)
    frames = len(frame_indices(result.trajectory.shape[0], every))
    with progress(frames, "animating") as bar, writing(out_path):
        result.animate(
            out_path,
            fps=fps,
            every=every,
            trail=trail,
            field=field,
            forces=forces,
            dpi=float(dpi),
            progress=bar.update,
        )
    click.echo(f"wrote {out_path} ({frames} frames)")


@click.command("field")
@click.argument("source", metavar="SCENARIO|RESULT.json")
@output_option(
    "out_path", "figure", metavar="OUT.png|.svg|.pdf", help="The figure (format by suffix)."
)
@click.option("--robot", default=None, help="Whose field (default: the leader).")
@click.option(
    "--at",
    type=click.IntRange(min=0),
    default=0,
    show_default=True,
    help="Iteration of the other robots' positions.",
)
@click.option(
    "--method",
    type=click.Choice(["both", "perpendicular", *FIELD_METHODS]),
    metavar="METHOD",
    default="both",
    show_default=True,
    help="Which panels: both (classic and perpendicular side by side), or one: classic,"
    " perpendicular (the scenario's side, or --side) or one of apfnav bench's methods whose"
    " force depends on the position alone: " + ", ".join(FIELD_METHODS[1:]) + ".",
)
@click.option(
    "--side",
    type=click.Choice(["right", "left", "auto"]),
    default=None,
    help="Side of the perpendicular panel (default: the scenario's).",
)
@click.option("--resolution", type=click.IntRange(11, 1001), default=121, show_default=True)
def field_cmd(
    source: str,
    out_path: str,
    robot: str | None,
    at: int,
    method: str,
    side: str | None,
    resolution: int,
) -> None:
    """Draw the potential and the force field of SCENARIO, classic and perpendicular."""
    check_scenario_args([source])  # before the engine is imported
    check_outputs([out_path], inputs=[source])
    from apfnav.viz.field import save_field_figure
    from apfnav.world.scenario import ScenarioError

    scenario = _load_run(source).scenario if _is_result_json(source) else None
    with bad_input(ScenarioError), writing(out_path):
        scenario = scenario or resolve_scenario(source)
        if robot is not None and robot not in scenario.robot_names:
            raise click.BadParameter(
                f"no robot {robot!r} in {scenario.name}; robots: {', '.join(scenario.robot_names)}",
                param_hint="'--robot'",
            )
        methods = ("classic", "perpendicular") if method == "both" else (method,)
        if side is not None and method not in ("both", "perpendicular"):
            raise click.BadParameter(
                f"the method {method!r} sets its own side; give --side with perpendicular or both",
                param_hint="'--side'",
            )
        save_field_figure(
            scenario,
            out_path,
            robot=robot,
            at=at,
            methods=methods,
            side=side,
            resolution=resolution,
        )
    click.echo(f"wrote {out_path}")


@click.command("report")
@click.argument("sources", nargs=-1, required=True, metavar="RESULTS...")
@output_option(
    "out_path", "html", metavar="OUT.html", help="The report: one self-contained HTML file."
)
@click.option("--title", default="apfnav report", show_default=True)
@click.option("--no-animation", is_flag=True, help="Leave out a single run's animation (faster).")
def report_cmd(sources: tuple[str, ...], out_path: str, title: str, no_animation: bool) -> None:
    """Write an HTML report of result JSONs, batch JSONLs or bench output folders."""
    from apfnav._extras import require

    require("report")  # the 'report' extra (Jinja2), before anything is read
    from apfnav.viz.report import write_report
    from apfnav.world.scenario import ScenarioError

    check_outputs([out_path], inputs=list(sources))
    with progress(len(sources), "reading") as bar, bad_input(ScenarioError), writing(out_path):
        write_report(
            sources, out_path, title=title, animation=not no_animation, progress=bar.update
        )
    click.echo(f"wrote {out_path}")
