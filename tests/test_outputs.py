"""Outputs never destroy a file: what is at the path, outputs equal to inputs, partial output.

Each case asserts the outcome: the exit code, one stderr line without a traceback, the files
around it byte for byte as they were, and no temporary file left behind.
"""

from __future__ import annotations

import json
import os
import stat
import threading
from pathlib import Path

import pytest

from apfnav.cli import main
from apfnav.io import atomic
from apfnav.io.paths import OutputPathError, check_outputs
from apfnav.world.registry import BUILTIN

SCENARIO = (Path(__file__).parents[1] / "src/apfnav/world/scenarios/paper-1.toml").read_text()


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _one_line(code: int, err: str, *needles: str) -> None:
    assert code == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for needle in needles:
        assert needle in lines[0]


def _snapshot(folder: Path) -> dict[str, bytes | str]:
    """Every entry below ``folder``: file bytes, or what it is (a link's target, a folder)."""
    out: dict[str, bytes | str] = {}
    for p in sorted(folder.rglob("*")):
        key = str(p.relative_to(folder))
        if p.is_symlink():
            out[key] = "-> " + os.readlink(p)
        elif p.is_dir():
            out[key] = "folder"
        else:
            out[key] = p.read_bytes()
    return out


# --------------------------------------------------------------------------------------------
# What is at the output path: devices and FIFOs are written through, links followed
# --------------------------------------------------------------------------------------------
def test_dev_null_stays_a_device(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(["run", "paper-1", "--json", os.devnull], capsys)
    assert code == 0 and f"wrote {os.devnull}" in out
    assert stat.S_ISCHR(os.stat(os.devnull).st_mode)
    code, out, _ = _run(["batch", "paper-1", "--out", os.devnull], capsys)
    assert code == 0 and out.startswith(f"1 scenarios -> {os.devnull}")
    assert stat.S_ISCHR(os.stat(os.devnull).st_mode)


def test_a_symlink_loop_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    loop = tmp_path / "loop.json"
    loop.symlink_to(loop)
    code, out, err = _run(["run", "paper-1", "--json", str(loop)], capsys)
    _one_line(code, err, "loop.json", "cannot write")
    assert out == "" and loop.is_symlink()


def test_a_fifo_is_written_through(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    received: list[bytes] = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()))
    reader.start()
    code, _, _ = _run(["run", "paper-1", "--json", str(fifo)], capsys)
    reader.join(timeout=60)
    assert code == 0
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)  # still a FIFO, not a regular file
    assert json.loads(received[0])["status"] == "reached"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe.json"]


def test_a_symlink_is_followed_and_stays_a_link(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "real").mkdir()
    target = tmp_path / "real" / "result.json"
    target.write_text("old\n")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    assert _run(["run", "paper-1", "--json", str(link)], capsys)[0] == 0
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert json.loads(target.read_text())["scenario"] == "paper-1"
    assert sorted(p.name for p in target.parent.iterdir()) == ["result.json"]


def test_a_dangling_symlink_creates_its_target(tmp_path: Path) -> None:
    link = tmp_path / "link.txt"
    link.symlink_to("made.txt")
    atomic.atomic_write_text(link, "new\n")
    assert link.is_symlink() and (tmp_path / "made.txt").read_text() == "new\n"


@pytest.mark.parametrize("mode", [0o600, 0o640, 0o444])
def test_an_existing_file_keeps_its_mode(tmp_path: Path, mode: int) -> None:
    out = tmp_path / "secret.json"
    out.write_text("old\n")
    out.chmod(mode)
    atomic.atomic_write_text(out, "new\n")
    assert out.read_text() == "new\n"
    assert stat.S_IMODE(out.stat().st_mode) == mode


def test_a_hard_linked_file_is_replaced_under_its_name_only(tmp_path: Path) -> None:
    out = tmp_path / "a.json"
    out.write_text("old\n")
    out.chmod(0o600)
    os.link(out, tmp_path / "b.json")
    atomic.atomic_write_text(out, "new\n")
    assert out.read_text() == "new\n" and stat.S_IMODE(out.stat().st_mode) == 0o600
    assert (tmp_path / "b.json").read_text() == "old\n"  # the other name keeps the old file


def test_a_socket_is_refused(tmp_path: Path) -> None:
    import socket

    path = tmp_path / "s.sock"
    with socket.socket(socket.AF_UNIX) as sock:
        sock.bind(str(path))
        with pytest.raises(OutputPathError, match="not a regular file"):
            check_outputs([path])


# --------------------------------------------------------------------------------------------
# An output that is an input is refused before running, however it is spelled
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("spelling", ["same", "dotdot", "missing-dotdot", "symlink", "hardlink"])
def test_an_output_that_is_the_input_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], spelling: str
) -> None:
    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO)
    (tmp_path / "sub").mkdir()
    out = {
        "same": scenario,
        "dotdot": tmp_path / "sub" / ".." / "s.toml",
        "missing-dotdot": tmp_path / "nothing" / ".." / "s.toml",
        "symlink": tmp_path / "link.json",
        "hardlink": tmp_path / "hard.json",
    }[spelling]
    if spelling == "symlink":
        out.symlink_to(scenario)
    if spelling == "hardlink":
        os.link(scenario, out)
    before = _snapshot(tmp_path)
    code, out_text, err = _run(["run", str(scenario), "--json", str(out)], capsys)
    _one_line(code, err, "is also an input")
    assert out_text == ""  # refused before running: no summary
    assert _snapshot(tmp_path) == before


def test_batch_output_equal_to_a_scenario_file_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "a.toml").write_text(SCENARIO)
    before = _snapshot(tmp_path)
    code, _, err = _run(
        ["batch", str(tmp_path / "a.toml"), "--out", str(tmp_path / "a.toml")], capsys
    )
    _one_line(code, err, "is also an input")
    assert _snapshot(tmp_path) == before


@pytest.mark.parametrize("name", ["a.json", "new.json", "new.yaml"])
def test_batch_never_writes_what_its_folder_would_read_back(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str
) -> None:
    folder = tmp_path / "scenarios"
    folder.mkdir()
    (folder / "a.json").write_text(
        json.dumps(
            {
                "name": "x",
                "goal": {"position": [5.0, 0.0]},
                "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0]}],
            }
        )
    )
    before = _snapshot(tmp_path)
    code, _, err = _run(["batch", str(folder), "--out", str(folder / name)], capsys)
    _one_line(code, err, "would be read as a scenario")
    assert _snapshot(tmp_path) == before
    if name.endswith(".json"):
        code, _, err = _run(["batch", str(folder / "*.json"), "--out", str(folder / name)], capsys)
        _one_line(code, err, "matches the scenario pattern")


def test_batch_over_a_folder_twice_reads_the_same_scenarios(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "a.toml").write_text(SCENARIO)
    out = tmp_path / "results.jsonl"
    for _ in range(2):
        code, text, _ = _run(["batch", str(tmp_path), "--out", str(out)], capsys)
        assert code == 0 and text.startswith("1 scenarios")
    assert len(out.read_text().splitlines()) == 1


# --------------------------------------------------------------------------------------------
# Every output path is checked before running: nothing partial
# --------------------------------------------------------------------------------------------
def test_reproduce_with_a_folder_in_the_way_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "fig4.png").mkdir()
    code, out, err = _run(["reproduce", "--out", str(tmp_path)], capsys)
    _one_line(code, err, "fig4.png", "it is a folder")
    assert out == ""
    assert _snapshot(tmp_path) == {"fig4.png": "folder"}


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--json", ""], "an empty output path"),
        (["--plot", ""], "an empty output path"),
        (["--json", "dir/"], "names a folder"),
        (["--json", "same.png", "--plot", "same.png"], "the same file as the output"),
        (["--json", "x/./../same.png", "--plot", "same.png"], "the same file as the output"),
        (["--plot", "figure.txt"], "is not a .png, .svg or .pdf file"),
    ],
)
def test_bad_output_paths_are_refused_before_running(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    argv: list[str],
    needle: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    code, out, err = _run(["run", "paper-1", *argv], capsys)
    _one_line(code, err, needle)
    assert out == "" and list(tmp_path.iterdir()) == []


def test_batch_with_an_empty_out_is_refused_before_running(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    code, out, err = _run(["batch", "paper-1", "--out", ""], capsys)
    _one_line(code, err, "an empty output path")
    assert out == "" and list(tmp_path.iterdir()) == []


def test_a_longest_legal_file_name_is_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    longest = atomic.name_max(tmp_path)
    out = tmp_path / ("r" * (longest - len(".json")) + ".json")
    assert _run(["run", "paper-1", "--json", str(out)], capsys)[0] == 0
    assert [p.name for p in tmp_path.iterdir()] == [out.name]
    too_long = tmp_path / ("r" * longest + ".json")
    code, _, err = _run(["run", "paper-1", "--json", str(too_long)], capsys)
    _one_line(code, err, "too long for the file system")


def test_a_folder_named_like_a_builtin_does_not_hide_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    for name in BUILTIN:
        (tmp_path / name).mkdir()
        code, out, _ = _run(["run", name], capsys)
        assert code == 0 and out.startswith(f"{name}: method=perpendicular")
    code, _, err = _run(["run", "./paper-1"], capsys)
    _one_line(code, err, "it is a directory")
