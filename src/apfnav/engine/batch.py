"""The batch engine: thousands of scenarios in one call, in parallel over scenarios.

Each scenario is run by :func:`apfnav.physics.kernel.run` and measured by
:func:`apfnav.physics.metrics.compute`, the very functions :func:`apfnav.simulate` calls, on slices
of packed arrays (:class:`~apfnav.engine.packing.ScenarioBatch`) that hold exactly that scenario's
robots and obstacles. A scenario's result therefore equals running it alone, bit for bit.
Groups of small scenarios of one shape run instead in the scenario-lane layout
(:mod:`apfnav.engine.lane_blocks`, :mod:`apfnav.physics.lanes`): side by side, the vector lanes over
scenarios, with the same laws in the same order, so bit for bit too; the layout is chosen per
call (``layout="auto"``). The scenarios are spread over the threads with ``numba.prange``; a
thread reuses one scratch trajectory for every scenario it runs when the full trajectories are
not kept, so memory does not grow with what nobody asked for.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Hashable, Sequence
from typing import Any, Literal, Unpack

import numba
import numpy as np
from numpy.typing import NDArray

from apfnav.engine import lane_blocks
from apfnav.engine.args import as_choice, as_int, as_scenarios
from apfnav.engine.direct import Direct, type_key
from apfnav.engine.interrupt import interruptible
from apfnav.engine.memory import check_memory
from apfnav.engine.options import RunOptions, RunOverrides, run_options
from apfnav.engine.outputs import Outputs, finish, place, scratch
from apfnav.engine.packing import ScenarioBatch
from apfnav.engine.results import (
    _FULL,
    _METRICS,
    MAX_STRIDE,
    BatchResult,
    Dtype,
    parse_record,
)
from apfnav.physics import kernel, metrics, structs
from apfnav.world.scenario import Scenario, check_float32

__all__ = ["MAX_STRIDE", "BatchResult", "ScenarioBatch", "parse_record", "simulate_batch"]

_DTYPES: dict[str, type[np.floating[Any]]] = {"float64": np.float64, "float32": np.float32}
_DTYPE_NAMES = tuple(_DTYPES)
#: The layouts of simulate_batch, and the least block of the scenario-lane layout of each.
#: each layout option's (min_width, min_fill) for lane_blocks.plan
_LAYOUTS = {
    "auto": (lane_blocks.MIN_WIDTH, lane_blocks.MIN_FILL),
    "scenarios": (1, 0.0),
    "obstacles": (0, 0.0),
}
#: Scenarios handed to a thread at a time (it keeps one scratch buffer for all of them).
_SUB_CHUNK = 32
#: A batch of at most this much work (robot steps times one plus their obstacles) runs on
#: one thread.
_PARALLEL_WORK = 2_000_000
#: Work of one compiled call when ``chunk`` is not given, counted as _running_work counts
#: it (robot steps times their obstacles and one; a call may exceed it by one scenario's
#: work, and a scenario above it is a call of its own): about a tenth of a second at this machine's
#: rate, so progress is reported and an interrupt heard that often, and a call's fixed costs
#: (waking the threads, planning the blocks, the buffers' first touch) stay a small share.
_CALL_WORK = 1 << 27
_N_METRICS = len(metrics.METRIC_NAMES)


def _offsets(lengths: NDArray[np.int64]) -> NDArray[np.int64]:
    # the B + 1 offsets of back-to-back lengths
    out = np.zeros(lengths.shape[0] + 1, dtype=np.int64)
    np.cumsum(lengths, out=out[1:])
    return out


def _kept(n: NDArray[np.int64], stride: int) -> NDArray[np.int64]:
    # rows 0, stride, 2 stride, ... < n
    return np.asarray((n + stride - 1) // stride, dtype=np.int64)


@numba.njit(cache=True, nogil=True, parallel=True)
def _run_batch(
    which: NDArray[np.int64],
    robots: NDArray[Any],
    robot_offsets: NDArray[np.int64],
    obstacles: structs.Obstacles,
    obstacle_offsets: structs.Obstacles,
    scalars: NDArray[Any],
    out: Outputs,
    sub: int,
) -> None:
    # Scenarios `which` of a packed batch (see ScenarioBatch), each by kernel.run and
    # metrics.compute on its own rows of the tables, handed to the threads `sub` at a time.
    # Numba (0.68) loses writes through a named tuple's array inside a prange loop: every
    # output is taken out of `out` before it
    (mode, stride, with_metrics, traj_out, traj_off, force_out, force_off, head_out, head_off,
     table, n_run) = out  # fmt: skip
    n_sub = (which.shape[0] + sub - 1) // sub
    for c in numba.prange(n_sub):
        lo = c * sub
        hi = min(lo + sub, which.shape[0])
        # one scratch trajectory and force buffer per thread's share, sized for its largest
        need = 0
        for at in range(lo, hi):
            b = which[at]
            n_r = robot_offsets[b + 1] - robot_offsets[b]
            need = max(need, (scalars[b].iterations + 1) * n_r * 2)
        own_h = mode == _FULL and head_out.shape[0] > 0  # headings kept in place
        scratch_t, scratch_f, scratch_h, scratch_64, scratch_h64 = scratch(
            need, mode != _FULL, not own_h, traj_out
        )
        for at in range(lo, hi):
            b = which[at]
            r0 = robot_offsets[b]
            r1 = robot_offsets[b + 1]
            sc = scalars[b : b + 1]  # the kernels take a table of one row
            team = robots[r0:r1]
            world = structs.obstacles_of(obstacles, obstacle_offsets, b)
            n = sc[0].iterations
            n_r = r1 - r0
            trajectory, force, heading, t0, f0, h0 = place(
                b,
                n,
                n_r,
                mode,
                own_h,
                (traj_out, traj_off, force_out, force_off, head_out, head_off),
                (scratch_t, scratch_f, scratch_h),
            )
            n = kernel.run(team, world, sc, trajectory, force, heading)
            n_run[b] = n
            finish(
                mode, stride, with_metrics, n, trajectory, force, heading,
                traj_out, t0, force_out, f0, head_out, h0,
                team, world, sc, table[r0:r1], scratch_64, scratch_h64,
            )  # fmt: skip


def _turning(batch: ScenarioBatch) -> bool:
    # whether some robot's heading changes during a run: a unicycle's pose, or a holonomic
    # robot's direction of travel when followers have offsets (the scalars' frames)
    return bool(batch.robots["unicycle"].any() or batch.scalars["frames"].any())


def _running_work(batch: ScenarioBatch) -> NDArray[np.int64]:
    # each scenario's work, its robot steps times their obstacles and one, summed up to it
    return np.cumsum(batch.iterations * batch.n_robots * (batch.n_obstacles + 1))


def _one_thread(work: NDArray[np.int64]) -> bool:
    # a batch too small to share: waking the other threads costs milliseconds on a busy
    # machine, more than the work (the results are the same for any thread count)
    return work.shape[0] <= 1 or int(work[-1]) <= _PARALLEL_WORK


#: _run_batch called through the overload its first call chose (apfnav.engine.direct), for a
#: key naming the batch's table types, the precision (the outputs are made in one way) and
#: the type of the scenarios' list
_RUN_BATCH = Direct(_run_batch)


def _calls(work: NDArray[np.int64], chunk: int | None) -> list[tuple[int, int]]:
    # the scenarios of each compiled call, (b0, b1), from the running work (_running_work):
    # ``chunk`` at a time when it is given, else ceil(total / _CALL_WORK) calls of equal
    # work, each ending at the first scenario that reaches its share (so within one
    # scenario's work of it)
    size = work.shape[0]
    if chunk is not None:
        return [(b0, min(b0 + chunk, size)) for b0 in range(0, size, chunk)]
    total = int(work[-1])
    if total <= _CALL_WORK:
        return [(0, size)]
    n_calls = -(-total // _CALL_WORK)
    # call c ends after the first scenario whose running work reaches c / n_calls of the total
    ends = np.searchsorted(work, total * np.arange(1, n_calls) / n_calls, side="left") + 1
    edges = np.unique(np.concatenate(([0], ends, [size])))
    return list(zip(edges[:-1].tolist(), edges[1:].tolist(), strict=True))


def _run_threaded(
    threads: int | None,
    b0: int,
    b1: int,
    args: tuple[Any, ...],
    choice: tuple[int, float],
    key: Hashable,
) -> None:
    # Numba's thread count and chunk size are per calling thread: set them in this one where
    # they differ (a get or a set costs about a microsecond), and put them back after; one
    # thread takes every chunk whatever their size (and no split changes a result)
    previous = numba.get_num_threads()
    n_threads = previous if threads is None else threads
    if n_threads != previous:
        numba.set_num_threads(n_threads)
    old_chunksize = 1 if n_threads == 1 else numba.get_parallel_chunksize()
    if old_chunksize != 1:
        numba.set_parallel_chunksize(1)
    try:
        robots, robot_offsets, _, obstacle_offsets, scalars, _ = args
        min_width, min_fill = choice
        if b1 - b0 < max(min_width, 1):  # too few to share a block: no plan needed
            which = np.arange(b0, b1, dtype=np.int64)
        else:
            which, members, widths = lane_blocks.plan(
                robots,
                robot_offsets,
                obstacle_offsets,
                scalars,
                b0,
                b1,
                n_threads,
                min_width,
                min_fill,
            )
            if widths.shape[0] > 0:  # blocks of small same-shaped scenarios, side by side
                lane_blocks.run_lanes(members, widths, *args, 4 * n_threads)
        if which.shape[0] > 0:
            # sub-chunks of up to _SUB_CHUNK scenarios, fewer for a small batch so that every
            # thread gets a share (each scenario is run alone: the split never changes a
            # result)
            sub = max(1, min(_SUB_CHUNK, which.shape[0] // (4 * n_threads)))
            _RUN_BATCH((key, type_key(which)), which, *args, sub)
    finally:
        if old_chunksize != 1:
            numba.set_parallel_chunksize(old_chunksize)
        if n_threads != previous:
            numba.set_num_threads(previous)


def batch_bytes(
    batch: ScenarioBatch,
    t_off: NDArray[np.int64],
    f_off: NDArray[np.int64],
    itemsize: int,
    threads: int | None = None,
) -> int:
    """Memory :func:`simulate_batch` allocates: kept rows, metrics and each thread's scratch.

    Parameters
    ----------
    batch : ScenarioBatch
        The packed scenarios.
    t_off, f_off : ndarray of int64
        Offsets of the kept trajectories and forces (their last entry is the total).
    itemsize : int
        Bytes per number (8 for float64, 4 for float32).
    threads : int, optional
        Threads that run at once (default: Numba's).

    Returns
    -------
    int
        Bytes.
    """
    kept = (int(t_off[-1]) + int(f_off[-1])) * itemsize
    if _turning(batch):  # the headings, half the trajectories' numbers
        kept += int(t_off[-1]) // 2 * itemsize
    table = int(batch.robots.shape[0]) * _N_METRICS * 8
    size = len(batch)
    if size == 1:  # the same figure without array arithmetic (a third of a small call)
        largest = (int(batch.scalars[0]["iterations"]) + 1) * int(batch.n_robots[0]) * 2
    else:
        largest = int(((batch.iterations + 1) * batch.n_robots).max()) * 2
    per_thread = largest * (2 * itemsize + (8 if itemsize == 4 else 0))
    # the blocks of the scenario-lane layout: their trajectories and forces
    per_thread += (
        min(largest * 2 * lane_blocks.MAX_WIDTH, lane_blocks.BLOCK_NUMBERS + largest) * itemsize
    )
    # one scenario has one thread's scratch, whatever the thread count (not asked for then)
    n_threads: int = 1 if size <= 1 else threads or int(numba.get_num_threads())
    return kept + table + per_thread * min(n_threads, size)


def simulate_batch(
    scenarios: Sequence[Scenario] | ScenarioBatch,
    *,
    record: str = "full",
    dtype: Dtype = "float64",
    options: RunOptions | None = None,
    threads: int | None = None,
    progress: Callable[[int], object] | None = None,
    chunk: int | None = None,
    with_metrics: bool = True,
    layout: Literal["auto", "scenarios", "obstacles"] = "auto",
    **overrides: Unpack[RunOverrides],
) -> BatchResult:
    """Simulate many scenarios in one call, in parallel over scenarios.

    Each scenario is run by the same compiled loop and metrics as :func:`apfnav.simulate`,
    so with ``dtype="float64"`` its trajectory, forces and metrics equal a single run's,
    bit for bit.

    Parameters
    ----------
    scenarios : sequence of Scenario, or ScenarioBatch
        The scenarios (any sizes, methods and sides), or a packed batch (for example from
        :meth:`ScenarioBatch.from_arrays`).
    record : {"full", "every:K", "metrics"}, optional
        What to keep besides the metrics: every position and force (default), every K-th
        (``0, K, 2K, ...``), or nothing. The metrics are always computed from the full
        trajectory, so they are the same for every record option.
    dtype : {"float64", "float32"}, optional
        Precision of the simulation. float32 is faster for many obstacles; its deviation
        from float64 is documented in the README's Performance section. Metrics are then
        evaluated in float64 on the float32 trajectory.
    options : RunOptions, optional
        What every scenario overrides (:class:`~apfnav.RunOptions`: method, side,
        iterations, detection settings), as :func:`apfnav.simulate` applies it (sequences of
        scenarios only; a packed batch carries its own).
    threads : int, optional
        Number of threads (default: Numba's, normally every core).
    progress : callable, optional
        Called after each compiled call with the number of scenarios it finished (an
        increment, as ``tqdm.update`` takes).
    chunk : int, optional
        Scenarios per compiled call (between two progress reports). Default: calls of equal
        work, about ``2**27`` robot steps times (obstacles + 1) each at most (a tenth of a
        second here; a call may exceed it by one scenario's work), as few as that allows: a
        batch of 10,000 paper-sized scenarios is one call.
    with_metrics : bool, optional
        Compute the metrics (default). ``False`` leaves the metrics table NaN and costs
        only the simulation (the benchmark uses it to time the two apart).
    layout : {"auto", "scenarios", "obstacles"}, optional
        How the compiled loop is laid out; never what it computes (every layout gives each
        scenario's results bit for bit). ``"obstacles"`` runs one scenario at a time, the
        vector lanes over its obstacles; ``"scenarios"`` steps same-shaped scenarios side by
        side, the lanes over scenarios (:mod:`apfnav.physics.lanes`), wherever that layout
        can run them; ``"auto"`` (default) does so for groups of at least
        :data:`apfnav.engine.lane_blocks.MIN_WIDTH` such scenarios, except groups of many discs
        whose blocks would run mostly copies (:data:`apfnav.engine.lane_blocks.MIN_FILL`).
    **overrides
        The fields of :class:`~apfnav.RunOptions` as keywords (``method="classic"``,
        ``iterations=50``, ...), each replacing the field of ``options``.

    Returns
    -------
    BatchResult
        Metrics for every robot, and the trajectories kept.

    Raises
    ------
    TypeError
        If ``scenarios`` is one scenario or not a sequence of them, or an argument has the
        wrong type.
    ValueError
        If an argument is out of range, a scenario is outside the float32 range with
        ``dtype="float32"`` (:func:`apfnav.world.model.check_float32`), or the batch would
        need more memory than allowed (:class:`~apfnav.engine.memory.MemoryLimitError`).

    Examples
    --------
    >>> from apfnav import builtin, simulate
    >>> out = simulate_batch([builtin("paper-1"), builtin("paper-2")], record="metrics")
    >>> [out.summary(b)["status"] for b in range(len(out))]
    ['reached', 'reached']
    """
    run = run_options(options, overrides)
    mode, stride = parse_record(record)
    as_choice(dtype, "dtype", _DTYPE_NAMES)
    layout = as_choice(layout, "layout", tuple(_LAYOUTS)) or "auto"
    threads = as_int(threads, "threads", minimum=1)
    chunk = as_int(chunk, "chunk", minimum=1)
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be callable, not {type(progress).__name__}")
    if isinstance(scenarios, ScenarioBatch):
        if run.given():
            raise ValueError(f"{', '.join(run.given())} override scenarios, not a packed batch")
        batch = scenarios
    else:
        batch = ScenarioBatch.from_scenarios(as_scenarios(scenarios), options=run)
    if dtype == "float32" and batch.scenarios is not None:
        for b, scenario in enumerate(batch.scenarios):
            check_float32(scenario, source=f"scenarios[{b}] ({scenario.name})")
    real = _DTYPES[dtype]
    size = len(batch)
    if mode == _METRICS:  # nothing kept: every offset is 0 (the compiled loop only reads them)
        t_off = f_off = h_off = np.zeros(size + 1, dtype=np.int64)
    else:
        n_r, n = batch.n_robots, batch.iterations
        t_off = _offsets(_kept(n + 1, stride) * n_r * 2)
        f_off = _offsets(_kept(n, stride) * n_r * 2)
        h_off = t_off // 2
    check_memory(
        batch_bytes(batch, t_off, f_off, np.dtype(real).itemsize, threads),
        f"a batch of {size} scenarios with record={record!r}",
        "use fewer iterations, robots or scenarios per call"
        + (
            ""
            if mode == _METRICS
            else ", or record='metrics' or 'every:K' with a larger K (each running scenario"
            " still needs its whole trajectory while it runs)"
        ),
    )
    if mode == _METRICS:  # one empty buffer for the three (nothing is written to them)
        traj_out = force_out = heading_out = np.empty(0, dtype=real)
    else:
        traj_out = np.empty(int(t_off[-1]), dtype=real)
        force_out = np.empty(int(f_off[-1]), dtype=real)
        # headings are kept only where some change (item 8 of the second performance pass):
        # elsewhere each is the robot's initial one, which BatchResult.heading gives
        heading_out = np.empty(int(t_off[-1]) // 2 if _turning(batch) else 0, dtype=real)
    table = np.empty((batch.robots.shape[0], _N_METRICS))
    table.fill(np.nan)
    n_run = batch.iterations.copy()
    out = Outputs(
        mode=mode,
        stride=max(stride, 1),
        with_metrics=bool(with_metrics),
        trajectories=traj_out,
        trajectory_offsets=t_off,
        forces=force_out,
        force_offsets=f_off,
        headings=heading_out,
        heading_offsets=h_off,
        metrics=table,
        iterations_run=n_run,
    )
    tables = (batch.robots, batch.robot_offsets, batch.obstacles, batch.obstacle_offsets)
    types = (batch.type_key, dtype)  # the outputs' types follow from the precision
    work = _running_work(batch)
    if threads is None and _one_thread(work):
        threads = 1
    # a small batch is quick: run in this thread (see apfnav.engine.interrupt.QUICK)
    quick = batch.interactions if size <= _SUB_CHUNK else None
    # the thread count and the chunk size are set by _run_threaded, in the thread that runs
    for b0, b1 in _calls(work, chunk):
        interruptible(
            functools.partial(
                _run_threaded,
                threads,
                b0,
                b1,
                (*tables, batch.scalars, out),
                _LAYOUTS[layout],
                types,
            ),
            size=quick,
        )
        if progress is not None:
            progress(b1 - b0)
    return BatchResult(
        batch=batch,
        record=record,
        dtype=dtype,
        metrics=table,
        trajectories=None if mode == _METRICS else traj_out,
        forces=None if mode == _METRICS else force_out,
        iterations_run=n_run,
        _traj_off=t_off,
        _force_off=f_off,
        headings=None if mode == _METRICS or heading_out.shape[0] == 0 else heading_out,
    )
