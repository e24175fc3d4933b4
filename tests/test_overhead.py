"""The Python around the compiled code: what is derived once per scenario, and stays exact."""

from __future__ import annotations

import gc
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from apfnav import Scenario, ScenarioBatch, builtin, simulate, simulate_batch
from apfnav.engine import scenario_tables
from apfnav.engine.results import _CHUNK
from apfnav.world.cache import ScenarioCache

NAMES = ("paper-1", "paper-2", "unicycle-pair", "polygon-corridor", "moving-crossing")


@pytest.fixture(scope="module")
def worlds() -> list[Scenario]:
    return [builtin(name) for name in NAMES]


def test_a_cache_entry_lives_as_long_as_its_scenario() -> None:
    cache: ScenarioCache[list[str]] = ScenarioCache()
    calls: list[str] = []

    def names(s: Scenario) -> list[str]:
        calls.append(s.name)
        return s.robot_names

    s = builtin("paper-2")
    first = cache.get(s, names)
    assert cache.get(s, names) is first and calls == ["paper-2"]
    twin = s.model_copy()  # equal, but another object: its own entry
    assert cache.get(twin, names) == first and calls == ["paper-2", "paper-2"]
    assert len(cache) == 2
    del s, twin
    gc.collect()
    assert len(cache) == 0
    # a new object, even at a reused address, is computed afresh
    other = builtin("paper-1")
    assert cache.get(other, names) == ["leader"] and calls[-1] == "paper-1"


def _same_table(a: np.ndarray, b: np.ndarray) -> None:
    assert a.dtype == b.dtype and a.shape == b.shape
    for name in a.dtype.names or ():
        np.testing.assert_array_equal(a[name], b[name], strict=True)
    if a.dtype.names is None:
        np.testing.assert_array_equal(a, b, strict=True)


def test_packing_from_kept_tables_equals_building_them(worlds: list[Scenario]) -> None:
    mixed = [*worlds, worlds[1], worlds[0].model_copy()]  # repeated and equal objects too
    batch = ScenarioBatch.from_scenarios(mixed)
    assert scenario_tables.to_arrays(worlds[1]) is scenario_tables.to_arrays(worlds[1])
    for b, scenario in enumerate(mixed):
        fresh = scenario_tables._build(scenario)  # what to_arrays keeps, built anew
        r0, r1 = batch.robot_offsets[b], batch.robot_offsets[b + 1]
        _same_table(batch.robots[r0:r1], fresh.robots)
        _same_table(batch.scalars[b : b + 1], fresh.scalars)
        for kind, offsets, want in zip(
            batch.obstacles, batch.obstacle_offsets, fresh.obstacles, strict=True
        ):
            _same_table(kind[offsets[b] : offsets[b + 1]], want)
    assert batch.n_obstacles.tolist() == [
        sum(len(t) for t in scenario_tables._build(s).obstacles) for s in mixed
    ]
    assert batch.interactions == int(np.sum(batch.iterations * batch.n_robots * batch.n_obstacles))


def test_overrides_pack_the_scenario_as_run(worlds: list[Scenario]) -> None:
    batch = ScenarioBatch.from_scenarios(worlds, method="classic", iterations=7)
    assert batch.iterations.tolist() == [7] * len(worlds)
    assert batch.scenarios is not None
    for b, s in enumerate(batch.scenarios):
        assert s.method == "classic" and s is not worlds[b]
        _same_table(batch.scalars[b : b + 1], scenario_tables._build(s).scalars)


def _metrics_view(record: dict[str, Any], record_option: str) -> dict[str, Any]:
    # a full record as record="metrics" gives it: nothing per position, the first episodes only
    dropped = ("leader_follower_distance", "obstacle_positions", "dtype")
    out = {k: v for k, v in record.items() if k not in dropped}
    per_position = ("trajectory", "heading", "formation_error")
    out["robots"] = [
        {k: v for k, v in r.items() if not k.startswith(per_position)}
        | {"violations": r["violations"][:1], "settled_at": None}
        for r in record["robots"]
    ]
    return out | {"record": record_option, "dtype": record["dtype"]}


def test_summaries_equal_the_full_results(worlds: list[Scenario]) -> None:
    full = simulate_batch(worlds)
    short = simulate_batch(worlds, record="metrics")
    for b, (long, brief) in enumerate(zip(full.summaries(), short.summaries(), strict=True)):
        single = simulate(worlds[b])
        assert long == single.to_dict() | {"dtype": "float64"}
        assert brief == _metrics_view(long, "metrics")
        assert long["status"] == single.status == short.status(b)
        assert long["robots"] == [r.to_dict() for r in single.robots]
        assert long["parameters"] == worlds[b].parameters()


def test_records_of_one_scenario_share_its_parameters(worlds: list[Scenario]) -> None:
    out = simulate_batch([worlds[0], worlds[0]], record="metrics")
    first, second = out.summaries()
    assert first["parameters"] is second["parameters"]
    assert first["parameters"] == worlds[0].parameters()


def test_a_result_computes_its_status_codes_when_not_given(worlds: list[Scenario]) -> None:
    out = simulate_batch(worlds)
    for b, s in enumerate(worlds):
        given = out.result(b)
        alone = type(given)(
            scenario=s,
            trajectory=given.trajectory,
            force=given.force,
            metrics=given.metrics,
            violations=given.violations,
            heading=given.heading,
        )
        assert alone.codes is None and given.codes is not None
        assert alone.to_dict() == given.to_dict()
        assert [r.status for r in alone.robots] == [r.status for r in given.robots]


def test_interactions_follow_the_iterations_set_after_packing(worlds: list[Scenario]) -> None:
    # the sweep sets each scenario's iterations in a packed batch's scalars
    batch = ScenarioBatch.from_arrays(
        start=np.zeros((3, 1, 2)), goal=[10.0, 10.0], obstacles=np.full((3, 2, 2), 5.0)
    )
    assert batch.interactions == 3 * 100 * 2
    batch.scalars["iterations"] = [1, 2, 3]
    assert batch.interactions == (1 + 2 + 3) * 2
    assert batch.n_obstacles.tolist() == [2, 2, 2]


def _mixed() -> list[Scenario]:
    # every method, robot model and obstacle kind, a run given by its duration, collisions
    from apfnav import parse_scenario
    from apfnav.world.registry import BUILTIN

    out = [builtin(name) for name in BUILTIN]
    out += [s.with_overrides(method="classic") for s in out[:5]]
    timed = {k: v for k, v in builtin("paper-1").parameters().items() if k != "iterations"}
    out.append(parse_scenario(timed | {"name": "timed", "duration": 60.0}))
    for name, safety in (("paper-2", 2.0), ("v-formation", 3.0), ("moving-crossing", 3.0)):
        near = builtin(name).parameters()  # violations of robots and obstacles
        near["forces"]["safety_distance"] = safety
        out.append(parse_scenario(near | {"name": f"near {name}"}))
    return out


def _kept_view(full: dict[str, Any], option: str, stride: int) -> dict[str, Any]:
    # the record simulate() gives, as a batch keeps it with record="every:K" (stride K)
    out = _metrics_view(full, option)
    rows = -(-(full["iterations"] + 1) // stride)
    for robot, whole in zip(out["robots"], full["robots"], strict=True):
        order = list(robot)
        robot["trajectory"] = whole["trajectory"][::stride]
        order.insert(order.index("target") + 1, "trajectory")
        robot_items = {k: robot[k] for k in order}
        robot.clear()
        robot.update(robot_items)
    if rows == 1 and "obstacle_positions" in full:  # one position kept: the run's first
        tail = {k: out.pop(k) for k in ("record", "dtype")}
        out["obstacle_positions"] = {k: v[:1] for k, v in full["obstacle_positions"].items()}
        out |= tail
    return out | {"trajectory_stride": stride}


@pytest.mark.parametrize("option", ["metrics", "every:7", "every:1", "every:100000"])
def test_batch_records_equal_the_single_runs_json(option: str) -> None:
    worlds = _mixed()
    statuses = set()
    out = simulate_batch(worlds, record=option)
    records = list(out.summaries())
    for b, s in enumerate(worlds):
        full = json.loads(simulate(s).to_json()) | {"dtype": "float64"}
        want = (
            _metrics_view(full, option)
            if option == "metrics"
            else _kept_view(full, option, int(option.split(":")[1]))
        )
        got = json.loads(json.dumps(records[b], allow_nan=False))
        assert got == want, s.name
        assert list(got) == list(want) and [list(r) for r in got["robots"]] == [
            list(r) for r in want["robots"]
        ]
        assert json.dumps(out.summary(b)) == json.dumps(records[b])
        statuses.add(records[b]["status"])
    assert {"reached", "collided", "stalled", "max_iterations"} <= statuses
    violated = {r["violated"] for rec in records for r in rec["robots"]}
    assert {"leader", "obstacles[0]", "obstacles[5]"} <= violated
    assert any("reached_at_time" in r for rec in records for r in rec["robots"])


@pytest.mark.parametrize("option", ["metrics", "every:7", "every:100000", "full"])
def test_summaries_across_chunks_equal_each_summary_and_the_single_runs(
    option: str, tmp_path: Path
) -> None:
    # more scenarios than summaries() converts at once, robot counts varying between chunks:
    # summaries() (lists read once per batch and chunk) and summary(b) (the arrays) build the
    # same records, equal to simulate()'s as the option keeps them, JSON for JSON
    worlds = _mixed()
    order = [(7 * b) % len(worlds) for b in range(2 * _CHUNK + 37)]
    out = simulate_batch([worlds[i] for i in order], record=option)
    want = []
    for s in worlds:
        full = json.loads(simulate(s).to_json()) | {"dtype": "float64"}
        if option == "metrics":
            full = _metrics_view(full, option)
        elif option != "full":
            full = _kept_view(full, option, int(option.split(":")[1]))
        want.append(json.dumps(full, allow_nan=False))
    records = list(out.summaries())
    lines = [json.dumps(r, allow_nan=False) for r in records]
    assert len(lines) == len(order) > 2 * _CHUNK
    for b, (record, line) in enumerate(zip(records, lines, strict=True)):
        one = out.summary(b)
        assert record == one and line == json.dumps(one, allow_nan=False)
        assert list(record) == list(one)
        assert [list(r) for r in record["robots"]] == [list(r) for r in one["robots"]]
        assert line == want[order[b]], worlds[order[b]].name
        assert record["parameters"] == worlds[order[b]].parameters()
    assert out.save_jsonl(tmp_path / "out.jsonl").read_text().splitlines() == lines
    assert {r["status"] for r in records} == {"reached", "collided", "stalled", "max_iterations"}
    assert {len(r["robots"]) for r in records} >= {1, 2, 5}
