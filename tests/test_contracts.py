"""Contracts an adversarial input used to break: YAML 1.2 numbers, names, the replay contract,
the float32 range, memory and scale limits, and the Python API's argument checks.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from apfnav import builtin, laws, simulate
from apfnav.cli import main
from apfnav.engine.batch import simulate_batch
from apfnav.engine.memory import MemoryLimitError
from apfnav.world.files import parse_text
from apfnav.world.model import MAX_YAML_NODES, ScenarioError, check_float32, parse_scenario

BASE = (
    "name: y\ngoal: {position: [10.0, 0.0]}\nrobots: [{name: r, role: leader, start: [0.0, 0.0]}]\n"
)


def _one_line(code: int, err: str, *needles: str) -> None:
    assert code == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for needle in needles:
        assert needle in lines[0]


def _scenario(**changes: Any) -> dict[str, Any]:
    data: dict[str, Any] = {
        "name": "t",
        "goal": {"position": [10.0, 0.0]},
        "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0]}],
    }
    data.update(changes)
    return data


# --------------------------------------------------------------------------------------------
# YAML: 1.2 numbers, merge keys, size
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "text", ["0100", "0x10", "0o10", "1:40", "-012", "190:20:30", "!!int 0100", "!!int 0x10"]
)
def test_yaml_1_1_number_forms_are_refused(text: str) -> None:
    with pytest.raises(ScenarioError, match="ambiguous"):
        parse_text(f"iterations: {text}\n", "yaml", source="s.yaml")


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("1e-3", 1e-3),
        ("2E5", 2e5),
        ("100", 100),
        ("0", 0),
        ("-.inf", -math.inf),
        ("0.5", 0.5),
        ("yes", "yes"),
        ("off", "off"),
        ("2020-01-02", "2020-01-02"),
        ("true", True),
    ],
)
def test_yaml_1_2_scalars(text: str, value: Any) -> None:
    got = parse_text(f"v: {text}\n", "yaml", source="s.yaml")["v"]
    assert got == value and type(got) is type(value)


@pytest.mark.parametrize("text", ["!!bool yes", "!!bool on"])
def test_yaml_1_1_booleans_are_refused_even_when_tagged(text: str) -> None:
    with pytest.raises(ScenarioError, match="not a boolean"):
        parse_text(f"v: {text}\n", "yaml", source="s.yaml")


def test_yaml_epsilon_1e_3_runs_and_inf_gets_a_hint() -> None:
    s = parse_scenario(parse_text(BASE + "forces: {epsilon: 1e-3}\n", "yaml", source="s"))
    assert s.forces.epsilon == 1e-3
    with pytest.raises(ScenarioError, match=r"\.inf in YAML.*null"):
        parse_scenario(parse_text(BASE + "forces: {influence_radius: inf}\n", "yaml", source="s"))


def test_yaml_merge_key_may_be_overridden_but_own_keys_stay_unique() -> None:
    doc = "base: &b {k_r: 10.0, epsilon: 0.5}\nforces:\n  <<: *b\n  k_r: 20.0\n"
    assert parse_text(doc, "yaml", source="s")["forces"] == {"k_r": 20.0, "epsilon": 0.5}
    with pytest.raises(ScenarioError, match="duplicate key 'k_r'"):
        parse_text("forces:\n  k_r: 1.0\n  k_r: 2.0\n", "yaml", source="s")


def test_a_large_yaml_without_aliases_is_refused_early_and_truthfully() -> None:
    lines = [f"  - {{position: [{1000 + i}.0, 5.0]}}" for i in range(MAX_YAML_NODES // 3)]
    text = BASE + "obstacles:\n" + "\n".join(lines)
    with pytest.raises(ScenarioError, match=f"more than {MAX_YAML_NODES} nodes") as info:
        parse_text(text, "yaml", source="s")
    assert "alias" not in str(info.value)


# --------------------------------------------------------------------------------------------
# Names
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["obstacles[0]", "goal", "a\nb", "x\x1b[31m", " lead", "a:b", ""])
def test_unsafe_robot_names_are_refused(name: str) -> None:
    with pytest.raises(ScenarioError, match=r"robots\[0\]\.name") as info:
        parse_scenario(_scenario(robots=[{"name": name, "role": "leader", "start": [0.0, 0.0]}]))
    assert "\n" not in str(info.value) and "\x1b" not in str(info.value)


def test_a_scenario_name_with_control_characters_is_refused() -> None:
    with pytest.raises(ScenarioError, match="printable"):
        parse_scenario(_scenario(name="fake\nleader reached"))


def test_safe_names_are_kept() -> None:
    robots = [
        {"name": "lead-1.a", "role": "leader", "start": [0.0, 0.0]},
        {"name": "stuck follower", "role": "follower", "follows": "lead-1.a", "start": [-2.0, 0.0]},
    ]
    assert parse_scenario(_scenario(robots=robots)).robot_names == ["lead-1.a", "stuck follower"]


def test_a_chain_of_ten_thousand_followers_validates_in_linear_time() -> None:
    robots = [{"name": "r0", "role": "leader", "start": [0.0, 0.0]}] + [
        {"name": f"r{i}", "role": "follower", "follows": f"r{i - 1}", "start": [float(i), 0.0]}
        for i in range(1, 10_000)
    ]
    parse_scenario(_scenario(goal={"position": [-100.0, 100.0]}, robots=robots))
    cycle = robots[:1] + [dict(r) for r in robots[1:]]
    cycle[1]["follows"] = "r9999"
    with pytest.raises(ScenarioError, match="cycle"):
        parse_scenario(_scenario(goal={"position": [-100.0, 100.0]}, robots=cycle))


# --------------------------------------------------------------------------------------------
# Replay
# --------------------------------------------------------------------------------------------
def _saved(tmp_path: Path, capsys: pytest.CaptureFixture[str], *args: str) -> Path:
    out = tmp_path / "r.json"
    assert main(["run", "paper-1", *args, "--json", str(out)]) == 0
    capsys.readouterr()
    return out


def test_an_unedited_result_replays_silently(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = _saved(tmp_path, capsys)
    assert main(["run", str(out), "--strict"]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d.update(status="stalled"), "status"),
        (lambda d: d["robots"][0]["trajectory"][5].__setitem__(0, 1.5), "trajectory[5][0]"),
        (lambda d: d.update(iterations=99), "iterations"),
        (lambda d: d["robots"][0].update(reached_at=3), "reached_at"),
        (lambda d: d.update(apfnav_version="0.0.1"), "apfnav_version"),
    ],
)
def test_an_edited_result_warns_naming_the_field_and_strict_refuses(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], edit: Any, field: str
) -> None:
    out = _saved(tmp_path, capsys)
    doc = json.loads(out.read_text())
    edit(doc)
    out.write_text(json.dumps(doc))
    assert main(["run", str(out)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("apfnav: warning:") and field in err[0]
    code = main(["run", str(out), "--strict"])
    _one_line(code, capsys.readouterr().err, field, "--strict")


def test_a_result_with_scenario_keys_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = _saved(tmp_path, capsys)
    doc = json.loads(out.read_text())
    doc["goal"] = {"position": [1.0, 1.0]}
    out.write_text(json.dumps(doc))
    _one_line(main(["run", str(out)]), capsys.readouterr().err, "goal", "result document")


def test_a_result_larger_than_the_input_cap_replays(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from apfnav.world import files

    out = _saved(tmp_path, capsys, "--iterations", "2000")
    size = out.stat().st_size
    monkeypatch.setattr(files, "MAX_DOCUMENT_BYTES", size // 4)  # as a 300,000-iteration run
    monkeypatch.setattr(files, "MAX_RESULT_HEAD_BYTES", size)
    assert main(["run", str(out), "--strict"]) == 0
    assert capsys.readouterr().err == ""
    out.write_text(out.read_text().replace('"status": "reached"', '"status": "stalled"'))
    _one_line(main(["run", str(out), "--strict"]), capsys.readouterr().err, "differs")


# --------------------------------------------------------------------------------------------
# float32 range, memory
# --------------------------------------------------------------------------------------------
def test_float32_range_is_bounded_in_validation_and_the_batch_keeps_nothing_nan() -> None:
    extreme = parse_scenario(
        _scenario(
            dt=1e-6,
            iterations=1000,
            forces={"k_r": 1e12, "epsilon": 1e-12},
            obstacles=[{"position": [5.0, 1.0]}],
        )
    )
    with pytest.raises(ScenarioError, match="float32"):
        check_float32(extreme)
    with pytest.raises(ScenarioError, match="float32"):
        simulate_batch([builtin("paper-1"), extreme], dtype="float32", record="metrics")
    ok = simulate_batch([builtin("paper-1"), builtin("paper-2")], dtype="float32")
    assert np.isfinite(ok.metrics[:, :3]).all() and np.isfinite(ok.trajectories).all()


def test_memory_is_estimated_before_allocating() -> None:
    robots = [{"name": "l", "role": "leader", "start": [0.0, 0.0]}] + [
        {"name": f"f{i}", "role": "follower", "follows": "l", "start": [float(i + 1), 0.0]}
        for i in range(9_999)
    ]
    huge = parse_scenario(
        _scenario(goal={"position": [-5.0, 5.0]}, robots=robots, iterations=10_000_000)
    )
    with pytest.raises(MemoryLimitError, match="record='metrics' or 'every:K'"):
        simulate(huge)
    with pytest.raises(MemoryLimitError, match="of memory"):
        simulate_batch([huge], record="metrics")


# --------------------------------------------------------------------------------------------
# The Python API checks its arguments
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("call", "error", "needle"),
    [
        (lambda: simulate("paper-1"), TypeError, r"apfnav\.builtin\('paper-1'\)"),
        (lambda: simulate(None), TypeError, "scenario must be a Scenario"),
        (lambda: simulate(builtin("paper-1"), iterations=True), TypeError, "iterations"),
        (lambda: simulate(builtin("paper-1"), iterations=0), ValueError, "iterations"),
        (lambda: simulate(builtin("paper-1"), method="sideways"), ValueError, "method"),
        (lambda: simulate(builtin("paper-1"), stall_threshold="x"), TypeError, "stall_threshold"),
        (lambda: simulate_batch(builtin("paper-1")), TypeError, "not one Scenario"),
        (lambda: simulate_batch([builtin("paper-1"), "paper-2"]), TypeError, r"scenarios\[1\]"),
        (lambda: simulate_batch([builtin("paper-1")], record=None), TypeError, "record"),
        (lambda: simulate_batch([builtin("paper-1")], dtype="float16"), ValueError, "dtype"),
        (lambda: simulate_batch([builtin("paper-1")], threads=0), ValueError, "threads"),
        (lambda: laws.unit([1e-200, 1e-200]), ValueError, "v:"),
        (lambda: laws.unit([math.nan, 0.0]), ValueError, "finite"),
        (lambda: laws.obstacle_force([0.0, 0.0], [1.0, 1.0], epsilon=-1), ValueError, "epsilon"),
        (lambda: laws.attraction([0.0, 0.0], [1.0, 1.0], k_a=math.inf), ValueError, "k_a"),
        (lambda: laws.repulsion_magnitude([1.0], influence_radius=0.0), ValueError, "influence"),
    ],
)
def test_public_functions_check_their_arguments(call: Any, error: type, needle: str) -> None:
    with pytest.raises(error, match=needle):
        call()


def test_numpy_scalars_are_numbers_and_indices_are_checked() -> None:
    r = simulate(builtin("paper-1"), iterations=np.int64(10), stall_threshold=np.float32(0.01))
    assert r.iterations == 10
    out = simulate_batch(
        [builtin("paper-1"), builtin("paper-2")], record="metrics", iterations=np.int32(20)
    )
    assert out.summary(-1) == out.summary(1) and out.summary(np.int64(0))["scenario"] == "paper-1"
    with pytest.raises(IndexError, match="out of range for a batch of 2"):
        out.summary(2)
    with pytest.raises(IndexError, match="out of range"):
        out.status(-3)
    with pytest.raises(TypeError, match="integer"):
        out.summary(0.5)  # type: ignore[arg-type]
    assert laws.unit([3.0, 4.0]).tolist() == [0.6, 0.8]
    assert laws.obstacle_force([0.0, 0.0], [3.0, 4.0], k_r=np.float64(100.0)).shape == (2,)
