"""Reproduce the paper: run both scenarios with both methods, draw figures 2–6, check claims.

:func:`reproduce` runs the built-in scenarios ``paper-1`` and ``paper-2`` with the classic APF
and with the perpendicular force to the right, writes ``fig2.png`` … ``fig6.png`` and a claims
table (``claims.md``, ``claims.csv``) into a folder, and returns the table: one row per claim
of the paper (section 3 of apfnav's interpretation), with the value measured and PASS or FAIL.

One departure from the paper is built in, and stated in the table. The paper says the
leader–follower distance "is unchanged at 2 units after more than 70 iterations". With the laws
as written the distance cannot stay at or below ``l_s`` for good: once the follower is closer
than ``l_s`` its attraction is off (eq 5) while the obstacles keep pushing it, so it chatters
around ``l_s`` with an amplitude of up to one follower step (in ``paper-2`` between about 1.5
and 2.6 after iteration 73). apfnav counts the follower as settled from the first iteration at
which the distance is at most ``l_s`` and after which it stays within one follower step
(``dt * k_a2``) of ``l_s`` or below it (:func:`apfnav.analysis.follow.settling_iteration`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from apfnav.analysis.result import Result
from apfnav.engine.simulate import simulate
from apfnav.io.atomic import atomic_write_text
from apfnav.paper.claims import RUNS, Claim, ClaimTable, evaluate_claims
from apfnav.world.registry import builtin

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

__all__ = [
    "FIGURES",
    "RUNS",
    "Claim",
    "ClaimTable",
    "evaluate_claims",
    "output_names",
    "paper_runs",
    "reproduce",
]

#: Files written by :func:`reproduce`, figures first.
FIGURES = ("fig2.png", "fig3.png", "fig4.png", "fig5.png", "fig6.png")


def output_names(fmt: str = "png") -> tuple[str, ...]:
    """Every file :func:`reproduce` writes with figures in ``fmt``, figures first.

    Parameters
    ----------
    fmt : {"png", "svg", "pdf"}, optional
        Format of the figures.

    Returns
    -------
    tuple of str
        File names, relative to the output folder.

    Examples
    --------
    >>> output_names("svg")[0], output_names()[-1]
    ('fig2.svg', 'claims.csv')
    """
    return (*(str(Path(n).with_suffix(f".{fmt}")) for n in FIGURES), "claims.md", "claims.csv")


def paper_runs() -> dict[str, Result]:
    """Run every entry of :data:`apfnav.paper.claims.RUNS`.

    Returns
    -------
    dict of str to Result
        The results, by key of :data:`RUNS`.
    """
    return {
        key: simulate(builtin(name), method=method, side="right")
        for key, (name, method) in RUNS.items()
    }


def _figures(runs: Mapping[str, Result]) -> dict[str, Callable[[Axes], object]]:
    from apfnav.viz import plotting

    def paths(key: str, caption: str) -> Callable[[Axes], object]:
        r = runs[key]
        label = f"{r.scenario.name}, {r.method}" + ("" if r.side is None else f" ({r.side})")
        return lambda ax: plotting.plot_paths(r, ax, title=f"{caption}\n{label}")

    s2 = runs["paper-2/right"]
    sub = "\npaper-2, perpendicular (right)"
    return {
        "fig2.png": paths("paper-1/classic", "Fig. 2: APF unable to escape from local minima"),
        "fig3.png": paths("paper-1/right", "Fig. 3: modified APF escapes the local minima"),
        "fig4.png": paths("paper-2/right", "Fig. 4: modified APF for the leader–follower system"),
        "fig5.png": lambda ax: plotting.plot_goal_distance(
            s2, ax, title="Fig. 5: distance between leader and goal" + sub
        ),
        "fig6.png": lambda ax: plotting.plot_follower_distance(
            s2, ax, title="Fig. 6: distance between leader and follower" + sub, settling_band=True
        ),
    }


def reproduce(
    out_dir: Path, *, fmt: str = "png", progress: Callable[[int], object] | None = None
) -> ClaimTable:
    """Reproduce the paper into ``out_dir``: figures 2–6 and the claims table.

    Runs ``paper-1`` and ``paper-2`` with the classic APF and with the perpendicular force to
    the right, writes ``fig2.png`` (scenario 1, classic), ``fig3.png`` (scenario 1,
    perpendicular), ``fig4.png`` (scenario 2, both robots' paths), ``fig5.png`` (leader–goal
    distance), ``fig6.png`` (leader–follower distance), ``claims.md`` and ``claims.csv``,
    each atomically. The settling of the follower departs from the paper's wording (see the
    module docstring and the claim ``S2-right-distance-settles``).

    Parameters
    ----------
    out_dir : Path
        Output folder (created if needed).
    fmt : {"png", "svg", "pdf"}, optional
        Format of the figures (``fig2.svg`` ... with ``"svg"``). Default ``"png"``.
    progress : callable, optional
        Called with 1 after each file is written (for a progress bar).

    Returns
    -------
    ClaimTable
        The claims with their measured values; ``all_passed`` tells whether the
        reproduction succeeded.
    """
    from apfnav.viz import plotting

    out = Path(out_dir)
    runs = paper_runs()
    for name, draw in _figures(runs).items():
        fig = plotting.figure(figsize=(6.4, 5.4) if name in FIGURES[:3] else (6.4, 4.0))
        draw(fig.add_subplot())
        plotting.save_figure(fig, out / Path(name).with_suffix(f".{fmt}"))
        if progress is not None:
            progress(1)
    table = evaluate_claims(runs)
    atomic_write_text(out / "claims.md", table.to_markdown())
    atomic_write_text(out / "claims.csv", table.to_csv())
    if progress is not None:
        progress(2)
    return table
