"""What a benchmark writes: one record per run, one summary row per suite and method.

A run is *stuck* when it ends ``stalled``, or ``max_iterations`` while no robot that is away
from its target made a net progress of at least :data:`PROGRESS_FRACTION` of the leader's
straight start–goal distance over the last :data:`PROGRESS_WINDOW` of its iterations (net
progress: the distance to its target at the start of that window minus the distance at the
end). On BARN (10 m, 100 s) this is less than 0.25 m closer over the last 10 s.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from apfnav.io.atomic import atomic_write_text

__all__ = [
    "PROGRESS_FRACTION",
    "PROGRESS_WINDOW",
    "SUMMARY_FIELDS",
    "markdown",
    "summarise",
    "wilson",
    "write_jsonl",
    "write_summaries",
]

#: The window of the net-progress test, as a fraction of the run's iterations.
PROGRESS_WINDOW = 0.1
#: Least net progress over that window of a robot still on its way, as a fraction of the
#: leader's straight start–goal distance.
PROGRESS_FRACTION = 0.025
#: Columns of a summary row, in order.
SUMMARY_FIELDS = (
    "suite",
    "method",
    "cases",
    "success_rate",
    "success_low",
    "success_high",
    "collision_rate",
    "stall_rate",
    "timeout_rate",
    "stuck_rate",
    "mean_path_ratio",
    "mean_time_s",
    "barn_score",
    "wall_s",
)


def wilson(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a proportion (95% by default).

    Parameters
    ----------
    successes, n : int
        Successes out of ``n`` trials.
    z : float, optional
        Normal quantile (1.96 for 95%).

    Returns
    -------
    tuple of float
        ``(low, high)``, within ``[0, 1]``; ``(0, 1)`` when ``n == 0``.

    Examples
    --------
    >>> [round(v, 4) for v in wilson(8, 10)]
    [0.4902, 0.9433]
    >>> wilson(0, 10)[0], wilson(10, 10)[1]
    (0.0, 1.0)
    """
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    centre = p + z * z / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    denom = 1 + z * z / n
    low = 0.0 if successes == 0 else max(0.0, (centre - half) / denom)
    high = 1.0 if successes == n else min(1.0, (centre + half) / denom)
    return low, high


def _mean(values: Sequence[float]) -> float | None:
    return sum(values) / len(values) if values else None


def summarise(records: Sequence[dict[str, Any]], wall_s: float) -> dict[str, Any]:
    """One summary row from the records of one suite and one method.

    Parameters
    ----------
    records : sequence of dict
        The JSONL records (all of the same suite and method, at least one).
    wall_s : float
        Wall time of those runs, seconds.

    Returns
    -------
    dict
        The row, keys :data:`SUMMARY_FIELDS`; rates over all cases, means over successes
        (``None`` without any), ``barn_score`` the mean over worlds (``None`` off BARN).

    Examples
    --------
    >>> rows = [{"suite": "s", "method": "m", "success": True, "status": "reached",
    ...          "stuck": False, "path_ratio": 1.5, "time_s": 10.0, "barn_score": None},
    ...         {"suite": "s", "method": "m", "success": False, "status": "stalled",
    ...          "stuck": True, "path_ratio": 0.5, "time_s": None, "barn_score": None}]
    >>> row = summarise(rows, 0.25)
    >>> row["success_rate"], row["stall_rate"], row["mean_path_ratio"], row["barn_score"]
    (0.5, 0.5, 1.5, None)
    """
    n = len(records)
    wins = [r for r in records if r["success"]]

    def rate(status: str) -> float:
        return float(sum(r["status"] == status for r in records) / n)

    low, high = wilson(len(wins), n)
    scores = [r["barn_score"] for r in records if r["barn_score"] is not None]
    return {
        "suite": records[0]["suite"],
        "method": records[0]["method"],
        "cases": n,
        "success_rate": len(wins) / n,
        "success_low": low,
        "success_high": high,
        "collision_rate": rate("collided"),
        "stall_rate": rate("stalled"),
        "timeout_rate": rate("max_iterations"),
        "stuck_rate": sum(bool(r["stuck"]) for r in records) / n,
        "mean_path_ratio": _mean([r["path_ratio"] for r in wins if r["path_ratio"] is not None]),
        "mean_time_s": _mean([r["time_s"] for r in wins if r["time_s"] is not None]),
        "barn_score": _mean(scores) if len(scores) == n else None,
        "wall_s": wall_s,
    }


def write_jsonl(path: Path, records: Sequence[dict[str, Any]]) -> Path:
    """Write records as JSON lines, atomically (strict JSON: no NaN).

    Parameters
    ----------
    path : Path
        The file.
    records : sequence of dict
        One line each.

    Returns
    -------
    Path
        The file written.
    """
    text = "".join(json.dumps(r, allow_nan=False) + "\n" for r in records)
    return atomic_write_text(path, text)


def _cell(value: Any, digits: int) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The summary rows as a Markdown table (rates in percent, the interval in brackets).

    Parameters
    ----------
    rows : sequence of dict
        Summary rows.

    Returns
    -------
    str
        The table, one line per row.
    """
    head = (
        "| suite | method | cases | success % [95% CI] | collided % | stalled % | timeout % |"
        " stuck % | path ratio | time s | BARN score | wall s |"
    )
    lines = [head, "|" + "---|" * 12]
    for r in rows:

        def pct(key: str, row: dict[str, Any] = r) -> str:
            return f"{100 * row[key]:.1f}"

        ci = f"{pct('success_rate')} [{pct('success_low')}, {pct('success_high')}]"
        cells = [
            r["suite"],
            r["method"],
            str(r["cases"]),
            ci,
            pct("collision_rate"),
            pct("stall_rate"),
            pct("timeout_rate"),
            pct("stuck_rate"),
            _cell(r["mean_path_ratio"], 3),
            _cell(r["mean_time_s"], 2),
            _cell(r["barn_score"], 4),
            _cell(r["wall_s"], 2),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_summaries(folder: Path, rows: Sequence[dict[str, Any]]) -> list[Path]:
    """Write ``summary.json``, ``summary.csv`` and ``summary.md`` (each atomically).

    Parameters
    ----------
    folder : Path
        The output folder.
    rows : sequence of dict
        Summary rows (:func:`summarise`).

    Returns
    -------
    list of Path
        The files written.
    """
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=SUMMARY_FIELDS, lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow({k: "" if r[k] is None else r[k] for k in SUMMARY_FIELDS})
    return [
        atomic_write_text(folder / "summary.json", json.dumps(list(rows), indent=1) + "\n"),
        atomic_write_text(folder / "summary.csv", buffer.getvalue()),
        atomic_write_text(folder / "summary.md", markdown(rows)),
    ]
