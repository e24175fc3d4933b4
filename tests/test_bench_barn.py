"""The BARN adapter: world files to scenarios, the challenge's score, bad world files."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from apfnav import ScenarioError, simulate
from apfnav.bench import barn

DATA = Path(__file__).parent / "data" / "barn"  # two BARN world files (see LICENSE-BARN)


def _raw(path: Path) -> dict:
    return json.loads(path.read_text("utf-8"))


def _all_worlds() -> list[Path]:
    # the packaged worlds 0-149: missing files fail the collection, they never vanish from it
    return barn.world_files()


@pytest.mark.parametrize("path", _all_worlds(), ids=lambda p: p.stem)
def test_adapter_reproduces_obstacles_start_and_goal(path: Path) -> None:
    w = _raw(path)
    s = barn.load_world(path)
    assert len(s.obstacles) == len(w["obstacles"])
    assert [list(o.position) for o in s.obstacles] == w["obstacles"]
    assert {o.radius for o in s.obstacles} == {w["obstacle_radius"]} == {0.075}
    assert list(s.leader.start) == w["start"] and list(s.goal.position) == w["goal"]
    assert s.goal.tolerance == w["goal_tolerance"] == 1.0
    assert s.iterations * s.dt == pytest.approx(w["time_limit_s"])
    assert s.leader.max_step == pytest.approx(w["max_speed"] * s.dt)
    assert s.leader.k_a == w["max_speed"]
    # the Jackal is the robot's own disc (no longer folded into the safety distance)
    assert all(r.radius == barn.ROBOT_RADIUS for r in s.robots)
    assert s.forces.safety_distance == 0.0
    assert s.detection.progress_window * s.dt == pytest.approx(10.0)


def test_team_world_has_a_follower_one_metre_behind() -> None:
    s = barn.load_world(DATA / "world_000.json", team=True)
    leader, follower = s.robots
    assert follower.follows == "leader" and follower.min_distance == barn.FOLLOWER_OFFSET
    assert math.dist(leader.start, follower.start) == pytest.approx(1.0)
    # behind: farther from the goal than the leader, on the start-goal line
    assert follower.start == pytest.approx((-2.25, 2.0))


def test_the_free_robot_moves_at_the_top_speed() -> None:
    s = barn.load_world(DATA / "world_000.json")
    free = s.with_overrides(obstacles=[], iterations=10, method="classic")
    r = simulate(free)
    step = math.dist(r.trajectory[1, 0], r.trajectory[0, 0])
    assert step == pytest.approx(2.0 * s.dt)  # 2 m/s


def test_score_against_hand_computed_values() -> None:
    # optimal time = 13.592298 / 2 = 6.796149 s
    ot = 13.592298 / 2
    assert barn.score(True, 10.0, 13.592298) == pytest.approx(ot / (2 * ot))  # clipped up
    assert barn.score(True, 20.0, 13.592298) == pytest.approx(6.796149 / 20.0)
    assert barn.score(True, 60.0, 13.592298) == pytest.approx(6.796149 / (8 * 6.796149))
    assert barn.score(False, 20.0, 13.592298) == 0.0
    assert barn.score(True, None, 13.592298) == 0.0
    assert barn.score(True, 30.0, 5.0) == pytest.approx(2.5 / 20.0)  # clipped down at 8 OT


def test_cases_carry_the_reference_path_and_the_file_name() -> None:
    cases = barn.cases(DATA)
    assert [c.case for c in cases] == ["world_000", "world_149"]
    assert [c.optimal_path_length for c in cases] == [13.592298, 12.399637]
    assert not cases[0].team and barn.cases(DATA, team=True)[0].team


def test_a_folder_with_a_worlds_subfolder_is_accepted(tmp_path: Path) -> None:
    (tmp_path / "worlds").mkdir()
    (tmp_path / "worlds" / "world_000.json").write_text((DATA / "world_000.json").read_text())
    assert [p.name for p in barn.world_files(tmp_path)] == ["world_000.json"]


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda w: w.pop("goal"), "goal"),
        (lambda w: w.update(obstacle_radius="wide"), "obstacle_radius"),
        (lambda w: w.update(optimal_path_length=0.0), "optimal_path_length"),
        (lambda w: w.update(start=[-2.25, 0.1]), "robots[0].start"),
    ],
)
def test_a_bad_world_file_names_the_file_and_the_field(tmp_path: Path, change, field) -> None:
    w = _raw(DATA / "world_000.json")
    change(w)
    path = tmp_path / "world_bad.json"
    path.write_text(json.dumps(w))
    with pytest.raises(ScenarioError) as err:
        barn.load_world(path)
    assert err.value.source == str(path) and err.value.field == field


def test_missing_folders_and_files(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="no such folder"):
        barn.world_files(tmp_path / "nope")
    with pytest.raises(ScenarioError, match="holds no BARN world file"):
        barn.world_files(tmp_path)
    (tmp_path / "world_x.json").write_text("{not json")
    with pytest.raises(ScenarioError, match="not valid JSON"):
        barn.cases(tmp_path)


# --- the challenge's own files (world_N.world with path_files/path_N.npy) ---

NATIVE = DATA / "native"  # world 0's cylinders in the challenge's SDF, and its reference path


def _native_folder(tmp_path: Path, indices: list[int]) -> Path:
    """A folder of challenge files: world 0's content under the given indices."""
    (tmp_path / "path_files").mkdir()
    for i in indices:
        (tmp_path / f"world_{i}.world").write_bytes((NATIVE / "world_0.world").read_bytes())
        (tmp_path / "path_files" / f"path_{i}.npy").write_bytes(
            (NATIVE / "path_files" / "path_0.npy").read_bytes()
        )
    return tmp_path


def test_a_challenge_world_file_reads_as_the_json_world() -> None:
    # the same record, key for key: 209 cylinder centres, and the reference path's length
    # from the cells as the challenge's evaluation computes it (13.592298 m)
    record = barn._read(NATIVE / "world_0.world")
    assert record == _raw(DATA / "world_000.json")
    assert len(record["obstacles"]) == 209 and record["optimal_path_length"] == 13.592298
    native = barn.load_world(NATIVE / "world_0.world")
    assert native.parameters() == barn.load_world(DATA / "world_000.json").parameters()


def test_challenge_worlds_run_in_world_order_with_three_digit_case_names(tmp_path: Path) -> None:
    folder = _native_folder(tmp_path, [10, 2, 150])
    assert [p.name for p in barn.world_files(folder)] == [
        "world_2.world",
        "world_10.world",
        "world_150.world",
    ]
    assert [c.case for c in barn.cases(folder)] == ["world_002", "world_010", "world_150"]
    assert barn.load_world(folder / "world_150.world").name == "barn/world_150"


def test_bad_challenge_files_name_the_file(tmp_path: Path) -> None:
    folder = _native_folder(tmp_path, [3])
    (folder / "path_files" / "path_3.npy").unlink()
    with pytest.raises(ScenarioError, match="reference path") as err:
        barn.load_world(folder / "world_3.world")
    assert err.value.source == str(folder / "path_files" / "path_3.npy")
    (folder / "world_4.world").write_text("<sdf><world></sdf>")
    with pytest.raises(ScenarioError, match="cannot read the world file") as err:
        barn.load_world(folder / "world_4.world")
    assert err.value.source == str(folder / "world_4.world")
    (folder / "world_5.world").write_text("<sdf><world name='default'></world></sdf>")
    with pytest.raises(ScenarioError, match="no unit_cylinder"):
        barn.load_world(folder / "world_5.world")
    (folder / "world_6.world").write_text(
        "<sdf><world><model name='unit_cylinder_0'><pose>a b</pose></model></world></sdf>"
    )
    with pytest.raises(ScenarioError, match="numeric pose") as err:
        barn.load_world(folder / "world_6.world")
    assert err.value.field == "unit_cylinder_0"
    (folder / "world_x.world").write_text("<sdf/>")
    with pytest.raises(ScenarioError, match=r"named world_N\.world"):
        barn.load_world(folder / "world_x.world")


# --- hostile world files: refused naming the file and the field, never run, never a crash ---


def _world_text(**changes: str) -> str:
    """World 0's JSON with some values replaced by raw JSON text (NaN, 1e400, nesting...)."""
    w = _raw(DATA / "world_000.json")
    marks = {key: f"@{key}@" for key in changes}
    w.update(marks)
    text = json.dumps(w)
    for key, raw in changes.items():
        text = text.replace(json.dumps(marks[key]), raw)
    return text


DEEP = "[" * 100_000 + "]" * 100_000


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"obstacle_radius": "NaN"}, "obstacle_radius"),
        ({"obstacle_radius": "-0.075"}, "obstacle_radius"),
        ({"time_limit_s": "Infinity"}, "time_limit_s"),
        ({"time_limit_s": "NaN"}, "time_limit_s"),
        ({"time_limit_s": "1e300"}, "time_limit_s"),
        ({"time_limit_s": "1e-9"}, "time_limit_s"),
        ({"time_limit_s": "10" + "0" * 400}, "time_limit_s"),
        ({"max_speed": "1e400"}, "max_speed"),
        ({"max_speed": "0"}, "max_speed"),
        ({"max_speed": "true"}, "max_speed"),
        ({"goal_tolerance": "-Infinity"}, "goal_tolerance"),
        ({"optimal_path_length": "Infinity"}, "optimal_path_length"),
        ({"optimal_path_length": "NaN"}, "optimal_path_length"),
        ({"world": "1" + "0" * 40}, "world"),
        ({"world": "-1"}, "world"),
        ({"world": "0.5"}, "world"),
        ({"start": "[-2.25]"}, "start"),
        ({"start": "[-2.25, 3.0, 0.0]"}, "start"),
        ({"start": '["a", 3.0]'}, "start"),
        ({"start": "[NaN, 3.0]"}, "start"),
        ({"start": '{"x": 1}'}, "start"),
        ({"goal": "[-2.25, Infinity]"}, "goal"),
        ({"goal": "[[[-2.25]], 13.0]"}, "goal"),
        ({"obstacles": "[[NaN, 0.075]]"}, "obstacles[0]"),
        ({"obstacles": "[[0.5, 0.075], [1, 2, 3]]"}, "obstacles[1]"),
        ({"obstacles": "[[0.5, 0.075], 7]"}, "obstacles[1]"),
        ({"obstacles": "[[true, 0.075]]"}, "obstacles[0]"),
        ({"obstacles": "[[1e13, 0.075]]"}, "obstacles[0]"),
        ({"obstacles": "[[[[[0.5]]]], [0, 0]]"}, "obstacles[0]"),
        ({"obstacles": '{"a": 1}'}, "obstacles"),
        ({"obstacle_radious": "0.075"}, "obstacle_radious"),
    ],
    ids=lambda v: json.dumps(v)[:40] if isinstance(v, dict) else v,
)
def test_malformed_numbers_and_shapes_name_the_file_and_the_field(
    tmp_path: Path, changes: dict[str, str], field: str
) -> None:
    path = tmp_path / "world_000.json"
    path.write_text(_world_text(**changes))
    with pytest.raises(ScenarioError) as err:
        barn.load_world(path)
    assert err.value.source == str(path)
    assert err.value.field == field, str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        (DEEP, "nested too deeply"),
        ('{"world": 0, "world": 1}', "duplicate key 'world'"),
        ('{"world": ' + "9" * 5000 + "}", "digits"),
        ("", "empty"),
    ],
    ids=["deep", "duplicate-key", "5000-digit-integer", "empty"],
)
def test_unparseable_world_files_name_the_file(tmp_path: Path, text: str, reason: str) -> None:
    path = tmp_path / "world_000.json"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=reason) as err:
        barn.load_world(path)
    assert err.value.source == str(path) and "\n" not in str(err.value)


def _native_with(tmp_path: Path, cells: object = None, world: str | None = None) -> Path:
    import numpy as np

    folder = _native_folder(tmp_path, [3])
    if cells is not None:
        np.save(folder / "path_files" / "path_3.npy", cells, allow_pickle=False)
    if world is not None:
        (folder / "world_3.world").write_text(world)
    return folder / "world_3.world"


def _cylinder(pose: str, radius: str = "0.075") -> str:
    return (
        "<sdf><world><model name='unit_cylinder_0'><pose>"
        + pose
        + "</pose><link><collision><geometry><cylinder><radius>"
        + radius
        + "</radius></cylinder></geometry></collision></link></model></world></sdf>"
    )


@pytest.mark.parametrize(
    ("cells", "reason"),
    [
        ([[26.0, 0.0], [float("nan"), 1.0]], "finite"),
        ([[26.0, 0.0], [float("inf"), 1.0]], "finite"),
        ([[1e300, 0.0], [-1e300, 1.0]], "finite"),
        ([[26, 0, 1], [26, 1, 1]], r"\(n, 2\)"),
        ([26, 0, 26, 1], r"\(n, 2\)"),
        ([[[26, 0]]], r"\(n, 2\)"),
        ([[1 + 2j, 0], [3, 4]], "real"),
        ([[True, False]], "real"),
        ([["26", "0"]], "real"),
        (np.zeros((0, 2)), "at least one cell"),
    ],
    ids=["nan", "inf", "overflow", "3-columns", "1-d", "3-d", "complex", "bool", "str", "empty"],
)
def test_a_malformed_reference_path_names_its_file(tmp_path: Path, cells: object, reason: str):
    world = _native_with(tmp_path, cells=cells)
    with pytest.raises(ScenarioError, match=reason) as err:
        barn.load_world(world)
    assert err.value.source == str(world.parent / "path_files" / "path_3.npy")


@pytest.mark.parametrize(
    ("world", "field"),
    [
        (_cylinder("nan 1.0 0 0 0 0"), "unit_cylinder_0"),
        (_cylinder("1.0 inf 0 0 0 0"), "unit_cylinder_0"),
        (_cylinder("1e400 1.0 0 0 0 0"), "unit_cylinder_0"),
        (_cylinder("1e13 1.0 0 0 0 0"), "unit_cylinder_0"),
        (_cylinder("1.0 1.0 0 0 0 0", radius="nan"), "unit_cylinder_0"),
        (_cylinder("1.0 1.0 0 0 0 0", radius="-1"), "unit_cylinder_0"),
        (_cylinder("1.0"), "unit_cylinder_0"),
    ],
    ids=["nan-x", "inf-y", "1e400", "1e13", "nan-radius", "negative-radius", "one-number"],
)
def test_a_malformed_cylinder_names_the_world_file_and_the_model(
    tmp_path: Path, world: str, field: str
) -> None:
    path = _native_with(tmp_path, world=world)
    with pytest.raises(ScenarioError) as err:
        barn.load_world(path)
    assert err.value.source == str(path) and err.value.field == field, str(err.value)


def test_deeply_nested_xml_is_refused_or_read_without_a_crash(tmp_path: Path) -> None:
    path = _native_with(tmp_path, world="<sdf>" + "<a>" * 200_000 + "</a>" * 200_000 + "</sdf>")
    with pytest.raises(ScenarioError) as err:
        barn.load_world(path)
    assert err.value.source == str(path)


def test_two_files_of_one_case_name_are_refused(tmp_path: Path) -> None:
    # world_1.world and world_01.world are both case world_001 (and read one path file)
    folder = _native_folder(tmp_path, [1])
    (folder / "world_01.world").write_bytes((folder / "world_1.world").read_bytes())
    with pytest.raises(ScenarioError, match="world_001") as err:
        barn.cases(folder)
    assert err.value.field == "world" and "world_01.world" in str(err.value)


def test_two_json_files_of_one_world_index_are_refused(tmp_path: Path) -> None:
    for name in ("world_000.json", "world_000-copy.json"):
        (tmp_path / name).write_bytes((DATA / "world_000.json").read_bytes())
    with pytest.raises(ScenarioError, match="world 0") as err:
        barn.cases(tmp_path)
    assert err.value.field == "world"


def test_cli_bench_refuses_a_hostile_world_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from apfnav.cli import main

    worlds = tmp_path / "w"
    worlds.mkdir()
    (worlds / "world_000.json").write_bytes((DATA / "world_000.json").read_bytes())
    (worlds / "world_001.json").write_text(_world_text(world="1", time_limit_s="NaN"))
    out = tmp_path / "out"
    code = main(["bench", "barn", "--worlds", str(worlds), "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 2, captured
    (line,) = captured.err.strip().splitlines()
    assert f"{worlds / 'world_001.json'}: time_limit_s: " in line
    assert not out.exists()
