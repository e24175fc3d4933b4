"""``apfnav warmup``: every kernel compiled once, so that no later command compiles."""

from __future__ import annotations

import click

__all__ = ["warmup_cmd"]


@click.command("warmup")
@click.option("--list", "show", is_flag=True, help="List every compiled function ready now.")
def warmup_cmd(show: bool) -> None:
    """Compile every kernel once (Numba caches them on disk); later commands only load.

    Run it once after installing (``make demo`` does): the first compile takes a minute or
    so, and without it the first run, batch or float32 batch would pay for it instead.
    """
    from apfnav.engine.precompile import warmup

    done = warmup()
    click.echo(
        f"apfnav warmup: {len(done.specialisations)} compiled functions ready,"
        f" {done.compiled} specialisations compiled now (the rest from the cache),"
        f" {done.seconds:.1f} s ({done.cpu_seconds:.1f} s of CPU)"
    )
    if show:
        for name, types in done.specialisations:
            click.echo(f"  {name} {types}")
