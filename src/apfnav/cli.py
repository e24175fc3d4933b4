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
    return (
        f"{robot.name:<12} {robot.role:<9} {robot.status:<15} reached_at={reached:<5}"
        f" min_clearance={robot.min_clearance:.4g}"
        f" final_distance={robot.final_distance:.4g} (to {robot.target})"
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
    metavar="OUT.png",
    help="Write a figure of the paths to this PNG file.",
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

    if plot_out and Path(plot_out).suffix.lower() != ".png":
        raise click.BadParameter(f"{plot_out!r} is not a .png file", param_hint="'--plot'")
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
    for name in BUILTIN:
        s = builtin(name)
        click.echo(f"{name:<10} v{s.version}  {s.description}")


@cli.command("reproduce")
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False),
    default="out",
    show_default=True,
    help="Folder for the figures and the claims table.",
)
def reproduce_cmd(out_dir: str) -> None:
    """Run both paper scenarios with both methods; write figures 2-6 and the claims table."""
    from apfnav.paper.reproduce import reproduce

    table = reproduce(Path(out_dir))
    click.echo(table.to_markdown())
    if not table.all_passed:
        raise click.exceptions.Exit(1)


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
