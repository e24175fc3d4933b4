"""``apfnav bench``: benchmark suites with every method (the work is in apfnav.bench)."""

from __future__ import annotations

from pathlib import Path

import click

from apfnav.cli.common import (
    bad_input,
    check_outputs,
    choose_names,
    folder_option,
    format_option,
    progress,
    writing,
)

__all__ = ["bench_cmd"]


@click.command("bench")
@click.argument("suites", nargs=-1, required=True)
@click.option(
    "--methods",
    default=None,
    metavar="M1,M2,...",
    help="Comma-separated methods (default: every registered method).",
)
@folder_option(
    "out_dir",
    default="out/bench",
    help="Folder for SUITE.jsonl, summary.json/.csv/.md and the figures: new or empty"
    " (one invocation's files only; see --force).",
)
@click.option(
    "--force",
    is_flag=True,
    help="Replace the --out folder of an earlier bench whole (once the new one is complete);"
    " a folder holding other files is never touched.",
)
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option(
    "--worlds",
    type=click.Path(file_okay=False),
    default=None,
    help="Folder of BARN world files for the barn suites"
    " (default: BARN worlds 0-149, shipped in the package).",
)
@click.option(
    "--limit",
    type=click.IntRange(min=1),
    default=None,
    help="Run only the first K cases of each suite.",
)
@format_option
@click.option(
    "--html",
    is_flag=True,
    help="Also write the HTML report, OUT/report.html (needs the 'report' extra).",
)
def bench_cmd(
    suites: tuple[str, ...],
    methods: str | None,
    out_dir: str,
    seed: int,
    worlds: str | None,
    limit: int | None,
    fmt: str,
    html: bool,
    force: bool,
) -> None:
    """Run benchmark SUITES with every method and write what they measured.

    \b
    Suites: sarog, near-sarog, gnron, clutter, traps, peers, barn, barn-team.
    Methods (--methods; the same names as --method of run, batch and animate):
      the paper's:  classic, perpendicular-right, perpendicular-left
      baselines:    tangential, khatib, random-escape
      apfnav's own: auto, auto-gated, apfnav-local, apfnav-follow, apfnav-guide

    The --out folder holds one invocation's files only: it must be new or empty, or an
    earlier bench's folder given with --force (replaced whole once the new one is complete).
    Exits 0 when the runs completed, whatever the success rates.
    """
    from apfnav.bench import METHODS, SUITES, build_suite, run
    from apfnav.bench.outdir import OutputFolderError, check_folder
    from apfnav.bench.runner import check_output_folder
    from apfnav.world.scenario import ScenarioError

    for name in suites:
        choose_names(name, list(SUITES), "suite", "'SUITE'")
    suites = tuple(dict.fromkeys(suites))  # each suite and method once, in order
    chosen = choose_names(methods, list(METHODS), "method", "'--methods'")
    chosen = None if chosen is None else list(dict.fromkeys(chosen))
    if html:
        from apfnav._extras import require

        require("report", "apfnav bench --html")  # before any benchmark runs
    outputs = [Path(out_dir) / "summary.json"] + ([Path(out_dir) / "report.html"] if html else [])
    check_outputs(outputs)
    with bad_input(ScenarioError):  # an output folder among the worlds is named as such
        check_output_folder(out_dir, suites, worlds)
    with bad_input(OutputFolderError):
        check_folder(out_dir, replace=force)
    with bad_input(ScenarioError):  # every suite is built once here: a bad world fails first
        total = sum(len(build_suite(s, seed=seed, worlds=worlds, limit=limit)) for s in suites)
    total *= len(chosen or METHODS)
    with progress(total, "bench", unit="run") as bar, writing(out_dir, folder=True):
        result = run(
            list(suites),
            methods=chosen,
            out=out_dir,
            seed=seed,
            worlds=worlds,
            limit=limit,
            progress=bar.update,
            fmt=fmt,
            html=html,
            replace=force,
        )
    for row in result.summary:
        click.echo(
            f"{row['suite']:<11} {row['method']:<22} cases={row['cases']:<4}"
            f" success={100 * row['success_rate']:5.1f}%"
            f" collided={100 * row['collision_rate']:5.1f}%"
            f" stuck={100 * row['stuck_rate']:5.1f}%"
        )
    click.echo(f"wrote {len(result.files)} files to {out_dir}")
