"""The rows of a chunk: generate its scenarios, run them with ``simulate_batch``, tabulate.

:func:`compute` is what a Dask worker runs: a pure function of the spec's canonical JSON and
the chunk's scenario range. Nothing large is shipped to the worker, and the rows are the
same wherever and in whatever chunks they are computed.
"""

from __future__ import annotations

import functools
import hashlib
from typing import Any

import numpy as np
from numpy.typing import NDArray

from apfnav.analysis.result import STATUSES, run_status_codes, status_codes
from apfnav.engine.batch import parse_record, simulate_batch
from apfnav.physics.schema import METRIC_NAMES
from apfnav.sweep.design import design
from apfnav.sweep.spec import Spec, parse_spec
from apfnav.sweep.store import encode

__all__ = ["INTEGER_METRICS", "compute", "table"]

#: Metrics stored as integers (``-1``: never / none, as in the metrics table).
INTEGER_METRICS = frozenset(
    {
        "reached_at",
        "at_target",
        "first_violation",
        "violated_obstacle",
        "stalled_at",
        "n_violations",
        "stall_kind",
        "oscillation_period",
    }
)


@functools.lru_cache(maxsize=8)
def _spec(canonical: str) -> Spec:
    import json

    return parse_spec(json.loads(canonical), source="<sweep spec>")


def compute(canonical: str, lo: int, hi: int, threads: int | None = None) -> bytes:
    """Rows of scenarios ``lo .. hi - 1`` of the sweep whose canonical JSON is ``canonical``.

    Encoded as a Parquet file where they are computed (on a worker: in parallel), so the
    client only writes bytes.

    Parameters
    ----------
    canonical : str
        :meth:`Spec.canonical_json` of the sweep.
    lo, hi : int
        Scenario range.
    threads : int, optional
        Numba threads for the batch (results do not depend on it).

    Returns
    -------
    bytes
        The Parquet file of one row per scenario, in index order (:func:`table`), its
        metadata naming the sweep's SHA-256 and the range.
    """
    digest = hashlib.sha256(canonical.encode("utf-8")).hexdigest()
    return encode(table(_spec(canonical), lo, hi, threads=threads), digest, lo, hi)


def table(spec: Spec, lo: int, hi: int, *, threads: int | None = None) -> Any:
    """Rows of scenarios ``lo .. hi - 1`` of ``spec`` (see :func:`compute`).

    Parameters
    ----------
    spec : Spec
        The sweep.
    lo, hi : int
        Scenario range.
    threads : int, optional
        Numba threads.

    Returns
    -------
    pyarrow.Table
        The rows.
    """
    import pyarrow as pa

    d = design(spec, lo, hi)
    n = hi - lo
    names = spec.robot_names
    n_r = len(names)
    present = np.zeros((n, n_r), dtype=bool)  # which robots each scenario has
    rows, cols = np.nonzero(d.slots >= 0)
    present[rows, d.slots[rows, cols]] = True
    batch = d.batch()
    table = np.full((n, n_r, len(METRIC_NAMES)), np.nan)
    iterations = np.full(n, -1, dtype=np.int64)
    codes = np.full((n, n_r), -1, dtype=np.int8)
    run = np.full(n, len(STATUSES), dtype=np.int8)  # "invalid" until run
    mode = parse_record(spec.record)[0]
    kept: list[list[Any]] = [[None] * n for _ in names]
    if batch is not None:
        result = simulate_batch(batch, record=spec.record, threads=threads)
        ok = np.flatnonzero(d.valid)
        slots = d.slots[ok]
        # the batch's robot rows, scenario by scenario: (row, column slot) of each
        where = np.nonzero(slots >= 0)
        at = (ok[where[0]], slots[where])
        table[at] = result.metrics
        iterations[ok] = result.iterations_run
        codes[at] = status_codes(result.metrics)
        # an absent robot counts as "max_iterations", which never decides a run's status
        mine = np.where(present[ok], codes[ok], np.int8(STATUSES.index("max_iterations")))
        run[ok] = run_status_codes(mine, d.leader[ok])
        if mode != 2:
            for b, row in enumerate(ok.tolist()):
                traj = result.trajectory(b)
                for j, r in enumerate(slots[b][slots[b] >= 0].tolist()):
                    kept[r][row] = np.asarray(traj[:, j, :], dtype=np.float64).reshape(-1)
    labels = np.asarray([*STATUSES, "invalid"], dtype=object)
    missing = ~(d.valid[:, None] & present)
    columns: dict[str, Any] = {
        "index": pa.array(d.index),
        "point": pa.array(d.index // len(spec.methods)),
        "method": pa.array(np.asarray(spec.methods, dtype=object)[d.method], pa.string()),
        "side": pa.array(d.side.tolist(), pa.string()),
    }
    for key, values in d.columns.items():
        columns[key] = pa.array(values.tolist() if values.dtype == object else values)
    columns["status"] = pa.array(labels[run], pa.string())
    columns["iterations_run"] = pa.array(iterations, mask=~d.valid)
    for r, name in enumerate(names):
        columns[f"{name}.status"] = pa.array(labels[codes[:, r]], pa.string(), mask=~present[:, r])
        for m, metric in enumerate(METRIC_NAMES):
            columns[f"{name}.{metric}"] = _metric(table[:, r, m], metric, missing[:, r])
        if mode != 2:
            columns[f"{name}.trajectory"] = pa.array(kept[r], pa.list_(pa.float64()))
    return pa.table(columns)


def _metric(values: NDArray[np.float64], metric: str, missing: NDArray[np.bool_]) -> Any:
    import pyarrow as pa

    if metric in INTEGER_METRICS:
        return pa.array(np.where(missing, 0, values).astype(np.int64), mask=missing)
    return pa.array(values, mask=missing)
