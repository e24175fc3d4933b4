"""Compiled calls past Numba's dispatch: the same code on the same arguments, or the dispatch."""

from __future__ import annotations

from typing import Any, NamedTuple

import numba
import numpy as np
import pytest

from apfnav import ScenarioBatch, builtin, simulate, simulate_batch
from apfnav.engine import batch as batch_module
from apfnav.engine import simulate as simulate_module
from apfnav.engine.direct import Direct, type_key
from apfnav.engine.scenario_tables import to_arrays
from apfnav.physics import kernel, metrics


class _Pair(NamedTuple):
    a: Any
    b: Any


class _Other(NamedTuple):
    a: Any
    b: Any


def test_the_type_key_tells_apart_what_numba_types_apart() -> None:
    x = np.zeros((4, 2))
    same = [np.ones((7, 2)), np.empty((3, 2))]
    assert all(type_key(x) == type_key(y) for y in same)
    different = [
        x.astype(np.float32),  # dtype
        x.reshape(-1),  # dimensions
        x.T,  # layout: F-contiguous
        np.zeros((4, 4))[:, ::2],  # neither
        np.frombuffer(x.tobytes(), dtype=np.float64).reshape(4, 2),  # read-only
        np.zeros((4, 2), dtype=np.dtype(np.float64).newbyteorder()),  # byte order
    ]
    keys = {type_key(y) for y in different}
    assert type_key(x) not in keys and len(keys) == len(different)
    pair = _Pair(x, 1)
    assert type_key(pair) == type_key(_Pair(same[0], 5))
    assert type_key(pair) != type_key(_Other(x, 1))  # another named tuple
    assert type_key(pair) != type_key(_Pair(x, 1.0))  # another scalar type
    assert type_key(pair) != type_key((x, 1))  # a plain tuple


def _run_outputs(n: int, r: int, dtype: type) -> list[np.ndarray]:
    return [np.zeros((n + 1, r, 2), dtype), np.zeros((n, r, 2), dtype), np.zeros((n + 1, r), dtype)]


def test_a_direct_call_equals_the_dispatched_call_bit_for_bit() -> None:
    s = builtin("paper-2")
    a = to_arrays(s)
    n, r = s.iterations, a.robots.shape[0]
    run = Direct(kernel.run)
    expected = _run_outputs(n, r, np.float64)
    steps = kernel.run(a.robots, a.obstacles, a.scalars, *expected)
    for _ in range(3):  # the first call dispatches, the later ones go direct
        got = _run_outputs(n, r, np.float64)
        assert run(a.type_key, a.robots, a.obstacles, a.scalars, *got) == steps
        for g, e in zip(got, expected, strict=True):
            np.testing.assert_array_equal(g, e, strict=True)
    assert run._entries[a.type_key] is not None  # the exact overload was found


def test_each_key_calls_its_own_overload() -> None:
    total = numba.njit(lambda v: v.sum() * 2)
    call = Direct(total)
    ints, floats = np.arange(5), np.linspace(0.0, 1.0, 5)
    for _ in range(3):
        got = call(type_key(ints), ints), call(type_key(floats), floats)
        assert got == (20, 5.0) and type(got[0]) is int and type(got[1]) is float
    assert len(call._entries) == 2 and None not in call._entries.values()


def test_without_an_exact_overload_every_call_is_dispatched() -> None:
    double = numba.njit("float64(float64)")(lambda v: 2.0 * v)  # no other type compiles
    call = Direct(double)
    assert [call("ints", 3) for _ in range(3)] == [6.0, 6.0, 6.0]  # an int, converted
    assert call._entries == {"ints": None}
    assert [call("floats", 1.5) for _ in range(2)] == [3.0, 3.0]
    assert call._entries["floats"] is not None


def test_a_plain_function_is_always_called_as_it_is() -> None:
    seen: list[int] = []
    call = Direct(lambda v: seen.append(v) or v + 1)
    assert [call("k", 1), call("k", 2)] == [2, 3] and seen == [1, 2]
    assert call._entries == {"k": None}


def test_simulate_goes_direct_and_stays_exact() -> None:
    s = builtin("paper-1")
    first = simulate(s)  # dispatched (or direct, if this process ran paper-1 before)
    again = simulate(s)
    assert simulate_module._KERNEL_RUN._entries[to_arrays(s).type_key] is not None
    assert simulate_module._METRICS_COMPUTE._entries[to_arrays(s).type_key] is not None
    for name in ("trajectory", "force", "metrics", "heading", "violations"):
        np.testing.assert_array_equal(getattr(first, name), getattr(again, name), strict=True)
    # a run stopped early keeps only the rows it ran, as before
    stopped = simulate(builtin("paper-1"), method="classic", stop_at_stall=True)
    n = stopped.iterations
    assert n < s.iterations and stopped.trajectory.shape[0] == stopped.heading.shape[0] == n + 1


def test_a_batch_leaves_the_thread_count_and_chunk_size_as_it_found_them() -> None:
    tiny = ScenarioBatch.from_scenarios([builtin("paper-1").with_overrides(iterations=5)])
    before = numba.get_num_threads(), numba.get_parallel_chunksize()
    try:
        for threads, chunksize in ((numba.config.NUMBA_NUM_THREADS, 0), (1, 7), (1, 1)):
            numba.set_num_threads(threads)
            numba.set_parallel_chunksize(chunksize)
            for asked in (None, 1, numba.config.NUMBA_NUM_THREADS):
                simulate_batch(tiny, record="metrics", threads=asked)
                assert (numba.get_num_threads(), numba.get_parallel_chunksize()) == (
                    threads,
                    chunksize,
                )
    finally:
        numba.set_num_threads(before[0])
        numba.set_parallel_chunksize(before[1])


@pytest.mark.parametrize("itemsize", [8, 4])
def test_the_memory_of_one_scenario_is_the_general_figure(itemsize: int) -> None:
    s = builtin("paper-2")
    one, two = ScenarioBatch.from_scenarios([s]), ScenarioBatch.from_scenarios([s, s])
    zeros2, zeros3 = np.zeros(2, dtype=np.int64), np.zeros(3, dtype=np.int64)
    # two of the same scenario on one thread (the general figure): one more metrics table
    table = len(s.robots) * len(metrics.METRIC_NAMES) * 8
    general = batch_module.batch_bytes(two, zeros3, zeros3, itemsize, 1)
    for threads in (None, 1, 2):  # one scenario has one scratch, whatever the threads
        assert batch_module.batch_bytes(one, zeros2, zeros2, itemsize, threads) == general - table
    on_two = batch_module.batch_bytes(two, zeros3, zeros3, itemsize, 2)
    assert on_two > general  # two threads, two scratches
    kept = np.array([0, 300], dtype=np.int64)
    assert (
        batch_module.batch_bytes(one, kept, kept, itemsize)
        - batch_module.batch_bytes(one, zeros2, zeros2, itemsize)
        >= 600 * itemsize
    )


def test_a_batch_goes_direct_and_equals_the_single_runs() -> None:
    worlds = [builtin("paper-2"), builtin("paper-1")]
    batch = ScenarioBatch.from_scenarios(worlds)
    runs = [simulate_batch(batch, record="full", layout="obstacles") for _ in range(3)]
    mine = [
        e
        for k, e in batch_module._RUN_BATCH._entries.items()
        if k[0] == (batch.type_key, "float64")
    ]
    assert mine and None not in mine  # the scenarios run one at a time went direct
    for out in runs:
        for b, s in enumerate(worlds):
            single = simulate(s)
            np.testing.assert_array_equal(out.trajectory(b), single.trajectory, strict=True)
            np.testing.assert_array_equal(out.metrics_of(b), single.metrics, strict=True)
