"""The README's tables of `apfnav bench` numbers, made from the runs themselves.

Two tables of the README come from ``apfnav bench`` with the default seed: the success rate
per suite and method (section "Methods beyond the paper", *Measured*) and the summary of
``apfnav bench sarog peers barn`` (section "Benchmarks", *Measured*). Each sits under a
``<!-- bench-table: NAME SUITE ... -->`` comment naming its suites; this script runs those
suites with every method, prints the tables, and with ``--write`` puts them into the README
in place of the old ones. ``tests/test_readme_tables.py`` checks that the README's tables
equal what it prints, suite by suite, so no stale number can land.

Run: ``python -m benchmarks.readme_tables [--write] [README.md]`` (every suite: several
minutes on two cores, BARN's 150 worlds twice over most of it).
"""

from __future__ import annotations

import re
import sys
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from apfnav.bench import run
from apfnav.bench.records import markdown

README = Path(__file__).resolve().parents[1] / "README.md"
#: ``<!-- bench-table: NAME SUITE ... -->``, then the table (its lines start with ``|``).
MARKER = re.compile(r"^<!-- bench-table: (?P<name>\S+) (?P<suites>[^>]*?) -->\n", re.MULTILINE)

Rows = Sequence[Mapping[str, Any]]


def tables_in(text: str) -> dict[str, tuple[tuple[str, ...], str]]:
    """The bench tables of a README text: name -> (its suites, the table's text).

    Parameters
    ----------
    text : str
        The README.

    Returns
    -------
    dict
        One entry per ``bench-table`` marker, in order.
    """
    found = {}
    for m in MARKER.finditer(text):
        rest = text[m.end() :].split("\n")
        table = []
        for line in rest:
            if not line.startswith("|"):
                break
            table.append(line)
        found[m["name"]] = (tuple(m["suites"].split()), "\n".join(table) + "\n")
    return found


def success_table(rows: Rows, suites: Sequence[str]) -> str:
    """Success rate (%) per method (rows) and suite (columns), and BARN's score.

    Parameters
    ----------
    rows : sequence of dict
        Summary rows of :func:`apfnav.bench.run` over at least ``suites``.
    suites : sequence of str
        The columns, in order; the score column is ``barn``'s when it is among them.

    Returns
    -------
    str
        The Markdown table.
    """
    cell = {(r["suite"], r["method"]): r for r in rows}
    methods = list(dict.fromkeys(r["method"] for r in rows))
    score = "barn" in suites
    head = ["method", *suites] + (["BARN score"] if score else [])
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    for method in methods:
        cells = [method] + [f"{100 * cell[s, method]['success_rate']:.1f}" for s in suites]
        if score:
            cells.append(f"{cell['barn', method]['barn_score']:.3f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def summary_table(rows: Rows, suites: Sequence[str]) -> str:
    """The bench's own ``summary.md`` of ``suites``, without its wall-time column.

    Parameters
    ----------
    rows : sequence of dict
        Summary rows of :func:`apfnav.bench.run` over at least ``suites``.
    suites : sequence of str
        The suites kept, in the order of ``rows``.

    Returns
    -------
    str
        The Markdown table (the wall times differ from one machine and run to the next).
    """
    kept = [r for r in rows if r["suite"] in suites]
    lines = [line.rsplit("|", 2)[0] + "|" for line in markdown(kept).splitlines()]
    return "\n".join(lines) + "\n"


#: How each table is made from the summary rows.
MAKERS = {"success": success_table, "summary": summary_table}


def measure(suites: Iterable[str]) -> list[dict[str, Any]]:
    """Summary rows of every method on ``suites`` (default seed), suite by suite.

    Parameters
    ----------
    suites : iterable of str
        Suite names of :data:`apfnav.bench.suites.SUITES`.

    Returns
    -------
    list of dict
        The rows of :func:`apfnav.bench.run`, suites in the order given.
    """
    rows: list[dict[str, Any]] = []
    for suite in suites:
        rows += run([suite]).summary
    return rows


def rewrite(text: str, rows: Rows) -> str:
    """The README text with each bench table replaced by the one made from ``rows``.

    Parameters
    ----------
    text : str
        The README.
    rows : sequence of dict
        Summary rows covering every suite the tables name.

    Returns
    -------
    str
        The new text.
    """
    for name, (suites, old) in tables_in(text).items():
        text = text.replace(old, MAKERS[name](rows, suites), 1)
    return text


def main(argv: Sequence[str]) -> int:
    """Print the README's bench tables (``--write``: put them into the README)."""
    path = Path(next((a for a in argv if not a.startswith("--")), README))
    text = path.read_text("utf-8")
    found = tables_in(text)
    suites = dict.fromkeys(s for names, _ in found.values() for s in names)
    rows = measure(suites)
    for name, (names, _) in found.items():
        print(f"<!-- bench-table: {name} {' '.join(names)} -->")
        print(MAKERS[name](rows, names))
    if "--write" in argv:
        path.write_text(rewrite(text, rows), "utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
