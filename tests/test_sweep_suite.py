"""Sweeps over a bench suite (``suite = "sarog"``): every case crossed with the axes.

The rows equal running the same cases with the axis values through ``simulate_batch``
directly; a suite sweep resumes, refuses another spec or another version of the suite, and
its report groups by axis value over all cases and by case.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import apfnav
from apfnav import simulate_batch, sweep
from apfnav.bench import SUITES, build_suite
from apfnav.bench.methods import configure
from apfnav.cli import main
from apfnav.engine.packing import ScenarioBatch
from apfnav.physics.metrics import METRIC_NAMES
from apfnav.sweep import rows as sweep_rows

#: Every sarog case (240) x two gains x two methods: 960 scenarios.
SAROG: dict[str, Any] = {
    "suite": "sarog",
    "methods": ["perpendicular", "classic"],
    "axes": {"forces.k_r": [10.0, 1000.0]},
}


def write(folder: Path, data: dict[str, Any], name: str = "spec.json") -> Path:
    path = folder / name
    path.write_text(json.dumps(data), "utf-8")
    return path


def test_a_suite_sweep_equals_simulate_batch_of_its_cases_row_for_row() -> None:
    spec = sweep.parse_spec(SAROG)
    cases = build_suite("sarog")
    assert spec.cases == len(cases) == 240 and spec.total == 960
    assert spec.robot_names == ("leader", "follower") and spec.name == "sarog"
    table = sweep_rows.table(spec, 0, spec.total).to_pylist()
    # the same cases, run directly: case slowest, then the gain, then the method
    direct = [
        c.scenario.with_overrides(method=m, forces={**c.scenario.forces.model_dump(), "k_r": k_r})
        for c in cases
        for k_r in (10.0, 1000.0)
        for m in ("perpendicular", "classic")
    ]
    result = simulate_batch(ScenarioBatch.from_scenarios(direct))
    assert len(table) == len(direct) == 960
    statuses = set()
    for b, row in enumerate(table):
        s = direct[b]
        assert (row["index"], row["case"]) == (b, cases[b // 4].case)
        assert (row["forces.k_r"], row["method"]) == (s.forces.k_r, s.method)
        assert row["side"] == (None if s.method == "classic" else "right")
        run = result.result(b)
        assert (row["status"], row["iterations_run"]) == (run.status, result.iterations_run[b])
        statuses.add(run.status)
        metrics = result.metrics_of(b)
        for r, robot in enumerate(run.robots):
            assert row[f"{robot.name}.status"] == robot.status
            for m, name in enumerate(METRIC_NAMES):
                assert row[f"{robot.name}.{name}"] == metrics[r, m], (b, name)
        if len(s.robots) == 1:  # a solo case: its follower's columns are null
            assert row["follower.status"] is None and row["follower.path_length"] is None
    assert {"reached", "stalled"} <= statuses  # several outcomes, not one
    # the sweep's scenario i is the case as run
    for i in (0, 5, 333, 959):
        assert sweep.scenario(spec, i) == direct[i]
    # the perpendicular method reaches the goal on the aligned cases far more than classic
    rate = {
        m: np.mean([r["status"] == "reached" for r in table if r["method"] == m])
        for m in ("perpendicular", "classic")
    }
    assert rate["perpendicular"] > rate["classic"] + 0.3


def test_bench_methods_and_a_case_filter_and_a_random_design() -> None:
    data = {
        "suite": {"name": "clutter", "seed": 3, "cases": ["d0.05-*", "d0.20-s0[01]"]},
        "design": "random",
        "samples": 3,
        "seed": 5,
        "methods": ["perpendicular-left", "auto", "random-escape"],
        "axes": {
            "robots[0].start": {"random": "uniform", "low": [0.5, 0.5], "high": [1.5, 1.5]},
            "side": ["left", "auto"],
        },
    }
    spec = sweep.parse_spec(data)
    assert spec.suite is not None and spec.suite.cases[-2:] == ("d0.20-s00", "d0.20-s01")
    assert spec.cases == 12 and spec.total == 12 * 3 * 3
    cases = {c.case: c for c in build_suite("clutter", seed=3)}
    table = sweep_rows.table(spec, 0, spec.total).to_pylist()
    direct = []
    for row in table:
        s = configure(row["method"], cases[row["case"]])
        robots = s.parameters()["robots"]
        robots[0]["start"] = [row["robots[0].start.x"], row["robots[0].start.y"]]
        direct.append(s.with_overrides(robots=robots, side=row["side"]))  # classic ignores it
    assert {r["side"] for r in table} == {"left", "auto"}  # the side axis's column
    valid = [i for i, r in enumerate(table) if r["status"] != "invalid"]
    result = simulate_batch(ScenarioBatch.from_scenarios([direct[i] for i in valid]))
    for b, i in enumerate(valid):
        row, run = table[i], result.result(b)
        assert sweep.scenario(spec, i) == direct[i]
        assert row["status"] == run.status
        assert (
            row["leader.path_length"] == result.metrics_of(b)[0, METRIC_NAMES.index("path_length")]
        )
    # each (case, point) is drawn once and shared by the methods
    starts = {(r["case"], r["point"]): r["robots[0].start.x"] for r in table}
    assert len(starts) == 36 and len(set(starts.values())) == 36


def test_resume_refusal_and_a_new_version_of_the_suite(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    spec = write(tmp_path, SAROG)
    store = tmp_path / "store"
    assert main(["sweep", str(spec), "--out", str(store), "--chunk", "200"]) == 0
    manifest = json.loads((store / "manifest.json").read_text("utf-8"))
    assert manifest["suite"] == {"name": "sarog", "version": 1}
    assert manifest["spec"]["suite"]["cases"][0] == "h000-paper-n1-solo"
    assert "base" not in manifest["spec"]
    full = sweep.load(store)
    assert full.equals(sweep_rows.table(sweep.parse_spec(SAROG), 0, 960))  # any chunking
    (store / "chunks" / "chunk-000002.parquet").unlink()
    summary = sweep.run(spec, store)
    assert summary.ran == (2,) and summary.skipped == (0, 1, 3, 4)
    assert sweep.load(store).equals(full)
    # another spec into the store: refused, the store untouched
    other = write(tmp_path, {**SAROG, "suite": {"name": "sarog", "seed": 1}}, "other.json")
    assert main(["sweep", str(other), "--out", str(store)]) == 2
    assert "holds a different sweep" in capsys.readouterr().err
    # a new version of the suite: the spec no longer matches the store, nor the store's spec
    bumped = dataclasses.replace(SUITES["sarog"], version=2)
    monkeypatch.setitem(SUITES, "sarog", bumped)
    assert main(["sweep", str(spec), "--out", str(store)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "suite.version: version 1 of suite 'sarog' asked" in err
    assert "this apfnav builds version 2" in err
    assert main(["sweep", "--status", str(store)]) == 2
    assert "manifest.json: suite.version" in capsys.readouterr().err
    monkeypatch.undo()
    assert sweep.load(store).equals(full)


def test_the_report_of_a_suite_sweep_groups_by_axis_and_by_case(tmp_path: Path) -> None:
    data = {**SAROG, "suite": {"name": "sarog", "cases": ["h045-*"]}}
    sweep.run(sweep.parse_spec(data), tmp_path / "store", chunk=64)
    assert main(["sweep", "report", str(tmp_path / "store"), "--out", str(tmp_path / "r")]) == 0
    assert (tmp_path / "r" / "success-vs-forces_k_r.png").is_file()
    md = (tmp_path / "r" / "report.md").read_text("utf-8")
    t = sweep.load(tmp_path / "store").to_pylist()
    assert len(t) == 20 * 4
    # success over every case at one gain, and per case over the gains
    per = [r for r in t if r["method"] == "perpendicular" and r["forces.k_r"] == 10.0]
    k = sum(r["status"] == "reached" for r in per)
    lo, hi = apfnav.viz.report.wilson(k, 20)
    assert f"| 10 | perpendicular | 20 | {k / 20:.4g} | [{lo:.4g}, {hi:.4g}] |" in md
    assert "## success rate per case of suite sarog (version 1, seed 0)" in md
    case = [r for r in t if r["case"] == "h045-room-n3-team" and r["method"] == "classic"]
    k = sum(r["status"] == "reached" for r in case)
    lo, hi = apfnav.viz.report.wilson(k, 2)
    assert f"| h045-room-n3-team | classic | 2 | {k / 2:.4g} | [{lo:.4g}, {hi:.4g}] |" in md


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"suite": "sarogg"}, "suite: no suite 'sarogg'; did you mean 'sarog'?"),
        ({"suite": "barn"}, "suite: suite 'barn' reads world files"),
        ({"base": "paper-1"}, "suite: give a base scenario or a suite, not both"),
        ({"suite": None, "base": {"suite": "sarog"}}, "base.suite: a suite is the spec's own key"),
        ({"suite": {"name": "sarog", "cases": ["x*"]}}, "suite.cases[0]: matches no case"),
        ({"suite": {"name": "sarog", "seeds": 1}}, "suite.seeds: unknown key"),
        ({"suite": {"name": "sarog", "version": 7}}, "suite.version: version 7"),
        (
            {"axes": {"robots[1].start": [[0.0, 1.0]]}},
            "axes.\"robots[1].start\": out of range: suite case 'h000-paper-n1-solo' has 1",
        ),
        (
            {"axes": {"obstacles[2].radius": [1.0]}},
            "axes.\"obstacles[2].radius\": out of range: suite case 'h000-paper-n1-solo' has 1",
        ),
        (
            {"axes": {"obstacles": {"random": "discs", "count": 2, "low": [0, 0], "high": [1, 1]}}},
            'axes."obstacles": a suite\'s cases bring their own obstacles',
        ),
        ({"methods": ["perpendicular", "fast"]}, "methods[1]: must be a bench method"),
    ],
)
def test_a_bad_suite_spec_is_one_line_naming_the_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], change: dict[str, Any], field: str
) -> None:
    data = {k: v for k, v in {**SAROG, **change}.items() if v is not None}
    spec = write(tmp_path, data)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "store")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"{spec}: {field}" in err, err
    assert not (tmp_path / "store").exists()


def test_the_readme_suite_spec_is_a_valid_sweep() -> None:
    import re

    readme = (Path(__file__).parents[1] / "README.md").read_text("utf-8")
    text = next(b for b in re.findall(r"```toml\n(.*?)```", readme, re.S) if "suite = " in b)
    spec = sweep.parse_spec(apfnav.world.scenario.parse_text(text, "toml", source="README"))
    assert spec.suite is not None and (spec.suite.name, spec.suite.version) == ("sarog", 1)
    assert spec.total == 240 * 4 * 3 and spec.methods == ("perpendicular", "classic", "auto")
