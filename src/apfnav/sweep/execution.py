"""Run a sweep into a store: in this process, on a local Dask cluster, or on a remote one.

Dask distributed is the engine for the last two: each missing chunk is one task, a call of
:func:`apfnav.sweep.rows.compute` with the spec's canonical JSON and the chunk's range, so a
worker generates its scenarios from the seed and encodes its rows as a Parquet file; the
client writes each finished chunk into the store as it arrives. Dask reschedules the tasks of
a lost worker; a chunk finished twice is written twice to the same file with the same rows.
"""

from __future__ import annotations

import itertools
import os
import socket
import struct
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from apfnav._extras import require
from apfnav.sweep.rows import compute
from apfnav.sweep.spec import Spec, SweepError, load_spec
from apfnav.sweep.store import Store, create_or_open, locked, writable

__all__ = ["CONNECT_TIMEOUT", "RunSummary", "run"]

#: Least number of chunks handed to a Dask cluster at a time (4 per worker if more).
_IN_FLIGHT = 16
#: Seconds within which a Dask scheduler must answer, or ``run`` gives up (one line).
CONNECT_TIMEOUT = 30.0
#: Largest first message read from an address before it counts as a Dask scheduler (a
#: scheduler's handshake is a few hundred bytes; another service's stream is never buffered).
_HANDSHAKE_BYTES = 1 << 16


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
    workers: int | np.integer[Any] | None = None,
    scheduler: str | None = None,
    client: Any = None,
    chunk: int | np.integer[Any] | None = None,
    threads: int | np.integer[Any] | None = None,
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
    require("sweep")
    workers = _count(workers, "workers")
    chunk = _count(chunk, "chunk")
    threads = _count(threads, "threads")
    if scheduler is not None and (not isinstance(scheduler, str) or not scheduler):
        raise SweepError(f"must be an address such as tcp://host:8786, not {scheduler!r}",
                         field="scheduler")  # fmt: skip
    if progress is not None and not callable(progress):
        raise SweepError(f"must be callable, not {type(progress).__name__}", field="progress")
    if not isinstance(store, str | os.PathLike):
        raise SweepError(f"must be a folder path, not {type(store).__name__}", field="store")
    if not isinstance(spec, Spec):
        if not isinstance(spec, str | os.PathLike):
            raise SweepError(f"must be a Spec or a spec file, not {type(spec).__name__}",
                             field="spec")  # fmt: skip
        spec = load_spec(spec)
    ways = sum(x is not None for x in (workers, scheduler, client))
    if ways > 1:
        raise SweepError("give at most one of workers, scheduler and client")
    opened = create_or_open(store, spec, chunk, write=False)  # refused before connecting
    done = opened.done()
    first = next(opened.missing(), None)
    if first is not None:  # a store that cannot take its missing chunks is refused before any runs
        writable(opened.file(first), str(store))
    ran: list[int] = []
    if first is None:  # nothing to run: no cluster is started
        pass
    elif ways == 0:
        with locked(store):
            opened = create_or_open(store, spec, chunk)
            for c in opened.missing():
                _store(
                    opened, c, compute(spec.canonical_json(), *opened.bounds(c), threads), progress
                )
                ran.append(c)
    else:
        if workers is not None and threads is None:
            threads = max(1, (os.cpu_count() or 1) // workers)
        with _DaskClient(workers, scheduler, client) as dask, locked(store):
            opened = create_or_open(store, spec, chunk)  # connected: now the store is made
            _on_dask(dask, opened, opened.missing(), threads, progress, ran)
    return RunSummary(opened, tuple(ran), tuple(sorted(done)))


def _count(v: Any, field: str) -> int | None:
    # a positive integer (a NumPy integer too), or None
    if v is None:
        return None
    if isinstance(v, bool | np.bool_) or not isinstance(v, int | np.integer):
        raise SweepError(f"must be a positive integer, not {v!r}", field=field)
    if v < 1:
        raise SweepError(f"must be at least 1, not {int(v)}", field=field)
    return int(v)


def _store(store: Store, c: int, data: bytes, progress: Callable[[int], object] | None) -> None:
    store.write(c, data)
    if progress is not None:
        lo, hi = store.bounds(c)
        progress(hi - lo)


def _on_dask(
    dask: Any,
    store: Store,
    missing: Iterator[int],
    threads: int | None,
    progress: Callable[[int], object] | None,
    ran: list[int],
) -> None:
    from distributed import as_completed

    canonical = store.spec.canonical_json()
    tag = store.spec.digest[:16]
    queue = missing  # generated as they are submitted: millions of chunks are never listed
    # a bounded number of chunks in flight: millions of chunks never become millions of tasks
    limit = max(_IN_FLIGHT, 4 * len(dask.scheduler_info().get("workers", {})))

    def submit(c: int) -> Any:
        key = f"apfnav-sweep-{tag}-{c}"
        return dask.submit(compute, canonical, *store.bounds(c), threads, key=key, retries=3)

    futures: dict[Any, int] = {}
    for c in itertools.islice(queue, limit):
        futures[submit(c)] = c
    pending = as_completed(list(futures))
    try:
        for future in pending:
            c = futures.pop(future)
            _store(store, c, future.result(), progress)
            ran.append(c)
            future.release()
            c = next(queue, -1)
            if c >= 0:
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
            self.client = _connect(self.scheduler, CONNECT_TIMEOUT)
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


def _connect(address: str, timeout: float) -> Any:
    """A client of the Dask scheduler at ``address``, or one line within ``timeout`` seconds.

    A ``tcp://`` address is probed first with a plain socket: a Dask scheduler greets a new
    connection with a short handshake, so an address that stays silent, closes, or sends
    anything else (another service) is refused within the time, having read at most
    :data:`_HANDSHAKE_BYTES` (Dask's own reader would wait, or allocate what a stranger's
    first eight bytes ask for).
    """
    from distributed import Client
    from distributed.comm.addressing import parse_address

    def fail(reason: str) -> SweepError:
        return SweepError(f"cannot reach a Dask scheduler: {reason}", source=address)

    try:
        protocol, location = parse_address(address, strict=True)
    except (ValueError, TypeError) as err:
        raise fail(f"{' '.join(str(err).split())} (give tcp://host:port)") from None
    if protocol not in ("tcp", "tls"):
        raise fail(f"unsupported protocol {protocol!r} (give tcp://host:port or tls://...)")
    deadline = time.monotonic() + timeout
    if protocol == "tcp":
        _probe(location, deadline, fail)
    left = max(1.0, deadline - time.monotonic())
    try:
        return Client(address, timeout=f"{left}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as err:
        raise fail(" ".join(str(err).split()) or type(err).__name__) from None


def _probe(location: str, deadline: float, fail: Callable[[str], SweepError]) -> None:
    host, _, port = location.rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise fail(f"{location!r} is not host:port")
    host = host.strip("[]")
    try:
        with socket.create_connection((host, int(port)), timeout=deadline - time.monotonic()) as s:
            head = _read(s, 8, deadline)
            (size,) = struct.unpack("Q", head)  # Dask's frame header: its length, native order
            if not 0 < size <= _HANDSHAKE_BYTES:
                raise fail("the address answers, but not as a Dask scheduler")
            body = _read(s, size, deadline)
    except TimeoutError:
        raise fail(f"no Dask handshake within {CONNECT_TIMEOUT:g} s") from None
    except ConnectionError as err:
        raise fail(f"the connection was closed or refused ({err.strerror or err})") from None
    except OSError as err:
        raise fail(err.strerror or str(err)) from None
    if b"pickle-protocol" not in body:
        raise fail("the address answers, but not as a Dask scheduler")


def _read(s: socket.socket, n: int, deadline: float) -> bytes:
    out = bytearray()
    while len(out) < n:
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError
        s.settimeout(left)
        part = s.recv(n - len(out))
        if not part:
            raise ConnectionResetError("closed before a handshake")
        out += part
    return bytes(out)
