"""The replay contract: a result file reruns to itself, and says so when it does not.

``apfnav run RESULT.json`` reads only the result's ``parameters`` (the scenario) to run; a
result document may have no top-level keys besides those of
:data:`apfnav.world.model.RESULT_KEYS`. After the rerun, what the file recorded is compared with
what the rerun gives: :func:`version_note` for ``apfnav_version``, :func:`differences` for
everything else (every key of the result, the trajectories included). A single-run result
(``Result.save``) is compared in full; a batch line (it has ``dtype``) in float64 is compared
on its own fields except the kept trajectory rows, and a float32 batch line not at all (a
float64 rerun differs from it by design).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from apfnav._version import __version__
from apfnav.analysis.result import Result

__all__ = ["compared", "differences", "version_note"]

#: Per-robot fields of a batch line compared with a rerun (the others depend on the record).
_BATCH_ROBOT_KEYS = (
    "name",
    "role",
    "target",
    "status",
    "reached_at",
    "min_clearance",
    "path_length",
    "final_distance",
    "stalled_at",
    "stall_kind",
    "path_ratio",
)
_BATCH_TOP_KEYS = ("scenario", "method", "side", "dt", "status", "iterations")


def version_note(recorded: Mapping[str, Any]) -> str | None:
    """Why a rerun of this result may differ because of the version, or ``None``.

    Parameters
    ----------
    recorded : mapping
        The result document.

    Returns
    -------
    str or None
        A message naming ``apfnav_version`` when it is not this apfnav's version.
    """
    version = recorded.get("apfnav_version")
    if version == __version__:
        return None
    return (
        f"recorded by apfnav_version {str(version)[:40]!r}, this is {__version__!r}:"
        " a rerun may differ"
    )


def compared(recorded: Mapping[str, Any]) -> str | None:
    """What :func:`differences` compares of a result document, or ``None`` for nothing.

    Parameters
    ----------
    recorded : mapping
        The result document.

    Returns
    -------
    str or None
        ``"every field"`` for a single-run result, the outcome fields for a float64 batch
        line, ``None`` for a float32 batch line (not compared).

    Examples
    --------
    >>> compared({"status": "reached"}), compared({"dtype": "float32"})
    ('every field, the trajectories included', None)
    """
    if "dtype" not in recorded:
        return "every field, the trajectories included"
    if recorded["dtype"] == "float64":
        return "its status and each robot's outcome"
    return None


def _walk(a: Any, b: Any, path: str, out: list[str], limit: int) -> None:
    if len(out) >= limit:
        return
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        for key in list(a) + [k for k in b if k not in a]:
            where = f"{path}.{key}" if path else str(key)
            if key not in a or key not in b:
                out.append(where)
            else:
                _walk(a[key], b[key], where, out, limit)
        return
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        if len(a) != len(b):
            out.append(f"{path} (length {len(a)}, rerun {len(b)})")
            return
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _walk(x, y, f"{path}[{i}]", out, limit)
        return
    same = a == b and type(a) is type(b)
    if isinstance(a, float) and isinstance(b, float):
        same = a == b or (math.isnan(a) and math.isnan(b))
    if not same:
        out.append(f"{path} (recorded {_brief(a)}, rerun {_brief(b)})")


def _brief(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 30 else text[:27] + "..."


def differences(recorded: Mapping[str, Any], rerun: Result, *, limit: int = 5) -> list[str]:
    """The fields where a result file and the rerun of its parameters differ.

    Parameters
    ----------
    recorded : mapping
        The result document as read (JSON data).
    rerun : Result
        The result of running its ``parameters``.
    limit : int, optional
        Stop after this many differences.

    Returns
    -------
    list of str
        Field paths (``status``, ``robots[0].trajectory[12][1]``), each with the recorded
        and the rerun value; empty when the rerun reproduces the record. ``apfnav_version``
        is left to :func:`version_note`.
    """
    fresh = rerun.to_dict()
    fresh.pop("apfnav_version", None)
    old = {k: v for k, v in recorded.items() if k != "apfnav_version"}
    if "dtype" in old:  # a batch line
        if old["dtype"] != "float64":
            return []
        top = {k: old.get(k) for k in _BATCH_TOP_KEYS}
        new = {k: fresh.get(k) for k in _BATCH_TOP_KEYS}
        old_robots = old.get("robots")
        if isinstance(old_robots, list):
            top["robots"] = [
                {k: r.get(k) for k in _BATCH_ROBOT_KEYS} if isinstance(r, Mapping) else r
                for r in old_robots
            ]
            new["robots"] = [{k: r.get(k) for k in _BATCH_ROBOT_KEYS} for r in fresh["robots"]]
        old, fresh = top, new
    out: list[str] = []
    _walk(old, _jsonish(fresh), "", out, limit)
    return out


def _jsonish(value: Any) -> Any:
    # what the JSON of ``value`` reads back as: tuples are lists
    if isinstance(value, Mapping):
        return {k: _jsonish(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonish(v) for v in value]
    return value
