"""The command line, through ``main(argv)``: every command, the JSON contract, exit codes.

The exhaustive list of bad inputs lives in the malformed-file tests; here are a few smoke
cases of the CLI's own error path (one line on stderr, exit code 2, no traceback, no file).
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path
from typing import Any

import jsonschema
import pytest

import apfnav
from apfnav.cli import main

SCHEMA = json.loads((Path(__file__).parent / "data" / "result.schema.json").read_text("utf-8"))

SMALL_TOML = """\
name = "small"
description = "one leader, one follower, one obstacle off the line"
iterations = 30
method = "classic"
side = "right"
dt = 1.0

[forces]
k_r = 100.0

[goal]
position = [20.0, 0.0]

[[robots]]
name = "boss"
role = "leader"
start = [0.0, 0.0]

[[robots]]
name = "tail"
role = "follower"
follows = "boss"
start = [-3.0, 0.0]
min_distance = 2.0

[[obstacles]]
position = [10.0, 8.0]
"""


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _strict_json(path: Path) -> Any:
    def refuse(token: str) -> None:
        raise AssertionError(f"non-standard JSON constant {token}")

    return json.loads(path.read_text("utf-8"), parse_constant=refuse)


def _check_contract(doc: dict[str, Any]) -> None:
    """Schema, plus what a JSON Schema cannot say: lengths and the start first."""
    jsonschema.validate(doc, SCHEMA)
    n = doc["iterations"]
    names = [r["name"] for r in doc["robots"]]
    followers = [r["name"] for r in doc["robots"] if r["role"] == "follower"]
    assert sorted(doc["leader_follower_distance"]) == sorted(followers)
    for robot in doc["robots"]:
        assert len(robot["trajectory"]) == n + 1
    by_name = {r["name"]: r for r in doc["robots"]}
    for follower, distances in doc["leader_follower_distance"].items():
        assert len(distances) == n + 1
        # One distance per position: |q_followed(k) - q_follower(k)| at every k.
        followed = by_name[by_name[follower]["target"]]["trajectory"]
        own = by_name[follower]["trajectory"]
        for k in (0, n // 2, n):
            expected = math.dist(followed[k], own[k])
            assert distances[k] == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert len(set(names)) == len(names)


# --------------------------------------------------------------------------------------------
# --version, --help, list
# --------------------------------------------------------------------------------------------
def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["--version"], capsys)
    assert code == 0
    assert out.strip() == f"apfnav, version {version('apfnav')}"
    assert apfnav.__version__ == version("apfnav")


def test_python_m_apfnav_version() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "apfnav", "--version"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"apfnav, version {version('apfnav')}"


@pytest.mark.parametrize("command", [[], ["run"], ["list"], ["reproduce"]])
@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_help_on_everything(
    command: list[str], flag: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = _run([*command, flag], capsys)
    assert code == 0
    assert err == ""
    assert out.startswith(f"Usage: apfnav {' '.join(command)}".rstrip())
    assert "--help" in out


def test_help_documents_the_run_options(capsys: pytest.CaptureFixture[str]) -> None:
    _, out, _ = _run(["run", "--help"], capsys)
    for option in ("--method", "--side", "--iterations", "--json", "--plot"):
        assert option in out
    from apfnav.world.method_names import NAMES

    # every method of apfnav bench, and the paper's perpendicular with --side
    flat = " ".join(out.split())
    assert all(f" {name}," in flat or f" {name};" in flat for name in NAMES)
    assert "or perpendicular, the perpendicular force on the scenario's own side" in flat
    assert "[right|left|auto]" in out


def test_every_side_option_takes_auto(capsys: pytest.CaptureFixture[str]) -> None:
    for command in ("run", "batch", "animate", "field"):
        _, out, _ = _run([command, "--help"], capsys)
        assert "--side [right|left|auto]" in out, command


def test_bench_help_lists_the_methods_and_the_suites(capsys: pytest.CaptureFixture[str]) -> None:
    from apfnav.bench import METHODS, SUITES

    _, out, _ = _run(["bench", "--help"], capsys)
    listed = re.findall(r"[a-z][a-z-]*[a-z]", out.split("Options:")[0])
    assert set(METHODS) <= set(listed) and set(SUITES) <= set(listed)


def test_top_level_help_lists_the_commands(capsys: pytest.CaptureFixture[str]) -> None:
    _, out, _ = _run(["--help"], capsys)
    for command in ("run", "list", "reproduce"):
        assert f"  {command} " in out


def test_bare_apfnav_shows_help_with_usage_exit_code(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run([], capsys)
    assert code == 2
    assert out.startswith("Usage: apfnav")


def test_list(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = _run(["list"], capsys)
    assert code == 0
    assert err == ""
    lines = out.strip().splitlines()
    assert [line.split()[0] for line in lines] == [
        "paper-1",
        "paper-2",
        "unicycle-pair",
        "polygon-corridor",
        "moving-crossing",
        "v-formation",
    ]
    assert all(line.split()[1] == "v1" for line in lines)
    assert "three obstacles" in lines[0]
    assert "four obstacles" in lines[1]


# --------------------------------------------------------------------------------------------
# run
# --------------------------------------------------------------------------------------------
def test_run_builtin_prints_one_line_per_robot(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["run", "paper-2"], capsys)
    assert code == 0
    header, *robots = out.strip().splitlines()
    assert header == "paper-2: method=perpendicular side=right iterations=100 status=reached"
    assert [line.split()[:3] for line in robots] == [
        ["leader", "leader", "reached"],
        ["follower", "follower", "reached"],
    ]
    for line in robots:
        for field in ("reached_at=", "min_clearance=", "final_distance="):
            assert field in line
    assert robots[0].endswith("(to goal)")
    assert robots[1].endswith("(to leader)")


def test_run_classic_paper_1_stalls(capsys: pytest.CaptureFixture[str]) -> None:
    # Figure 2: classic APF stalls on the diagonal, ~109.5 from the goal, never reaching it.
    code, out, _ = _run(["run", "paper-1", "--method", "classic"], capsys)
    assert code == 0  # the simulation ran; its status is in the output
    header, leader = out.strip().splitlines()
    assert header == "paper-1: method=classic side=- iterations=100 status=stalled"
    assert "stalled" in leader.split()
    assert "reached_at=-" in leader
    assert "final_distance=109.5 " in leader


def test_run_json_matches_the_contract(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out_file = tmp_path / "sub" / "paper-2.json"
    code, out, _ = _run(["run", "paper-2", "--json", str(out_file)], capsys)
    assert code == 0
    assert f"wrote {out_file}" in out
    doc = _strict_json(out_file)
    _check_contract(doc)
    assert (doc["scenario"], doc["method"], doc["side"], doc["iterations"], doc["dt"]) == (
        "paper-2",
        "perpendicular",
        "right",
        100,
        1.0,
    )
    leader, follower = doc["robots"]
    assert (leader["name"], leader["role"], follower["role"]) == ("leader", "leader", "follower")
    # The start first: leader (0, 0), follower (10, 10) as in the scenario file.
    assert leader["trajectory"][0] == [0.0, 0.0]
    assert follower["trajectory"][0] == [10.0, 10.0]
    # First leader-follower distance |(10, 10) - (0, 0)| = 10√2.
    assert doc["leader_follower_distance"]["follower"][0] == pytest.approx(10 * math.sqrt(2))
    # The JSON agrees with the printed summary and with the library.
    result = apfnav.simulate(apfnav.builtin("paper-2"))
    assert doc == json.loads(result.to_json())
    assert f"reached_at={leader['reached_at']} " in out


def test_run_json_without_obstacles_is_strict_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "open.json"
    scenario.write_text(
        json.dumps(
            {
                "name": "open",
                "iterations": 5,
                "dt": 1.0,
                "goal": {"position": [3.0, 4.0]},
                "robots": [{"name": "solo", "role": "leader", "start": [0.0, 0.0]}],
            }
        )
    )
    out_file = tmp_path / "open-result.json"
    code, _, _ = _run(["run", str(scenario), "--json", str(out_file)], capsys)
    assert code == 0
    doc = _strict_json(out_file)
    _check_contract(doc)
    (solo,) = doc["robots"]
    # No obstacle: no clearance to report (null, not Infinity). Straight to the goal (3, 4)
    # at unit speed, (0,0) -> (0.6,0.8) -> (1.2,1.6) -> ..., so the distance to the goal at
    # iteration k is 5 - k: 3 > 2 at k = 2, and 2 <= tolerance 2 first at k = 3.
    assert solo["min_clearance"] is None
    assert solo["reached_at"] == 3
    assert solo["trajectory"][1] == pytest.approx([0.6, 0.8])
    assert doc["leader_follower_distance"] == {}


def test_run_options_override_the_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scenario = tmp_path / "small.toml"
    scenario.write_text(SMALL_TOML)
    plain = tmp_path / "plain.json"
    assert main(["run", str(scenario), "--json", str(plain)]) == 0
    doc = _strict_json(plain)
    _check_contract(doc)
    assert (doc["scenario"], doc["method"], doc["side"], doc["iterations"]) == (
        "small",
        "classic",
        None,
        30,
    )
    over = tmp_path / "over.json"
    argv = ["run", str(scenario), "--method", "perpendicular", "--side", "left"]
    assert main([*argv, "--iterations", "12", "--json", str(over)]) == 0
    doc = _strict_json(over)
    _check_contract(doc)
    assert (doc["method"], doc["side"], doc["iterations"]) == ("perpendicular", "left", 12)
    assert [len(r["trajectory"]) for r in doc["robots"]] == [13, 13]
    assert [r["name"] for r in doc["robots"]] == ["boss", "tail"]
    assert doc["robots"][1]["target"] == "boss"
    out, _ = capsys.readouterr()
    assert "small: method=perpendicular side=left iterations=12" in out


@pytest.mark.parametrize("fmt", ["yaml", "json"])
def test_run_reads_yaml_and_json(
    fmt: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import tomllib

    import yaml

    data = tomllib.loads(SMALL_TOML)
    scenario = tmp_path / f"small.{fmt}"
    scenario.write_text(yaml.safe_dump(data) if fmt == "yaml" else json.dumps(data))
    reference = tmp_path / "small.toml"
    reference.write_text(SMALL_TOML)
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert main(["run", str(scenario), "--json", str(a)]) == 0
    assert main(["run", str(reference), "--json", str(b)]) == 0
    assert _strict_json(a) == _strict_json(b)


# --------------------------------------------------------------------------------------------
# Bad input: a few smoke cases of the CLI's error path
# --------------------------------------------------------------------------------------------
def _assert_one_line_error(code: int, err: str, *needles: str) -> None:
    assert code == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for needle in needles:
        assert needle in lines[0]


def test_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "nowhere.toml"
    out_file = tmp_path / "r.json"
    code, out, err = _run(["run", str(missing), "--json", str(out_file)], capsys)
    _assert_one_line_error(code, err, str(missing), "cannot read")
    assert out == ""
    assert not out_file.exists()


def test_unknown_builtin_name_suggests_the_nearest(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(["run", "paper2"], capsys)
    _assert_one_line_error(code, err, "paper2", "did you mean 'paper-2'?", "paper-1")


def test_invalid_scenario_names_the_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "bad.toml"
    scenario.write_text(SMALL_TOML.replace("min_distance = 2.0", "min_distance = -1.0"))
    out_file = tmp_path / "r.json"
    code, _, err = _run(["run", str(scenario), "--json", str(out_file)], capsys)
    _assert_one_line_error(code, err, str(scenario), "robots[1].min_distance")
    assert not out_file.exists()


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["run", "paper-1", "--method", "sideways"], "--method"),
        (["run", "paper-1", "--side", "up"], "--side"),
        (["run", "paper-1", "--iterations", "0"], "--iterations"),
        (["run", "paper-1", "--iterations", "many"], "--iterations"),
        (["run", "paper-1", "--bogus"], "--bogus"),
        (["run"], "SCENARIO"),
        (["walk", "paper-1"], "walk"),
        (["list", "extra"], "extra"),
        (["run", "paper-1", "--plot", "paths.gif"], "--plot"),
    ],
)
def test_bad_options(
    argv: list[str],
    needle: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.chdir(tmp_path)
    code, out, err = _run(argv, capsys)
    _assert_one_line_error(code, err, needle, "--help")
    assert out == ""
    assert list(tmp_path.iterdir()) == []


def test_json_output_that_is_a_directory(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = _run(["run", "paper-1", "--json", str(tmp_path)], capsys)
    _assert_one_line_error(code, err, "--json", "directory")
    assert list(tmp_path.iterdir()) == []


def test_json_output_that_cannot_be_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a folder")
    target = blocker / "r.json"
    code, _, err = _run(["run", "paper-1", "--json", str(target)], capsys)
    _assert_one_line_error(code, err, str(target), "cannot write")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]


def test_run_plot_writes_a_png_of_the_paths(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "p2.png"
    assert main(["run", "paper-2", "--side", "left", "--plot", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"  # a PNG file, complete: it ends with IEND
    assert data[-12:-4] == b"\x00\x00\x00\x00IEND"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p2.png"]  # no temporary left


def test_stop_at_stall_option_ends_the_classic_run_early(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # paper-1 classic stalls from iteration 34; the early stop ends the run 10 later
    out = tmp_path / "r.json"
    argv = ["run", "paper-1", "--method", "classic", "--stop-at-stall", "--json", str(out)]
    assert main(argv) == 0
    assert "iterations=44 status=stalled" in capsys.readouterr().out
    data = json.loads(out.read_text())
    assert data["iterations"] == 44 and len(data["robots"][0]["trajectory"]) == 45
    assert data["parameters"]["detection"]["stop_at_stall"] is True
    lines = tmp_path / "b.jsonl"
    assert (
        main(["batch", "paper-1", "--method", "classic", "--stop-at-stall", "--out", str(lines)])
        == 0
    )
    assert json.loads(lines.read_text())["iterations"] == 44
    assert main(["run", "paper-1", "--method", "classic", "--no-stop-at-stall"]) == 0
    assert "iterations=100 status=stalled" in capsys.readouterr().out


@pytest.mark.parametrize("which", ["--json", "--plot"])
def test_run_checks_every_output_before_writing_any(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], which: str
) -> None:
    # one output fine, the other under a regular file: nothing may be written at all
    blocker = tmp_path / "afile"
    blocker.write_text("not a folder")
    good = {"--json": tmp_path / "ok.png", "--plot": tmp_path / "ok.json"}[which]
    other = "--plot" if which == "--json" else "--json"
    bad = blocker / ("x.json" if which == "--json" else "x.png")
    code, out, err = _run(["run", "paper-1", which, str(bad), other, str(good)], capsys)
    _assert_one_line_error(code, err, str(bad), "is not a folder")
    assert out == ""  # refused before the run: no summary, no file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_outputs_that_are_folders_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = _run(["run", "paper-1", "--json", str(tmp_path)], capsys)
    _assert_one_line_error(code, err, str(tmp_path), "is a directory")  # click's own check
    code, _, err = _run(["batch", "paper-1", "--out", str(tmp_path)], capsys)
    _assert_one_line_error(code, err, str(tmp_path), "is a directory")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "name", ["unicycle-pair", "polygon-corridor", "moving-crossing", "v-formation"]
)
def test_new_builtins_run_batch_and_plot(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out_json, out_png = tmp_path / "r.json", tmp_path / "r.png"
    code, out, _ = _run(["run", name, "--json", str(out_json), "--plot", str(out_png)], capsys)
    assert code == 0
    assert f"{name}: method=perpendicular" in out and "status=reached" in out
    doc = _strict_json(out_json)
    assert doc["status"] == "reached"
    assert out_png.read_bytes().startswith(b"\x89PNG")
    lines = tmp_path / "b.jsonl"
    code, out, _ = _run(["batch", name, "--out", str(lines)], capsys)
    assert code == 0
    (record,) = [json.loads(line) for line in lines.read_text("utf-8").splitlines()]
    assert record["status"] == "reached"
    assert [r["status"] for r in record["robots"]] == [r["status"] for r in doc["robots"]]
