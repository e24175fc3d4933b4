"""The tables of a report: its rows, read from result JSONs, batch JSONLs and bench folders.

The page's data before any figure is drawn or any HTML written (no matplotlib here): the
columns of each table, its cells (what they show and the value they sort by), the records
read from the files (one clear :class:`apfnav.ScenarioError`, a ``ValueError``, naming the
file, the line and the field when one is not a record or holds a string where a metric
belongs), how bad a run is (for the worst cases), and the Wilson interval of a success rate.
:mod:`apfnav.viz.report` builds the page from these and re-exports every public name.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from apfnav.world.base import ScenarioError

__all__ = [
    "BENCH_COLUMNS",
    "CASE_COLUMNS",
    "RUN_COLUMNS",
    "Cell",
    "Report",
    "ReportFigure",
    "ReportTable",
    "check_case",
    "check_result",
    "check_summary_row",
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


def table_row(record: dict[str, Any], columns: Iterable[tuple[str, str]]) -> list[Cell]:
    return [_cell(record.get(name)) for name, _ in columns]


def new_table(tid: str, caption: str, columns: tuple[tuple[str, str], ...]) -> ReportTable:
    return ReportTable(tid, caption, [c for c, _ in columns], [k for _, k in columns])


def read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or err
        raise ScenarioError(f"cannot read: {reason}", source=str(path)) from None
    except RecursionError:
        raise ScenarioError("not JSON: nested too deeply", source=str(path)) from None
    except json.JSONDecodeError as err:
        raise ScenarioError(f"not JSON: {err.msg} (line {err.lineno})", source=str(path)) from None
    except ValueError as err:  # an integer of more digits than Python converts
        raise ScenarioError(f"not JSON: {err}", source=str(path)) from None


def read_jsonl(path: Path) -> list[dict[str, Any]]:
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or err
        raise ScenarioError(f"cannot read: {reason}", source=str(path)) from None
    out = []
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except RecursionError:
            raise ScenarioError(
                "not JSON: nested too deeply", field=f"line {n}", source=str(path)
            ) from None
        except json.JSONDecodeError as err:
            raise ScenarioError(
                f"not JSON: {err.msg}", field=f"line {n}", source=str(path)
            ) from None
        except ValueError as err:
            raise ScenarioError(f"not JSON: {err}", field=f"line {n}", source=str(path)) from None
        if not isinstance(record, dict):
            raise ScenarioError("not a JSON object", field=f"line {n}", source=str(path))
        out.append(record)
    return out


# --------------------------------------------------------------------------------------------
# What a record holds: each value the page reads is checked before it is read
# --------------------------------------------------------------------------------------------
def _where(where: str, key: str) -> str:
    return f"{where}: {key}" if where else key


def _text(
    record: dict[str, Any],
    key: str,
    source: str,
    where: str,
    *,
    required: bool = False,
    within: str = "",
) -> None:
    # ``within``: the object's own path in the record (``robots[1].``)
    value = record.get(key)
    if value is None and not required:
        return
    if not isinstance(value, str):
        got = "missing" if value is None else f"not {type(value).__name__}"
        field = _where(where, within + key)
        raise ScenarioError(f"must be text, {got}", field=field, source=source)


def _number(record: dict[str, Any], key: str, source: str, where: str, *, within: str = "") -> None:
    value = record.get(key)
    if value is None:
        return
    if isinstance(value, bool) or not isinstance(value, int | float) or not _finite(value):
        kind = type(value).__name__
        field = _where(where, within + key)
        raise ScenarioError(
            f"must be a finite number or null, not {kind}", field=field, source=source
        )


def _finite(value: int | float) -> bool:
    return isinstance(value, int) or math.isfinite(value)


def _numbers_of(columns: Iterable[tuple[str, str]]) -> tuple[str, ...]:
    return tuple(name for name, kind in columns if kind == "num")


#: What a result record's robots hold that the page reads.
_ROBOT_TEXT = ("name", "role", "status")
_ROBOT_NUMBERS = ("reached_at", "path_ratio", "min_clearance", "path_length", "final_distance")


def check_result(record: dict[str, Any], source: str, where: str = "") -> None:
    """Refuse a result record whose values the page cannot read.

    ``status`` is text and ``robots`` a non-empty list of objects; the text fields
    (``scenario``, ``method``, ``side``, a robot's ``name``, ``role`` and ``status``) are
    text or null, the metrics (``iterations``, ``dt``, a robot's ``reached_at``,
    ``path_ratio``, ``min_clearance``, ``path_length``, ``final_distance``) finite numbers or
    null, a robot's ``trajectory`` a list of ``[x, y]`` pairs, ``trajectory_stride`` a
    positive integer and ``parameters`` an object.

    Parameters
    ----------
    record : dict
        The parsed record.
    source : str
        Its file.
    where : str, optional
        Where in the file (``line 3``); empty for a whole file.

    Raises
    ------
    ScenarioError
        Naming the file, the line and the field.
    """
    robots = record.get("robots")
    if not isinstance(robots, list) or not robots or "status" not in record:
        raise ScenarioError(
            "not a result record (needs 'status' and 'robots')", field=where, source=source
        )
    _text(record, "status", source, where, required=True)
    for key in ("scenario", "method", "side"):
        _text(record, key, source, where)
    for key in ("iterations", "dt"):
        _number(record, key, source, where)
    stride = record.get("trajectory_stride", 1)
    if isinstance(stride, bool) or not isinstance(stride, int) or stride < 1:
        raise ScenarioError(
            "must be a positive integer", field=_where(where, "trajectory_stride"), source=source
        )
    if "parameters" in record and not isinstance(record["parameters"], dict):
        raise ScenarioError("must be an object", field=_where(where, "parameters"), source=source)
    for i, robot in enumerate(robots):
        at = _where(where, f"robots[{i}]")
        if not isinstance(robot, dict):
            raise ScenarioError("must be an object", field=at, source=source)
        for key in _ROBOT_TEXT:
            _text(robot, key, source, where, within=f"robots[{i}].")
        for key in _ROBOT_NUMBERS:
            _number(robot, key, source, where, within=f"robots[{i}].")
        path = robot.get("trajectory")
        if path is not None and not (
            isinstance(path, list) and path and all(_pair(p) for p in path)
        ):
            raise ScenarioError(
                "must be a non-empty list of [x, y] pairs of finite numbers",
                field=f"{at}.trajectory",
                source=source,
            )


def _pair(p: Any) -> bool:
    return (
        isinstance(p, list)
        and len(p) == 2
        and all(isinstance(v, int | float) and not isinstance(v, bool) and _finite(v) for v in p)
    )


def check_case(record: dict[str, Any], source: str, where: str) -> None:
    """Refuse a benchmark record (a line of ``SUITE.jsonl``) whose values the page cannot read.

    ``suite`` and ``case`` are text; ``method``, ``status`` and ``stall_kind`` text or
    null; the numeric columns of :data:`CASE_COLUMNS` finite numbers or null.

    Parameters
    ----------
    record : dict
        The parsed record.
    source : str
        Its file.
    where : str
        Its line (``line 3``).

    Raises
    ------
    ScenarioError
        Naming the file, the line and the field.
    """
    for key in ("suite", "case"):
        _text(record, key, source, where, required=True)
    for key in ("method", "status", "stall_kind"):
        _text(record, key, source, where)
    for key in _numbers_of(CASE_COLUMNS):
        _number(record, key, source, where)


def check_summary_row(row: Any, source: str, where: str) -> None:
    """Refuse a row of a benchmark's ``summary.json`` that the page cannot read.

    ``suite`` and ``method`` are text, the numeric columns of :data:`BENCH_COLUMNS` finite
    numbers or null.

    Parameters
    ----------
    row : Any
        The parsed row.
    source : str
        The ``summary.json``.
    where : str
        Its index (``[3]``).

    Raises
    ------
    ScenarioError
        Naming the file, the row and the field.
    """
    if not isinstance(row, dict) or "suite" not in row or "method" not in row:
        raise ScenarioError("a row needs 'suite' and 'method'", field=where, source=source)
    for key in ("suite", "method"):
        _text(row, key, source, where, required=True)
    for key in _numbers_of(BENCH_COLUMNS):
        _number(row, key, source, where)


def run_row(record: dict[str, Any], source: str, where: str) -> dict[str, Any]:
    """The table row of a result record (leader's reached_at and path_ratio)."""
    robots = record.get("robots")
    if not isinstance(robots, list) or not robots or "status" not in record:
        raise ScenarioError("not a result record (needs 'status' and 'robots')", source=where)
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


def badness(row: dict[str, Any]) -> tuple[int, float]:
    """Sort key of a run or case row, worst first: its status, then its least clearance."""
    clearance = row.get("min_clearance")
    return (
        _SEVERITY.get(str(row.get("status")), len(_SEVERITY)),
        math.inf if clearance is None else float(clearance),
    )


def method_label(record: dict[str, Any]) -> str:
    side = record.get("side")
    return str(record.get("method")) + ("" if side in (None, "") else f" ({side})")
