"""The ``apfnav`` command line: a thin layer over the library.

Every command is reachable as ``main(argv)``, which returns the exit code instead of exiting:
0 on success (``run`` succeeds whenever the simulation ran, whatever the robots' status: the
status is in its output), 1 when ``reproduce`` finds a claim of the paper not met, 2 on bad
input: a scenario that does not load, an unknown option or value, an output file that cannot
be written. Bad input is reported on one line of standard error (naming the file, the field
and the reason) with no traceback, and no output file is written.
"""

from __future__ import annotations

import difflib
import os
import signal
import sys
import threading
from collections import Counter
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import click

from apfnav._version import __version__
from apfnav.analysis.result import Result, RobotResult
from apfnav.world.registry import BUILTIN, builtin
from apfnav.world.scenario import Scenario, ScenarioError, load_scenario

__all__ = ["cli", "main", "resolve_scenario"]


class InputError(click.ClickException):
    """Bad input: printed as one line, exit code 2."""

    exit_code = 2

    def show(self, file: Any = None) -> None:
        click.echo(f"apfnav: error: {self.format_message()}", err=True)


def resolve_scenario(arg: str) -> Scenario:
    """Return the scenario named by a command-line argument: a built-in name or a file.

    Parameters
    ----------
    arg : str
        ``paper-1``, ``paper-2`` or the path of a TOML, YAML or JSON scenario file.

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ScenarioError
        If ``arg`` is neither an existing file nor a built-in name, or the file is not a
        valid scenario.

    Examples
    --------
    >>> resolve_scenario("paper-2").robot_names
    ['leader', 'follower']
    """
    path = Path(arg)
    if path.exists():
        return load_scenario(path)
    if arg in BUILTIN:
        return builtin(arg)
    if not path.suffix:
        close = difflib.get_close_matches(arg, list(BUILTIN), n=1, cutoff=0.6)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise ScenarioError(
            f"no such file, and no built-in scenario of that name; {hint}"
            f"built-in: {', '.join(BUILTIN)} (see 'apfnav list')",
            source=arg,
        )
    return load_scenario(path)


def _check_writable(path: str) -> None:
    """Refuse, before any work is done, an output path that cannot be written.

    So that a run with several outputs never writes one and then fails on the next.
    """
    folder = Path(path).parent  # a path that is itself a folder: click's dir_okay=False
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent  # missing folders are created on writing
    if not folder.is_dir():
        raise InputError(f"{path}: cannot write the file: {folder} is not a folder")
    if not os.access(folder, os.W_OK):
        raise InputError(f"{path}: cannot write the file: {folder} is not writable")


def _write_output(write: Callable[[Result, str], object], result: Result, path: str) -> None:
    """Write one output file; an unwritable path is bad input (exit 2), not a traceback."""
    try:
        write(result, path)
    except OSError as err:
        raise InputError(f"{path}: cannot write the file: {err.strerror or err}") from None
    click.echo(f"wrote {path}")


def _save_json(result: Result, path: str) -> None:
    result.save(path)


def _save_plot(result: Result, path: str) -> None:
    from apfnav.viz.plotting import save_paths_figure

    save_paths_figure(result, path)


def _summary_line(robot: RobotResult) -> str:
    reached = "-" if robot.reached_at is None else str(robot.reached_at)
    target = robot.target if robot.formation_error is None else f"{robot.target}'s offset point"
    return (
        f"{robot.name:<12} {robot.role:<9} {robot.status:<15} reached_at={reached:<5}"
        f" min_clearance={robot.min_clearance:.4g}"
        f" final_distance={robot.final_distance:.4g} (to {target})"
    )


_stop_option = click.option(
    "--stop-at-stall/--no-stop-at-stall",
    default=None,
    help="Stop a run once some robot is stalled and every robot is stalled or at rest"
    " (default: the scenario's detection.stop_at_stall, false unless set).",
)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="apfnav")
def cli() -> None:
    """Artificial-potential-field navigation with the perpendicular-force escape.

    Exit codes: 0 success, 1 a paper claim not reproduced, 2 bad input.
    """


@cli.command("run")
@click.argument("scenario")
@click.option(
    "--method",
    type=click.Choice(["classic", "perpendicular"]),
    default=None,
    help="Override the scenario's method.",
)
@click.option(
    "--side",
    type=click.Choice(["right", "left"]),
    default=None,
    help="Override the perpendicular side.",
)
@click.option(
    "--iterations",
    type=click.IntRange(min=1),
    default=None,
    help="Override the number of iterations.",
)
@click.option(
    "--json",
    "json_out",
    type=click.Path(dir_okay=False),
    default=None,
    metavar="OUT.json",
    help="Write the result as JSON to this file.",
)
@click.option(
    "--plot",
    "plot_out",
    type=click.Path(dir_okay=False),
    default=None,
    metavar="OUT.png|.svg|.pdf",
    help="Write a figure of the paths to this file (format by suffix: .png, .svg or .pdf).",
)
@_stop_option
def run_cmd(
    scenario: str,
    method: str | None,
    side: str | None,
    iterations: int | None,
    json_out: str | None,
    plot_out: str | None,
    stop_at_stall: bool | None,
) -> None:
    """Simulate SCENARIO and print one summary line per robot.

    SCENARIO is a TOML, YAML or JSON file, or the name of a built-in scenario (see
    'apfnav list'). The options override the scenario's own values. Each line gives the
    robot's status, the iteration it first reached its target, its least clearance to an
    obstacle (minus the safety distance) and its final distance to its target.
    """
    from apfnav.engine.simulate import simulate

    if plot_out:
        _check_figure_suffix(plot_out, "--plot")
    for out in (json_out, plot_out):
        if out:
            _check_writable(out)
    try:
        s = resolve_scenario(scenario)
        result = simulate(
            s,
            method=method,  # type: ignore[arg-type]
            side=side,  # type: ignore[arg-type]
            iterations=iterations,
            stop_at_stall=stop_at_stall,
        )
    except ScenarioError as err:
        raise InputError(str(err)) from None
    click.echo(
        f"{s.name}: method={result.method} side={result.side or '-'}"
        f" iterations={result.iterations} status={result.status}"
    )
    for robot in result.robots:
        click.echo(_summary_line(robot))
    if json_out:
        _write_output(_save_json, result, json_out)
    if plot_out:
        _write_output(_save_plot, result, plot_out)


@cli.command("list")
def list_cmd() -> None:
    """List the built-in scenarios: name, version and description."""
    width = max(map(len, BUILTIN))
    for name in BUILTIN:
        s = builtin(name)
        click.echo(f"{name:<{width}}  v{s.version}  {s.description}")


@cli.command("reproduce")
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False),
    default="out",
    show_default=True,
    help="Folder for the figures and the claims table.",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["png", "svg", "pdf"]),
    default="png",
    show_default=True,
    help="Format of the figures.",
)
def reproduce_cmd(out_dir: str, fmt: str) -> None:
    """Run both paper scenarios with both methods; write figures 2-6 and the claims table."""
    from apfnav.paper.reproduce import FIGURES, reproduce

    with _progress(len(FIGURES) + 2, "reproducing") as bar:
        table = reproduce(Path(out_dir), fmt=fmt, progress=bar.update)
    click.echo(table.to_markdown())
    if not table.all_passed:
        raise click.exceptions.Exit(1)


# --------------------------------------------------------------------------------------------
# Pictures: animate, field, report (thin: the work is in apfnav.viz)
# --------------------------------------------------------------------------------------------
def _check_figure_suffix(path: str, option: str) -> None:
    from apfnav.viz.plotting import check_figure_path

    try:
        check_figure_path(path)
    except ValueError as err:
        raise click.BadParameter(str(err), param_hint=f"'{option}'") from None


def _progress(total: int, desc: str) -> Any:
    """A progress bar on standard error, only when it is a terminal (never in pipes or CI)."""
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, file=sys.stderr, disable=not sys.stderr.isatty())


def _load_run(source: str, **overrides: Any) -> Result:
    """SOURCE as a run: a result JSON replayed, else a scenario simulated with overrides."""
    from apfnav.engine.simulate import simulate
    from apfnav.viz.replay import replay

    try:
        if _is_result_json(source):
            if any(v is not None for v in overrides.values()):
                raise InputError(f"{source}: a result JSON replays as recorded; drop the overrides")
            return replay(source)
        return simulate(resolve_scenario(source), **overrides)
    except ValueError as err:  # ScenarioError included
        raise InputError(str(err)) from None


def _is_result_json(source: str) -> bool:
    import json

    path = Path(source)
    if path.suffix.lower() != ".json" or not path.is_file():
        return False
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return False  # resolve_scenario reports it
    return isinstance(data, dict) and "parameters" in data


_method_option = click.option(
    "--method", type=click.Choice(["classic", "perpendicular"]), default=None
)
_side_option = click.option("--side", type=click.Choice(["right", "left"]), default=None)


@cli.command("animate")
@click.argument("source", metavar="SCENARIO|RESULT.json")
@click.option(
    "--out",
    "out_path",
    required=True,
    type=click.Path(dir_okay=False),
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
@_method_option
@_side_option
@click.option("--iterations", type=click.IntRange(min=1), default=None)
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
    from apfnav.viz.animate import MissingWriterError, check_animation_path, frame_indices

    try:
        check_animation_path(out_path)
    except ValueError as err:
        raise click.BadParameter(str(err), param_hint="'--out'") from None
    except MissingWriterError as err:
        raise InputError(str(err)) from None
    _check_writable(out_path)
    result = _load_run(source, method=method, side=side, iterations=iterations)
    frames = len(frame_indices(result.trajectory.shape[0], every))
    with _progress(frames, "animating") as bar:
        try:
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
        except OSError as err:
            raise InputError(f"{out_path}: cannot write the file: {err.strerror or err}") from None
    click.echo(f"wrote {out_path} ({frames} frames)")


@cli.command("field")
@click.argument("source", metavar="SCENARIO|RESULT.json")
@click.option(
    "--out",
    "out_path",
    required=True,
    type=click.Path(dir_okay=False),
    metavar="OUT.png|.svg|.pdf",
    help="The figure (format by suffix).",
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
    type=click.Choice(["both", "classic", "perpendicular"]),
    default="both",
    show_default=True,
    help="Which panels: both side by side, or one.",
)
@_side_option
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
    from apfnav.viz.field import save_field_figure

    _check_figure_suffix(out_path, "--out")
    _check_writable(out_path)
    scenario = _load_run(source).scenario if _is_result_json(source) else None
    try:
        scenario = scenario or resolve_scenario(source)
        if robot is not None and robot not in scenario.robot_names:
            raise click.BadParameter(
                f"no robot {robot!r} in {scenario.name}; robots: {', '.join(scenario.robot_names)}",
                param_hint="'--robot'",
            )
        methods = ("classic", "perpendicular") if method == "both" else (method,)
        save_field_figure(
            scenario,
            out_path,
            robot=robot,
            at=at,
            methods=methods,
            side=side,
            resolution=resolution,
        )
    except ScenarioError as err:
        raise InputError(str(err)) from None
    except OSError as err:
        raise InputError(f"{out_path}: cannot write the file: {err.strerror or err}") from None
    click.echo(f"wrote {out_path}")


@cli.command("report")
@click.argument("sources", nargs=-1, required=True, metavar="RESULTS...")
@click.option(
    "--out",
    "out_path",
    required=True,
    type=click.Path(dir_okay=False),
    metavar="OUT.html",
    help="The report: one self-contained HTML file.",
)
@click.option("--title", default="apfnav report", show_default=True)
@click.option("--no-animation", is_flag=True, help="Leave out a single run's animation (faster).")
def report_cmd(sources: tuple[str, ...], out_path: str, title: str, no_animation: bool) -> None:
    """Write an HTML report of result JSONs, batch JSONLs or bench output folders."""
    from apfnav.viz.report import write_report

    if Path(out_path).suffix.lower() not in (".html", ".htm"):
        raise click.BadParameter(f"{out_path!r} is not an .html file", param_hint="'--out'")
    _check_writable(out_path)
    with _progress(len(sources), "reading") as bar:
        try:
            write_report(
                sources, out_path, title=title, animation=not no_animation, progress=bar.update
            )
        except ValueError as err:  # ScenarioError included
            raise InputError(str(err)) from None
        except OSError as err:
            raise InputError(f"{out_path}: cannot write the file: {err.strerror or err}") from None
    click.echo(f"wrote {out_path}")


def _usage_line(err: click.UsageError) -> str:
    """One line for a usage error: where, what, and where to find help."""
    command = err.ctx.command_path if err.ctx is not None else "apfnav"
    message = " ".join(err.format_message().split())
    return f"{command}: error: {message} (see '{command} --help')"


def _exit_on_sigterm() -> None:
    """Turn SIGTERM into ``SystemExit`` so that an interrupted write removes its temporary file."""

    def handler(signum: int, frame: object) -> None:
        raise SystemExit(128 + signum)

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, handler)


_SCENARIO_SUFFIXES = (".toml", ".yaml", ".yml", ".json")


def _expand_scenario_args(args: Sequence[str]) -> list[str]:
    # files and built-in names as given; a folder: its scenario files; a glob: its matches
    import glob

    found: list[str] = []
    for arg in args:
        if Path(arg).is_dir():
            found += sorted(
                str(p) for p in Path(arg).iterdir() if p.suffix.lower() in _SCENARIO_SUFFIXES
            )
        elif glob.has_magic(arg) and not Path(arg).exists():
            matches = sorted(glob.glob(arg))
            if not matches:
                raise InputError(f"{arg}: no scenario file matches")
            found += matches
        else:
            found.append(arg)
    return found


@cli.command("batch")
@click.argument("scenarios", nargs=-1, required=True)
@click.option(
    "--out",
    "out_path",
    required=True,
    type=click.Path(dir_okay=False),
    help="Write one JSON line per scenario to this file.",
)
@click.option(
    "--record",
    default="metrics",
    show_default=True,
    help="What to keep per scenario: metrics, full, or every:K (every K-th position).",
)
@click.option(
    "--dtype",
    type=click.Choice(["float64", "float32"]),
    default="float64",
    show_default=True,
    help="Precision of the simulation.",
)
@click.option("--method", type=click.Choice(["classic", "perpendicular"]), default=None)
@click.option("--side", type=click.Choice(["right", "left"]), default=None)
@click.option("--iterations", type=click.IntRange(min=1), default=None)
@_stop_option
def batch_cmd(
    scenarios: tuple[str, ...],
    out_path: str,
    record: str,
    dtype: str,
    method: str | None,
    side: str | None,
    iterations: int | None,
    stop_at_stall: bool | None,
) -> None:
    """Simulate many SCENARIOS (files, globs, folders or built-in names) in parallel."""
    from tqdm import tqdm

    from apfnav.engine.batch import parse_record, simulate_batch

    quiet = not sys.stderr.isatty()  # a progress bar only for a person watching
    _check_writable(out_path)
    try:
        parse_record(record)
        names = _expand_scenario_args(scenarios)
        loaded = [
            resolve_scenario(arg)
            for arg in tqdm(names, desc="loading", unit="file", file=sys.stderr, disable=quiet)
        ]
    except (ScenarioError, ValueError) as err:
        raise InputError(str(err)) from None
    if not loaded:
        raise InputError("no scenario given (the folders hold no scenario files)")
    with tqdm(
        total=len(loaded), desc="simulating", unit="scenario", file=sys.stderr, disable=quiet
    ) as bar:
        result = simulate_batch(
            loaded,
            record=record,
            dtype=dtype,  # type: ignore[arg-type]
            method=method,  # type: ignore[arg-type]
            side=side,  # type: ignore[arg-type]
            iterations=iterations,
            stop_at_stall=stop_at_stall,
            progress=bar.update,
        )
    try:
        result.save_jsonl(out_path)
    except OSError as err:
        raise InputError(f"{out_path}: cannot write: {err.strerror or err}") from None
    counts = Counter(result.status(b) for b in range(len(result)))
    summary = ", ".join(f"{n} {status}" for status, n in sorted(counts.items()))
    click.echo(f"{len(result)} scenarios -> {out_path}: {summary}")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line and return its exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; ``sys.argv[1:]`` if ``None``.

    Returns
    -------
    int
        0 on success, 1 when a paper claim is not reproduced, 2 on bad input.

    Examples
    --------
    >>> main(["--version"])  # doctest: +ELLIPSIS
    apfnav, version ...
    0
    """
    if argv is None:
        _exit_on_sigterm()
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        # Not standalone, click returns (not raises) the code of an Exit raised in a command.
        code = cli.main(args=args, prog_name="apfnav", standalone_mode=False)
    except click.exceptions.Exit as e:
        return int(e.exit_code)
    except click.UsageError as e:
        if type(e).__name__ == "NoArgsIsHelpError":  # bare ``apfnav``: click's help, as is
            click.echo(e.format_message())
        else:
            click.echo(_usage_line(e), err=True)
        return 2
    except click.ClickException as e:
        e.show()
        return e.exit_code
    except click.exceptions.Abort:
        click.echo("apfnav: aborted", err=True)
        return 1
    return code if isinstance(code, int) else 0
