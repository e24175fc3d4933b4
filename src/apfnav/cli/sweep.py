"""``apfnav sweep``: parameter sweeps into a resumable store (the work is in apfnav.sweep)."""

from __future__ import annotations

from pathlib import Path

import click

from apfnav.cli.common import InputError, bad_input, folder_option, progress
from apfnav.io.signals import Interrupted, exit_code, signal_name

__all__ = ["sweep_cmd"]


class _SweepGroup(click.Group):
    """``apfnav sweep SPEC ...`` is ``apfnav sweep run SPEC ...``; ``--status`` is ``status``."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        if args and args[0] == "--status":
            args = ["status", *args[1:]]
        elif args and args[0] not in self.commands and args[0] not in ("-h", "--help"):
            args = ["run", *args]
        return super().parse_args(ctx, args)


@click.group("sweep", cls=_SweepGroup)
def sweep_cmd() -> None:
    """Parameter sweeps: apfnav sweep SPEC --out STORE, status STORE, report STORE.

    `apfnav sweep SPEC --out STORE` is `apfnav sweep run SPEC --out STORE`;
    `apfnav sweep --status STORE` is `apfnav sweep status STORE`. Needs the 'sweep' extra:
    pip install 'apfnav[sweep]'.
    """
    from apfnav._extras import require

    require("sweep")  # before any subcommand: exit 2 naming the extra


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
    "--scheduler",
    default=None,
    help="Run on the Dask cluster of this scheduler (tcp://host:port); an address that is not"
    " a Dask scheduler answering within 30 s is refused (exit 2).",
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
    from apfnav import sweep

    if workers is not None and scheduler is not None:
        raise InputError("--workers and --scheduler: give one of them")
    with bad_input(sweep.SweepError):
        spec = sweep.load_spec(spec_path)
    try:
        before = sweep.open_store(store).scenarios_done()
    except sweep.SweepError:
        before = 0  # a new store, or one that run() refuses with its own message
    try:
        bar = progress(spec.total, "", unit="scenario", initial=before)
        with bar, bad_input(sweep.SweepError):
            summary = sweep.run(
                spec,
                store,
                workers=workers,
                scheduler=scheduler,
                chunk=chunk,
                progress=bar.update,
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

    with bad_input(sweep.SweepError):
        s = sweep.open_store(store)
    click.echo(
        f"{store}: {len(s.done())}/{s.chunks} chunks, {s.scenarios_done()}/"
        f"{s.spec.total} scenarios done (spec sha256 {s.spec.digest[:12]})"
    )


@sweep_cmd.command("report")
@click.argument("store")
@folder_option("out_dir", help="Folder for the figures and report.md.")
@click.option(
    "--metric",
    default="success",
    show_default=True,
    help="success (rate, Wilson 95% interval) or a column, e.g. leader.path_length.",
)
def sweep_report_cmd(store: str, out_dir: str, metric: str) -> None:
    """Draw the success rate (or a metric) over the axes of the sweep in STORE."""
    from apfnav.sweep import SweepError
    from apfnav.sweep.store_figures import report

    with bad_input(SweepError):
        written = report(store, out_dir, metric=metric)
    for path in written:
        click.echo(f"wrote {path}")
