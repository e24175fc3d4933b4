"""The batch engine equals single runs, bit for bit; record modes; packing; the CLI command."""

from __future__ import annotations

import importlib.util
import itertools
import json
import math
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from apfnav import Scenario, ScenarioBatch, builtin, parse_scenario, simulate, simulate_batch
from apfnav.cli import main
from apfnav.engine.batch import parse_record

N_GENERATED = 220


def _free_point(rng: np.random.Generator, obstacles: list[dict], margin: float) -> list[float]:
    # a point outside every obstacle's radius + margin (so validation accepts it)
    while True:
        p = rng.uniform(-30.0, 30.0, 2)
        if all(
            math.hypot(p[0] - o["position"][0], p[1] - o["position"][1]) - o["radius"] > margin
            for o in obstacles
        ):
            return [float(p[0]), float(p[1])]


def generated_scenario(seed: int) -> Scenario:
    """A random valid scenario: 1-4 robots (leader, followers, chains), 0-40 obstacles."""
    rng = np.random.default_rng(seed)
    d_s = float(rng.choice([0.0, 0.0, 0.5]))
    obstacles = [
        {
            "position": [float(v) for v in rng.uniform(-25.0, 25.0, 2)],
            "radius": float(rng.choice([0.0, 0.0, rng.uniform(0.1, 2.0)])),
        }
        for _ in range(int(rng.integers(0, 41)))
    ]
    n_robots = int(rng.integers(1, 5))
    robots = []
    for i in range(n_robots):
        robot = {
            "name": f"r{i}",
            "role": "leader" if i == 0 else "follower",
            "start": _free_point(rng, obstacles, d_s + 0.01),
            "k_a": float(rng.uniform(0.5, 2.0)),
        }
        if i > 0:
            robot["follows"] = f"r{int(rng.integers(0, i))}"
            robot["min_distance"] = float(rng.uniform(0.0, 4.0))
        if rng.random() < 0.3:
            robot["max_step"] = float(rng.uniform(0.5, 3.0))
        robots.append(robot)
    influence = float(rng.choice([math.inf, rng.uniform(2.0, 15.0)]))
    return parse_scenario(
        {
            "name": f"generated-{seed}",
            "iterations": int(rng.integers(1, 60)),
            "method": str(rng.choice(["classic", "perpendicular"])),
            "side": str(rng.choice(["right", "left"])),
            "dt": float(rng.uniform(0.2, 2.0)),
            "forces": {
                "k_r": float(rng.uniform(1.0, 150.0)),
                "safety_distance": d_s,
                "epsilon": float(rng.choice([1e-3, 0.1])),
                "influence_radius": influence,
            },
            "goal": {"position": _free_point(rng, obstacles, d_s + 0.01), "tolerance": 2.0},
            "robots": robots,
            "obstacles": obstacles,
        },
        source=f"generated-{seed}",
    )


@pytest.fixture(scope="module")
def mixed() -> list[Scenario]:
    paper = [builtin("paper-1"), builtin("paper-2")]
    variants = [s.with_overrides(method="classic") for s in paper] + [
        s.with_overrides(side="left") for s in paper
    ]
    return paper + variants + [generated_scenario(seed) for seed in range(N_GENERATED)]


def test_mixed_set_covers_what_it_claims(mixed: list[Scenario]) -> None:
    assert len(mixed) >= 200
    sizes = {(len(s.robots), len(s.obstacles)) for s in mixed}
    assert len(sizes) > 50
    assert {s.method for s in mixed} == {"classic", "perpendicular"}
    assert {s.side for s in mixed} == {"right", "left"}
    assert any(len(s.robots) == 1 for s in mixed) and any(len(s.robots) >= 3 for s in mixed)
    assert any(math.isfinite(s.forces.influence_radius) for s in mixed)
    assert any(math.isfinite(r.max_step) for s in mixed for r in s.robots)


def test_batch_equals_single_runs_bit_for_bit(mixed: list[Scenario]) -> None:
    out = simulate_batch(mixed, record="full")
    assert len(out) == len(mixed)
    for b, scenario in enumerate(mixed):
        single = simulate(scenario)
        batched = out.result(b)
        np.testing.assert_array_equal(batched.trajectory, single.trajectory, strict=True)
        np.testing.assert_array_equal(batched.force, single.force, strict=True)
        np.testing.assert_array_equal(batched.metrics, single.metrics, strict=True)
        assert batched.status == single.status
    # the paper scenarios come out as the paper says
    assert out.result(0).leader.reached_at == 64
    assert out.result(2).status == "stalled"


def test_record_modes_give_the_same_metrics(mixed: list[Scenario]) -> None:
    subset = mixed[:40]
    full = simulate_batch(subset, record="full")
    every = simulate_batch(subset, record="every:7")
    only = simulate_batch(subset, record="metrics")
    np.testing.assert_array_equal(every.metrics, full.metrics)
    np.testing.assert_array_equal(only.metrics, full.metrics)
    assert only.trajectories is None
    for b in range(len(subset)):
        np.testing.assert_array_equal(every.trajectory(b), full.trajectory(b)[::7])
        np.testing.assert_array_equal(every.force(b), full.force(b)[::7])
        assert only.summary(b)["status"] == full.result(b).status
        assert only.status(b) == every.status(b) == full.status(b) == full.result(b).status
    with pytest.raises(ValueError, match="keeps no trajectory"):
        only.trajectory(0)


def test_threads_do_not_change_results(mixed: list[Scenario]) -> None:
    one = simulate_batch(mixed[:60], record="full", threads=1, chunk=7)
    two = simulate_batch(mixed[:60], record="full", threads=2)
    np.testing.assert_array_equal(one.trajectories, two.trajectories)
    np.testing.assert_array_equal(one.metrics, two.metrics)


def test_default_calls_are_of_equal_work_and_change_no_result(
    mixed: list[Scenario], monkeypatch: pytest.MonkeyPatch
) -> None:
    from apfnav.engine import batch as engine

    batch = ScenarioBatch.from_scenarios(mixed[:60])
    work = batch.iterations * batch.n_robots * (batch.n_obstacles + 1)
    whole: list[int] = []
    one = simulate_batch(batch, record="full", progress=whole.append)
    assert whole == [60]  # far below a call's work: one call
    monkeypatch.setattr(engine, "_CALL_WORK", int(work.sum()) // 5)
    calls = engine._calls(engine._running_work(batch), None)
    assert len(calls) in (5, 6)
    assert calls[0][0] == 0 and calls[-1][1] == 60
    assert all(b1 > b0 for b0, b1 in calls)
    assert all(a[1] == b[0] for a, b in itertools.pairwise(calls))
    # equal work: each call within one scenario's work of the share
    share = work.sum() / len(calls)
    for b0, b1 in calls:
        assert abs(work[b0:b1].sum() - share) <= work.max()
    seen: list[int] = []
    split = simulate_batch(batch, record="full", progress=seen.append)
    assert seen == [b1 - b0 for b0, b1 in calls]
    np.testing.assert_array_equal(split.trajectories, one.trajectories)
    np.testing.assert_array_equal(split.metrics, one.metrics)
    assert engine._calls(engine._running_work(batch), 25) == [(0, 25), (25, 50), (50, 60)]


def test_overrides_apply_to_every_scenario() -> None:
    out = simulate_batch([builtin("paper-1")] * 3, method="classic", iterations=50)
    assert [out.result(b).status for b in range(3)] == ["stalled"] * 3
    assert out.trajectory(2).shape == (51, 1, 2)
    # the classic run stays on the diagonal, exactly
    np.testing.assert_array_equal(out.trajectory(1)[:, 0, 0], out.trajectory(1)[:, 0, 1])


def test_detection_and_early_stop_follow_each_scenario(mixed: list[Scenario]) -> None:
    # paper-1 classic stalls at 34 and stop_at_stall ends it at 44; with dt = 12 it oscillates
    # with period 2 and stops at 28 (see test_metrics); a scenario's own [detection] table is
    # honoured per scenario, and batch equals simulate bit for bit, violations included.
    classic = builtin("paper-1").with_overrides(method="classic")
    stopping = classic.with_overrides(detection={"stop_at_stall": True})
    bouncing = stopping.with_overrides(dt=12.0)
    scenarios = [stopping, bouncing, classic, *mixed[:20]]
    for record in ("full", "every:3", "metrics"):
        out = simulate_batch(scenarios, record=record)
        assert out.iterations_run[:3].tolist() == [44, 28, 100]
        for b, scenario in enumerate(scenarios):
            single = simulate(scenario)
            np.testing.assert_array_equal(out.metrics_of(b), single.metrics, strict=True)
            assert out.summary(b)["iterations"] == single.iterations
            if record == "full":
                batched = out.result(b)
                np.testing.assert_array_equal(batched.trajectory, single.trajectory, strict=True)
                assert batched.to_json() == single.to_json()
            elif record == "every:3":
                np.testing.assert_array_equal(out.trajectory(b), single.trajectory[::3])
            if record != "full":  # settling needs every position: not claimed from a part
                assert all(r["settled_at"] is None for r in out.summary(b)["robots"])
            lead = out.summary(b)["robots"][scenario.leader_index]
            assert lead["path_ratio"] == single.leader.path_ratio
    # an override applies to every scenario, like simulate's
    out = simulate_batch([classic, classic], stop_at_stall=True, stall_window=5)
    single = simulate(classic, stop_at_stall=True, stall_window=5)
    assert out.iterations_run.tolist() == [single.iterations] * 2
    assert single.iterations < 44


def test_padded_arrays_pack_to_the_same_runs() -> None:
    # Three scenarios with 3, 1 and 0 obstacles, given padded to 3 with NaN in the unused
    # slots: the padding never reaches the loop, so each equals its unpadded single run.
    rng = np.random.default_rng(7)
    obstacles = rng.uniform(20.0, 80.0, (3, 3, 2))
    counts = np.array([3, 1, 0])
    padded = obstacles.copy()
    for b, n in enumerate(counts):
        padded[b, n:] = np.nan
    start = np.zeros((3, 1, 2))
    packed = ScenarioBatch.from_arrays(
        start=start, goal=[100.0, 100.0], obstacles=padded, n_obstacles=counts, dt=2.0
    )
    out = simulate_batch(packed)
    for b, n in enumerate(counts):
        data = builtin("paper-1").model_dump()
        data["obstacles"] = [{"position": [float(v) for v in p]} for p in obstacles[b, :n]]
        scenario = parse_scenario(data, source="padded")
        np.testing.assert_array_equal(out.trajectory(b), simulate(scenario).trajectory)
    assert packed.interactions == 100 * (3 + 1 + 0)


def test_bad_input_is_refused() -> None:
    with pytest.raises(ValueError, match="record"):
        parse_record("every:0")
    with pytest.raises(ValueError, match="record"):
        simulate_batch([builtin("paper-1")], record="some")
    with pytest.raises(ValueError, match="dtype"):
        simulate_batch([builtin("paper-1")], dtype="float16")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="at least one"):
        simulate_batch([])
    with pytest.raises(ValueError, match="finite"):
        ScenarioBatch.from_arrays(
            start=np.full((1, 1, 2), np.nan), goal=[1.0, 1.0], obstacles=np.zeros((1, 0, 2))
        )
    with pytest.raises(ValueError, match="target"):
        ScenarioBatch.from_arrays(
            start=np.zeros((1, 2, 2)), goal=[1.0, 1.0], obstacles=np.zeros((1, 0, 2)), target=[0, 1]
        )


def _write(folder: Path, name: str, scenario: Scenario) -> Path:
    path = folder / name
    path.write_text(scenario.model_dump_json(), encoding="utf-8")
    return path


def test_cli_batch_writes_one_line_per_scenario(tmp_path: Path) -> None:
    folder = tmp_path / "in"
    folder.mkdir()
    for seed in range(3):
        _write(folder, f"g{seed}.json", generated_scenario(seed))
    out = tmp_path / "results.jsonl"
    code = main(["batch", str(folder), str(folder / "g1.json"), "paper-1", "--out", str(out)])
    assert code == 0
    lines = [json.loads(line) for line in out.read_text("utf-8").splitlines()]
    # the folder (sorted), the file again, the built-in
    assert [r["scenario"] for r in lines] == [
        "generated-0",
        "generated-1",
        "generated-2",
        "generated-1",
        "paper-1",
    ]
    assert lines[-1]["status"] == "reached" and lines[-1]["robots"][0]["reached_at"] == 64
    assert "trajectory" not in lines[-1]["robots"][0]  # record defaults to metrics
    code = main(
        ["batch", str(folder / "g*.json"), "--out", str(out), "--record", "full", "--dtype",
         "float32"]
    )  # fmt: skip
    assert code == 0
    lines = [json.loads(line) for line in out.read_text("utf-8").splitlines()]
    assert len(lines) == 3 and lines[0]["dtype"] == "float32"
    assert len(lines[0]["robots"][0]["trajectory"]) == lines[0]["iterations"] + 1


def test_cli_batch_bad_input_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "x", "goal": {"position": [1, 1]}, "robots": []}', "utf-8")
    good = _write(tmp_path, "good.json", generated_scenario(5))
    out = tmp_path / "results.jsonl"
    assert main(["batch", str(good), str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "bad.json" in err and "robots" in err and "Traceback" not in err
    assert not out.exists()
    assert main(["batch", str(tmp_path / "none*.toml"), "--out", str(out)]) == 2
    assert "no scenario" in capsys.readouterr().err
    assert main(["batch", str(good), "--out", str(out), "--record", "every:x"]) == 2
    assert not out.exists()
    blocked = tmp_path / "file"
    blocked.write_text("", "utf-8")
    assert main(["batch", str(good), "--out", str(blocked / "results.jsonl")]) == 2
    assert "cannot write" in capsys.readouterr().err


def _baselines() -> ModuleType:
    # benchmarks/ is not installed; load its baselines by path
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "baselines.py"
    spec = importlib.util.spec_from_file_location("apfnav_bench_baselines", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", ["numpy_run", "python_run"])
def test_benchmark_baselines_give_apfnav_trajectories(name: str) -> None:
    # The benchmark compares apfnav with these; they must compute the same motion (to 1e-12
    # of the path's scale: only the summation order differs).
    baselines = _baselines()
    run = getattr(baselines, name)
    rng = np.random.default_rng(21)
    cases = [
        ScenarioBatch.from_scenarios([s.with_overrides(method=m)])
        for s in (builtin("paper-1"), builtin("paper-2"))
        for m in ("classic", "perpendicular")
    ]
    cases.append(
        ScenarioBatch.from_arrays(
            start=rng.uniform(0.0, 10.0, (6, 3, 2)),
            goal=[100.0, 100.0],
            obstacles=rng.uniform(20.0, 80.0, (6, 12, 2)),
            radius=rng.uniform(0.0, 1.0, (6, 12)),
            target=[-1, 0, 1],
            min_distance=2.0,
            max_step=2.0,
            safety_distance=0.2,
            influence_radius=15.0,
            side=[1.0, -1.0, 0.0, 1.0, -1.0, 0.0],
            iterations=60,
        )
    )
    for batch in cases:
        out = simulate_batch(batch)
        expected = np.stack([out.trajectory(b) for b in range(len(batch))], axis=1)
        got = run(**baselines.padded(batch))
        assert got.shape == expected.shape
        assert np.abs(got - expected).max() <= 1e-12 * max(1.0, np.abs(expected).max())


def test_cache_stamp_covers_every_compiled_module(tmp_path: Path) -> None:
    # Numba alone would keep a cached kernel.run compiled with old laws after an edit of
    # laws.py; apfnav stamps its cache entries with all its compiled modules instead.
    from apfnav.physics import _cache, kernel

    (tmp_path / "laws.py").write_text("import numba\nA = 1\n", "utf-8")
    (tmp_path / "kernel.py").write_text("import numba\nB = 2\n", "utf-8")
    (tmp_path / "cli.py").write_text("import click\n", "utf-8")
    before = _cache.package_digest(tmp_path)
    (tmp_path / "cli.py").write_text("import click  # not compiled: no effect\n", "utf-8")
    assert _cache.package_digest(tmp_path) == before
    (tmp_path / "laws.py").write_text("import numba\nA = 3\n", "utf-8")
    assert _cache.package_digest(tmp_path) != before
    assert _cache.install()  # idempotent
    locator = kernel.run._cache._impl.locator
    assert isinstance(locator, _cache._PackageStamp)
    assert locator.get_source_stamp()[1] == _cache.package_digest()
