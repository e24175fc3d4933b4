"""Hostile input to sweeps: schedulers that are not, stores shared or tampered with, specs
beyond the limits, the Python API's arguments, reports of malformed stores.

Each test is the minimal case of one defect class; the servers are threads on 127.0.0.1,
stopped by the test.
"""

from __future__ import annotations

import importlib
import json
import shutil
import socket
import struct
import threading
import time
import tracemalloc
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from apfnav import sweep
from apfnav.cli import main
from apfnav.sweep import rows as sweep_rows
from apfnav.sweep.store import locked
from apfnav.world.base import MAX_DOCUMENT_BYTES, ScenarioError

run_module = importlib.import_module("apfnav.sweep.execution")

BASE: dict[str, Any] = {
    "name": "tiny",
    "iterations": 30,
    "goal": {"position": [20.0, 20.0]},
    "robots": [{"name": "leader", "role": "leader", "start": [0.0, 0.0]}],
    "obstacles": [{"position": [10.0, 10.0], "radius": 1.0}],
}


def spec_data(**changes: Any) -> dict[str, Any]:
    data: dict[str, Any] = {
        "base": BASE,
        "methods": ["perpendicular", "classic"],
        "axes": {"forces.k_r": [10.0, 100.0, 300.0]},
    }
    return data | changes


def write(folder: Path, data: dict[str, Any], name: str = "spec.json") -> Path:
    path = folder / name
    path.write_text(json.dumps(data), "utf-8")
    return path


def one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


# --- b. a scheduler address that is not a Dask scheduler -----------------------------------


@pytest.fixture
def server() -> Iterator[Callable[[Callable[[socket.socket], None]], int]]:
    """Start a TCP server on 127.0.0.1 whose every connection is handled by ``answer``."""
    stop = threading.Event()
    threads: list[threading.Thread] = []
    listeners: list[socket.socket] = []

    def start(answer: Callable[[socket.socket], None]) -> int:
        listener = socket.create_server(("127.0.0.1", 0))
        listener.settimeout(0.2)
        listeners.append(listener)

        def serve() -> None:
            conns = []
            while not stop.is_set():
                try:
                    conn, _ = listener.accept()
                except TimeoutError:
                    continue
                conns.append(conn)
                answer(conn)
            for conn in conns:
                conn.close()

        thread = threading.Thread(target=serve, daemon=True)
        thread.start()
        threads.append(thread)
        return int(listener.getsockname()[1])

    yield start
    stop.set()
    for thread in threads:
        thread.join(5)
    for listener in listeners:
        listener.close()


def _silent(conn: socket.socket) -> None:
    pass  # accepts, never answers


def _huge_frame(conn: socket.socket) -> None:
    conn.sendall(struct.pack("Q", 2**62) + b"x" * 64)  # asks its reader for 4 EiB


def _http(conn: socket.socket) -> None:
    conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")


def _small_garbage(conn: socket.socket) -> None:
    conn.sendall(struct.pack("Q", 24) + b"\x00" * 24)  # Dask's framing, no handshake


def test_the_timeout_is_documented() -> None:
    assert run_module.CONNECT_TIMEOUT == 30.0
    readme = (Path(__file__).parents[1] / "README.md").read_text("utf-8")
    assert "within 30 s" in readme
    from click.testing import CliRunner

    from apfnav.cli import cli

    out = CliRunner().invoke(cli, ["sweep", "run", "--help"]).output
    assert "within 30 s" in " ".join(out.split())


@pytest.mark.parametrize("answer", [_silent, _huge_frame, _http, _small_garbage])
def test_a_server_that_is_not_a_scheduler_fails_in_bounded_time(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    server: Any,
    answer: Callable[[socket.socket], None],
) -> None:
    monkeypatch.setattr(run_module, "CONNECT_TIMEOUT", 2.0)
    port = server(answer)
    spec = write(tmp_path, spec_data())
    t0 = time.monotonic()
    code = main(
        ["sweep", str(spec), "--out", str(tmp_path / "s"), "--scheduler", f"tcp://127.0.0.1:{port}"]
    )
    assert code == 2 and time.monotonic() - t0 < 10.0
    err = one_line(capsys)
    assert "cannot reach a Dask scheduler" in err and f"127.0.0.1:{port}" in err
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize("address", ["http://127.0.0.1:1", "nonsense", "tcp://127.0.0.1:notaport"])
def test_a_bad_scheduler_address_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], address: str
) -> None:
    spec = write(tmp_path, spec_data())
    t0 = time.monotonic()
    assert main(["sweep", str(spec), "--out", str(tmp_path / "s"), "--scheduler", address]) == 2
    assert time.monotonic() - t0 < 30.0
    assert "cannot reach a Dask scheduler" in one_line(capsys)
    assert not (tmp_path / "s").exists()


# --- c. stores shared or tampered with -----------------------------------------------------


def test_a_manifest_replaced_mid_run_stops_the_run_unmixed(tmp_path: Path) -> None:
    a = sweep.parse_spec(spec_data())
    b = sweep.parse_spec(spec_data(axes={"forces.k_r": [1.0, 2.0, 3.0]}))
    store = tmp_path / "s"
    other = tmp_path / "other"
    sweep.run(b, other, chunk=2)  # a store of b, whose manifest "wins the race" into a's
    seen: list[int] = []

    def swap(n: int) -> None:
        seen.append(n)
        if len(seen) == 1:
            shutil.copy(other / "manifest.json", store / "manifest.json")

    with pytest.raises(sweep.SweepError, match="no longer holds this sweep"):
        sweep.run(a, store, chunk=2, progress=swap)
    assert len(seen) == 1 and len(list((store / "chunks").iterdir())) == 1  # nothing more
    assert sweep.open_store(store).done() == set()  # b's store: a's chunk is not b's


def test_a_second_run_into_a_store_in_use_is_refused(tmp_path: Path) -> None:
    store = tmp_path / "s"
    with locked(store), pytest.raises(sweep.SweepError, match="another sweep is running"):
        sweep.run(sweep.parse_spec(spec_data()), store, chunk=2)  # another run holds the store
    summary = sweep.run(sweep.parse_spec(spec_data()), store, chunk=2)  # released: runs
    assert summary.complete


def test_a_corrupt_or_swapped_chunk_is_rerun_never_counted(tmp_path: Path) -> None:
    spec = sweep.parse_spec(spec_data())
    store = tmp_path / "s"
    sweep.run(spec, store, chunk=2)
    whole = sweep.load(store)
    s = sweep.open_store(store)
    s.file(1).write_bytes(b"PAR1 not a parquet file")
    shutil.copy(s.file(0), s.file(2))  # chunk 0's rows under chunk 2's name
    assert s.done() == {0}
    summary = sweep.run(spec, store)
    assert sorted(summary.ran) == [1, 2] and summary.complete
    again = sweep.load(store)
    assert again.equals(whole) and again.column("index").to_pylist() == list(range(spec.total))


def test_chunks_of_one_are_generated_lazily(tmp_path: Path) -> None:
    spec = sweep.parse_spec(
        spec_data(axes={"forces.k_r": [10.0]}, design="random", samples=2_000_000, seed=1)
    )
    calls = 0

    def stop(n: int) -> None:
        nonlocal calls
        calls += 1
        raise KeyboardInterrupt

    tracemalloc.start()
    with pytest.raises(KeyboardInterrupt):
        sweep.run(spec, tmp_path / "s", chunk=1, progress=stop)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert calls == 1 and peak < 30 * 2**20  # a list of 4 million chunks would be > 100 MB


# --- d. specs beyond the limits ------------------------------------------------------------


def test_a_spec_over_the_size_limit_is_refused_not_cut(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "big.json"
    path.write_text(json.dumps(spec_data()) + " " * MAX_DOCUMENT_BYTES, "utf-8")
    assert main(["sweep", str(path), "--out", str(tmp_path / "s")]) == 2
    err = one_line(capsys)
    assert str(path) in err and "larger than the limit" in err
    assert not (tmp_path / "s").exists()


def test_a_spec_name_with_control_characters_is_refused() -> None:
    with pytest.raises(sweep.SweepError, match="name: must be printable"):
        sweep.parse_spec(spec_data(name="study\x1b[2J"))
    assert issubclass(sweep.SweepError, ScenarioError)  # the project's bad input


def test_random_discs_keep_their_clearance_or_the_row_is_invalid() -> None:
    # discs drawn in a box around the start: none can be 5 clear of it
    discs = {"random": "discs", "count": [3], "low": [-1.0, -1.0], "high": [1.0, 1.0]}
    spec = sweep.parse_spec(
        spec_data(seed=2, repeat=4, axes={"obstacles": discs | {"clearance": 5.0}})
    )
    t = sweep_rows.table(spec, 0, spec.total).to_pylist()
    assert [r["status"] for r in t] == ["invalid"] * spec.total
    with pytest.raises(ScenarioError, match="clear of the starts"):
        sweep.scenario(spec, 0)
    # a box that leaves room: every disc of every valid row keeps the clearance
    box = {"random": "discs", "count": [6], "low": [-4.0, -4.0], "high": [24.0, 24.0]}
    spec = sweep.parse_spec(
        spec_data(
            seed=3, repeat=40, axes={"obstacles": box | {"radius": [0.5, 2.0], "clearance": 3.0}}
        )
    )
    t = sweep_rows.table(spec, 0, spec.total).to_pylist()
    valid = [r["index"] for r in t if r["status"] != "invalid"]
    assert len(valid) > spec.total // 2
    for i in valid:
        s = sweep.scenario(spec, i)
        for o in s.obstacles:
            for p in (s.goal.position, *(r.start for r in s.robots)):
                assert o.position is not None
                assert np.hypot(*np.subtract(o.position, p)) - o.radius > 3.0


def test_the_position_of_a_polygon_is_refused() -> None:
    with pytest.raises(sweep.SweepError, match=r"obstacle 0 is a polygon"):
        sweep.parse_spec(
            {"base": "polygon-corridor", "axes": {"obstacles[0].position": [[1.0, 2.0]]}}
        )


# --- e. the Python API checks its arguments first ------------------------------------------


def test_numpy_numbers_and_tuples_are_read_as_numbers_and_lists() -> None:
    plain = sweep.parse_spec(spec_data(design="random", samples=3, seed=4))
    spec = sweep.parse_spec(
        spec_data(
            design="random",
            samples=np.int64(3),
            seed=np.uint32(4),
            axes={"forces.k_r": np.array([10.0, 100.0, 300.0])},
            methods=("perpendicular", "classic"),
        )
    )
    assert spec.digest == plain.digest


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"chunk": 2.5}, "chunk"),
        ({"chunk": True}, "chunk"),
        ({"chunk": "4"}, "chunk"),
        ({"chunk": 0}, "chunk"),
        ({"workers": "2"}, "workers"),
        ({"threads": 1.0}, "threads"),
        ({"scheduler": 8786}, "scheduler"),
        ({"progress": "bar"}, "progress"),
    ],
)
def test_bad_arguments_are_refused_before_any_store_is_made(
    tmp_path: Path, kwargs: dict[str, Any], field: str
) -> None:
    with pytest.raises(sweep.SweepError, match=f": {field}: "):
        sweep.run(sweep.parse_spec(spec_data()), tmp_path / "s", **kwargs)
    assert not (tmp_path / "s").exists()


def test_a_numpy_chunk_size_is_a_chunk_size(tmp_path: Path) -> None:
    summary = sweep.run(sweep.parse_spec(spec_data()), tmp_path / "s", chunk=np.int64(4))
    assert summary.store.chunk == 4 and summary.complete
    assert json.loads((tmp_path / "s" / "manifest.json").read_text("utf-8"))["chunk"] == 4


# --- f. a complete store starts no cluster -------------------------------------------------


def test_workers_on_a_complete_store_start_no_cluster(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = write(tmp_path, spec_data())
    store = tmp_path / "s"
    assert main(["sweep", str(spec), "--out", str(store)]) == 0

    class NoCluster:
        def __init__(self, *args: Any) -> None:
            raise AssertionError("a Dask cluster was started")

    monkeypatch.setattr(run_module, "_DaskClient", NoCluster)
    capsys.readouterr()
    assert main(["sweep", str(spec), "--out", str(store), "--workers", "2"]) == 0
    assert "1/1 chunks" in capsys.readouterr().out


# --- g. a report of a malformed store ------------------------------------------------------


def test_a_string_where_a_metric_belongs_is_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    store = tmp_path / "s"
    sweep.run(sweep.parse_spec(spec_data()), store, chunk=2)
    out = tmp_path / "r"
    assert (
        main(["sweep", "report", str(store), "--out", str(out), "--metric", "leader.status"]) == 2
    )
    err = one_line(capsys)
    assert "metric" in err and "not a numeric column" in err
    # a chunk whose metric column holds strings (its metadata intact)
    file = sweep.open_store(store).file(1)
    t = pq.read_table(file)
    i = t.column_names.index("leader.path_length")
    bad = t.set_column(i, "leader.path_length", pa.array(["far"] * t.num_rows))
    pq.write_table(bad.replace_schema_metadata(t.schema.metadata), file)
    assert main(["sweep", "report", str(store), "--out", str(out)]) == 2
    err = one_line(capsys)
    assert str(file) in err and "leader.path_length" in err and "where a number belongs" in err
    assert not out.exists()
