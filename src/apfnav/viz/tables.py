"""The tables of a report: its rows, read from result JSONs, batch JSONLs and bench folders.

The page's data before any figure is drawn or any HTML written (no matplotlib here): the
columns of each table, its cells (what they show and the value they sort by), the records
read from the files (one clear ``ValueError`` naming the file and line when one is not a
record), how bad a run is (for the worst cases), and the Wilson interval of a success rate.
:mod:`apfnav.viz.report` builds the page from these and re-exports every public name.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    pass

__all__ = [
    "BENCH_COLUMNS",
    "CASE_COLUMNS",
    "RUN_COLUMNS",
    "Cell",
    "Report",
    "ReportFigure",
    "ReportTable",
    "wilson",
]

#: Columns of the table of runs (result JSON and batch JSONL), and their kinds.
RUN_COLUMNS = (
    ("source", "text"),
    ("scenario", "text"),
    ("method", "text"),
    ("side", "text"),
    ("status", "text"),
    ("iterations", "num"),
    ("reached_at", "num"),
    ("path_ratio", "num"),
    ("min_clearance", "num"),
)
#: Columns of the benchmark summary (``summary.json`` of ``apfnav bench``).
BENCH_COLUMNS = (
    ("suite", "text"),
    ("method", "text"),
    ("cases", "num"),
    ("success_rate", "num"),
    ("collision_rate", "num"),
    ("stall_rate", "num"),
    ("timeout_rate", "num"),
    ("stuck_rate", "num"),
    ("mean_path_ratio", "num"),
    ("mean_time_s", "num"),
    ("barn_score", "num"),
    ("wall_s", "num"),
)
#: Columns of the worst benchmark cases (rows of ``SUITE.jsonl``).
CASE_COLUMNS = (
    ("suite", "text"),
    ("case", "text"),
    ("method", "text"),
    ("seed", "num"),
    ("status", "text"),
    ("stall_kind", "text"),
    ("reached_at", "num"),
    ("path_ratio", "num"),
    ("min_clearance", "num"),
)
#: How bad an end status is, worst first (the order of the worst-case lists).
_SEVERITY = {"collided": 0, "stalled": 1, "max_iterations": 2, "reached": 3}


@dataclass(frozen=True)
class Cell:
    """One table cell: what it shows, and the value it sorts by (``""`` for none)."""

    text: str
    value: str


@dataclass
class ReportTable:
    """A sortable table of the report."""

    id: str
    caption: str
    columns: list[str]
    kinds: list[str]
    rows: list[list[Cell]] = field(default_factory=list)
    note: str = ""


@dataclass
class ReportFigure:
    """A figure of the report, inlined as a ``data:`` URI."""

    id: str
    title: str
    uri: str
    caption: str = ""


@dataclass
class Report:
    """Everything the page shows, before rendering."""

    title: str
    sources: list[str] = field(default_factory=list)
    tables: list[ReportTable] = field(default_factory=list)
    figures: list[ReportFigure] = field(default_factory=list)


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a success rate (95% for ``z = 1.96``).

    Parameters
    ----------
    successes, n : int
        Successes out of ``n`` trials.
    z : float, optional
        Normal quantile.

    Returns
    -------
    tuple of float
        ``(low, high)``; ``(0, 1)`` when ``n == 0``.

    Examples
    --------
    >>> [round(v, 4) for v in wilson(8, 10)]
    [0.4902, 0.9433]
    """
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def _cell(value: Any) -> Cell:
    if value is None:
        return Cell("", "")
    if isinstance(value, bool):
        return Cell(str(value).lower(), str(int(value)))
    if isinstance(value, float):
        return Cell(f"{value:.4g}", repr(value))
    return Cell(str(value), str(value))


def _row(record: dict[str, Any], columns: Iterable[tuple[str, str]]) -> list[Cell]:
    return [_cell(record.get(name)) for name, _ in columns]


def _table(tid: str, caption: str, columns: tuple[tuple[str, str], ...]) -> ReportTable:
    return ReportTable(tid, caption, [c for c, _ in columns], [k for _, k in columns])


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: cannot read: {getattr(err, 'strerror', None) or err}") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not JSON: {err.msg} (line {err.lineno})") from None


def _read_jsonl(path: Path) -> list[dict[str, Any]]:
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: cannot read: {getattr(err, 'strerror', None) or err}") from None
    out = []
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as err:
            raise ValueError(f"{path}: line {n}: not JSON: {err.msg}") from None
        if not isinstance(record, dict):
            raise ValueError(f"{path}: line {n}: not a JSON object")
        out.append(record)
    return out


def _run_row(record: dict[str, Any], source: str, where: str) -> dict[str, Any]:
    """The table row of a result record (leader's reached_at and path_ratio)."""
    robots = record.get("robots")
    if not isinstance(robots, list) or not robots or "status" not in record:
        raise ValueError(f"{where}: not a result record (needs 'status' and 'robots')")
    leader = next((r for r in robots if r.get("role") == "leader"), robots[0])
    clearances = [r["min_clearance"] for r in robots if r.get("min_clearance") is not None]
    return {
        "source": source,
        "scenario": record.get("scenario"),
        "method": record.get("method"),
        "side": record.get("side"),
        "status": record.get("status"),
        "iterations": record.get("iterations"),
        "reached_at": leader.get("reached_at"),
        "path_ratio": leader.get("path_ratio"),
        "min_clearance": min(clearances) if clearances else None,
    }


def _badness(row: dict[str, Any]) -> tuple[int, float]:
    """Sort key of a run or case row, worst first: its status, then its least clearance."""
    clearance = row.get("min_clearance")
    return (
        _SEVERITY.get(str(row.get("status")), len(_SEVERITY)),
        math.inf if clearance is None else float(clearance),
    )


def _method_label(record: dict[str, Any]) -> str:
    side = record.get("side")
    return str(record.get("method")) + ("" if side in (None, "") else f" ({side})")
