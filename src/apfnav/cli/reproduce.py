"""``apfnav reproduce``: the paper's figures and its claims table (the work is in apfnav.paper)."""

from __future__ import annotations

from pathlib import Path

import click

from apfnav.cli.common import (
    check_outputs,
    folder_option,
    format_option,
    progress,
    writing,
)

__all__ = ["reproduce_cmd"]


@click.command("reproduce")
@folder_option("out_dir", default="out", help="Folder for the figures and the claims table.")
@format_option
def reproduce_cmd(out_dir: str, fmt: str) -> None:
    """Run both paper scenarios with both methods; write figures 2-6 and the claims table."""
    from apfnav.paper.reproduction import FIGURES, output_names, reproduce

    check_outputs([Path(out_dir) / name for name in output_names(fmt)])
    with writing(out_dir, folder=True), progress(len(FIGURES) + 2, "reproducing") as bar:
        table = reproduce(Path(out_dir), fmt=fmt, progress=bar.update)
    click.echo(table.to_markdown())
    if not table.all_passed:
        raise click.exceptions.Exit(1)
