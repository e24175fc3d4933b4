"""``python -m benchmarks.sweep [--scenarios N]``: a metrics-only parameter sweep, two ways.

The same sweep (default 10⁶ paper-sized scenarios: paper scenario 2, a random leader start,
three gains, both methods) runs into a fresh store in this process and on a local Dask
cluster of 2 worker processes (one Numba thread each), and, as the floor, the bare
``simulate_batch`` of the same scenarios. Reports scenarios per second and the overhead of
Dask against in-process as a ratio of wall times. ``make bench`` runs it (``--sweep-scenarios``
there) and checks that both stores hold the same rows.

``--suite`` measures a suite sweep instead (every sarog case x ten gains x two methods, 4,800
scenarios, built through the scenario schema): in-process into a store, against the bare
``simulate_batch`` of the same scenarios and against building them alone.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from apfnav import simulate_batch, sweep
from apfnav.sweep.design import design

Row = dict[str, Any]
SEED = 13


def spec(scenarios: int) -> sweep.Spec:
    """The benchmark's sweep: ``scenarios`` (rounded to even) paper-2 scenarios, 2 methods."""
    return sweep.parse_spec(
        {
            "name": "bench",
            "base": "paper-2",
            "design": "random",
            "samples": max(1, scenarios // 2),
            "seed": SEED,
            "methods": ["perpendicular", "classic"],
            "axes": {
                "forces.k_r": [10.0, 100.0, 1000.0],
                "robots[0].start": {"random": "uniform", "low": [-4.0, -4.0], "high": [4.0, 4.0]},
            },
        }
    )


def _import_rows() -> None:
    """Import the sweep's row builder (and so the engine) on a worker; returns nothing.

    ``client.run`` ships the return value back: the module itself would not pickle.
    """
    importlib.import_module("apfnav.sweep.rows")


def measure(scenarios: int, chunk: int = 16384, workers: int = 2) -> Row:
    """Wall times and rates of the sweep in-process, on Dask, and of the bare engine."""
    from distributed import Client, LocalCluster

    s = spec(scenarios)
    n = s.total
    warm = design(s, 0, min(n, 1000)).batch()
    assert warm is not None
    simulate_batch(warm, record="metrics")  # compiled and cached before timing
    t = time.perf_counter()
    for lo in range(0, n, chunk):  # the engine alone, on the same generated batches
        batch = design(s, lo, min(lo + chunk, n)).batch()
        assert batch is not None
        simulate_batch(batch, record="metrics")
    engine_s = time.perf_counter() - t
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        sweep.run(s, Path(tmp, "here"), chunk=chunk)
        here_s = time.perf_counter() - t
        t = time.perf_counter()
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=":0",
        )
        client = Client(cluster)
        client.run(_import_rows)  # import on every worker
        start_s = time.perf_counter() - t
        try:
            t = time.perf_counter()
            sweep.run(s, Path(tmp, "dask"), client=client, chunk=chunk, threads=1)
            dask_s = time.perf_counter() - t
        finally:
            client.close()
            cluster.close()
        same = sweep.load(Path(tmp, "here")).equals(sweep.load(Path(tmp, "dask")))
    return {
        "scenarios": n,
        "chunk": chunk,
        "seed": SEED,
        "workers": workers,
        "engine_s": engine_s,
        "engine_per_s": n / engine_s,
        "in_process_s": here_s,
        "in_process_per_s": n / here_s,
        "cluster_start_s": start_s,
        "dask_s": dask_s,
        "dask_per_s": n / dask_s,
        "dask_over_in_process": dask_s / here_s,
        "dask_with_start_over_in_process": (dask_s + start_s) / here_s,
        "store_overhead": here_s / engine_s,
        "same_rows": same,
    }


#: The suite benchmark's gains.
SUITE_GAINS = [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0]


def measure_suite(chunk: int = 16384) -> Row:
    """Wall times and rates of a sarog suite sweep: building, the engine, into a store."""
    s = sweep.parse_spec(
        {
            "suite": "sarog",
            "methods": ["perpendicular", "classic"],
            "axes": {"forces.k_r": SUITE_GAINS},
        }
    )
    n = s.total
    warm = design(s, 0, 100).batch()
    assert warm is not None
    simulate_batch(warm, record="metrics")
    t = time.perf_counter()
    batches = [design(s, lo, min(lo + chunk, n)).batch() for lo in range(0, n, chunk)]
    build_s = time.perf_counter() - t
    t = time.perf_counter()
    for batch in batches:
        assert batch is not None
        simulate_batch(batch, record="metrics")
    engine_s = time.perf_counter() - t
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        sweep.run(s, Path(tmp, "here"), chunk=chunk)
        here_s = time.perf_counter() - t
    return {
        "suite": "sarog",
        "scenarios": n,
        "build_s": build_s,
        "build_per_s": n / build_s,
        "engine_s": engine_s,
        "engine_per_s": n / engine_s,
        "in_process_s": here_s,
        "in_process_per_s": n / here_s,
    }


def main(argv: list[str] | None = None) -> int:
    """Run :func:`measure` (or :func:`measure_suite`) and print its row as JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=1_000_000)
    parser.add_argument("--chunk", type=int, default=16384)
    parser.add_argument("--suite", action="store_true", help="measure a sarog suite sweep")
    args = parser.parse_args(argv)
    row = measure_suite(args.chunk) if args.suite else measure(args.scenarios, args.chunk)
    print(json.dumps(row))
    return 0


if __name__ == "__main__":
    sys.exit(main())
