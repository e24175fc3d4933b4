"""Running benchmarks: known outcomes, the output files against their schemas, the CLI."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from apfnav import simulate
from apfnav.bench import METHODS, Method, register, run
from apfnav.bench.cases import Case
from apfnav.bench.runner import worst_runs
from apfnav.bench.suites import build_suite
from apfnav.cli import main
from apfnav.world.scenario import parse_scenario

DATA = Path(__file__).parent / "data"
RECORD = json.loads((DATA / "bench-record.schema.json").read_text("utf-8"))
SUMMARY = json.loads((DATA / "bench-summary.schema.json").read_text("utf-8"))
PAPER = ("classic", "perpendicular-right", "perpendicular-left")


@pytest.fixture(scope="module")
def sarog() -> dict[str, list[dict]]:
    res = run(["sarog"], methods=PAPER)
    return {m: [r.record for r in res.runs["sarog"] if r.method == m] for m in PAPER}


def test_sarog_classic_never_reaches(sarog: dict[str, list[dict]]) -> None:
    records = sarog["classic"]
    assert len(records) == 240
    assert not any(r["success"] or r["status"] == "reached" for r in records)
    # alone, the robot stalls on the line; a pair drifts back along it and is stuck
    solo = [r for r in records if r["case"].endswith("solo")]
    assert {r["status"] for r in solo} == {"stalled"}
    assert all(r["stuck"] for r in solo)


@pytest.mark.parametrize("method", PAPER[1:])
def test_sarog_perpendicular_reaches_at_least_95_percent(
    sarog: dict[str, list[dict]], method: str
) -> None:
    records = sarog[method]
    assert sum(r["success"] for r in records) >= 0.95 * len(records)
    assert not any(r["collided"] for r in records)


def test_both_sides_take_mirror_paths_of_equal_length_on_the_diagonal(
    sarog: dict[str, list[dict]],
) -> None:
    right = {r["case"]: r for r in sarog["perpendicular-right"] if r["case"].startswith("h045")}
    left = {r["case"]: r for r in sarog["perpendicular-left"] if r["case"].startswith("h045")}
    for case, r in right.items():
        assert r["path_length"] == left[case]["path_length"]  # mirror images, bit for bit
        assert r["reached_at"] == left[case]["reached_at"]


def _crosses(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> bool:
    # do the segments p-q and a-b intersect (proper or touching)?
    def orient(u: np.ndarray, v: np.ndarray, w: np.ndarray) -> float:
        return float((v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0]))

    d1, d2 = orient(a, b, p), orient(a, b, q)
    d3, d4 = orient(p, q, a), orient(p, q, b)
    return d1 * d2 <= 0 and d3 * d4 <= 0


def test_traps_are_never_reached_through_a_wall() -> None:
    res = run(["traps"], methods=PAPER)
    reached = [r for r in res.runs["traps"] if r.record["status"] == "reached"]
    for r in reached:
        assert r.record["min_clearance"] > 0 and not r.record["collided"]
        # the full path (every step) never crosses the chain of wall disc centres
        full = simulate(r.case.scenario.with_overrides(**_method_fields(r.method)))
        path = full.trajectory[:, 0, :]
        wall = np.array([o.position for o in r.case.scenario.obstacles])
        for k in range(path.shape[0] - 1):
            for j in range(wall.shape[0] - 1):
                if math.dist(wall[j], wall[j + 1]) < 0.3:  # neighbours on one wall
                    assert not _crosses(path[k], path[k + 1], wall[j], wall[j + 1])
    # classic APF stops in front of every trap, and says so
    classic = [r.record for r in res.runs["traps"] if r.method == "classic"]
    assert {r["status"] for r in classic} == {"stalled"}
    assert all(r["stuck"] for r in classic)


def _method_fields(method: str) -> dict[str, str]:
    if method == "classic":
        return {"method": "classic"}
    return {"method": "perpendicular", "side": method.split("-")[1]}


def _line(iterations: int, obstacles: list[dict]) -> Case:
    s = parse_scenario(
        {
            "name": "t/line",
            "iterations": iterations,
            "goal": {"position": [100.0, 0.0]},
            "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0]}],
            "obstacles": obstacles,
        }
    )
    return Case("t", "line", 0, s)


def test_stuck_means_stalled_or_little_net_progress(monkeypatch: pytest.MonkeyPatch) -> None:
    from apfnav.bench import runner

    cases = [
        _line(40, []),  # on its way: 1 unit per iteration, max_iterations, not stuck
        _line(200, [{"position": [50.0, 0.0]}]),  # stops in front of the obstacle: stalled
    ]
    monkeypatch.setattr(runner, "build_suite", lambda *a, **k: cases)
    monkeypatch.setitem(runner.SUITES, "t", runner.SUITES["peers"])
    res = run(["t"], methods=["classic"])
    moving, stopped = (r.record for r in res.runs["t"])
    assert moving["status"] == "max_iterations" and not moving["stuck"]
    # over the last 10% (4 iterations): 4 units, above 2.5% of the 100 units to go
    assert moving["net_progress"] == pytest.approx(4.0)
    assert stopped["status"] == "stalled" and stopped["stuck"]
    assert res.summary[0]["stuck_rate"] == 0.5 and res.summary[0]["timeout_rate"] == 0.5


def test_outputs_match_their_schemas(tmp_path: Path) -> None:
    res = run(["peers", "gnron"], methods=PAPER, out=tmp_path)
    names = sorted(p.name for p in res.files)
    assert names == sorted(
        [
            "peers.jsonl",
            "gnron.jsonl",
            "summary.json",
            "summary.csv",
            "summary.md",
            "peers-success.png",
            "gnron-success.png",
            "peers-worst.png",
            "gnron-worst.png",
        ]
    )
    for suite, n in (("peers", 4), ("gnron", 16)):
        lines = (tmp_path / f"{suite}.jsonl").read_text("utf-8").splitlines()
        assert len(lines) == n * len(PAPER)
        for line in lines:
            record = json.loads(line)
            jsonschema.validate(record, RECORD)
            assert record["suite"] == suite
    rows = json.loads((tmp_path / "summary.json").read_text("utf-8"))
    jsonschema.validate(rows, SUMMARY)
    assert [(r["suite"], r["method"]) for r in rows] == [
        (s, m) for s in ("peers", "gnron") for m in PAPER
    ]
    with open(tmp_path / "summary.csv", encoding="utf-8") as fh:
        table = list(csv.DictReader(fh))
    assert [float(r["success_rate"]) for r in table] == [r["success_rate"] for r in rows]
    md = (tmp_path / "summary.md").read_text("utf-8").splitlines()
    assert len(md) == 2 + len(rows) and md[2].startswith("| peers | classic | 4 |")
    for png in tmp_path.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_records_agree_with_a_single_run() -> None:
    res = run(["peers"], methods=["perpendicular-right"])
    record = res.runs["peers"][2].record  # paper-1
    alone = simulate(build_suite("peers")[2].scenario)
    assert record["case"] == "paper-1" and record["status"] == alone.status == "reached"
    assert record["reached_at"] == alone.leader.reached_at == 64
    assert record["time_s"] == 64 * 2.0
    assert record["path_length"] == alone.leader.path_length
    assert record["min_clearance"] == alone.leader.min_clearance


def test_worst_runs_put_collisions_first_and_one_per_case() -> None:
    res = run(["gnron"], methods=PAPER)
    worst = worst_runs(res.runs["gnron"])
    assert worst and len({r.case.case for r in worst}) == len(worst)
    assert not any(r.record["success"] for r in worst)
    ratio = [r.record["final_distance"] for r in worst if not r.record["collided"]]
    assert ratio == sorted(ratio, reverse=True)


def test_a_registered_method_runs_through_the_harness(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("apfnav.bench.methods.METHODS", dict(METHODS))
    import apfnav.bench.methods as methods_module
    import apfnav.bench.runner as runner_module

    monkeypatch.setattr(runner_module, "METHODS", methods_module.METHODS)
    slow = Method(
        "classic-slow",
        "classic at half the attraction (a test method)",
        "apfnav",
        lambda case: case.scenario.with_overrides(method="classic", iterations=50),
    )
    register(slow)
    with pytest.raises(ValueError, match="already registered"):
        register(slow)
    res = run(["peers"], methods=["classic-slow"])
    assert {r.record["iterations"] for r in res.runs["peers"]} == {50}
    with pytest.raises(KeyError, match="no method 'nope'"):
        run(["peers"], methods=["nope"])


def test_cli_bench_writes_and_exits_0(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "b"
    code = main(["bench", "peers", "--methods", "classic,perpendicular-right", "--out", str(out)])
    assert code == 0
    text = capsys.readouterr().out
    assert "peers       classic" in text and f"to {out}" in text
    rows = json.loads((out / "summary.json").read_text("utf-8"))
    assert [r["method"] for r in rows] == ["classic", "perpendicular-right"]
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    # a second bench into the same folder: refused, the folder untouched
    assert main(["bench", "gnron", "--limit", "1", "--out", str(out)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert f"{out}: holds an earlier benchmark's output; give --force" in line
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    # --force replaces it whole: no file of the first run is left beside the second's
    assert main(["bench", "gnron", "--limit", "1", "--out", str(out), "--force"]) == 0
    rows = json.loads((out / "summary.json").read_text("utf-8"))
    assert {r["suite"] for r in rows} == {"gnron"} and rows[0]["cases"] == 1
    names = {p.name for p in out.iterdir()}
    assert {"gnron.jsonl", "gnron-success.png", "summary.json", "summary.csv"} <= names
    assert not [n for n in names if n.startswith("peers")]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


def test_cli_bench_never_touches_a_folder_of_other_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "b"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    for force in ([], ["--force"]):
        assert main(["bench", "peers", "--limit", "1", "--out", str(out), *force]) == 2
        (line,) = capsys.readouterr().err.strip().splitlines()
        assert f"{out}: the folder holds other files" in line
    assert [p.name for p in out.iterdir()] == ["notes.txt"]


def test_an_interrupted_bench_leaves_the_earlier_folder_as_it_was(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from apfnav.bench import runner

    out = tmp_path / "b"
    run(["peers"], methods=["classic"], limit=1, out=out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def broken(*args: object, **kwargs: object) -> list[Path]:
        folder = args[0]
        assert isinstance(folder, Path) and folder != out  # written beside, not in place
        (folder / "peers.jsonl").write_text("half")
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "_write", broken)
    with pytest.raises(KeyboardInterrupt):
        run(["peers"], methods=["classic"], limit=1, out=out, replace=True)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["b"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["bench", "sarg"], "no suite 'sarg'; did you mean 'sarog'?"),
        (["bench", "peers", "--methods", "classik"], "no method 'classik'"),
        (["bench", "barn", "--worlds", "NOWHERE"], "no such folder of BARN world files"),
        (["bench", "peers", "--limit", "0"], "--limit"),
    ],
)
def test_cli_bench_bad_input_is_one_line_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    out = tmp_path / "b"
    if "NOWHERE" in args:
        args = [str(tmp_path / "nowhere") if a == "NOWHERE" else a for a in args]
    assert main([*args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and "Traceback" not in err[0]
    assert not out.exists()


def test_cli_bench_names_a_bad_world_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = json.loads((DATA / "barn" / "world_000.json").read_text("utf-8"))
    del world["optimal_path_length"]
    worlds = tmp_path / "worlds"
    worlds.mkdir()
    (worlds / "world_007.json").write_text(json.dumps(world))
    out = tmp_path / "b"
    assert main(["bench", "barn", "--worlds", str(worlds), "--out", str(out)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "world_007.json: optimal_path_length: missing key" in line
    assert not out.exists()


def test_cli_bench_on_a_folder_of_world_files(tmp_path: Path) -> None:
    out = tmp_path / "b"
    worlds = str(DATA / "barn")
    assert main(["bench", "barn", "barn-team", "--worlds", worlds, "--out", str(out)]) == 0
    lines = (out / "barn.jsonl").read_text("utf-8").splitlines()
    assert len(lines) == 2 * len(METHODS)
    for line in lines:
        record = json.loads(line)
        jsonschema.validate(record, RECORD)
        assert (record["barn_score"] > 0) == record["success"]
    rows = json.loads((out / "summary.json").read_text("utf-8"))
    assert all(r["barn_score"] is not None for r in rows)


def test_cli_bench_writes_vector_figures_and_the_html_report(tmp_path: Path) -> None:
    import xml.etree.ElementTree as ET

    out = tmp_path / "b"
    args = ["bench", "peers", "--methods", "classic,perpendicular-right", "--out", str(out)]
    assert main([*args, "--format", "svg", "--html"]) == 0
    figure = out / "peers-success.svg"
    assert ET.parse(figure).getroot().tag == "{http://www.w3.org/2000/svg}svg"
    assert not list(out.glob("*.png"))
    page = (out / "report.html").read_text("utf-8")
    # self-contained: the summary rows and the suite's figure are in the page itself
    assert page.count("perpendicular-right") >= 1 and "peers" in page
    assert "data:image/svg+xml;base64," in page
    assert "http://" not in page.replace("http://www.w3.org", "")
    assert main([*args, "--format", "gif"]) == 2


@pytest.mark.parametrize("where", [".", "sub/out"])
def test_cli_bench_refuses_an_output_folder_inside_the_worlds_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], where: str
) -> None:
    # its summary.json would be read as a world file by the next run over that folder
    worlds = tmp_path / "worlds"
    worlds.mkdir()
    (worlds / "world_000.json").write_bytes((DATA / "barn" / "world_000.json").read_bytes())
    out = worlds / where
    args = ["bench", "barn", "--worlds", str(worlds), "--out", str(out), "--methods", "classic"]
    assert main(args) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "inside the folder of BARN world files" in line and str(worlds) in line
    assert sorted(p.name for p in worlds.iterdir()) == ["world_000.json"]
    with pytest.raises(ValueError, match="inside the folder of BARN world files"):
        run(["barn"], methods=["classic"], worlds=worlds, out=out)
    # a suite that reads no world file may write there, into a folder of its own: the worlds
    # folder itself holds other files, which a bench never writes beside (bench.outdir)
    peers = ["bench", "peers", "--worlds", str(worlds), "--out", str(out), "--limit", "1"]
    code = main([*peers, "--methods", "classic"])
    if where == ".":
        assert code == 2
        assert "holds other files" in capsys.readouterr().err
        assert sorted(p.name for p in worlds.iterdir()) == ["world_000.json"]
    else:
        assert code == 0
        assert (out / "summary.json").is_file()


def test_a_method_or_suite_named_twice_runs_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    res = run(["peers", "peers"], methods=["classic", "perpendicular-right", "classic"], limit=2)
    assert [(r["suite"], r["method"]) for r in res.summary] == [
        ("peers", "classic"),
        ("peers", "perpendicular-right"),
    ]
    assert len(res.runs["peers"]) == 4
    out = tmp_path / "b"
    args = ["bench", "peers", "peers", "--methods", "classic,classic", "--limit", "2"]
    assert main([*args, "--out", str(out)]) == 0
    rows = json.loads((out / "summary.json").read_text("utf-8"))
    assert [(r["method"], r["cases"]) for r in rows] == [("classic", 2)]
    assert len((out / "peers.jsonl").read_text("utf-8").splitlines()) == 2


def test_outputs_are_staged_and_moved_in_all_at_once(tmp_path: Path) -> None:
    from apfnav.bench.outdir import staged
    from apfnav.io.signals import Interrupted

    out = tmp_path / "deep" / "bench"
    with pytest.raises(Interrupted), staged(out) as folder:
        (folder / "a.jsonl").write_text("1\n")
        raise Interrupted(15)
    assert list(tmp_path.iterdir()) == []  # not even the parent folder made for it
    with staged(out) as folder:
        (folder / "a.jsonl").write_text("1\n")
        assert not out.exists()
    assert [p.name for p in out.iterdir()] == ["a.jsonl"]
    with staged(out) as folder:  # an earlier run's folder is replaced whole
        (folder / "b.jsonl").write_text("2\n")
    assert [p.name for p in out.iterdir()] == ["b.jsonl"]
    assert sorted(p.name for p in out.parent.iterdir()) == ["bench"]  # no staging left
