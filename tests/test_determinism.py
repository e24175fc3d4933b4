"""Determinism and versions: a result JSON can be rerun exactly from itself.

The JSON records the apfnav version and every resolved parameter (defaults filled in,
infinities as null), and ``apfnav run result.json`` takes the scenario from there, so the
rerun's JSON is the same, byte for byte, in this process or another one.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import apfnav
from apfnav import builtin, simulate
from apfnav.cli import main
from apfnav.world.scenario import Detection, Forces, Goal, Obstacle, Robot, Scenario, load_scenario


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(args) in (0, 1)
    capsys.readouterr()


@pytest.mark.parametrize(
    "args",
    [
        ["paper-2"],
        ["paper-1", "--method", "classic", "--iterations", "37"],
        ["paper-1", "--side", "left"],
    ],
)
def test_rerunning_a_result_json_reproduces_it_byte_for_byte(
    args: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    first, again = tmp_path / "result.json", tmp_path / "again.json"
    run_cli(["run", *args, "--json", str(first)], capsys)
    run_cli(["run", str(first), "--json", str(again)], capsys)
    assert again.read_bytes() == first.read_bytes()


def test_the_json_records_the_version_and_every_parameter(tmp_path: Path) -> None:
    result = simulate(builtin("paper-2"), method="classic")
    data = json.loads(result.to_json())
    assert data["apfnav_version"] == apfnav.__version__
    p = data["parameters"]
    assert set(p) == set(Scenario.model_fields)
    assert set(p["forces"]) == set(Forces.model_fields)
    assert set(p["goal"]) == set(Goal.model_fields)
    assert set(p["detection"]) == set(Detection.model_fields)
    assert all(set(r) == set(Robot.model_fields) for r in p["robots"])
    assert all(set(o) == set(Obstacle.model_fields) for o in p["obstacles"])
    # the overrides of the run and the defaults, resolved
    assert p["method"] == "classic" and p["iterations"] == 100
    assert p["forces"]["influence_radius"] is None  # infinite: no cutoff
    assert [r["max_step"] for r in p["robots"]] == [None, None]
    assert p["detection"] == {
        "stall_window": 10,
        "stall_threshold": 0.01,
        "oscillation_period": 4,
        "oscillation_tolerance": 0.001,
        "stop_at_stall": False,
        "progress_window": 0,  # beyond the paper: the no-progress test, off
        "progress_threshold": 0.1,
    }
    path = tmp_path / "r.json"
    result.save(path)
    assert load_scenario(path) == result.scenario


def test_a_stopped_run_reruns_as_a_stopped_run(tmp_path: Path) -> None:
    first = simulate(builtin("paper-1"), method="classic", stop_at_stall=True)
    path = tmp_path / "stopped.json"
    first.save(path)
    again = simulate(load_scenario(path))
    assert again.iterations == 44
    assert again.to_json() == first.to_json()


def test_a_toml_scenario_and_its_result_give_the_same_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "s.toml"
    scenario.write_text(
        'name = "s"\niterations = 30\ndt = 0.5\n[forces]\ninfluence_radius = 6.0\n'
        "[goal]\nposition = [10.0, 3.0]\n"
        '[[robots]]\nname = "l"\nrole = "leader"\nstart = [0.0, 0.0]\nmax_step = 0.4\n'
        '[[robots]]\nname = "f"\nrole = "follower"\nfollows = "l"\nstart = [-2.0, 0.0]\n'
        "min_distance = 1.0\n[[obstacles]]\nposition = [5.0, 1.5]\nradius = 0.5\n",
        encoding="utf-8",
    )
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    run_cli(["run", str(scenario), "--json", str(a)], capsys)
    run_cli(["run", str(a), "--json", str(b)], capsys)
    assert a.read_bytes() == b.read_bytes()
    assert json.loads(a.read_text())["parameters"]["forces"]["influence_radius"] == 6.0


def test_another_process_writes_the_same_bytes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    here, there = tmp_path / "here.json", tmp_path / "there.json"
    run_cli(["run", "paper-2", "--json", str(here)], capsys)
    subprocess.run(
        [sys.executable, "-m", "apfnav", "run", str(here), "--json", str(there)],
        check=True,
        capture_output=True,
    )
    assert there.read_bytes() == here.read_bytes()


@pytest.mark.parametrize("name", list(apfnav.BUILTIN))
def test_every_builtin_result_replays_and_says_it_matched(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # a result with moving obstacles (obstacle_positions) was refused as not a result
    first = tmp_path / "result.json"
    run_cli(["run", name, "--json", str(first)], capsys)
    assert main(["run", str(first), "--strict"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert "replay: the rerun matches the recorded result" in out.splitlines()[-1]


def test_a_replay_that_differs_says_so_and_not_that_it_matched(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "result.json"
    run_cli(["run", "moving-crossing", "--json", str(path)], capsys)
    data = json.loads(path.read_text())
    data["obstacle_positions"]["obstacles[0]"][3][0] += 1.0
    path.write_text(json.dumps(data))
    assert main(["run", str(path)]) == 0
    out, err = capsys.readouterr()
    assert "matches" not in out
    assert "obstacle_positions.obstacles[0][3][0]" in err
