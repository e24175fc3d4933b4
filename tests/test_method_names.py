"""One method vocabulary: the bench's names in run, batch, animate, field and the library.

Each command given a bench method's name runs the scenario as ``apfnav bench`` configures
that method (:func:`apfnav.bench.methods.configure` of a case of the scenario): the same
trajectory, bit for bit.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import apfnav
from apfnav.bench.cases import Case
from apfnav.bench.methods import METHODS, configure
from apfnav.cli import main
from apfnav.cli.pictures import FIELD_METHODS as CLI_FIELD_METHODS
from apfnav.viz.field import FIELD_METHODS
from apfnav.world import method_names

#: A scene small and quick enough for every method: paper scenario 1 at 40 iterations.
SCENE = apfnav.builtin("paper-1").with_overrides(iterations=40)
#: Its name on the command line: a file holding it.
NAMES = list(method_names.NAMES)


def _bench(name: str, scenario: apfnav.Scenario = SCENE) -> apfnav.Result:
    # the scenario as `apfnav bench` runs the method: a case whose own seed is the scenario's
    seed = scenario.baseline.seed
    case = Case("run", scenario.name, 0, scenario)
    configured = configure(name, case)
    if name == "random-escape":  # the bench seeds each case; a run, by the scenario's seed
        configured = configured.with_overrides(
            baseline={**configured.baseline.model_dump(), "seed": seed}
        )
    return apfnav.simulate(configured)


def _trajectory(record: dict) -> np.ndarray:
    # a result JSON's (or a batch line's) trajectories, shaped (iterations + 1, robots, 2)
    return np.stack([np.array(r["trajectory"]) for r in record["robots"]], axis=1)


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("scene") / "scene.json"
    path.write_text(SCENE.model_dump_json(), "utf-8")
    return path


def test_the_vocabulary_is_the_benchs_and_the_clis() -> None:
    assert tuple(METHODS) == method_names.NAMES
    assert set(CLI_FIELD_METHODS) == set(FIELD_METHODS) <= set(method_names.NAMES)


def test_bench_configures_with_the_named_methods() -> None:
    case = Case("peers", "x", 3, SCENE)
    for name in NAMES:
        expected = method_names.with_method(SCENE, name, seed=case.case_seed)
        assert configure(name, case) == expected


@pytest.mark.parametrize("name", NAMES)
def test_simulate_takes_every_bench_method(name: str) -> None:
    r = apfnav.simulate(SCENE, method=name)
    assert np.array_equal(r.trajectory, _bench(name).trajectory)
    assert np.array_equal(r.trajectory, apfnav.simulate(apfnav.with_method(SCENE, name)).trajectory)


def test_the_aliases_are_the_fixed_sides() -> None:
    right = apfnav.simulate(SCENE, method="perpendicular", side="right").trajectory
    left = apfnav.simulate(SCENE, method="perpendicular", side="left").trajectory
    assert np.array_equal(right, apfnav.simulate(SCENE, method="perpendicular-right").trajectory)
    assert np.array_equal(left, apfnav.simulate(SCENE, method="perpendicular-left").trajectory)
    assert not np.array_equal(right, left)
    classic = apfnav.simulate(SCENE, method="classic").trajectory
    assert np.array_equal(classic, _bench("classic").trajectory)


def test_a_side_with_a_method_of_its_own_side_is_refused() -> None:
    with pytest.raises(apfnav.ScenarioError, match="side: method 'apfnav-local' sets its own"):
        apfnav.simulate(SCENE, method="apfnav-local", side="left")
    with pytest.raises(ValueError, match="method must be one of 'classic', "):
        apfnav.simulate(SCENE, method="magic")


@pytest.mark.parametrize("name", NAMES)
def test_run_takes_every_bench_method(
    name: str, scene_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r.json"
    assert main(["run", str(scene_file), "--method", name, "--json", str(out)]) == 0
    recorded = json.loads(out.read_text("utf-8"))
    assert np.array_equal(_trajectory(recorded), _bench(name).trajectory)


def test_batch_takes_a_bench_method(scene_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "b.jsonl"
    argv = ["batch", str(scene_file), "--record", "full", "--method", "apfnav-follow"]
    assert main([*argv, "--out", str(out)]) == 0
    (line,) = out.read_text("utf-8").splitlines()
    trajectory = _trajectory(json.loads(line))
    assert np.array_equal(trajectory, _bench("apfnav-follow").trajectory)


def test_animate_takes_a_bench_method_and_the_auto_side(
    scene_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: list[apfnav.Result] = []
    monkeypatch.setattr(
        apfnav.Result, "animate", lambda self, path, **kw: seen.append(self) or Path(path)
    )
    for argv in (["--method", "random-escape"], ["--method", "perpendicular", "--side", "auto"]):
        out = tmp_path / "a.gif"
        assert main(["animate", str(scene_file), "--out", str(out), "--every", "10", *argv]) == 0
    assert np.array_equal(seen[0].trajectory, _bench("random-escape").trajectory)
    assert np.array_equal(seen[1].trajectory, _bench("auto").trajectory)


def test_field_draws_a_bench_method_as_bench_configures_it() -> None:
    from apfnav.viz.field import plot_field

    for name in ("auto-gated", "khatib"):
        art = plot_field(SCENE, methods=(name,), resolution=21)
        (panel,) = art.panels
        assert np.array_equal(panel.result.trajectory, _bench(name).trajectory)
    with pytest.raises(ValueError, match="method must be one of"):
        plot_field(SCENE, methods=("apfnav-local",), resolution=21)


def test_field_cli_takes_a_bench_method(
    scene_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "f.png"
    assert main(["field", str(scene_file), "--method", "auto", "--out", str(out)]) == 0
    assert out.stat().st_size > 0
    assert (
        main(["field", str(scene_file), "--method", "auto", "--side", "left", "--out", str(out)])
        == 2
    )
    assert "sets its own side" in capsys.readouterr().err


def test_a_base_sweep_takes_bench_methods() -> None:
    from apfnav import sweep
    from apfnav.physics.metrics import METRIC_NAMES
    from apfnav.sweep import rows as sweep_rows

    names = ["classic", "perpendicular", "apfnav-local", "random-escape"]
    data = {"base": "paper-1", "methods": names, "axes": {"forces.k_r": [50.0, 100.0]}}
    spec = sweep.parse_spec(data)
    table = sweep_rows.table(spec, 0, spec.total).to_pylist()
    assert [r["method"] for r in table] == names * 2
    for i, row in enumerate(table):
        k_r = [50.0, 100.0][i // len(names)]
        s = sweep.scenario(spec, i)
        # the base as the method runs it (as apfnav bench configures it), then the axis
        expected = apfnav.with_method(apfnav.builtin("paper-1"), row["method"])
        forces = {**expected.forces.model_dump(), "k_r": k_r}
        expected = expected.with_overrides(name=s.name, forces=forces)
        assert s.parameters() == expected.parameters()
        result = apfnav.simulate(s)
        assert row["status"] == result.status
        for m, metric in enumerate(METRIC_NAMES):
            assert row[f"leader.{metric}"] == result.metrics[0, m], (i, metric)
    with pytest.raises(sweep.SweepError, match="a bench method or 'perpendicular'"):
        sweep.parse_spec({**data, "methods": ["magic"]})
