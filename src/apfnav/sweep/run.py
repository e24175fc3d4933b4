"""Run a sweep into a store: in this process, on a local Dask cluster, or on a remote one.

Dask distributed is the engine for the last two: each missing chunk is one task, a call of
:func:`apfnav.sweep.rows.compute` with the spec's canonical JSON and the chunk's range, so a
worker generates its scenarios from the seed and encodes its rows as a Parquet file; the
client writes each finished chunk into the store as it arrives. Dask reschedules the tasks of
a lost worker; a chunk finished twice is written twice to the same file with the same rows.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from apfnav.sweep.rows import compute
from apfnav.sweep.spec import Spec, SweepError, load_spec
from apfnav.sweep.store import Store, create_or_open, writable

__all__ = ["RunSummary", "run"]

#: Least number of chunks handed to a Dask cluster at a time (4 per worker if more).
_IN_FLIGHT = 16


@dataclass(frozen=True)
class RunSummary:
    """What one call of :func:`run` did.

    Attributes
    ----------
    store : Store
        The store.
    ran : tuple of int
        The chunks computed by this call, in the order they finished.
    skipped : tuple of int
        The chunks already in the store.
    """

    store: Store
    ran: tuple[int, ...]
    skipped: tuple[int, ...]

    @property
    def complete(self) -> bool:
        """Whether every chunk of the sweep is in the store."""
        return len(self.store.done()) == self.store.chunks


def run(
    spec: Spec | str | Path,
    store: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client: Any = None,
    chunk: int | None = None,
    threads: int | None = None,
    progress: Callable[[int], object] | None = None,
) -> RunSummary:
    """Run (or resume) a sweep into a store.

    By default the chunks run here, one after the other, each a :func:`apfnav.simulate_batch`
    over every core. With ``workers`` a Dask ``LocalCluster`` of that many worker processes
    is started (and closed at the end); with ``scheduler`` (``tcp://host:port``) or
    ``client`` an existing Dask cluster runs them. The rows are the same every way.

    Parameters
    ----------
    spec : Spec, str or Path
        The sweep, or its spec file.
    store : str or Path
        The store folder: created if missing or empty; an existing store of the same spec
        is resumed (only its missing chunks run).
    workers : int, optional
        Worker processes of a local Dask cluster.
    scheduler : str, optional
        Address of a running Dask scheduler.
    client : distributed.Client, optional
        A connected Dask client (tests, notebooks).
    chunk : int, optional
        Scenarios per chunk (default 16384 for a new store; an existing store keeps its own).
    threads : int, optional
        Numba threads per chunk (default: all of this process's; with ``workers``, the
        cores shared out between the workers).
    progress : callable, optional
        Called with the number of scenarios of each chunk as it is stored.

    Returns
    -------
    RunSummary
        The store and the chunks run and skipped.

    Raises
    ------
    SweepError
        A bad spec, or a store that is not one or holds another sweep.
    """
    if not isinstance(spec, Spec):
        spec = load_spec(spec)
    ways = sum(x is not None for x in (workers, scheduler, client))
    if ways > 1:
        raise SweepError("give at most one of workers, scheduler and client")
    if workers is not None and workers < 1:
        raise SweepError("must be at least 1", field="workers")
    opened = create_or_open(store, spec, chunk, write=ways == 0)  # refused before connecting
    done = opened.done()
    missing = [c for c in range(opened.chunks) if c not in done]
    if missing:  # a store that cannot take its missing chunks is refused before any runs
        writable(opened.file(missing[0]), str(store))
    ran: list[int] = []
    if missing and ways == 0:
        for c in missing:
            _store(opened, c, compute(spec.canonical_json(), *opened.bounds(c), threads), progress)
            ran.append(c)
    elif ways:
        if workers is not None and threads is None:
            threads = max(1, (os.cpu_count() or 1) // workers)
        with _DaskClient(workers, scheduler, client) as dask:
            opened = create_or_open(store, spec, chunk)  # connected: now the store is made
            if missing:
                _on_dask(dask, opened, missing, threads, progress, ran)
    return RunSummary(opened, tuple(ran), tuple(sorted(done)))


def _store(store: Store, c: int, data: bytes, progress: Callable[[int], object] | None) -> None:
    store.write(c, data)
    if progress is not None:
        lo, hi = store.bounds(c)
        progress(hi - lo)


def _on_dask(
    dask: Any,
    store: Store,
    missing: Sequence[int],
    threads: int | None,
    progress: Callable[[int], object] | None,
    ran: list[int],
) -> None:
    from distributed import as_completed

    canonical = store.spec.canonical_json()
    tag = store.spec.digest[:16]
    queue = deque(missing)
    # a bounded number of chunks in flight: millions of chunks never become millions of tasks
    limit = max(_IN_FLIGHT, 4 * len(dask.scheduler_info().get("workers", {})))

    def submit(c: int) -> Any:
        key = f"apfnav-sweep-{tag}-{c}"
        return dask.submit(compute, canonical, *store.bounds(c), threads, key=key, retries=3)

    futures: dict[Any, int] = {}
    while queue and len(futures) < limit:
        c = queue.popleft()
        futures[submit(c)] = c
    pending = as_completed(list(futures))
    try:
        for future in pending:
            c = futures.pop(future)
            _store(store, c, future.result(), progress)
            ran.append(c)
            future.release()
            if queue:
                c = queue.popleft()
                new = submit(c)
                futures[new] = c
                pending.add(new)
    finally:
        for future in futures:
            future.cancel()


class _DaskClient:
    """The Dask client to use, as a context: a new local cluster, a remote one, or given."""

    def __init__(self, workers: int | None, scheduler: str | None, client: Any) -> None:
        self.workers, self.scheduler, self.given = workers, scheduler, client
        self.cluster: Any = None
        self.client: Any = None

    def __enter__(self) -> Any:
        if self.given is not None:
            return self.given
        from distributed import Client, LocalCluster

        if self.scheduler is not None:
            try:
                self.client = Client(self.scheduler, timeout="10s")
            except (OSError, TimeoutError, ValueError) as err:
                reason = " ".join(str(err).split())
                raise SweepError(
                    f"cannot reach the Dask scheduler ({reason})", source=self.scheduler
                ) from None
            return self.client
        self.cluster = LocalCluster(
            n_workers=self.workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=":0",
        )
        self.client = Client(self.cluster)
        return self.client

    def __exit__(self, *exc: object) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
