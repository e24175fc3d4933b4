"""``reproduce``: the files it writes, the claims table, and the CLI command over it."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np
import pytest

from apfnav import Result
from apfnav.cli import main
from apfnav.paper.claims import (
    Claim,
    ClaimTable,
    evaluate_claims,
    hold_iteration,
    line_coordinates,
    pass_margin,
)
from apfnav.paper.reproduction import FIGURES, paper_runs, reproduce

EXPECTED_FILES = {
    "fig2.png",
    "fig3.png",
    "fig4.png",
    "fig5.png",
    "fig6.png",
    "claims.md",
    "claims.csv",
}
#: One row per claim of section 3 of the interpretation (and of the brief of issue 2).
EXPECTED_IDS = [
    "S1-classic-fails",
    "S1-classic-stall",
    "S1-classic-diagonal",
    "S1-classic-stall-point",
    "S1-right-reaches",
    "S1-right-side",
    "S1-right-safe",
    "S2-right-leader-holds",
    "S2-right-distance-grows",
    "S2-right-distance-falls",
    "S2-right-distance-settles",
    "S2-right-leader-side",
    "S2-right-follower-side",
    "S2-right-safe",
    "S2-right-no-collision",
    "S2-classic-fails",
]


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, ClaimTable]:
    out = tmp_path_factory.mktemp("reproduce") / "out"  # not there yet: reproduce creates it
    return out, reproduce(out)


@pytest.fixture(scope="module")
def runs() -> dict[str, Result]:
    return paper_runs()


def test_writes_exactly_the_figures_and_the_tables(written: tuple[Path, ClaimTable]) -> None:
    out, _ = written
    # exactly these files: no temporary file of the atomic writes is left behind
    assert {p.name for p in out.iterdir()} == EXPECTED_FILES
    for name in FIGURES:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name


def test_every_claim_passes(written: tuple[Path, ClaimTable]) -> None:
    _, table = written
    assert [row.id for row in table.rows] == EXPECTED_IDS
    failed = [(row.id, row.measured) for row in table.rows if not row.passed]
    assert failed == []
    assert table.all_passed


def test_measured_values_in_the_table(written: tuple[Path, ClaimTable]) -> None:
    _, table = written
    measured = {row.id: row.measured for row in table.rows}
    assert "final distance 109.470" in measured["S1-classic-fails"]
    assert measured["S1-classic-diagonal"] == "x == y at 101 of 101 positions"
    assert measured["S1-classic-stall-point"].startswith("10.475 before obstacles[0]")
    assert "iteration 64" in measured["S1-right-reaches"]
    assert "holds from iteration 46" in measured["S2-right-leader-holds"]
    assert "33.374 (iteration 46)" in measured["S2-right-distance-grows"]
    assert "at iteration 73" in measured["S2-right-distance-falls"]
    assert measured["S2-right-distance-settles"].startswith("settles at iteration 73")
    settles = next(row for row in table.rows if row.id == "S2-right-distance-settles")
    assert "DEPARTURE" in settles.claim


def test_csv_has_one_row_per_claim(written: tuple[Path, ClaimTable]) -> None:
    out, table = written
    text = (out / "claims.csv").read_text("utf-8")
    assert text == table.to_csv()
    rows = list(csv.reader(io.StringIO(text)))
    assert rows[0] == ["id", "scenario", "method", "claim", "measured", "result"]
    assert len(rows) == 1 + len(EXPECTED_IDS)
    assert [r[0] for r in rows[1:]] == EXPECTED_IDS
    assert {r[5] for r in rows[1:]} == {"PASS"}
    # claims with commas survive the round trip
    by_id = {r[0]: r for r in rows[1:]}
    row = next(r for r in table.rows if r.id == "S2-right-leader-holds")
    assert by_id[row.id][3] == row.claim and "," in row.claim


def test_markdown_table(written: tuple[Path, ClaimTable]) -> None:
    out, table = written
    text = (out / "claims.md").read_text("utf-8")
    assert text == table.to_markdown()
    assert f"{len(EXPECTED_IDS)} of {len(EXPECTED_IDS)} claims PASS." in text
    body = [line for line in text.splitlines() if line.startswith("| S")]
    assert len(body) == len(EXPECTED_IDS)
    assert all(line.endswith("| PASS |") for line in body)


def test_cli_reproduce_exit_code_and_output(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["reproduce", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "| S1-classic-fails | paper-1 | classic |" in printed
    assert {p.name for p in tmp_path.iterdir()} == EXPECTED_FILES


def test_cli_reproduce_exits_1_when_a_claim_fails(
    runs: dict[str, Result], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    swapped = {**runs, "paper-1/classic": runs["paper-1/right"]}
    monkeypatch.setattr("apfnav.paper.reproduction.paper_runs", lambda: swapped)
    assert main(["reproduce", "--out", str(tmp_path)]) == 1
    # the table is still written, with the failures in it
    assert "| S1-classic-fails | paper-1 | classic |" in (tmp_path / "claims.md").read_text()
    assert "FAIL" in (tmp_path / "claims.csv").read_text()


def test_claims_fail_on_the_wrong_runs(runs: dict[str, Result]) -> None:
    # Feed the perpendicular runs where the classic ones belong and vice versa.
    swapped = {
        "paper-1/classic": runs["paper-1/right"],
        "paper-1/right": runs["paper-1/classic"],
        "paper-2/classic": runs["paper-2/right"],
        "paper-2/right": runs["paper-2/classic"],
    }
    table = evaluate_claims(swapped)
    assert not table.all_passed
    result = {row.id: row.result for row in table.rows}
    for id_ in [
        "S1-classic-fails",
        "S1-classic-stall",
        "S1-classic-diagonal",
        "S1-right-reaches",
        "S2-right-leader-holds",
        "S2-classic-fails",
    ]:
        assert result[id_] == "FAIL", id_
    assert "FAIL" in table.to_markdown() and "FAIL" in table.to_csv()


def test_table_formatting_edge_cases() -> None:
    row = Claim("X-1", "s", "classic", "a | b, with a comma", 'say "hi"', True)
    table = ClaimTable((row, Claim("X-2", "s", "classic", "c", "d", False)))
    assert not table.all_passed
    assert '| X-1 | s | classic | a \\| b, with a comma | say "hi" | PASS |' in table.to_markdown()
    parsed = list(csv.reader(io.StringIO(table.to_csv())))
    assert parsed[1] == ["X-1", "s", "classic", "a | b, with a comma", 'say "hi"', "PASS"]
    assert parsed[2][5] == "FAIL"
    assert not ClaimTable(()).all_passed  # nothing measured is not a success


def test_line_coordinates_by_hand() -> None:
    # line from (1, 1) heading east: along = x - 1, across = y - 1 (left positive)
    along, across = line_coordinates([[4.0, 3.0], [0.0, -1.0]], [1.0, 1.0], [9.0, 1.0])
    np.testing.assert_array_equal(along, [3.0, -1.0])
    np.testing.assert_array_equal(across, [2.0, -2.0])
    # heading north-east from the origin, (1, 0) is on the right: across = -1/sqrt(2)
    _, across = line_coordinates([1.0, 0.0], [0.0, 0.0], [5.0, 5.0])
    assert float(across) == pytest.approx(-1.0 / math.sqrt(2.0))


def test_pass_margin_by_hand() -> None:
    obstacles = [[10.0, 0.0], [20.0, 0.0]]  # span 10..20 along an eastward line
    right = [[0.0, 0.0], [9.0, 5.0], [10.0, -1.0], [15.0, -3.0], [20.0, -0.5], [30.0, 4.0]]
    assert pass_margin(right, [0.0, 0.0], [30.0, 0.0], obstacles) == (-0.5, 3)
    left = [[10.0, -1.0], [15.0, 0.25], [20.0, -0.5]]
    assert pass_margin(left, [0.0, 0.0], [30.0, 0.0], obstacles) == (0.25, 3)
    on_line = [[12.0, 0.0]]  # on the line is not strictly right
    assert pass_margin(on_line, [0.0, 0.0], [30.0, 0.0], obstacles) == (0.0, 1)
    margin, count = pass_margin([[0.0, 0.0], [5.0, -1.0]], [0.0, 0.0], [30.0, 0.0], obstacles)
    assert count == 0 and math.isnan(margin)


def test_hold_iteration_by_hand() -> None:
    assert hold_iteration([9.0, 2.0, 1.0, 1.0], 2.0) == 1  # the tolerance is inclusive
    assert hold_iteration([9.0, 1.0, 2.5, 1.0], 2.0) == 3
    assert hold_iteration([1.0, 1.0, 2.5], 2.0) is None


def test_each_figure_draws_the_run_it_is_captioned_with() -> None:
    # the wiring of fig2..fig6 to the runs, through the data of the artists (not pixels)
    from apfnav.paper.reproduction import _figures
    from apfnav.viz import plotting

    runs = paper_runs()
    drawn = {}
    for name, draw in _figures(runs).items():
        fig = plotting.figure()
        drawn[name] = draw(fig.add_subplot())
    assert sorted(drawn) == sorted(FIGURES)

    def path_of(artists: object, robot: str) -> np.ndarray:
        return np.asarray(artists.paths[robot].get_xydata())  # type: ignore[attr-defined]

    np.testing.assert_array_equal(
        path_of(drawn["fig2.png"], "leader"), runs["paper-1/classic"].trajectory[:, 0]
    )
    np.testing.assert_array_equal(
        path_of(drawn["fig3.png"], "leader"), runs["paper-1/right"].trajectory[:, 0]
    )
    s2 = runs["paper-2/right"]
    for i, robot in enumerate(["leader", "follower"]):
        np.testing.assert_array_equal(path_of(drawn["fig4.png"], robot), s2.trajectory[:, i])
    fig5 = np.asarray(drawn["fig5.png"].lines["leader"].get_xydata())
    np.testing.assert_array_equal(fig5[:, 1], s2.goal_distance)
    np.testing.assert_array_equal(fig5[:, 0], np.arange(101))
    fig6 = np.asarray(drawn["fig6.png"].lines["follower"].get_xydata())
    np.testing.assert_array_equal(fig6[:, 1], s2.leader_follower_distance["follower"])
    assert drawn["fig2.png"].ax.get_title().startswith("Fig. 2")
    assert "paper-1, classic" in drawn["fig2.png"].ax.get_title()
    assert "(right)" in drawn["fig3.png"].ax.get_title()
