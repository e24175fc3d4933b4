"""What a batch run produced: :class:`BatchResult`, and the ``record`` option it was run with.

:func:`apfnav.engine.batch.simulate_batch` returns a :class:`BatchResult`; it reads each
scenario's kept rows out of the flat buffers, and turns them into the same records as
:func:`apfnav.simulate` (:meth:`BatchResult.summary`, :meth:`BatchResult.result`).
"""

from __future__ import annotations

import json
import numbers
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from apfnav.analysis.fields import _Info, _info, record_head, robot_fields, run_status
from apfnav.analysis.result import Result
from apfnav.analysis.robot import _robots_json
from apfnav.analysis.status import NOT_GUIDED, GuideOutcome, Status, status_codes
from apfnav.engine.packing import ScenarioBatch
from apfnav.engine.scenario_tables import to_arrays
from apfnav.engine.simulate import violation_events
from apfnav.io.atomic import atomic_path, flush_to_disk
from apfnav.world.cache import ScenarioCache
from apfnav.world.scenario import Scenario

__all__ = ["MAX_STRIDE", "BatchResult", "Dtype", "parse_record"]

Dtype = Literal["float64", "float32"]
_FULL, _EVERY, _METRICS = 0, 1, 2
# scenarios whose metrics rows summaries() converts at once
_CHUNK = 64
#: Largest K of ``record="every:K"`` (the most iterations a scenario may have).
MAX_STRIDE = 10_000_000


def parse_record(record: str) -> tuple[int, int]:
    """Parse a record option: ``"full"``, ``"every:k"`` or ``"metrics"``.

    Parameters
    ----------
    record : str
        ``"full"`` keeps every position and force; ``"every:k"`` keeps positions and forces
        ``0, k, 2k, ...``; ``"metrics"`` keeps the metrics only.

    Returns
    -------
    tuple of int
        ``(mode, stride)``: mode 0 full, 1 every k-th, 2 metrics only.

    Examples
    --------
    >>> parse_record("full"), parse_record("every:10"), parse_record("metrics")
    ((0, 1), (1, 10), (2, 0))
    """
    if not isinstance(record, str):
        raise TypeError(f"record must be a string, not {type(record).__name__}")
    if record == "full":
        return _FULL, 1
    if record == "metrics":
        return _METRICS, 0
    head, _, tail = record.partition(":")
    if head == "every" and tail.isascii() and tail.isdigit():
        if len(tail) > 9 or not 1 <= int(tail) <= MAX_STRIDE:
            raise ValueError(f"record 'every:K' needs 1 <= K <= {MAX_STRIDE}, not {tail[:20]}")
        return _EVERY, int(tail)
    raise ValueError(
        f"record must be 'full', 'metrics' or 'every:K' with K >= 1, not {record[:40]!r}"
    )


@dataclass(frozen=True, eq=False)
class BatchResult:
    """What :func:`simulate_batch` produced, for ``B`` scenarios.

    Attributes
    ----------
    batch : ScenarioBatch
        The packed input.
    record : str
        The record option used.
    dtype : {"float64", "float32"}
        Precision of the run.
    metrics : ndarray, shape (sum R_b, len(METRIC_NAMES))
        Metrics of every robot (rows as in ``batch``), see :func:`apfnav.physics.metrics.compute`.
    trajectories, forces : ndarray or None
        Flat buffers of the kept positions and forces (``None`` with ``record="metrics"``);
        read them with :meth:`trajectory` and :meth:`force`.
    iterations_run : ndarray of int64, shape (B,)
        Iterations actually run per scenario (fewer than asked where ``stop_at_stall``
        stopped it).
    headings : ndarray or None
        Flat buffer of the kept headings, where some robot's heading changes (a unicycle, or
        followers with offsets); ``None`` where none does, every heading then being the
        robot's initial one (:meth:`heading` gives them either way).
    """

    batch: ScenarioBatch
    record: str
    dtype: Dtype
    metrics: NDArray[np.float64]
    trajectories: NDArray[np.floating[Any]] | None
    forces: NDArray[np.floating[Any]] | None
    iterations_run: NDArray[np.int64]
    _traj_off: NDArray[np.int64]
    _force_off: NDArray[np.int64]
    headings: NDArray[np.floating[Any]] | None = None

    def __len__(self) -> int:
        return len(self.batch)

    def _robots_of(self, b: int) -> int:
        # scenario b's robot count from the offsets (n_robots would diff all B of them)
        off = self.batch.robot_offsets
        return int(off[b + 1] - off[b])

    def _index(self, b: Any) -> int:
        # a scenario index: a Python or NumPy integer, negative counting from the end
        if isinstance(b, bool | np.bool_) or not isinstance(b, numbers.Integral):
            raise TypeError(f"scenario index must be an integer, not {type(b).__name__}")
        if not -len(self) <= int(b) < len(self):
            raise IndexError(f"scenario index {b} out of range for a batch of {len(self)}")
        return int(b) % len(self)

    def _rows(self, b: int, what: str) -> tuple[int, int]:
        b = self._index(b)
        mode, stride = self._mode
        if mode == _METRICS:
            raise ValueError(f"record='metrics' keeps no {what}; use record='full' or 'every:K'")
        n = int(self.iterations_run[b]) + (1 if what == "trajectory" else 0)
        return (n + stride - 1) // stride, self._robots_of(b)

    def _kept(
        self,
        b: int,
        what: str,
        buffer: NDArray[np.floating[Any]] | None,
        offsets: NDArray[np.int64],
    ) -> NDArray[Any]:
        # scenario b's kept rows of a flat trajectory or force buffer, shaped (rows, R_b, 2)
        b = self._index(b)
        rows, n_r = self._rows(b, what)
        assert buffer is not None
        at = int(offsets[b])
        return buffer[at : at + rows * n_r * 2].reshape(rows, n_r, 2)

    def trajectory(self, b: int) -> NDArray[Any]:
        """Kept positions of scenario ``b`` (positions ``0, k, 2k, ...`` with ``every:k``).

        Parameters
        ----------
        b : int
            Scenario index.

        Returns
        -------
        ndarray, shape (rows, R_b, 2)
            The positions, in the batch's precision.
        """
        return self._kept(b, "trajectory", self.trajectories, self._traj_off)

    def force(self, b: int) -> NDArray[Any]:
        """Kept forces of scenario ``b``.

        Parameters
        ----------
        b : int
            Scenario index.

        Returns
        -------
        ndarray, shape (rows, R_b, 2)
            The forces, in the batch's precision.
        """
        return self._kept(b, "force", self.forces, self._force_off)

    def heading(self, b: int) -> NDArray[Any]:
        """Kept headings of scenario ``b`` (see :func:`apfnav.physics.kernel.run`).

        Parameters
        ----------
        b : int
            Scenario index.

        Returns
        -------
        ndarray, shape (rows, R_b)
            The headings, in the batch's precision.
        """
        b = self._index(b)
        rows, n_r = self._rows(b, "trajectory")
        if self.headings is None:  # nothing turned: each robot's initial heading throughout
            r0 = int(self.batch.robot_offsets[b])
            initial = self.batch.robots["heading"][r0 : r0 + n_r].astype(self.dtype)
            return np.repeat(initial[None, :], rows, axis=0)
        at = int(self._traj_off[b]) // 2
        return self.headings[at : at + rows * n_r].reshape(rows, n_r)

    def metrics_of(self, b: int) -> NDArray[np.float64]:
        """Metrics table of scenario ``b``.

        Parameters
        ----------
        b : int
            Scenario index.

        Returns
        -------
        ndarray, shape (R_b, len(METRIC_NAMES))
            A view of :attr:`metrics`.
        """
        b = self._index(b)
        off = self.batch.robot_offsets
        return self.metrics[off[b] : off[b + 1]]

    def result(self, b: int) -> Result:
        """Scenario ``b`` as a :class:`~apfnav.Result`, the same as :func:`apfnav.simulate`.

        Needs ``record="full"`` and a batch built from scenarios.

        Parameters
        ----------
        b : int
            Scenario index.

        Returns
        -------
        Result
            The result, with every violation episode.
        """
        if self._mode[0] != _FULL or self.batch.scenarios is None:
            raise ValueError("result() needs record='full' and a batch built from scenarios")
        return self._result(self._index(b))

    def _result(self, b: int) -> Result:
        # result() of a checked index
        assert self.batch.scenarios is not None
        trajectory = self.trajectory(b)
        heading = self.heading(b)
        table = self.metrics_of(b)
        arrays = to_arrays(self.batch.scenarios[b])
        return Result(
            scenario=self.batch.scenarios[b],
            trajectory=trajectory,
            force=self.force(b),
            metrics=table,
            violations=violation_events(trajectory, heading, arrays, table),
            heading=heading,
            codes=self._codes_of(b),
            guide=arrays.guide,
        )

    @cached_property
    def _mode(self) -> tuple[int, int]:
        return parse_record(self.record)

    @cached_property
    def _codes(self) -> NDArray[np.int8]:
        # every robot's status code, computed for the whole table at once
        return status_codes(self.metrics)

    def _codes_of(self, b: int) -> NDArray[np.int8]:
        off = self.batch.robot_offsets
        return self._codes[off[b] : off[b + 1]]

    def _from_metrics(self, b: int, kept: NDArray[Any] | None = None) -> Result:
        # Result derives each robot's status from the metrics table alone
        if self.batch.scenarios is None:
            raise ValueError("summary() and status() need a batch built from scenarios")
        off = self.batch.robot_offsets
        r0, r1 = int(off[b]), int(off[b + 1])
        empty = np.empty((0, r1 - r0, 2))
        scenario = self.batch.scenarios[b]
        return Result(
            scenario=scenario,
            trajectory=empty if kept is None else kept,
            force=empty,
            metrics=self.metrics[r0:r1],
            codes=self._codes[r0:r1],
            guide=_CONSTANT.get(scenario, _constant).guide,
        )

    def status(self, b: int) -> Status:
        """End status of scenario ``b``, the :attr:`apfnav.Result.status` of its run.

        Parameters
        ----------
        b : int
            Scenario index.

        Returns
        -------
        {"reached", "stalled", "collided", "max_iterations"}
            The status, from the metrics alone (any record option).
        """
        return self._from_metrics(self._index(b)).status

    def summary(self, b: int) -> dict[str, Any]:
        """JSON-ready record of scenario ``b``: the result contract, trajectories as kept.

        With ``record="full"`` this is :meth:`apfnav.Result.to_dict`; otherwise the same
        fields with the kept rows (``trajectory_stride``) or without trajectories, and
        without ``leader_follower_distance``; each robot's ``violations`` then lists its
        first episode only (the others need the full trajectory). Its ``parameters`` are
        computed once per scenario object and shared by every record of that object: copy
        them before changing them.

        Parameters
        ----------
        b : int
            Scenario index.

        Returns
        -------
        dict
            The record, with ``dtype`` (and, unless ``record="full"``, ``record``).
        """
        if self.batch.scenarios is None:
            raise ValueError("summary() needs a batch built from scenarios")
        return self._summary(self._index(b))

    def _summary(self, b: int) -> dict[str, Any]:
        # summary() of a checked index
        if self._mode[0] == _FULL:
            return self._full_summary(b)
        off = self.batch.robot_offsets
        r0, r1 = int(off[b]), int(off[b + 1])
        table = self.metrics[r0:r1].tolist()
        return self._record(b, table, self._codes[r0:r1].tolist(), int(self.iterations_run[b]))

    def _full_summary(self, b: int) -> dict[str, Any]:
        # summary() of a checked index, with record="full"
        assert self.batch.scenarios is not None
        parameters = _CONSTANT.get(self.batch.scenarios[b], _constant).head["parameters"]
        return self._result(b).to_dict(parameters=parameters) | {"dtype": self.dtype}

    def _record(
        self, b: int, table: list[list[float]], codes: list[int], iterations: int
    ) -> dict[str, Any]:
        # summary() of a checked index with record="every:K" or "metrics", from scenario b's
        # metrics rows, its robots' status codes and its iterations run
        assert self.batch.scenarios is not None
        scenario = self.batch.scenarios[b]
        constant = _CONSTANT.get(scenario, _constant)
        mode, stride = self._mode
        kept = self.trajectory(b) if mode == _EVERY else None
        if kept is not None and kept.shape[0] == 1:
            # one kept position: Result.to_dict sees a whole trajectory (moving obstacles)
            out = self._from_metrics(b, kept).to_dict(parameters=constant.head["parameters"])
            out.pop("leader_follower_distance", None)
        else:
            info = constant.info
            fields = robot_fields(scenario, table, codes, kept, info=info)
            out = constant.head.copy()  # record_head's, with this run's values put in place
            out["status"] = run_status(codes, info.leader)
            out["robots"] = _robots_json(fields, constant.times)  # in place
        out["iterations"] = iterations
        out["record"] = self.record
        out["dtype"] = self.dtype
        if mode == _EVERY:
            out["trajectory_stride"] = stride
        return out

    def summaries(self) -> Iterator[dict[str, Any]]:
        """:meth:`summary` of every scenario, in order.

        Yields
        ------
        dict
            One record per scenario.
        """
        if self.batch.scenarios is None:
            raise ValueError("summary() needs a batch built from scenarios")
        if self._mode[0] == _FULL:
            for b in range(len(self)):
                yield self._full_summary(b)
            return
        # every status code, robot offset and iteration count as Python ints, and the
        # metrics rows a chunk of scenarios at a time: rows of the whole batch, kept alive
        # while the records are built, would make Python's collector walk them again and again
        codes, offsets = self._codes.tolist(), self.batch.robot_offsets.tolist()
        iterations = self.iterations_run.tolist()
        record = self._record
        for start in range(0, len(self), _CHUNK):
            stop = min(start + _CHUNK, len(self))
            base = offsets[start]
            rows = self.metrics[base : offsets[stop]].tolist()
            for b in range(start, stop):
                r0, r1 = offsets[b], offsets[b + 1]
                yield record(b, rows[r0 - base : r1 - base], codes[r0:r1], iterations[b])

    def save_jsonl(self, path: str | Path) -> Path:
        """Write one JSON line per scenario (:meth:`summary`) atomically.

        Parameters
        ----------
        path : str or Path
            Output file; untouched if anything fails.

        Returns
        -------
        Path
            The file written.
        """
        with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
            for record in self.summaries():
                fh.write(json.dumps(record, allow_nan=False) + "\n")
            flush_to_disk(fh)
        return Path(path)


class _Constant(NamedTuple):
    # what every record of a scenario object shares
    #: record_head with its parameters, then record and dtype (iterations, status, robots,
    #: record and dtype are placeholders)
    head: dict[str, Any]
    info: _Info  # what its robots' fields read of it
    times: bool  # the robots' records give reached_at_time
    guide: GuideOutcome  # what the grid guide found


def _constant(s: Scenario) -> _Constant:
    guide = to_arrays(s).guide if s.guide != "none" else NOT_GUIDED
    head = record_head(s, s.parameters(), 0, "reached", [], guide)
    head["record"] = head["dtype"] = None  # places for the batch's (the record grows no more)
    return _Constant(head, _info(s), s.duration is not None, guide)


#: Each scenario's :class:`_Constant`, computed once per scenario object.
_CONSTANT: ScenarioCache[_Constant] = ScenarioCache()
