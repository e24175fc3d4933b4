"""The ``apfnav`` command line: a thin layer over the library.

Every command is reachable as ``main(argv)``, which returns the exit code instead of exiting:
0 on success (``run`` succeeds whenever the simulation ran, whatever the robots' status: the
status is in its output), 1 when ``reproduce`` finds a claim of the paper not met, 2 on bad
input: a scenario that does not load, an unknown option or value, an output file that cannot
or must not be written (checked, every one, before anything runs), a run too large for the
memory limit, a replay that differs with ``--strict``. Bad input is reported on one line of
standard error (naming the file, the field and the reason) with no traceback, and no output
file is written. A signal ends a command with ``128 + signal`` (130 Ctrl-C, 143 SIGTERM, 129
SIGHUP) and one line, its temporary files removed; 141 when the reader of the standard output
left (``| head``); 70 is an internal error (a bug), also one line.
"""

from __future__ import annotations

import contextlib
import difflib
import os
import signal
import stat
import sys
from collections import Counter
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from apfnav.io.paths import OutputPathError, check_outputs, same_file
from apfnav.io.signals import Interrupted, exit_code, exit_on_signals, signal_name

if TYPE_CHECKING:  # the layers below are imported by the commands that use them
    from apfnav.analysis.result import Result, RobotResult
    from apfnav.world.files import Document
    from apfnav.world.scenario import Scenario

__all__ = ["cli", "main", "resolve_document", "resolve_scenario"]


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
    return resolve_document(arg).scenario


def resolve_document(arg: str) -> Document:
    """As :func:`resolve_scenario`, with what a result file recorded (for the replay check).

    A built-in name always means the built-in scenario, even if a file or folder of that
    name exists (write ``./paper-1`` for the file).

    Parameters
    ----------
    arg : str
        ``paper-1``, ``paper-2`` or the path of a scenario or result file.

    Returns
    -------
    Document
        The scenario and, for a result file, its record.

    Raises
    ------
    ScenarioError
        As :func:`resolve_scenario`.
    """
    from apfnav.world.files import Document, load_document
    from apfnav.world.registry import BUILTIN, builtin
    from apfnav.world.scenario import ScenarioError

    if arg in BUILTIN:
        return Document(builtin(arg))
    if arg == "":
        raise ScenarioError("an empty scenario argument", source="''")
    path = Path(arg)
    try:
        os.stat(path)
    except FileNotFoundError:
        if not path.suffix:
            close = difflib.get_close_matches(arg, list(BUILTIN), n=1, cutoff=0.6)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise ScenarioError(
                f"no such file, and no built-in scenario of that name; {hint}"
                f"built-in: {', '.join(BUILTIN)} (see 'apfnav list')",
                source=arg,
            ) from None
    except OSError:
        pass  # load_document names the reason
    return load_document(path)


def _check_outputs(outputs: Sequence[str | None], inputs: Sequence[str] = ()) -> None:
    """Refuse, before any work is done, outputs that cannot or must not be written.

    So that a run with several outputs never writes one and then fails on the next, and
    never overwrites one of its inputs (see :func:`apfnav.io.paths.check_outputs`).
    """
    try:
        check_outputs([o for o in outputs if o is not None], inputs=inputs)
    except OutputPathError as err:
        raise InputError(str(err)) from None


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


def _warn(message: str) -> None:
    click.echo(f"apfnav: warning: {message}", err=True)


def _check_replay(arg: str, doc: Document, result: Result, strict: bool) -> None:
    """Compare a rerun result file with what it recorded (the replay contract)."""
    from apfnav.analysis.replay import differences, version_note

    if doc.recorded is None:
        return
    notes = []
    version = version_note(doc.recorded)
    if version:
        notes.append(version)
    if doc.head_only and _written_by_save(arg):
        same = _same_text(arg, result.to_json())
        if not same:
            notes.append(
                "the rerun differs from the recorded result (a large file: compared as text)"
            )
    elif not doc.head_only:
        diff = differences(doc.recorded, result)
        if diff:
            more = " and more" if len(diff) > 1 else ""
            notes.append(f"the rerun differs from the recorded result in {diff[0]}{more}")
    for note in notes:
        if strict:
            raise InputError(f"{arg}: {note} (--strict)")
        _warn(f"{arg}: {note}")


def _written_by_save(path: str) -> bool:
    # Result.to_json's layout (a batch line is one line: it is not compared as text)
    try:
        with open(path, "rb") as fh:
            return fh.read(32).startswith(b'{\n "apfnav_version": ')
    except OSError:
        return False


def _same_text(path: str, text: str) -> bool:
    data = text.encode("utf-8")
    try:
        with open(path, "rb") as fh:
            at = 0
            while chunk := fh.read(2**20):
                if data[at : at + len(chunk)] != chunk:
                    return False
                at += len(chunk)
    except OSError:
        return False
    return at == len(data)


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


def _print_version(ctx: click.Context, param: click.Parameter, value: bool) -> None:
    # the version is read only when asked for (reading the package metadata takes time)
    if not value or ctx.resilient_parsing:
        return
    from apfnav._version import __version__

    click.echo(f"apfnav, version {__version__}")
    ctx.exit()


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.option(
    "--version",
    is_flag=True,
    expose_value=False,
    is_eager=True,
    callback=_print_version,
    help="Show the version and exit.",
)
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
    type=click.Choice(["right", "left", "auto"]),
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
@click.option(
    "--strict",
    is_flag=True,
    help="Rerunning a result file: exit 2 if the rerun differs from what it recorded"
    " (otherwise a warning).",
)
def run_cmd(
    scenario: str,
    method: str | None,
    side: str | None,
    iterations: int | None,
    json_out: str | None,
    plot_out: str | None,
    stop_at_stall: bool | None,
    strict: bool,
) -> None:
    """Simulate SCENARIO and print one summary line per robot.

    SCENARIO is a TOML, YAML or JSON file, or the name of a built-in scenario (see
    'apfnav list'). The options override the scenario's own values. Each line gives the
    robot's status, the iteration it first reached its target, its least clearance to an
    obstacle (minus the safety distance) and its final distance to its target.
    """
    from apfnav.engine.memory import (
        JSON_BYTES_PER_POSITION,
        JSON_MEMORY_PER_POSITION,
        check_memory,
        human_bytes,
    )
    from apfnav.engine.simulate import resolve, run_bytes, simulate
    from apfnav.world.scenario import ScenarioError

    _check_outputs([json_out, plot_out], inputs=[scenario])
    if plot_out is not None:
        _check_figure_suffix(plot_out, "--plot")
    try:
        doc = resolve_document(scenario)
        s = resolve(
            doc.scenario,
            method=method,  # type: ignore[arg-type]
            side=side,  # type: ignore[arg-type]
            iterations=iterations,
            stop_at_stall=stop_at_stall,
        )
        if json_out is not None:
            positions = len(s.robots) * (s.iterations + 1)
            check_memory(
                run_bytes(s) + positions * JSON_MEMORY_PER_POSITION,
                f"a run of {len(s.robots)} robots x {s.iterations} iterations with --json (the"
                f" file would weigh about {human_bytes(positions * JSON_BYTES_PER_POSITION)})",
                "drop --json, or use 'apfnav batch --record every:K' or '--record metrics'",
            )
        result = simulate(s)
    except (ScenarioError, ValueError) as err:
        raise InputError(str(err)) from None
    click.echo(
        f"{s.name}: method={result.method} side={result.side or '-'}"
        f" iterations={result.iterations} status={result.status}"
    )
    for robot in result.robots:
        click.echo(_summary_line(robot))
    if s is doc.scenario:  # no override: a result file must rerun to itself
        _check_replay(scenario, doc, result, strict)
    if json_out is not None:
        _write_output(_save_json, result, json_out)
    if plot_out is not None:
        _write_output(_save_plot, result, plot_out)


@cli.command("list")
def list_cmd() -> None:
    """List the built-in scenarios: name, version and description."""
    from apfnav.world.registry import catalogue

    entries = catalogue()
    width = max(len(entry.name) for entry in entries)
    for entry in entries:
        click.echo(f"{entry.name:<{width}}  v{entry.version}  {entry.description}")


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
    from apfnav.paper.reproduce import FIGURES, output_names, reproduce

    if out_dir == "":
        raise InputError("'': an empty output folder")
    _check_outputs([str(Path(out_dir) / name) for name in output_names(fmt)])
    try:
        with _progress(len(FIGURES) + 2, "reproducing") as bar:
            table = reproduce(Path(out_dir), fmt=fmt, progress=bar.update)
    except OSError as err:
        raise InputError(
            f"{err.filename or out_dir}: cannot write: {err.strerror or err}"
        ) from None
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
    _check_outputs([out_path], inputs=[source])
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
    from apfnav.world.scenario import ScenarioError

    _check_outputs([out_path], inputs=[source])
    _check_figure_suffix(out_path, "--out")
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
    _check_outputs([out_path], inputs=list(sources))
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


@cli.command("warmup")
@click.option("--list", "show", is_flag=True, help="List every compiled function ready now.")
def warmup_cmd(show: bool) -> None:
    """Compile every kernel once (Numba caches them on disk); later commands only load.

    Run it once after installing (``make demo`` does): the first compile takes a minute or
    so, and without it the first run, batch or float32 batch would pay for it instead.
    """
    from apfnav.engine.warmup import warmup

    done = warmup()
    click.echo(
        f"apfnav warmup: {len(done.specialisations)} compiled functions ready,"
        f" {done.compiled} specialisations compiled now (the rest from the cache),"
        f" {done.seconds:.1f} s ({done.cpu_seconds:.1f} s of CPU)"
    )
    if show:
        for name, types in done.specialisations:
            click.echo(f"  {name} {types}")


def _usage_line(err: click.UsageError) -> str:
    """One line for a usage error: where, what, and where to find help."""
    command = err.ctx.command_path if err.ctx is not None else "apfnav"
    message = " ".join(err.format_message().split())
    return f"{command}: error: {message} (see '{command} --help')"


_SCENARIO_SUFFIXES = (".toml", ".yaml", ".yml", ".json")


def _is_dir(path: str) -> bool:
    try:
        return stat.S_ISDIR(os.stat(path).st_mode)
    except OSError:
        return False


def _expand_scenario_args(args: Sequence[str], output: str) -> list[str]:
    """Files and built-in names as given; a folder: its scenario files; a glob: its matches.

    An output that a rerun would pick up as a scenario (a scenario suffix in a folder given,
    or a match of a glob given) is refused, so that a batch never reads its own output.
    """
    import fnmatch
    import glob

    from apfnav.world.registry import BUILTIN

    found: list[str] = []
    out_suffix = Path(output).suffix.lower()
    for arg in args:
        if arg not in BUILTIN and _is_dir(arg):
            try:
                names = [str(p) for p in Path(arg).iterdir()]
            except OSError as err:
                raise InputError(f"{arg}: cannot list the folder: {err.strerror or err}") from None
            if out_suffix in _SCENARIO_SUFFIXES and same_file(Path(output).parent, arg):
                raise InputError(
                    f"{output}: a {out_suffix} file in the scenario folder {arg} would be read"
                    " as a scenario by the next batch; write it elsewhere or name it .jsonl"
                )
            found += sorted(p for p in names if Path(p).suffix.lower() in _SCENARIO_SUFFIXES)
        elif glob.has_magic(arg) and not os.path.lexists(arg):
            if fnmatch.fnmatch(os.path.normpath(output), os.path.normpath(arg)):
                raise InputError(
                    f"{output}: matches the scenario pattern {arg}; write it elsewhere"
                )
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
@click.option("--side", type=click.Choice(["right", "left", "auto"]), default=None)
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
    from apfnav.world.scenario import ScenarioError

    quiet = not sys.stderr.isatty()  # a progress bar only for a person watching
    names = _expand_scenario_args(scenarios, output=out_path)
    _check_outputs([out_path], inputs=names)
    try:
        parse_record(record)
        loaded = [
            resolve_scenario(arg)
            for arg in tqdm(names, desc="loading", unit="file", file=sys.stderr, disable=quiet)
        ]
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
    except (ScenarioError, ValueError) as err:
        raise InputError(str(err)) from None
    try:
        result.save_jsonl(out_path)
    except OSError as err:
        raise InputError(f"{out_path}: cannot write: {err.strerror or err}") from None
    counts = Counter(result.status(b) for b in range(len(result)))
    summary = ", ".join(f"{n} {status}" for status, n in sorted(counts.items()))
    click.echo(f"{len(result)} scenarios -> {out_path}: {summary}")


def _names(value: str | None, known: Sequence[str], what: str, hint: str) -> list[str] | None:
    # a comma-separated list of known names; an unknown one is bad input, with a hint
    if value is None:
        return None
    names = [v.strip() for v in value.split(",") if v.strip()]
    if not names:
        raise click.BadParameter(f"no {what} given", param_hint=hint)
    for name in names:
        if name not in known:
            close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
            close_hint = f"did you mean {close[0]!r}? " if close else ""
            raise click.BadParameter(
                f"no {what} {name!r}; {close_hint}{what}s: {', '.join(known)}",
                param_hint=hint,
            )
    return names


@cli.command("bench")
@click.argument("suites", nargs=-1, required=True)
@click.option(
    "--methods",
    default=None,
    metavar="M1,M2,...",
    help="Comma-separated methods (default: every registered method).",
)
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False),
    default="out/bench",
    show_default=True,
    help="Folder for SUITE.jsonl, summary.json/.csv/.md and the figures.",
)
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option(
    "--worlds",
    type=click.Path(file_okay=False),
    default=None,
    help="Folder of BARN world files for the barn suites"
    " (default: ../shared/benchmarks/barn from the repository).",
)
@click.option(
    "--limit",
    type=click.IntRange(min=1),
    default=None,
    help="Run only the first K cases of each suite.",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["png", "svg", "pdf"]),
    default="png",
    show_default=True,
    help="Format of the figures.",
)
@click.option("--html", is_flag=True, help="Also write the HTML report, OUT/report.html.")
def bench_cmd(
    suites: tuple[str, ...],
    methods: str | None,
    out_dir: str,
    seed: int,
    worlds: str | None,
    limit: int | None,
    fmt: str,
    html: bool,
) -> None:
    """Run benchmark SUITES with every method and write what they measured.

    Suites: sarog, near-sarog, gnron, clutter, traps, peers, barn, barn-team. Exits 0 when
    the runs completed, whatever the success rates.
    """
    from tqdm import tqdm

    from apfnav.bench import METHODS, SUITES, build_suite, run
    from apfnav.world.scenario import ScenarioError

    for name in suites:
        _names(name, list(SUITES), "suite", "'SUITE'")
    chosen = _names(methods, list(METHODS), "method", "'--methods'")
    outputs = [Path(out_dir) / "summary.json"] + ([Path(out_dir) / "report.html"] if html else [])
    _check_outputs([str(p) for p in outputs])
    try:  # every suite is built once here, so that a bad world file fails before any run
        total = sum(len(build_suite(s, seed=seed, worlds=worlds, limit=limit)) for s in suites)
    except ScenarioError as err:
        raise InputError(str(err)) from None
    total *= len(chosen or METHODS)
    quiet = not sys.stderr.isatty()
    with tqdm(total=total, desc="bench", unit="run", file=sys.stderr, disable=quiet) as bar:
        try:
            result = run(
                list(suites),
                methods=chosen,
                out=out_dir,
                seed=seed,
                worlds=worlds,
                limit=limit,
                progress=bar.update,
                fmt=fmt,
            )
            if html:
                from apfnav.viz.report import write_report

                result.files.append(write_report([out_dir], outputs[-1]))
        except OSError as err:
            raise InputError(f"{out_dir}: cannot write: {err.strerror or err}") from None
    for row in result.summary:
        click.echo(
            f"{row['suite']:<11} {row['method']:<22} cases={row['cases']:<4}"
            f" success={100 * row['success_rate']:5.1f}%"
            f" collided={100 * row['collision_rate']:5.1f}%"
            f" stuck={100 * row['stuck_rate']:5.1f}%"
        )
    click.echo(f"wrote {len(result.files)} files to {out_dir}")


# --------------------------------------------------------------------------------------------
# apfnav sweep: parameter sweeps into a resumable store (the work is in apfnav.sweep)
# --------------------------------------------------------------------------------------------
class _SweepGroup(click.Group):
    """``apfnav sweep SPEC ...`` is ``apfnav sweep run SPEC ...``; ``--status`` is ``status``."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        if args and args[0] == "--status":
            args = ["status", *args[1:]]
        elif args and args[0] not in self.commands and args[0] not in ("-h", "--help"):
            args = ["run", *args]
        return super().parse_args(ctx, args)


@cli.group("sweep", cls=_SweepGroup)
def sweep_cmd() -> None:
    """Parameter sweeps: apfnav sweep SPEC --out STORE, status STORE, report STORE.

    `apfnav sweep SPEC --out STORE` is `apfnav sweep run SPEC --out STORE`;
    `apfnav sweep --status STORE` is `apfnav sweep status STORE`.
    """


def _sweep_call(fn: Callable[[], Any]) -> Any:
    from apfnav.sweep import SweepError

    try:
        return fn()
    except SweepError as err:
        raise InputError(str(err)) from None


@sweep_cmd.command("run")
@click.argument("spec_path", metavar="SPEC")
@click.option("--out", "store", required=True, help="The store folder (created, or resumed).")
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=None,
    help="Run on a local Dask cluster of N worker processes.",
)
@click.option(
    "--scheduler", default=None, help="Run on the Dask cluster of this scheduler (tcp://host:port)."
)
@click.option(
    "--chunk",
    type=click.IntRange(min=1),
    default=None,
    help="Scenarios per chunk (a new store: default 16384).",
)
def sweep_run_cmd(
    spec_path: str, store: str, workers: int | None, scheduler: str | None, chunk: int | None
) -> None:
    """Run the sweep of SPEC into STORE; rerun to resume (only missing chunks run)."""
    from tqdm import tqdm

    from apfnav import sweep

    if workers is not None and scheduler is not None:
        raise InputError("--workers and --scheduler: give one of them")
    spec = _sweep_call(lambda: sweep.load_spec(spec_path))
    try:
        before = sweep.open_store(store).scenarios_done()
    except sweep.SweepError:
        before = 0  # a new store, or one that run() refuses with its own message
    bar = tqdm(
        total=spec.total,
        initial=before,
        unit="scenario",
        file=sys.stderr,
        disable=not sys.stderr.isatty(),
    )
    try:
        with bar:
            summary = _sweep_call(
                lambda: sweep.run(
                    spec,
                    store,
                    workers=workers,
                    scheduler=scheduler,
                    chunk=chunk,
                    progress=bar.update,
                )
            )
    except (KeyboardInterrupt, Interrupted) as err:
        done = sweep.open_store(store).done() if Path(store, "manifest.json").exists() else set()
        name = signal_name(err.signum) if isinstance(err, Interrupted) else "SIGINT"
        click.echo(
            f"apfnav: interrupted ({name}): {len(done)} chunks stored in {store};"
            " rerun the same command to resume",
            err=True,
        )
        raise click.exceptions.Exit(exit_code(err)) from None
    s = summary.store
    click.echo(
        f"{store}: {len(s.done())}/{s.chunks} chunks, {s.scenarios_done()}/"
        f"{s.spec.total} scenarios ({len(summary.ran)} chunks run now,"
        f" {len(summary.skipped)} already done)"
    )


@sweep_cmd.command("status")
@click.argument("store")
def sweep_status_cmd(store: str) -> None:
    """Print how much of the sweep in STORE is done (done/total)."""
    from apfnav import sweep

    s = _sweep_call(lambda: sweep.open_store(store))
    click.echo(
        f"{store}: {len(s.done())}/{s.chunks} chunks, {s.scenarios_done()}/"
        f"{s.spec.total} scenarios done (spec sha256 {s.spec.digest[:12]})"
    )


@sweep_cmd.command("report")
@click.argument("store")
@click.option(
    "--out",
    "out_dir",
    required=True,
    type=click.Path(file_okay=False),
    help="Folder for the figures and report.md.",
)
@click.option(
    "--metric",
    default="success",
    show_default=True,
    help="success (rate, Wilson 95% interval) or a column, e.g. leader.path_length.",
)
def sweep_report_cmd(store: str, out_dir: str, metric: str) -> None:
    """Draw the success rate (or a metric) over the axes of the sweep in STORE."""
    from apfnav.sweep.report import report

    written = _sweep_call(lambda: report(store, out_dir, metric=metric))
    for path in written:
        click.echo(f"wrote {path}")


def _exit_now(code: int) -> None:
    """End the process at once with ``code``.

    An interrupted compiled loop may still run in its worker thread, and the interpreter's
    clean-up would then take seconds for nothing: every output is settled by now.
    """
    with contextlib.suppress(Exception):
        sys.stdout.flush()
        sys.stderr.flush()
    os._exit(code)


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
        exit_on_signals()
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        # Not standalone, click returns (not raises) the code of an Exit raised in a command.
        code = cli.main(args=args, prog_name="apfnav", standalone_mode=False)
    except (KeyboardInterrupt, Interrupted) as e:
        name = signal_name(e.signum) if isinstance(e, Interrupted) else "SIGINT"
        click.echo(
            f"apfnav: interrupted ({name}); no output written by the interrupted step", err=True
        )
        if argv is None:  # the apfnav command: end now (its temporary files are already gone)
            _exit_now(exit_code(e))
        return exit_code(e)
    except BrokenPipeError:  # ``apfnav run ... | head``: the reader left
        with contextlib.suppress(OSError, ValueError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    except SystemExit:
        # click's own handling of a closed pipe: it quiets the streams, then exits 1
        if type(sys.stdout).__name__ == "_PacifyFlushWrapper":
            return 128 + signal.SIGPIPE
        raise
    except MemoryError:
        click.echo("apfnav: error: out of memory", err=True)
        return 2
    except OSError as e:
        where = f"{e.filename}: " if e.filename else ""
        click.echo(f"apfnav: error: {where}{e.strerror or e}", err=True)
        return 2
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
    except click.exceptions.Abort:  # click's own handling of Ctrl-C at a prompt
        click.echo("apfnav: interrupted (SIGINT)", err=True)
        return 128 + signal.SIGINT
    except Exception as e:  # a bug: still one line, never a traceback
        message = " ".join(str(e).split())[:300]
        click.echo(
            f"apfnav: internal error (a bug, please report it): {type(e).__name__}: {message}",
            err=True,
        )
        return 70
    return code if isinstance(code, int) else 0
