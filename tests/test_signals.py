"""A long run stops within a bound after SIGINT, SIGTERM or SIGHUP: exit 128 + signal, one line.

The compiled loop never returns to Python on its own before it is done; the engine runs it in
a worker thread so that the main thread handles the signal at once (apfnav.engine.interrupt).
Each case starts a run that would last far longer than the bound (a minute or more), waits
until the compiled work has started, sends the signal and measures how long the process
takes to end.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

#: Seconds within which an interrupted process must have ended (the run itself takes minutes).
BOUND = 15.0


def _slow_scenario(folder: Path) -> Path:
    path = folder / "slow.json"
    obstacles = [{"position": [5000.0 + i, 5000.0]} for i in range(20_000)]
    path.write_text(
        json.dumps(
            {
                "name": "slow",
                "iterations": 1_000_000,
                # never reached: the robot works at every step (a robot held at its goal
                # costs nothing, and the metrics skip the obstacles far from its path)
                "goal": {"position": [1e6, 1e6]},
                "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0]}],
                "obstacles": obstacles,
            }
        )
    )
    return path


def _worker_cpu_seconds(pid: int) -> float:
    # CPU time of the threads other than the main one (the compiled work runs in them)
    total = 0.0
    for tid in os.listdir(f"/proc/{pid}/task"):
        if int(tid) == pid:
            continue
        try:
            fields = Path(f"/proc/{pid}/task/{tid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += int(fields[11]) / os.sysconf("SC_CLK_TCK")  # utime
    return total


def _wait_for_worker(proc: subprocess.Popen[str], timeout: float = 300.0) -> None:
    # until the compiled work has run for a while in its worker thread
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        assert proc.poll() is None, "the run ended before it could be interrupted"
        if _worker_cpu_seconds(proc.pid) >= 0.5:
            return
        time.sleep(0.05)
    raise AssertionError("the compiled work never started")


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs /proc (Linux)")
@pytest.mark.parametrize(
    ("command", "sig"),
    [
        ("run", signal.SIGINT),
        ("run", signal.SIGTERM),
        ("run", signal.SIGHUP),
        ("batch", signal.SIGTERM),
        ("batch", signal.SIGINT),
    ],
    ids=lambda v: v if isinstance(v, str) else signal.Signals(v).name,
)
def test_a_long_run_ends_promptly_on_a_signal(
    tmp_path: Path, command: str, sig: signal.Signals
) -> None:
    scenario = _slow_scenario(tmp_path)
    out = tmp_path / "out.json"
    extra = ["--json", str(out)] if command == "run" else ["--out", str(out)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "apfnav", command, str(scenario), *extra],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        _wait_for_worker(proc)
        sent = time.monotonic()
        proc.send_signal(sig)
        proc.wait(timeout=BOUND)
        took = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.stderr is not None
    err = proc.stderr.read()
    proc.stderr.close()
    assert took < BOUND
    assert proc.returncode == 128 + sig
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if not line.startswith("apfnav: compiling")]
    assert lines == [f"apfnav: interrupted ({sig.name}); no output written by the interrupted step"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slow.json"]  # nothing written


# --- animate before its first frame, bench on a folder of mixed files: nothing half-written ---

DATA = Path(__file__).parent / "data" / "barn"


def _interrupt_when(
    argv: list[str], ready: Any, sig: signal.Signals, timeout: float = 300.0
) -> tuple[int, str, float]:
    """Start ``apfnav ARGV``, send ``sig`` once ``ready()`` holds; (exit code, stderr, took)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "apfnav", *argv],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        end = time.monotonic() + timeout
        while not ready():
            assert proc.poll() is None, "the command ended before it could be interrupted"
            assert time.monotonic() < end, "the moment to interrupt never came"
            time.sleep(0.02)
        sent = time.monotonic()
        proc.send_signal(sig)
        proc.wait(timeout=BOUND)
        took = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.stderr is not None
    err = proc.stderr.read()
    proc.stderr.close()
    return proc.returncode, err, took


def _interrupted_line(err: str, sig: signal.Signals) -> None:
    assert "Traceback" not in err and "internal error" not in err, err
    lines = [line for line in err.splitlines() if not line.startswith("apfnav: compiling")]
    assert lines == [f"apfnav: interrupted ({sig.name}); no output written by the interrupted step"]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=lambda s: s.name)
def test_animate_interrupted_before_its_first_frame(tmp_path: Path, sig: signal.Signals) -> None:
    # 20,000 discs: each frame takes seconds to draw; the signal comes once the writer has
    # opened its file, before the first frame is in it (the writer's clean-up used to fail)
    scene = tmp_path / "scene.json"
    obstacles = [
        {"position": [5.0 + (i % 200) * 0.5, 5.0 + (i // 200) * 0.5], "radius": 0.1}
        for i in range(20_000)
    ]
    scene.write_text(
        json.dumps(
            {
                "name": "slow frames",
                "iterations": 3,
                "goal": {"position": [-50.0, -50.0]},
                "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0]}],
                "obstacles": obstacles,
            }
        )
    )
    out = tmp_path / "out"
    out.mkdir()
    code, err, took = _interrupt_when(
        ["animate", str(scene), "--out", str(out / "a.gif")], lambda: any(out.iterdir()), sig
    )
    assert code == 128 + sig and took < BOUND
    _interrupted_line(err, sig)
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=lambda s: s.name)
def test_bench_on_a_folder_of_mixed_files_interrupted_while_writing(
    tmp_path: Path, sig: signal.Signals
) -> None:
    # world files beside other files; the signal comes once the first output appears, while
    # the rest (tables, figures) is still being written: no output folder at all after it
    worlds = tmp_path / "worlds"
    worlds.mkdir()
    for name in ("world_000.json", "world_149.json", "LICENSE-BARN"):
        (worlds / name).write_bytes((DATA / name).read_bytes())
    (worlds / "notes.txt").write_text("not a world\n")
    (worlds / "native").mkdir()
    out = tmp_path / "bench"
    before = {p.name for p in tmp_path.iterdir()}
    argv = ["bench", "peers", "barn", "barn-team", "--worlds", str(worlds), "--out", str(out)]
    code, err, took = _interrupt_when(
        [*argv, "--html"], lambda: {p.name for p in tmp_path.iterdir()} != before, sig
    )
    assert code == 128 + sig and took < BOUND
    _interrupted_line(err, sig)
    assert {p.name for p in tmp_path.iterdir()} == before  # nothing written, nothing left
