"""The HTML report: its contents from each kind of input, its self-containment, and the page
itself in headless Chromium (issue 11, items 4 and 5).

The benchmark folder is a fixture written here in the formats of the bench issue
(``SUITE.jsonl``, ``summary.json``, ``summary.csv``, ``summary.md`` and a figure), so these
tests do not depend on the benchmark code.
"""

from __future__ import annotations

import base64
import csv
import io
import json
import re
import shutil
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import pytest
from PIL import Image

from apfnav.cli import main
from apfnav.viz.plotting import figure, save_figure
from apfnav.viz.report import build_report, render_report, wilson

REPO = Path(__file__).resolve().parents[1]
METHODS = ("classic", "perpendicular-right", "perpendicular-left")


def _case(suite: str, c: int, method: str) -> dict[str, Any]:
    ok = method != "classic" and not (
        suite == "peers" and c == 0 and method == "perpendicular-left"
    )
    status = "reached" if ok else ("stalled" if c % 2 == 0 else "max_iterations")
    return {
        "suite": suite,
        "case": f"{suite}-{c:03d}",
        "method": method,
        "seed": c,
        "status": status,
        "stall_kind": "standstill" if status == "stalled" else None,
        "reached_at": 50 + c if ok else None,
        "time_s": 50.0 + c if ok else None,
        "path_length": 150.0 + c,
        "path_ratio": 1.05 + 0.01 * c,
        "min_clearance": 5.0 - 0.5 * c,
        "collided": False,
    }


def write_bench_folder(out: Path) -> list[dict[str, Any]]:
    """A bench output folder: two suites, three methods; returns the summary rows."""
    out.mkdir(parents=True)
    summary = []
    for suite, n in (("sarog", 6), ("peers", 3)):
        rows = [_case(suite, c, m) for c in range(n) for m in METHODS]
        (out / f"{suite}.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
        for m in METHODS:
            mine = [r for r in rows if r["method"] == m]
            won = [r for r in mine if r["status"] == "reached"]
            summary.append(
                {
                    "suite": suite,
                    "method": m,
                    "cases": len(mine),
                    "success_rate": len(won) / len(mine),
                    "collision_rate": 0.0,
                    "stall_rate": sum(r["status"] == "stalled" for r in mine) / len(mine),
                    "timeout_rate": sum(r["status"] == "max_iterations" for r in mine) / len(mine),
                    "stuck_rate": 0.0,
                    "mean_path_ratio": sum(r["path_ratio"] for r in won) / len(won)
                    if won
                    else None,
                    "mean_time_s": sum(r["time_s"] for r in won) / len(won) if won else None,
                    "barn_score": None,
                    "wall_s": 0.25 + len(summary),
                }
            )
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    with open(out / "summary.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(summary[0]))
        writer.writeheader()
        writer.writerows(summary)
    (out / "summary.md").write_text(
        "| suite | method |\n|---|---|\n"
        + "".join(f"| {r['suite']} | {r['method']} |\n" for r in summary)
    )
    fig = figure(figsize=(3, 2))
    fig.add_subplot().bar(["a", "b"], [1, 2])
    save_figure(fig, out / "sarog.png")
    return summary


@pytest.fixture(scope="module")
def bench(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[dict[str, Any]]]:
    folder = tmp_path_factory.mktemp("bench") / "bench"
    return folder, write_bench_folder(folder)


@pytest.fixture(scope="module")
def batch(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("batch") / "b.jsonl"
    argv = ["batch", "paper-1", "paper-2", "--record", "full", "--method", "classic"]
    assert main([*argv, "--out", str(out)]) == 0
    return out


def _decoded(uri: str) -> bytes:
    return base64.b64decode(uri.split(",", 1)[1])


def test_wilson_interval() -> None:
    lo, hi = wilson(8, 10)
    assert (round(lo, 4), round(hi, 4)) == (0.4902, 0.9433)
    assert wilson(0, 5)[0] == 0.0 and wilson(5, 5)[1] == 1.0
    assert wilson(0, 0) == (0.0, 1.0)


def test_bench_folder_report(bench: tuple[Path, list[dict[str, Any]]]) -> None:
    folder, summary = bench
    report = build_report([folder])
    tables = {t.id: t for t in report.tables}
    assert list(tables) == ["summary", "worst"]
    rows = tables["summary"].rows
    assert [(r[0].text, r[1].text) for r in rows] == [(s["suite"], s["method"]) for s in summary]
    assert [float(r[3].value) for r in rows] == [s["success_rate"] for s in summary]
    worst = tables["worst"].rows
    statuses = [r[4].text for r in worst]
    assert statuses == ["stalled"] * 6 + ["max_iterations"] * 4  # the failures, worst first
    clearances = [float(r[8].value) for r in worst[:6]]
    assert clearances == sorted(clearances)
    assert tables["worst"].note.startswith("10 of 27 cases did not reach")
    figs = {f.id: f for f in report.figures}
    assert set(figs) == {"bench-success", "bench-sarog"}
    assert _decoded(figs["bench-success"].uri).startswith(b"<?xml")
    assert _decoded(figs["bench-sarog"].uri) == (folder / "sarog.png").read_bytes()


def test_batch_report_has_runs_success_and_worst_paths(batch: Path) -> None:
    report = build_report([batch])
    (runs,) = report.tables
    assert [r[1].text for r in runs.rows] == ["paper-1", "paper-2"]
    assert [r[4].text for r in runs.rows] == ["stalled", "max_iterations"]
    assert {f.id for f in report.figures} == {"run-success", "worst-paths"}


@pytest.fixture(scope="module")
def single(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """The report of one run (paper-1, perpendicular): the report object and its page."""
    js = tmp_path_factory.mktemp("single") / "r.json"
    assert main(["run", "paper-1", "--json", str(js)]) == 0
    report = build_report([js])
    page = js.with_suffix(".html")
    page.write_text(render_report(report), encoding="utf-8")
    return report, page


def test_single_result_has_paths_animation_and_field(single: Any) -> None:
    report, _ = single
    figs = {f.id: f for f in report.figures}
    assert list(figs) == ["paths", "animation", "field"]
    with Image.open(io.BytesIO(_decoded(figs["animation"].uri))) as gif:
        assert gif.format == "GIF" and gif.n_frames == 51  # 101 positions, every second
    assert "51 frames" in figs["animation"].caption


def test_page_is_self_contained(bench: tuple[Path, list[dict[str, Any]]], batch: Path) -> None:
    html = render_report(build_report([batch, bench[0]]))
    assert re.search(r"""(src|href)\s*=\s*["'](?!data:|#)""", html) is None
    assert "http://" not in html and "https://" not in html
    assert "default-src 'none'" in html  # the browser refuses anything else


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (lambda p: p.mkdir(), "not a benchmark folder"),
        (lambda p: p.write_text('{"status": "reached"}\n'), "line 1: not a result record"),
        (lambda p: p.write_text('{"a": 1}\n{"b"\n'), "line 2: not JSON"),
        (lambda p: None, "no such file or folder"),
    ],
)
def test_cli_report_bad_input(
    make: Any, needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = tmp_path / "in.jsonl"
    make(src)
    out = tmp_path / "r.html"
    assert main(["report", str(src), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err and str(src) in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_cli_report_refuses_other_suffixes(tmp_path: Path, batch: Path) -> None:
    assert main(["report", str(batch), "--out", str(tmp_path / "r.pdf")]) == 2
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------------------------
# In a real browser
# --------------------------------------------------------------------------------------------
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1280,1800",
)


@pytest.fixture
def browser(tmp_path: Path) -> Any:
    chromium, driver = shutil.which("chromium"), shutil.which("chromedriver")
    if chromium is None or driver is None:
        pytest.skip(
            "NOT CHECKED IN A BROWSER: Debian's chromium and chromium-driver are not installed"
            " (make test installs them when run as root: apt-get install chromium chromium-driver)"
        )
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    options = Options()
    options.binary_location = chromium
    for flag in FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={tmp_path / 'profile'}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    drv = webdriver.Chrome(service=Service(driver), options=options)
    yield drv
    drv.quit()


def _column(drv: Any, table: str, index: int) -> list[str]:
    return list(
        drv.execute_script(
            "return Array.from(document.querySelectorAll(arguments[0] + ' tbody tr'))"
            ".map(r => r.cells[arguments[1]].dataset.value)",
            f"#table-{table}",
            index,
        )
    )


def test_report_renders_in_chromium(
    browser: Any, bench: tuple[Path, list[dict[str, Any]]], batch: Path, tmp_path: Path
) -> None:
    from selenium.webdriver.common.by import By

    folder, summary = bench
    page = tmp_path / "report.html"
    assert main(["report", str(folder), str(batch), "--out", str(page)]) == 0
    browser.get(page.as_uri())
    assert browser.title == "apfnav report"
    # no console errors (a blocked network request or a script error would be one)
    logs = browser.get_log("browser")
    assert [e for e in logs if e["level"] in ("SEVERE", "ERROR")] == []
    # the tables have the expected rows
    assert len(browser.find_elements(By.CSS_SELECTOR, "#table-summary tbody tr")) == len(summary)
    assert len(browser.find_elements(By.CSS_SELECTOR, "#table-runs tbody tr")) == 2
    # sorting: wall_s ascending, then descending; empty mean_time_s cells stay last
    header = browser.find_elements(By.CSS_SELECTOR, "#table-summary th")
    names = [h.text for h in header]
    wall = names.index("wall_s")
    expected = sorted(float(r["wall_s"]) for r in summary)
    header[wall].click()
    assert [float(v) for v in _column(browser, "summary", wall)] == expected
    assert header[wall].get_attribute("aria-sort") == "ascending"
    header[wall].click()
    assert [float(v) for v in _column(browser, "summary", wall)] == expected[::-1]
    time_col = names.index("mean_time_s")
    header[time_col].click()
    times = _column(browser, "summary", time_col)
    assert times[-2:] == ["", ""] and all(times[:-2])
    header[names.index("method")].click()
    methods = _column(browser, "summary", names.index("method"))
    assert methods == sorted(methods)
    # every embedded figure has loaded (decoded to a real size)
    sizes = browser.execute_script(
        "return Array.from(document.images).map(i => [i.complete, i.naturalWidth, i.naturalHeight])"
    )
    assert len(sizes) == 4 and all(ok and w > 0 and h > 0 for ok, w, h in sizes)
    assert [e for e in browser.get_log("browser") if e["level"] == "SEVERE"] == []
    shot = REPO / "out" / "report-screenshot.png"  # the note shows it
    shot.parent.mkdir(exist_ok=True)
    header[wall].click()  # back to ascending for the picture
    assert browser.save_screenshot(str(shot))
    with Image.open(shot) as img:
        assert img.size[0] > 0


def test_single_run_report_renders_in_chromium(browser: Any, single: Any) -> None:
    report, page = single
    browser.get(page.as_uri())
    assert [e for e in browser.get_log("browser") if e["level"] == "SEVERE"] == []
    images = browser.execute_script(
        "return Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth])"
    )
    assert [alt for alt, *_ in images] == [f.title for f in report.figures]
    assert all(ok and width > 0 for _, ok, width in images)  # the GIF and the SVGs decode
    rows = browser.execute_script(
        "return Array.from(document.querySelectorAll('#table-runs tbody tr'))"
        ".map(r => r.cells[4].textContent)"
    )
    assert rows == ["reached"]


def test_cli_report_progress_only_on_a_terminal(
    batch: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import sys

    out = tmp_path / "r.html"
    assert main(["report", str(batch), "--out", str(out)]) == 0
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert main(["report", str(batch), "--out", str(out)]) == 0
    assert "reading" in capsys.readouterr().err


# --- only the files given; a malformed record is bad input naming the file and the line ---


def test_a_symlink_inside_a_bench_folder_is_not_read(tmp_path: Path) -> None:
    folder = tmp_path / "bench"
    write_bench_folder(folder)
    secret = tmp_path / "elsewhere"
    secret.mkdir()
    fig = figure(figsize=(2, 2))
    fig.add_subplot().plot([0, 1], [1, 0])
    save_figure(fig, secret / "private.png")
    (secret / "private.jsonl").write_text(json.dumps(_case("secret", 0, "classic")) + "\n")
    (folder / "linked.png").symlink_to(secret / "private.png")
    (folder / "linked.jsonl").symlink_to(secret / "private.jsonl")
    (folder / "dir.png").mkdir()  # not a file: not read either
    report = build_report([folder])
    figs = {f.id for f in report.figures}
    assert "bench-linked" not in figs and "bench-dir" not in figs and "bench-sarog" in figs
    html = render_report(report)
    assert base64.b64encode((secret / "private.png").read_bytes()).decode() not in html
    assert "secret-000" not in html
    # a summary.json that is a link elsewhere is not the folder's own
    (folder / "summary.json").rename(secret / "summary.json")
    (folder / "summary.json").symlink_to(secret / "summary.json")
    with pytest.raises(ValueError, match="not a benchmark folder"):
        build_report([folder])


def _result_line(**changes: Any) -> dict[str, Any]:
    record = {
        "scenario": "s",
        "method": "classic",
        "side": None,
        "status": "reached",
        "iterations": 10,
        "robots": [
            {
                "name": "a",
                "role": "leader",
                "reached_at": 3,
                "path_ratio": 1.0,
                "min_clearance": 2.0,
            }
        ],
    }
    record.update(changes)
    return record


def _robot(**changes: Any) -> list[dict[str, Any]]:
    return [{**_result_line()["robots"][0], **changes}]


@pytest.mark.parametrize(
    ("record", "field"),
    [
        (_result_line(robots=_robot(min_clearance="abc")), "robots[0].min_clearance"),
        (
            _result_line(robots=[*_robot(), *_robot(name="b", min_clearance="x")]),
            "robots[1].min_clearance",
        ),
        (_result_line(robots=_robot(path_ratio=[1.0])), "robots[0].path_ratio"),
        (_result_line(robots=_robot(reached_at=True)), "robots[0].reached_at"),
        (_result_line(robots=[5]), "robots[0]"),
        (_result_line(robots=_robot(trajectory=[[0.0, 1.0], [2.0]])), "robots[0].trajectory"),
        (_result_line(robots=_robot(trajectory=[1.0, 2.0])), "robots[0].trajectory"),
        (_result_line(robots=_robot(trajectory=[]), parameters={}), "robots[0].trajectory"),
        (_result_line(robots=_robot(role=7)), "robots[0].role"),
        (_result_line(iterations="ten"), "iterations"),
        (_result_line(status=["reached"]), "status"),
        (_result_line(trajectory_stride="x"), "trajectory_stride"),
        (_result_line(parameters=[1]), "parameters"),
    ],
    ids=lambda v: v if isinstance(v, str) else None,
)
def test_a_malformed_result_line_is_bad_input_naming_the_line(
    record: dict[str, Any], field: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = tmp_path / "b.jsonl"
    good = _result_line(scenario="fine")
    src.write_text(json.dumps(good) + "\n" + json.dumps(record) + "\n")
    out = tmp_path / "r.html"
    assert main(["report", str(src), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error" not in err
    assert f"{src}: line 2: {field}: " in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("change", "where"),
    [
        (
            lambda rows, cases: rows[0].update(success_rate="high"),
            "summary.json: [0]: success_rate",
        ),
        (lambda rows, cases: rows[1].update(cases="many"), "summary.json: [1]: cases"),
        (lambda rows, cases: rows[2].update(method=None), "summary.json: [2]: method"),
        (
            lambda rows, cases: cases[4].update(min_clearance="abc"),
            "sarog.jsonl: line 5: min_clearance",
        ),
        (lambda rows, cases: cases[0].update(status=3), "sarog.jsonl: line 1: status"),
        (lambda rows, cases: cases[2].update(case=["x"]), "sarog.jsonl: line 3: case"),
    ],
)
def test_a_malformed_bench_folder_is_bad_input_naming_the_file(
    change: Any, where: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "bench"
    rows = write_bench_folder(folder)
    cases = [json.loads(line) for line in (folder / "sarog.jsonl").read_text().splitlines()]
    change(rows, cases)
    (folder / "summary.json").write_text(json.dumps(rows))
    (folder / "sarog.jsonl").write_text("".join(json.dumps(c) + "\n" for c in cases))
    out = tmp_path / "r.html"
    assert main(["report", str(folder), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error" not in err
    assert f"{folder / where}: " in err
    assert not out.exists()


def test_a_folder_of_two_bench_runs_is_refused_not_mixed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # what a second bench of an older version left: summary.json of peers only, the
    # sarog.jsonl and the sarog figures of the first run still there
    folder = tmp_path / "bench"
    rows = write_bench_folder(folder)
    (folder / "summary.json").write_text(json.dumps([r for r in rows if r["suite"] == "peers"]))
    out = tmp_path / "r.html"
    assert main(["report", str(folder), "--out", str(out)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert f"{folder / 'sarog.jsonl'}: not the run of {folder / 'summary.json'}" in line
    assert "different 'apfnav bench' runs" in line and not out.exists()
    # a figure of a suite the summary does not have: refused as well
    (folder / "sarog.jsonl").unlink()
    (folder / "sarog-success.png").write_bytes((folder / "sarog.png").read_bytes())
    assert main(["report", str(folder), "--out", str(out)]) == 2
    assert "sarog-success.png: a figure of suite 'sarog'" in capsys.readouterr().err
    (folder / "sarog-success.png").unlink()
    assert main(["report", str(folder), "--out", str(out)]) == 0  # one run again: fine
