"""Sweeps on a real Dask ``LocalCluster`` of 2 worker processes (loopback only).

The store a cluster writes equals the in-process one row for row; a worker killed mid-sweep
loses nothing and duplicates nothing; an interrupted client resumes only the missing chunks.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from apfnav import sweep

distributed = pytest.importorskip("distributed")

#: 12,000 small scenarios: 6,000 random points x 2 methods, 30 iterations, 0-6 discs.
SPEC: dict[str, Any] = {
    "base": {
        "name": "tiny",
        "iterations": 30,
        "goal": {"position": [20.0, 20.0]},
        "robots": [{"name": "leader", "role": "leader", "start": [0.0, 0.0]}],
    },
    "design": "random",
    "samples": 6000,
    "seed": 2024,
    "methods": ["perpendicular", "classic"],
    "axes": {
        "forces.k_r": [10.0, 100.0],
        "robots[0].start": {"random": "uniform", "low": [-3.0, -3.0], "high": [3.0, 3.0]},
        "obstacles": {
            "random": "discs",
            "count": [0, 2, 6],
            "low": [3.0, 3.0],
            "high": [17.0, 17.0],
            "radius": 0.5,
        },
    },
}


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """The in-process store of :data:`SPEC` (chunks of 1,000)."""
    store = tmp_path_factory.mktemp("reference") / "store"
    sweep.run(sweep.parse_spec(SPEC), store, chunk=1000)
    return sweep.load(store, complete=True)


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    """A client of a local cluster: 2 worker processes, one thread each, loopback."""
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
    )
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


def test_a_cluster_store_equals_the_in_process_one(
    tmp_path: Path, reference: Any, client: Any
) -> None:
    assert reference.num_rows == 12_000
    summary = sweep.run(sweep.parse_spec(SPEC), tmp_path / "store", client=client, chunk=700)
    assert summary.complete and sorted(summary.ran) == list(range(18))
    assert len(client.scheduler_info()["workers"]) == 2
    assert sweep.load(tmp_path / "store").equals(reference)  # and with other chunk sizes


def test_a_scheduler_address_passes_the_handshake_probe(
    tmp_path: Path, reference: Any, client: Any
) -> None:
    address = client.scheduler.address
    assert address.startswith("tcp://127.0.0.1:")
    summary = sweep.run(sweep.parse_spec(SPEC), tmp_path / "store", scheduler=address, chunk=3000)
    assert summary.complete and sweep.load(tmp_path / "store").equals(reference)


def test_a_worker_killed_mid_sweep_loses_and_duplicates_nothing(
    tmp_path: Path, reference: Any, client: Any
) -> None:
    pids = client.run(os.getpid)  # worker address -> process id
    assert len(pids) == 2
    killed: list[int] = []

    def kill_one(n: int) -> None:
        if not killed:  # after the first stored chunk, one worker dies mid-sweep
            pid = next(iter(pids.values()))
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    summary = sweep.run(
        sweep.parse_spec(SPEC), tmp_path / "store", client=client, chunk=400, progress=kill_one
    )
    assert killed and summary.complete
    assert sorted(summary.ran) == list(range(30))  # every chunk stored exactly once
    table = sweep.load(tmp_path / "store")
    index = table.column("index").to_pylist()
    assert index == list(range(12_000))  # none lost, none twice
    assert table.equals(reference)
    assert killed[0] not in client.run(os.getpid).values()  # the worker really died


def test_an_interrupted_client_resumes_only_the_missing_chunks(
    tmp_path: Path, reference: Any
) -> None:
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(SPEC), "utf-8")
    store = tmp_path / "store"
    cmd = [sys.executable, "-m", "apfnav", "sweep", str(spec), "--out", str(store)]
    proc = subprocess.Popen(
        [*cmd, "--workers", "2", "--chunk", "50"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 180
        while len(list((store / "chunks").glob("chunk-*.parquet"))) < 5:
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130
    assert "interrupted" in err and "rerun the same command to resume" in err
    done = sweep.open_store(store).done()
    assert 5 <= len(done) < 240
    assert not list((store / "chunks").glob(".*"))  # no temporary file left behind
    summary = sweep.run(spec, store)  # resumed in-process: the rows do not depend on it
    assert set(summary.ran) == set(range(240)) - done
    assert set(summary.skipped) == done
    assert sweep.load(store).equals(reference)


def test_an_unreachable_scheduler_is_one_line_and_no_store(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from apfnav.cli import main

    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(SPEC), "utf-8")
    store = tmp_path / "store"
    assert main(["sweep", str(spec), "--out", str(store), "--scheduler", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("apfnav: error: tcp://127.0.0.1:9: cannot reach a Dask scheduler")
    assert not store.exists()
    assert (
        main(["sweep", str(spec), "--out", str(store), "--workers", "2", "--scheduler", "x"]) == 2
    )


def test_a_suite_sweep_on_the_cluster_equals_the_in_process_one(
    tmp_path: Path, client: Any
) -> None:
    spec = sweep.parse_spec(
        {
            "suite": {"name": "sarog", "cases": ["h0*"]},
            "methods": ["perpendicular", "classic"],
            "axes": {"forces.k_r": [10.0, 1000.0]},
        }
    )
    assert spec.total == 100 * 2 * 2
    here = sweep.run(spec, tmp_path / "here", chunk=64)
    there = sweep.run(spec, tmp_path / "there", client=client, chunk=37)
    assert here.complete and there.complete and len(there.ran) == 11
    table = sweep.load(tmp_path / "there")
    assert table.equals(sweep.load(tmp_path / "here"))
    assert table.column("case").to_pylist()[::4][:2] == ["h000-paper-n1-solo", "h000-paper-n2-solo"]
    assert set(table.column("status").to_pylist()) >= {"reached", "stalled"}
