"""The result store: a Parquet dataset, one file per finished chunk, and a manifest.

Layout of a store folder::

    manifest.json              the spec (canonical JSON and its SHA-256), apfnav's version,
                               the number of scenarios, the chunk size and number of chunks
    chunks/chunk-000000.parquet
    chunks/chunk-000001.parquet ...

A chunk file is written to a temporary name and renamed into place, so it is either complete
or absent: a killed run loses at most the chunks in flight. A chunk computed twice (a worker
lost after finishing it) is renamed onto the same name with the same rows, so no row is ever
duplicated. Each chunk file records the SHA-256 of its spec and its scenario range in its
Parquet metadata: a chunk counts as done only if these match the manifest and its row count
the range (a corrupt, truncated or swapped file is run again and replaced). A run holds
``STORE/.lock`` (an advisory lock, released when the process ends) while it writes, and
checks before each chunk it writes that the manifest still holds its spec: two sweeps into
one store are refused, never mixed. ``load`` reads every finished chunk back, in scenario
order.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from apfnav._extras import require
from apfnav._version import __version__
from apfnav.io.atomic import atomic_write_bytes, atomic_write_text
from apfnav.io.paths import OutputPathError, check_outputs
from apfnav.physics.schema import METRIC_NAMES
from apfnav.sweep.spec import Spec, SweepError, parse_spec

__all__ = ["FORMAT", "Store", "encode", "load", "locked"]

#: The ``format`` of a store's manifest.
FORMAT = "apfnav-sweep"
FORMAT_VERSION = 1
_CHUNK = re.compile(r"chunk-(\d{6,})\.parquet")
#: The lock file of a store (ignored where a store must be empty).
LOCK = ".lock"
#: The keys of a chunk file's Parquet metadata: its spec's SHA-256 and scenario range.
_DIGEST, _RANGE = b"apfnav.spec_sha256", b"apfnav.range"


@dataclass(frozen=True)
class Store:
    """An opened store.

    Attributes
    ----------
    path : Path
        Its folder.
    spec : Spec
        The sweep it holds.
    chunk : int
        Scenarios per chunk (the last one may hold fewer).
    """

    path: Path
    spec: Spec
    chunk: int

    @property
    def chunks(self) -> int:
        """Number of chunks of the sweep."""
        return -(-self.spec.total // self.chunk)

    def bounds(self, c: int) -> tuple[int, int]:
        """Scenario indices ``lo, hi`` of chunk ``c``."""
        return c * self.chunk, min((c + 1) * self.chunk, self.spec.total)

    def file(self, c: int) -> Path:
        """The Parquet file of chunk ``c``."""
        return self.path / "chunks" / f"chunk-{c:06d}.parquet"

    def done(self) -> set[int]:
        """The chunks whose file is in place and holds their rows of this sweep.

        A file that cannot be read, or whose metadata names another spec, another scenario
        range or another number of rows (a corrupt, truncated or swapped file) is not done:
        a run computes that chunk again and replaces the file.
        """
        folder = self.path / "chunks"
        if not folder.is_dir():
            return set()
        found = (_CHUNK.fullmatch(p.name) for p in folder.iterdir())
        named = {int(m.group(1)) for m in found if m is not None and int(m.group(1)) < self.chunks}
        return {c for c in named if self._intact(c)}

    def _intact(self, c: int) -> bool:
        import pyarrow.parquet as pq

        try:
            meta = pq.read_metadata(self.file(c))
        except (OSError, ValueError):  # pyarrow's ArrowInvalid is a ValueError
            return False
        return _check(meta, self.spec.digest, self.bounds(c)) is None

    def missing(self) -> Iterator[int]:
        """The chunks not done, in order, generated one at a time (never all at once)."""
        done = self.done()
        return (c for c in range(self.chunks) if c not in done)

    def scenarios_done(self) -> int:
        """Scenarios in the finished chunks."""
        return sum(hi - lo for lo, hi in map(self.bounds, self.done()))

    def write(self, c: int, data: bytes) -> Path:
        """Write chunk ``c`` (its Parquet file's bytes, :func:`encode`) atomically.

        Parameters
        ----------
        c : int
            Chunk index.
        data : bytes
            The Parquet file of its rows.

        Returns
        -------
        Path
            The file.
        """
        import pyarrow as pa
        import pyarrow.parquet as pq

        problem = _check(pq.read_metadata(pa.BufferReader(data)), self.spec.digest, self.bounds(c))
        if problem is not None:
            raise ValueError(f"chunk {c}: {problem}")
        self._still_mine()
        return atomic_write_bytes(self.file(c), data)

    def _still_mine(self) -> None:
        # the manifest must still hold this sweep (another run may not replace it meanwhile)
        try:
            text = (self.path / "manifest.json").read_text("utf-8")
            digest = json.loads(text).get("spec_sha256")
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, AttributeError):
            digest = None
        if digest != self.spec.digest:
            raise SweepError(
                "the store's manifest.json no longer holds this sweep (another run changed"
                " it); nothing more is written",
                source=str(self.path),
            )


def _check(meta: Any, digest: str, bounds: tuple[int, int]) -> str | None:
    """What is wrong with a chunk file's Parquet metadata for ``bounds`` of ``digest``."""
    lo, hi = bounds
    kv = meta.metadata or {}
    if kv.get(_DIGEST) != digest.encode():
        return "it holds rows of another sweep (spec sha256)"
    if kv.get(_RANGE) != f"{lo}:{hi}".encode():
        return f"it holds scenarios {kv.get(_RANGE, b'?').decode(errors='replace')}, not {lo}:{hi}"
    if meta.num_rows != hi - lo:
        return f"it holds {meta.num_rows} rows, not {hi - lo}"
    return None


@contextlib.contextmanager
def locked(path: str | Path) -> Iterator[None]:
    """Hold the store's lock file (created with its folder) while the block runs.

    Parameters
    ----------
    path : str or Path
        The store folder.

    Raises
    ------
    SweepError
        If another process holds it: another sweep is running into this store.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - no advisory locks here: the manifest checks remain
        yield
        return
    folder = _folder(path)
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise SweepError(
                "another sweep is running into this store; wait for it or use another --out",
                source=str(path),
            ) from None
        yield
    finally:
        os.close(fd)  # releases the lock


def encode(table: Any, digest: str, lo: int, hi: int) -> bytes:
    """Rows ``lo .. hi - 1`` of the sweep ``digest`` as the bytes of a Parquet file.

    What a worker sends back; the file's metadata records the spec's SHA-256 and the range,
    which :meth:`Store.write` and :meth:`Store.done` check.

    Parameters
    ----------
    table : pyarrow.Table
        The rows.
    digest : str
        :attr:`Spec.digest` of the sweep.
    lo, hi : int
        Their scenario range.

    Returns
    -------
    bytes
        The file.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    meta = {
        **(table.schema.metadata or {}),
        _DIGEST: digest.encode(),
        _RANGE: f"{lo}:{hi}".encode(),
    }
    sink = pa.BufferOutputStream()
    pq.write_table(table.replace_schema_metadata(meta), sink)
    return bytes(sink.getvalue())


def _manifest(spec: Spec, chunk: int) -> dict[str, Any]:
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "apfnav_version": __version__,
        "spec_sha256": spec.digest,
        "scenarios": spec.total,
        "chunk": chunk,
        "chunks": -(-spec.total // chunk),
        **(
            {}
            if spec.suite is None
            else {"suite": {"name": spec.suite.name, "version": spec.suite.version}}
        ),
        "spec": json.loads(spec.canonical_json()),
    }


def open_store(path: str | Path) -> Store:
    """Open an existing store.

    Parameters
    ----------
    path : str or Path
        Its folder.

    Returns
    -------
    Store
        The store.

    Raises
    ------
    SweepError
        If ``path`` is not a store (no folder, no manifest, not an apfnav sweep manifest).
    """
    require("sweep")
    folder = _folder(path)
    source = str(path)
    if not folder.is_dir():
        reason = "no such folder" if not folder.exists() else "not a folder"
        raise SweepError(f"not a sweep store: {reason}", source=source)
    try:
        data = json.loads((folder / "manifest.json").read_text("utf-8"))
    except FileNotFoundError:
        raise SweepError("not a sweep store: it has no manifest.json", source=source) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise SweepError(
            f"not a sweep store: unreadable manifest.json ({err})", source=source
        ) from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise SweepError(
            f"not a sweep store: manifest.json is not an {FORMAT} manifest", source=source
        )
    if data.get("format_version") != FORMAT_VERSION:
        raise SweepError(
            f"store format {data.get('format_version')!r}; this apfnav reads {FORMAT_VERSION}",
            field="format_version",
            source=f"{source}/manifest.json",
        )
    spec = parse_spec(data.get("spec"), source=f"{source}/manifest.json")
    chunk = data.get("chunk")
    if not isinstance(chunk, int) or chunk < 1 or spec.digest != data.get("spec_sha256"):
        raise SweepError("not a sweep store: manifest.json is inconsistent", source=source)
    return Store(folder, spec, chunk)


def writable(file: Path, source: str) -> None:
    """Refuse, before any work, a file of a store or report that could not be written.

    Parameters
    ----------
    file : Path
        The file (its folders may be missing: they are created).
    source : str
        The store or report folder, for the message.

    Raises
    ------
    SweepError
        Naming the reason (below a file, a folder that cannot be written, ...).
    """
    try:
        check_outputs([file])
    except OutputPathError as err:
        reason = str(err).removeprefix(f"{file}: ")
        raise SweepError(f"{reason} ({file.name})", source=source) from None


def _folder(path: str | Path) -> Path:
    # an empty path would be the current folder: refused, as every output of the CLI
    if not str(path):
        raise SweepError("not a sweep store: an empty path", source="''")
    return Path(path)


def create_or_open(path: str | Path, spec: Spec, chunk: int | None, *, write: bool = True) -> Store:
    """The store for ``spec`` at ``path``: a new one, or the existing one if it holds ``spec``.

    Parameters
    ----------
    path : str or Path
        The store folder (created if missing or empty).
    spec : Spec
        The sweep.
    chunk : int, optional
        Scenarios per chunk; for an existing store, ``None`` or its own size.
    write : bool, optional
        Write the manifest of a new store (default); ``False`` only checks that it could.

    Returns
    -------
    Store
        The store.

    Raises
    ------
    SweepError
        If ``path`` holds a different sweep, another chunk size, or is a file or a folder that
        is not a store.
    """
    require("sweep")
    folder = _folder(path)
    if folder.is_dir() and (folder / "manifest.json").exists():
        store = open_store(folder)
        if store.spec.digest != spec.digest:
            raise SweepError(
                f"the store holds a different sweep (spec sha256 {store.spec.digest[:12]}…,"
                f" this spec {spec.digest[:12]}…); use a new --out",
                source=str(path),
            )
        if chunk is not None and chunk != store.chunk:
            raise SweepError(
                f"the store was made with chunks of {store.chunk}; rerun with --chunk"
                f" {store.chunk} or leave --chunk out",
                field="chunk",
                source=str(path),
            )
        return store
    if folder.exists() and (not folder.is_dir() or any(p.name != LOCK for p in folder.iterdir())):
        kind = "a file" if not folder.is_dir() else "a folder that is not a sweep store"
        raise SweepError(f"not a sweep store: it is {kind} (no manifest.json)", source=str(path))
    size = chunk if chunk is not None else 16384
    if size < 1:
        raise SweepError("must be at least 1", field="chunk", source=str(path))
    writable(folder / "manifest.json", str(path))
    if write:
        text = json.dumps(_manifest(spec, size), indent=1) + "\n"
        atomic_write_text(folder / "manifest.json", text)
    return Store(folder, spec, size)


def load(path: str | Path, *, complete: bool = False) -> Any:
    """The rows of a store, in scenario order, as a ``pyarrow.Table``.

    One row per scenario: ``index``, ``point``, ``method``, ``side``, the axis columns,
    ``status`` (the run's, or ``invalid``), ``iterations_run`` and each robot's status and
    metrics as ``NAME.status``, ``NAME.reached_at``, ... (see the README's Sweeps section).
    ``table.to_pandas()`` gives a DataFrame where pandas is installed.

    Parameters
    ----------
    path : str or Path
        The store.
    complete : bool, optional
        Refuse a store with chunks still missing (default: return what is finished).

    Returns
    -------
    pyarrow.Table
        The rows.

    Raises
    ------
    SweepError
        If ``path`` is not a store, or (``complete``) the sweep is not finished.
    """
    require("sweep")
    import pyarrow as pa

    store = open_store(path)
    done = sorted(store.done())
    if complete and len(done) < store.chunks:
        raise SweepError(f"{len(done)} of {store.chunks} chunks done", source=str(path))
    if not done:
        return pa.table({"index": pa.array([], pa.int64())})
    tables = [_read(store, c) for c in done]
    first = tables[0].schema.remove_metadata()
    for c, t in zip(done, tables, strict=True):
        if not t.schema.remove_metadata().equals(first):
            extra = sorted(set(t.column_names) ^ set(first.names))
            what = f"columns {', '.join(extra)}" if extra else "other column types"
            raise SweepError(f"{what} than chunk {done[0]}'s", source=str(store.file(c)))
    return pa.concat_tables(tables)


def _read(store: Store, c: int) -> Any:
    # one chunk's rows, its numeric columns checked (a string where a number belongs is bad)
    import pyarrow as pa
    import pyarrow.parquet as pq

    file = store.file(c)
    try:
        table = pq.read_table(file)
    except (OSError, ValueError) as err:
        raise SweepError(
            f"unreadable chunk ({' '.join(str(err).split())})", source=str(file)
        ) from None
    names = store.spec.robot_names
    numeric = ["index", "point", "iterations_run"]
    numeric += [f"{r}.{m}" for r in names for m in METRIC_NAMES]
    for name in numeric:
        if name not in table.column_names:
            raise SweepError("no such column", field=name, source=str(file))
        kind = table.schema.field(name).type
        if not (pa.types.is_integer(kind) or pa.types.is_floating(kind) or pa.types.is_null(kind)):
            raise SweepError(f"holds {kind} where a number belongs", field=name, source=str(file))
    return table
