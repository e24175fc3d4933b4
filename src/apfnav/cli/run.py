"""``apfnav run``, ``apfnav batch`` and ``apfnav list``: simulations and the scenarios they run.

``run`` simulates one scenario (and checks that a result file reruns to what it recorded);
``batch`` many, from files, globs, folders or built-in names; ``list`` names the built-in
scenarios.
"""

from __future__ import annotations

import os
import stat
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import click

from apfnav.cli.common import (
    InputError,
    bad_input,
    check_outputs,
    internal_error,
    output_option,
    override_options,
    progress,
    simulating,
    stop_option,
    warn,
    writing,
)
from apfnav.cli.scenarios import check_scenario_args, resolve_document, resolve_scenario
from apfnav.io.paths import same_file

if TYPE_CHECKING:
    from apfnav.analysis.result import Result, RobotResult
    from apfnav.world.files import Document
    from apfnav.world.scenario import Scenario

__all__ = ["batch_cmd", "list_cmd", "run_cmd"]


@click.command("run")
@click.argument("scenario")
@override_options()
@output_option(
    "json_out",
    name="--json",
    required=False,
    metavar="OUT.json",
    help="Write the result as JSON to this file.",
)
@output_option(
    "plot_out",
    "figure",
    name="--plot",
    required=False,
    metavar="OUT.png|.svg|.pdf",
    help="Write a figure of the paths to this file (format by suffix: .png, .svg or .pdf).",
)
@stop_option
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
    check_scenario_args([scenario])  # before the engine is imported: no compiler for a typo
    check_outputs([json_out, plot_out], inputs=[scenario])
    from apfnav.engine.memory import (
        JSON_BYTES_PER_POSITION,
        JSON_MEMORY_PER_POSITION,
        check_memory,
        human_bytes,
    )
    from apfnav.engine.simulate import resolve, run_bytes, simulate

    with bad_input():  # ScenarioError included
        doc = resolve_document(scenario)
        s = resolve(
            doc.scenario,
            method=method,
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
    with simulating():  # an engine's error other than a refusal of the input is a bug
        result = simulate(s)
    click.echo(
        f"{s.name}: method={result.method} side={result.side or '-'}"
        f" iterations={result.iterations} status={result.status}"
    )
    for robot in result.robots:
        click.echo(_summary_line(robot))
    if s is doc.scenario:  # no override: a result file must rerun to itself
        _check_replay(scenario, doc, result, strict)
    if json_out is not None:
        with writing(json_out):
            result.save(json_out)
        click.echo(f"wrote {json_out}")
    if plot_out is not None:
        from apfnav.viz.plotting import save_paths_figure

        with writing(plot_out):
            save_paths_figure(result, plot_out)
        click.echo(f"wrote {plot_out}")


def _summary_line(robot: RobotResult) -> str:
    reached = "-" if robot.reached_at is None else str(robot.reached_at)
    target = robot.target if robot.formation_error is None else f"{robot.target}'s offset point"
    return (
        f"{robot.name:<12} {robot.role:<9} {robot.status:<15} reached_at={reached:<5}"
        f" min_clearance={robot.min_clearance:.4g}"
        f" final_distance={robot.final_distance:.4g} (to {target})"
    )


def _check_replay(arg: str, doc: Document, result: Result, strict: bool) -> None:
    """Compare a rerun result file with what it recorded (the replay contract)."""
    from apfnav.analysis.replay_contract import compared, differences, version_note

    if doc.recorded is None:
        return
    notes = []
    scope = compared(doc.recorded)
    version = version_note(doc.recorded)
    if version:
        notes.append(version)
    if doc.head_only and _written_by_save(arg):
        same = _same_text(arg, result.to_json())
        if not same:
            notes.append(
                "the rerun differs from the recorded result (a large file: compared as text)"
            )
        scope = "the whole file, as text"
    elif doc.head_only:
        scope = None  # a large batch line: not compared
    else:
        diff = differences(doc.recorded, result)
        if diff:
            more = " and more" if len(diff) > 1 else ""
            notes.append(f"the rerun differs from the recorded result in {diff[0]}{more}")
    for note in notes:
        if strict:
            raise InputError(f"{arg}: {note} (--strict)")
        warn(f"{arg}: {note}")
    if not notes and scope is not None:
        click.echo(f"replay: the rerun matches the recorded result ({scope})")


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


@click.command("list")
def list_cmd() -> None:
    """List the built-in scenarios: name, version and description."""
    from apfnav.world.registry import catalogue

    entries = catalogue()
    width = max(len(entry.name) for entry in entries)
    for entry in entries:
        click.echo(f"{entry.name:<{width}}  v{entry.version}  {entry.description}")


@click.command("batch")
@click.argument("scenarios", nargs=-1, required=True)
@output_option("out_path", help="Write one JSON line per scenario to this file.")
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
@override_options()
@stop_option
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
    """Simulate many SCENARIOS (files, globs, folders or built-in names) in parallel.

    A scenario that fails in the engine (a bug) does not stop the others: their records are
    written, each failed one is named on a line of standard error, and the exit code is 1
    (70 when every scenario failed, and nothing is written).
    """
    names = _expand_scenario_args(scenarios, output=out_path)
    check_scenario_args(names)  # before the engine is imported
    check_outputs([out_path], inputs=names)
    from apfnav.engine.batch import parse_record, simulate_batch
    from apfnav.engine.simulate import resolve

    with bad_input():  # ScenarioError included
        parse_record(record)
        with progress(len(names), "loading", unit="file") as bar:
            loaded = []
            for arg in names:
                loaded.append(resolve_scenario(arg))
                bar.update()
        if not loaded:
            raise InputError("no scenario given (the folders hold no scenario files)")
        runs = [
            resolve(
                s,
                method=method,
                side=side,  # type: ignore[arg-type]
                iterations=iterations,
                stop_at_stall=stop_at_stall,
            )
            for s in loaded
        ]
    good, failed = _prepare(names, runs)
    if not good:
        for line in failed:
            click.echo(f"apfnav: error: {line}", err=True)
        raise click.exceptions.Exit(70)
    with simulating(), progress(len(good), "simulating", unit="scenario") as bar:
        result = simulate_batch(
            good,
            record=record,
            dtype=dtype,  # type: ignore[arg-type]
            progress=bar.update,
        )
    with writing(out_path):
        result.save_jsonl(out_path)
    counts = Counter(result.status(b) for b in range(len(result)))
    summary = ", ".join(f"{n} {status}" for status, n in sorted(counts.items()))
    click.echo(f"{len(result)} scenarios -> {out_path}: {summary}")
    if failed:
        for line in failed:
            click.echo(f"apfnav: error: {line}", err=True)
        click.echo(f"apfnav: {len(failed)} of {len(runs)} scenarios failed (not written)", err=True)
        raise click.exceptions.Exit(1)


def _prepare(names: Sequence[str], runs: Sequence[Scenario]) -> tuple[list[Scenario], list[str]]:
    """Build every scenario's compiled tables (its route too), one scenario at a time.

    Returns the scenarios that built, in order, and one line per scenario that did not,
    naming it: an error there is the engine's (the scenario loaded), so a bug.
    """
    from apfnav.engine.scenario_tables import to_arrays

    good: list[Scenario] = []
    failed: list[str] = []
    for name, s in zip(names, runs, strict=True):
        try:
            to_arrays(s)  # kept with the scenario: the batch reads the same tables
        except Exception as err:  # a bug in one scenario's tables: the others still run
            failed.append(f"{name}: {internal_error(err)}")
        else:
            good.append(s)
    return good, failed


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
