"""Sweeps in this process: the spec's errors, the design, the store, resuming, the report.

The Dask runs (a local cluster of worker processes) are in ``test_sweep_dask.py``.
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

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import apfnav
from apfnav import sweep
from apfnav.cli import main
from apfnav.physics.metrics import METRIC_NAMES
from apfnav.sweep import rows as sweep_rows
from apfnav.sweep.store_figures import axis_columns, curve, plot_curves
from apfnav.viz.report import build_report, wilson

#: A small scenario: one leader, one follower, 40 iterations.
BASE: dict[str, Any] = {
    "name": "tiny",
    "iterations": 40,
    "dt": 1.0,
    "goal": {"position": [20.0, 20.0]},
    "robots": [
        {"name": "leader", "role": "leader", "start": [0.0, 0.0]},
        {
            "name": "follower",
            "role": "follower",
            "follows": "leader",
            "start": [-3.0, -3.0],
            "min_distance": 2.0,
        },
    ],
    "obstacles": [{"position": [10.0, 10.0], "radius": 1.0}],
}


def spec_data(**changes: Any) -> dict[str, Any]:
    """A grid of 3 x 2 gains x 3 disc counts x 5 repeats x 2 methods = 180 scenarios."""
    data: dict[str, Any] = {
        "base": BASE,
        "seed": 11,
        "repeat": 5,
        "methods": ["perpendicular", "classic"],
        "axes": {
            "forces.k_r": [10.0, 100.0, 300.0],
            "side": ["right", "left"],
            "robots[0].start": {"random": "uniform", "low": [-4.0, -4.0], "high": [2.0, 2.0]},
            "obstacles": {
                "random": "discs",
                "count": [0, 3, 8],
                "low": [2.0, 2.0],
                "high": [18.0, 18.0],
                "radius": [0.2, 1.5],
                "clearance": 0.5,
            },
        },
    }
    data.update(changes)
    return data


def write_spec(folder: Path, data: dict[str, Any], name: str = "spec.json") -> Path:
    path = folder / name
    path.write_text(json.dumps(data), "utf-8")
    return path


def rows(table: Any) -> list[dict[str, Any]]:
    return list(table.to_pylist())


# --- the spec ------------------------------------------------------------------------------


def test_the_grid_has_every_combination_repeat_times() -> None:
    spec = sweep.parse_spec(spec_data())
    assert spec.points == 3 * 2 * 3 * 5 and spec.total == 180
    table = sweep_rows.table(spec, 0, spec.total)
    combos: dict[tuple[Any, ...], int] = {}
    for r in rows(table):
        key = (
            r["forces.k_r"],
            r["side"] if r["method"] != "classic" else "-",
            r["obstacles.count"],
        )
        combos[key] = combos.get(key, 0) + 1
    # perpendicular: 3 gains x 2 sides x 3 counts, 5 each; classic: no side, 10 each
    assert {k: v for k, v in combos.items() if k[1] != "-"} == {
        (k, s, c): 5 for k in (10.0, 100.0, 300.0) for s in ("right", "left") for c in (0, 3, 8)
    }
    assert {k: v for k, v in combos.items() if k[1] == "-"} == {
        (k, "-", c): 10 for k in (10.0, 100.0, 300.0) for c in (0, 3, 8)
    }


def test_the_methods_of_a_point_share_its_draws() -> None:
    spec = sweep.parse_spec(spec_data())
    t = rows(sweep_rows.table(spec, 0, spec.total))
    for a, b in zip(t[0::2], t[1::2], strict=True):
        assert (a["method"], b["method"]) == ("perpendicular", "classic")
        assert a["point"] == b["point"]
        assert a["robots[0].start.x"] == b["robots[0].start.x"]
        assert (
            sweep.scenario(spec, a["index"]).obstacles == sweep.scenario(spec, b["index"]).obstacles
        )


def test_random_draws_stay_in_bounds_and_the_discs_keep_clear() -> None:
    data = spec_data(design="random", samples=600, repeat=1)
    spec = sweep.parse_spec(data)
    assert spec.total == 1200
    t = sweep_rows.table(spec, 0, spec.total)
    x = t.column("robots[0].start.x").to_numpy()
    assert x.min() >= -4.0 and x.max() <= 2.0 and len(np.unique(x)) == 600  # one per point
    assert set(t.column("forces.k_r").to_pylist()) == {10.0, 100.0, 300.0}
    assert set(t.column("obstacles.count").to_pylist()) == {0, 3, 8}
    for i in range(0, spec.total, 37):
        s = sweep.scenario(spec, i)
        for o in s.obstacles:
            assert 2.0 <= o.position[0] <= 18.0 and 0.2 <= o.radius <= 1.5
            for p in [s.goal.position, *(r.start for r in s.robots)]:
                assert np.hypot(*np.subtract(o.position, p)) - o.radius > 0.5  # clearance
    other = sweep_rows.table(sweep.parse_spec(data | {"seed": 12}), 0, spec.total)
    assert not np.array_equal(other.column("robots[0].start.x").to_numpy(), x)


def test_a_row_equals_running_its_scenario_alone() -> None:
    spec = sweep.parse_spec(spec_data())
    table = rows(sweep_rows.table(spec, 0, spec.total))
    kinds = {r["status"]: r["index"] for r in reversed(table)}  # the first row of each status
    assert {"reached", "max_iterations", "collided"} <= set(kinds)  # several outcomes
    statuses = set()
    for i in sorted({*range(0, spec.total, 7), *kinds.values()}):
        result = apfnav.simulate(sweep.scenario(spec, i))
        row = table[i]
        assert row["index"] == i
        assert row["status"] == result.status
        statuses.add(result.status)
        for r, robot in enumerate(result.robots):
            assert row[f"{robot.name}.status"] == robot.status
            for m, name in enumerate(METRIC_NAMES):
                assert row[f"{robot.name}.{name}"] == result.metrics[r, m], (i, name)
    assert statuses == set(kinds)


def test_every_kind_of_field_lands_where_the_scenario_has_it() -> None:
    axes = {
        "iterations": [20, 35],
        "detection.stop_at_stall": [True, False],
        "detection.stall_window": [5, 10],
        "dt": [0.5, 1.0],
        "robots[1].min_distance": [1.0, 3.0],
        "goal.position": [[20.0, 20.0], [25.0, 5.0]],
        "obstacles[0].radius": [0.5, 2.0],
        "forces.influence_radius": [5.0, 50.0],
        "robots[0].max_step": [0.7, 5.0],
    }
    spec = sweep.parse_spec({"base": BASE, "methods": ["classic", "perpendicular"], "axes": axes})
    table = rows(sweep_rows.table(spec, 0, spec.total))
    assert spec.total == 1024 and len({r["iterations_run"] for r in table}) > 2  # early stops
    columns = axis_columns(spec)  # goal.position as .x and .y
    combos = {tuple(r[c] for c in columns) for r in table if r["method"] == "classic"}
    assert len(columns) == 10 and len(combos) == 512  # each of the 2**9 once per method
    for i in range(0, spec.total, 9):
        s = sweep.scenario(spec, i)
        row = table[i]
        assert [
            s.iterations,
            s.detection.stop_at_stall,
            s.detection.stall_window,
            s.dt,
            s.robots[1].min_distance,
            s.goal.position,
            s.obstacles[0].radius,
            s.forces.influence_radius,
            s.robots[0].max_step,
        ] == [
            row["iterations"],
            row["detection.stop_at_stall"],
            row["detection.stall_window"],
            row["dt"],
            row["robots[1].min_distance"],
            (row["goal.position.x"], row["goal.position.y"]),
            row["obstacles[0].radius"],
            row["forces.influence_radius"],
            row["robots[0].max_step"],
        ]
        result = apfnav.simulate(s)
        assert (row["status"], row["iterations_run"]) == (result.status, result.iterations)
        for r, robot in enumerate(result.robots):
            for m, name in enumerate(METRIC_NAMES):
                assert row[f"{robot.name}.{name}"] == result.metrics[r, m], (i, name)


def test_every_chunking_gives_the_same_rows() -> None:
    spec = sweep.parse_spec(spec_data(design="random", samples=2500, repeat=1))
    whole = sweep_rows.table(spec, 0, spec.total)
    for size in (1, 333, 1024, 4096):
        lo = list(range(0, spec.total, size))[:6] if size == 1 else range(0, spec.total, size)
        parts = [sweep_rows.table(spec, a, min(a + size, spec.total)) for a in lo]
        got = pa.concat_tables(parts)
        assert got.equals(whole.slice(0, got.num_rows)), size


def test_record_every_k_keeps_the_positions() -> None:
    spec = sweep.parse_spec(spec_data(record="every:10"))
    t = rows(sweep_rows.table(spec, 20, 30))
    for row in t:
        result = apfnav.simulate(sweep.scenario(spec, row["index"]))
        kept = result.trajectory[::10]
        assert np.array_equal(np.reshape(row["leader.trajectory"], (-1, 2)), kept[:, 0])
        assert np.array_equal(np.reshape(row["follower.trajectory"], (-1, 2)), kept[:, 1])


def test_a_start_drawn_inside_an_obstacle_is_invalid_not_run() -> None:
    data = spec_data()
    data["axes"] = {
        "robots[0].start": {"random": "uniform", "low": [8.0, 8.0], "high": [12.0, 12.0]}
    }
    data["repeat"] = 200
    spec = sweep.parse_spec(data)
    t = rows(sweep_rows.table(spec, 0, spec.total))
    inside = [np.hypot(r["robots[0].start.x"] - 10, r["robots[0].start.y"] - 10) <= 1.0 for r in t]
    assert 0 < sum(inside) < len(t)
    assert [r["status"] == "invalid" for r in t] == inside
    bad = [r for r, i in zip(t, inside, strict=True) if i]
    assert all(r["leader.min_clearance"] is None and r["iterations_run"] is None for r in bad)
    assert all(r["leader.status"] == "invalid" for r in bad)
    with pytest.raises(apfnav.ScenarioError, match="inside the safety distance"):
        sweep.scenario(spec, bad[0]["index"])


def test_a_toml_spec_names_its_base_file_relative_to_itself(tmp_path: Path) -> None:
    (tmp_path / "specs").mkdir()
    (tmp_path / "specs" / "tiny.json").write_text(json.dumps(BASE), "utf-8")
    (tmp_path / "specs" / "study.toml").write_text(
        'base = "tiny.json"\nmethods = "classic"\n[axes]\n"forces.k_r" = [1, 10.0]\n', "utf-8"
    )
    spec = sweep.load_spec(tmp_path / "specs" / "study.toml")
    assert spec.base == apfnav.parse_scenario(BASE) and spec.methods == ("classic",)
    assert spec.axes[0].values == (1.0, 10.0)  # 1 and 1.0: one value, one hash
    assert spec.digest == sweep.parse_spec({**spec_data(), "base": BASE, "seed": None,
        "repeat": 1, "methods": ["classic"], "axes": {"forces.k_r": [1.0, 10]}}).digest  # fmt: skip
    assert apfnav.sweep.load is sweep.load  # the facade names the subpackage


# --- bad input: exit 2, one line naming the field ------------------------------------------


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"axes": {"forces.kr": [1.0]}}, 'axes."forces.kr": unknown field path'),
        ({"axes": {"forces.k_r": []}}, 'axes."forces.k_r": empty axis'),
        ({"axes": {"forces.k_r": [1.0, -2.0]}}, 'axes."forces.k_r"[1]: Input should be greater'),
        ({"seed": None}, "seed: required: axis 'robots[0].start' draws random numbers"),
        ({"design": "random", "seed": 3}, "samples: required by a random design"),
        ({"axes": {"robots[5].k_a": [1.0]}}, 'axes."robots[5].k_a": out of range'),
        ({"method": "classic"}, "method: unknown key; did you mean 'methods'?"),
        ({"methods": ["classic", "fast"]}, "methods[1]: must be a bench method or 'perpendicular'"),
        ({"record": "most"}, "record: record must be"),
        ({"base": "paper-9"}, "base: no built-in scenario 'paper-9'"),
        (
            {"axes": {"robots[0].start": [[0.0, 0.0], [10.0, 10.5]]}},
            "axes.\"robots[0].start\"[1]: robot 'leader' starts inside the safety distance",
        ),
    ],
)
def test_a_bad_spec_is_one_line_naming_the_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], change: dict[str, Any], field: str
) -> None:
    data = spec_data()
    data.update(change)
    if data.get("seed") is None:
        data.pop("seed")
    spec = write_spec(tmp_path, data)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "store")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"{spec}: {field}" in err
    assert not (tmp_path / "store").exists()


def test_a_store_that_is_not_a_store_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = write_spec(tmp_path, spec_data())
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "keep.txt").write_text("mine", "utf-8")
    (tmp_path / "file").write_text("mine", "utf-8")
    (tmp_path / "fake").mkdir()
    (tmp_path / "fake" / "manifest.json").write_text('{"format": "other"}', "utf-8")
    for store, reason in [
        ("busy", "a folder that is not a sweep store"),
        ("file", "it is a file"),
        ("fake", "not an apfnav-sweep manifest"),
    ]:
        assert main(["sweep", str(spec), "--out", str(tmp_path / store)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and reason in err and str(tmp_path / store) in err
    assert (tmp_path / "busy" / "keep.txt").read_text("utf-8") == "mine"
    assert sorted(p.name for p in (tmp_path / "busy").iterdir()) == ["keep.txt"]
    for args in (["--status", str(tmp_path / "busy")], ["status", str(tmp_path / "nowhere")]):
        assert main(["sweep", *args]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "not a sweep store" in err


# --- the store -----------------------------------------------------------------------------


def test_run_status_resume_and_a_changed_spec(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = write_spec(tmp_path, spec_data())
    store = tmp_path / "store"
    assert main(["sweep", str(spec), "--out", str(store), "--chunk", "40"]) == 0
    assert (
        "5/5 chunks, 180/180 scenarios (5 chunks run now, 0 already done)"
        in capsys.readouterr().out
    )
    manifest = json.loads((store / "manifest.json").read_text("utf-8"))
    assert manifest["apfnav_version"] == apfnav.__version__
    assert manifest["spec_sha256"] == sweep.load_spec(spec).digest
    assert sweep.parse_spec(manifest["spec"]).digest == manifest["spec_sha256"]
    full = sweep.load(store)
    assert full.column("index").to_pylist() == list(range(180))
    # lose two chunks; the rerun computes exactly those
    (store / "chunks" / "chunk-000001.parquet").unlink()
    (store / "chunks" / "chunk-000004.parquet").unlink()
    assert main(["sweep", "--status", str(store)]) == 0
    assert "3/5 chunks, 120/180 scenarios done" in capsys.readouterr().out
    summary = sweep.run(spec, store)
    assert sorted(summary.ran) == [1, 4] and summary.skipped == (0, 2, 3)
    assert sweep.load(store).equals(full)
    # rerunning a finished sweep runs nothing
    assert sweep.run(spec, store).ran == ()
    # another spec, or another chunk size, into the same store: refused, store untouched
    changed = write_spec(tmp_path, spec_data(seed=12), "changed.json")
    assert main(["sweep", str(changed), "--out", str(store)]) == 2
    assert "holds a different sweep" in capsys.readouterr().err
    assert main(["sweep", str(spec), "--out", str(store), "--chunk", "50"]) == 2
    assert "chunk: the store was made with chunks of 40" in capsys.readouterr().err
    assert sweep.load(store).equals(full)


def test_a_killed_run_leaves_only_whole_chunks_and_resumes(tmp_path: Path) -> None:
    data = spec_data(design="random", samples=100_000, repeat=1)
    data["axes"].pop("obstacles")
    spec = write_spec(tmp_path, data)
    store = tmp_path / "store"
    cmd = [sys.executable, "-m", "apfnav", "sweep", str(spec), "--out", str(store)]
    proc = subprocess.Popen(
        [*cmd, "--chunk", "2000"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        deadline = time.monotonic() + 120
        while len(list((store / "chunks").glob("chunk-*.parquet"))) < 3:
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    done = sweep.open_store(store).done()
    assert 3 <= len(done) < 100
    for c in done:  # every file in place is complete
        assert pq.read_table(store / "chunks" / f"chunk-{c:06d}.parquet").num_rows == 2000
    summary = sweep.run(spec, store)
    assert set(summary.ran) == set(range(100)) - done and set(summary.skipped) == done
    t = sweep.load(store, complete=True)
    assert t.column("index").to_pylist() == list(range(200_000))


# --- the report ----------------------------------------------------------------------------


def test_the_report_draws_the_rates_of_the_store(tmp_path: Path) -> None:
    spec = write_spec(tmp_path, spec_data())
    sweep.run(spec, tmp_path / "store", chunk=64)
    assert main(["sweep", "report", str(tmp_path / "store"), "--out", str(tmp_path / "r")]) == 0
    names = sorted(p.name for p in (tmp_path / "r").iterdir())
    assert "success-vs-forces_k_r.png" in names and "report.md" in names
    assert "success-forces_k_r-side-perpendicular.png" in names
    t = rows(sweep.load(tmp_path / "store"))
    per = [r for r in t if r["method"] == "perpendicular" and r["forces.k_r"] == 300.0]
    rate = sum(r["status"] == "reached" for r in per) / len(per)
    c = curve(
        [np.array([r["forces.k_r"] for r in t if r["method"] == "perpendicular"])],
        np.array([r["status"] == "reached" for r in t if r["method"] == "perpendicular"], float),
        rate=True,
    )
    assert c.labels[0].tolist() == [10.0, 100.0, 300.0] and c.n.tolist() == [30, 30, 30]
    assert c.value[2] == rate
    lines = plot_curves({"perpendicular": c}, "forces.k_r", "success rate")
    assert lines[0].get_ydata().tolist() == c.value.tolist()
    md = (tmp_path / "r" / "report.md").read_text("utf-8")
    lo, hi = wilson(round(rate * 30), 30)
    assert f"| 300 | perpendicular | 30 | {rate:.4g} | [{lo:.4g}, {hi:.4g}] |" in md
    assert (c.low[2], c.high[2]) == (lo, hi)
    # the folder feeds the HTML report: its summary table and its figures
    summary = json.loads((tmp_path / "r" / "summary.json").read_text("utf-8"))
    statuses = [r["status"] for r in t if r["method"] == "classic"]
    assert summary[1] == {
        "suite": "sweep tiny",
        "method": "classic",
        "cases": 90,
        "success_rate": statuses.count("reached") / 90,
        "collision_rate": statuses.count("collided") / 90,
        "stall_rate": statuses.count("stalled") / 90,
        "timeout_rate": statuses.count("max_iterations") / 90,
        "invalid": 0,
    }
    html = build_report([tmp_path / "r"])
    assert [row[1].text for row in html.tables[0].rows] == ["perpendicular", "classic"]
    assert "r/success-vs-forces_k_r.png" in [f.title for f in html.figures]
    assert main(["sweep", "report", str(tmp_path / "store"), "--out", str(tmp_path / "m"),
                 "--metric", "leader.path_length"]) == 0  # fmt: skip
    assert main(["sweep", "report", str(tmp_path / "store"), "--out", str(tmp_path / "x"),
                 "--metric", "leader.speed"]) == 2  # fmt: skip


def test_the_side_axis_takes_auto_and_each_row_equals_its_scenario_alone() -> None:
    data = spec_data(repeat=2)
    data["axes"] = {
        "side": ["right", "left", "auto"],
        "robots[0].start": data["axes"]["robots[0].start"],
        "obstacles": data["axes"]["obstacles"],
    }
    spec = sweep.parse_spec(data)
    table = rows(sweep_rows.table(spec, 0, spec.total))
    assert spec.total == 3 * 3 * 2 * 2
    assert [r["side"] for r in table[:2]] == ["right", "right"]  # the axis's own column
    for i, row in enumerate(table):
        s = sweep.scenario(spec, i)
        assert s.method == row["method"]
        if s.method == "perpendicular":
            assert s.side == row["side"]
        result = apfnav.simulate(s)
        assert (row["status"], row["iterations_run"]) == (result.status, result.iterations)
        for r, robot in enumerate(result.robots):
            for m, name in enumerate(METRIC_NAMES):
                assert row[f"{robot.name}.{name}"] == result.metrics[r, m], (i, name)
    # the automatic side is a method of its own: some run of it ends otherwise than right's
    auto = [i for i, r in enumerate(table) if r["side"] == "auto" and r["method"] != "classic"]
    lengths = [
        (table[i]["leader.path_length"], apfnav.simulate(sweep.scenario(spec, i), side="right"))
        for i in auto
    ]
    assert any(a != right.robots[0].path_length for a, right in lengths)
