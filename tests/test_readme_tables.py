"""The README's `apfnav bench` tables equal what the bench gives now, suite by suite.

``benchmarks/readme_tables.py`` makes them (``python -m benchmarks.readme_tables --write``);
here each suite a table names is run with every method (the default seed) and its cells are
compared with the README's. The BARN suites (150 worlds, every method, twice over with the
follower) are the slow ones.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
FAST = ("sarog", "near-sarog", "gnron", "clutter", "traps", "peers")
SLOW = ("barn", "barn-team")


def _script() -> ModuleType:
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    return importlib.import_module("benchmarks.readme_tables")


def _parse(table: str) -> list[dict[str, str]]:
    """A Markdown table's rows as dicts of its header's names."""
    lines = [[c.strip() for c in line.strip().strip("|").split("|")] for line in table.split("\n")]
    lines = [cells for cells in lines if cells != [""]]
    head, _, *rows = lines
    return [dict(zip(head, cells, strict=True)) for cells in rows]


def _tables() -> dict[str, tuple[tuple[str, ...], str]]:
    return _script().tables_in((ROOT / "README.md").read_text("utf-8"))  # type: ignore[no-any-return]


def test_the_readme_has_both_bench_tables_and_every_suite_is_checked() -> None:
    tables = _tables()
    assert list(tables) == ["success", "summary"]
    assert tables["success"][0] == (*FAST[:5], "peers", *SLOW)
    assert tables["summary"][0] == ("sarog", "peers", "barn")
    # eleven methods in each table, one row per (suite, method)
    assert len(_parse(tables["success"][1])) == 11
    assert len(_parse(tables["summary"][1])) == 3 * 11


def test_the_table_parser_reads_a_tiny_table() -> None:
    text = "| method | a |\n|---|---:|\n| classic | 1.0 |\n"
    assert _parse(text) == [{"method": "classic", "a": "1.0"}]


@pytest.mark.parametrize("suite", [*FAST, *(pytest.param(s, marks=pytest.mark.slow) for s in SLOW)])
def test_the_readme_tables_are_what_the_bench_gives(suite: str) -> None:
    script = _script()
    rows = script.measure([suite])
    for name, (suites, table) in _tables().items():
        if suite not in suites:
            continue
        made = _parse(script.MAKERS[name](rows, [suite]))
        shown = _parse(table)
        if name == "success":
            keys = ["method", suite] + (["BARN score"] if suite == "barn" else [])
            shown_cells = [{k: r[k] for k in keys} for r in shown]
        else:
            shown_cells = [r for r in shown if r["suite"] == suite]
        assert shown_cells == made, f"README's {name} table, suite {suite}"
