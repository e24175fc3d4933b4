"""Hostile input through the command line: exit code 2, the field named, one line, no file.

The corpus ``tests/data/bad/`` holds one malformed scenario per case; ``expected.toml`` gives,
for each file, the field path its error message must name ("" for an error about the whole
document). Cases that cannot live in git as plain files (a directory, a broken symlink, a file
too large) are made here, in a temporary folder.
"""

from __future__ import annotations

import json
import os
import tomllib
from pathlib import Path

import pytest

from apfnav.cli import main
from apfnav.world.scenario import MAX_DOCUMENT_BYTES, ScenarioError, load_scenario

BAD = Path(__file__).parent / "data" / "bad"
EXPECTED: dict[str, str] = tomllib.loads((BAD / "expected.toml").read_text("utf-8"))["expected"]


def run_bad(path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> str:
    """Run ``apfnav run PATH --json OUT``; assert the bad-input contract; return stderr."""
    out = tmp_path / "out" / "result.json"
    code = main(["run", str(path), "--json", str(out)])
    captured = capsys.readouterr()
    assert code == 2, captured
    assert captured.out == ""
    err = captured.err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("apfnav: error: ")
    assert "Traceback" not in err
    assert str(path) in err
    assert not out.exists()
    assert not out.parent.exists() or not any(out.parent.iterdir())
    return err


def test_corpus_is_complete() -> None:
    files = {p.name for p in BAD.iterdir()} - {"expected.toml"}
    assert files == set(EXPECTED)
    assert len(files) >= 40


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_corpus_file_is_refused(
    name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)  # a YAML payload that ran would create files here
    err = run_bad(BAD / name, tmp_path, capsys)
    field = EXPECTED[name]
    with pytest.raises(ScenarioError) as info:
        load_scenario(BAD / name)
    if field:
        assert field in info.value.field
        assert f": {info.value.field}: " in err
    else:
        assert info.value.field == ""
    assert info.value.reason in err
    assert list(tmp_path.iterdir()) == []


def test_unknown_key_suggests_the_nearest(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    err = run_bad(BAD / "unknown-key-forces.yaml", tmp_path, capsys)
    assert "forces.kr: unknown key; did you mean 'k_r'?" in err
    err = run_bad(BAD / "unknown-key-top.toml", tmp_path, capsys)
    assert "did you mean 'iterations'?" in err


def test_yaml_never_constructs_python_objects() -> None:
    for name in EXPECTED:
        if name.startswith("yaml-python-"):
            with pytest.raises(ScenarioError, match="could not determine a constructor"):
                load_scenario(BAD / name)


def test_billion_laughs_is_refused_before_expansion() -> None:
    with pytest.raises(ScenarioError, match="aliases expand the document beyond"):
        load_scenario(BAD / "billion-laughs.yaml")


def test_a_directory_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "scenario.toml"
    folder.mkdir()
    assert "it is a directory" in run_bad(folder, tmp_path, capsys)
    plain = tmp_path / "scenarios"  # no extension: still said to be a directory, not a format
    plain.mkdir()
    assert "it is a directory" in run_bad(plain, tmp_path, capsys)


def test_a_broken_symlink_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    link = tmp_path / "scenario.yaml"
    link.symlink_to(tmp_path / "nowhere.yaml")
    assert "cannot read the file: No such file or directory" in run_bad(link, tmp_path, capsys)


def test_a_missing_file_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert "cannot read the file" in run_bad(tmp_path / "missing.json", tmp_path, capsys)


def test_a_fifo_is_refused_without_blocking(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fifo = tmp_path / "scenario.json"
    os.mkfifo(fifo)
    assert "not a regular file" in run_bad(fifo, tmp_path, capsys)


def test_an_enormous_file_is_refused_unread(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    big = tmp_path / "big.json"
    with open(big, "wb") as fh:  # sparse: nothing is written but the size
        fh.truncate(MAX_DOCUMENT_BYTES + 1)
    assert "the file is too large" in run_bad(big, tmp_path, capsys)


def test_unprintable_characters_stay_on_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    valid = (
        '{"name": "x", "goal": {"position": [9.0, 0.0]},'
        ' "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0]}]'
    )
    bad = tmp_path / "keys.json"
    bad.write_text(valid + ', "bad\\nkey\\u0000": 1}', encoding="utf-8")
    assert "bad\\nkey\\x00: unknown key" in run_bad(bad, tmp_path, capsys)
    bad.write_text(valid + ', "key\\ud800": 1}', encoding="utf-8")
    assert "key\\ud800" in run_bad(bad, tmp_path, capsys)  # a lone surrogate, escaped


def test_an_existing_output_is_left_alone(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "result.json"
    out.write_text("old contents\n")
    assert main(["run", str(BAD / "two-leaders.yaml"), "--json", str(out)]) == 2
    assert out.read_text() == "old contents\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json"]
    capsys.readouterr()


def test_a_scenario_too_large_to_run_is_refused_fast(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 5,000 robots and 20,001 obstacles: 5000 * 25001 > 1e8 interactions per iteration
    robots = [{"name": "r0", "role": "leader", "start": [0.0, 0.0]}] + [
        {"name": f"r{i}", "role": "follower", "follows": "r0", "start": [float(i), 1.0]}
        for i in range(1, 5000)
    ]
    obstacles = [{"position": [float(j), -5.0]} for j in range(20_001)]
    doc = {"name": "huge", "goal": {"position": [9.0, 9.0]}, "robots": robots}
    path = tmp_path / "huge.json"
    path.write_text(json.dumps({**doc, "obstacles": obstacles}), encoding="utf-8")
    err = run_bad(path, tmp_path, capsys)
    assert ": robots: too large: 5000 robots and 20001 obstacles" in err
