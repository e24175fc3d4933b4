"""Every CLI command through a matrix of faults: no traceback, one line, the documented code.

The faults are those of an adversarial user: out-of-range options, an unreadable scenario or
folder, outputs in a read-only place, a run too large for the memory, and no writable cache
for Numba. Permission faults are run as an unprivileged user (root ignores permissions), in a
subprocess with its own writable ``NUMBA_CACHE_DIR`` unless the case is about that.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from apfnav.cli import main

NOBODY = 65534
SCENARIO = (Path(__file__).parents[1] / "src/apfnav/world/scenarios/paper-1.toml").read_text()
#: A small sweep spec (2 scenarios), and the same with other values.
SPEC = json.dumps({"base": "paper-1", "axes": {"forces.k_r": [10.0, 100.0]}})
OTHER = json.dumps({"base": "paper-1", "axes": {"forces.k_r": [10.0, 1000.0]}})


def _sweep_files(folder: Path) -> None:
    """Sweep specs, a folder that is not a store, a broken store, a store of ``SPEC``."""
    from apfnav import sweep

    (folder / "spec.json").write_text(SPEC)
    (folder / "other.json").write_text(OTHER)
    (folder / "suite.json").write_text(json.dumps({"suite": "sarogg"}))
    (folder / "busy").mkdir()
    (folder / "busy" / "keep.txt").write_text("mine")
    (folder / "fake").mkdir()
    (folder / "fake" / "manifest.json").write_text("{not json")
    sweep.run(sweep.load_spec(folder / "spec.json"), folder / "store")


def _huge_team(folder: Path) -> Path:
    # 10,000 robots x 10^7 iterations: valid, and far beyond any machine's memory (3.2 TB)
    robots = [{"name": "l", "role": "leader", "start": [0.0, 0.0]}] + [
        {"name": f"f{i}", "role": "follower", "follows": "l", "start": [float(i + 1), 0.0]}
        for i in range(9_999)
    ]
    path = folder / "huge.json"
    path.write_text(
        json.dumps(
            {
                "name": "huge",
                "iterations": 10_000_000,
                "goal": {"position": [-5.0, 5.0]},
                "robots": robots,
            }
        )
    )
    return path


#: (command line, with {d} the test's folder; the needle of the one stderr line)
IN_PROCESS: list[tuple[list[str], str]] = [
    (["run", "paper-1", "--iterations", "100000000"], "less than or equal to 10000000"),
    (["batch", "paper-1", "--out", "{d}/o.jsonl", "--iterations", "100000000"], "10000000"),
    (["batch", "paper-1", "--out", "{d}/o.jsonl", "--record", "every:" + "9" * 25], "every:K"),
    (["batch", "paper-1", "--out", "{d}/o.jsonl", "--record", "every:0"], "every:K"),
    (["batch", "paper-1", "--out", "{d}/o.jsonl", "--record", "sometimes"], "record must be"),
    (["batch", "{d}/nothing-*.toml", "--out", "{d}/o.jsonl"], "no scenario file matches"),
    (["run", "{d}/huge.json"], "of memory, more than the limit"),
    (["batch", "{d}/huge.json", "--out", "{d}/o.jsonl", "--record", "full"], "of memory"),
    (["batch", "{d}/huge.json", "--out", "{d}/o.jsonl"], "of memory"),
    (["run", ""], "an empty scenario argument"),
    (["reproduce", "--out", ""], "an empty output folder"),
    (["reproduce", "--out", "{d}/afile"], "is a file"),
    (["run", "paper-1", "--json", "{d}/afile/x.json"], "not a folder"),
    (["batch", "paper-1", "--out", "{d}/afile/x.jsonl"], "not a folder"),
    (["animate", "paper-1", "--out", "{d}/afile/x.gif"], "not a folder"),
    (["animate", "paper-1", "--out", "{d}/a.gif", "--iterations", "100000000"], "10000000"),
    (["animate", "{d}/huge.json", "--out", "{d}/a.gif"], "of memory"),
    (["field", "paper-1", "--out", "{d}/afile/x.png"], "not a folder"),
    (["field", "paper-1", "--out", ""], "an empty output path"),
    (["field", "{d}/locked-nothing.toml", "--out", "{d}/f.png"], "No such file"),
    (["report", "{d}/huge.json", "--out", "{d}/afile/r.html"], "not a folder"),
    (["report", "{d}/huge.json", "--out", "{d}/huge.json"], "not an .html file"),
    # apfnav bench
    (["bench", "nosuch", "--out", "{d}/b"], "no suite 'nosuch'"),
    (["bench", "sarog", "--methods", "fast", "--out", "{d}/b"], "no method 'fast'"),
    (["bench", "sarog", "--limit", "0", "--out", "{d}/b"], "0 is not in the range"),
    (["bench", "sarog", "--format", "gif", "--out", "{d}/b"], "'gif' is not one of"),
    (["bench", "sarog", "--out", "{d}/afile"], "is a file"),
    (["bench", "sarog", "--out", "{d}/afile/b"], "afile is not a folder"),
    (["bench", "sarog", "--out", ""], "an empty output folder"),
    (["bench", "barn", "--worlds", "{d}/nowhere", "--out", "{d}/b"], "no such folder of BARN"),
    (["bench", "barn", "--worlds", "{d}/busy", "--out", "{d}/b"], "holds no BARN world file"),
    # an output folder inside the worlds folder is refused before any world is read (a bad
    # world file in one line: tests/test_bench_barn.py)
    (["bench", "barn", "--worlds", "{d}", "--out", "{d}/b"], "inside the folder of BARN world"),
    # apfnav sweep
    (["sweep", "{d}/nothing.toml", "--out", "{d}/s"], "nothing.toml: no such file"),
    (["sweep", "{d}/afile", "--out", "{d}/s"], "unknown format"),
    (["sweep", "{d}/huge.json", "--out", "{d}/s"], "iterations: unknown key"),
    (["sweep", "{d}/suite.json", "--out", "{d}/s"], "suite: no suite 'sarogg'"),
    (["sweep", "{d}/spec.json", "--out", "{d}/afile"], "not a sweep store: it is a file"),
    (["sweep", "{d}/spec.json", "--out", "{d}/afile/s"], "afile is not a folder (manifest"),
    (["sweep", "{d}/spec.json", "--out", "{d}/busy"], "a folder that is not a sweep store"),
    (["sweep", "{d}/spec.json", "--out", "{d}/fake"], "unreadable manifest.json"),
    (["sweep", "{d}/spec.json", "--out", ""], "'': not a sweep store: an empty path"),
    (["sweep", "{d}/other.json", "--out", "{d}/store"], "holds a different sweep"),
    (["sweep", "{d}/spec.json", "--out", "{d}/store", "--chunk", "5"], "made with chunks of"),
    (["sweep", "{d}/spec.json", "--out", "{d}/s", "--chunk", "0"], "0 is not in the range"),
    (["sweep", "{d}/spec.json", "--out", "{d}/s", "--workers", "0"], "0 is not in the range"),
    (["sweep", "{d}/spec.json", "--out", "{d}/s", "--workers", "2", "--scheduler", "x"], "one"),
    (["sweep", "--status", "{d}/afile"], "not a sweep store: not a folder"),
    (["sweep", "--status", "{d}/busy"], "not a sweep store: it has no manifest.json"),
    (["sweep", "status", ""], "'': not a sweep store: an empty path"),
    (["sweep", "report", "{d}/nowhere", "--out", "{d}/r"], "not a sweep store: no such folder"),
    (["sweep", "report", "{d}/store", "--out", ""], "an empty output folder"),
    (["sweep", "report", "{d}/store", "--out", "{d}/afile"], "is a file"),
    (["sweep", "report", "{d}/store", "--out", "{d}/afile/r"], "afile is not a folder"),
    (["sweep", "report", "{d}/store", "--out", "{d}/r", "--metric", "speed"], "no such column"),
]


@pytest.mark.parametrize(
    ("argv", "needle"), IN_PROCESS, ids=lambda v: " ".join(v)[:60] if isinstance(v, list) else None
)
def test_fault_matrix_in_process(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], needle: str
) -> None:
    _huge_team(tmp_path)
    (tmp_path / "afile").write_text("a file, not a folder")
    if argv[0] in ("bench", "sweep"):
        _sweep_files(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    kept = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    args = [a.replace("{d}", str(tmp_path)) for a in argv]
    code = main(args)
    out, err = capsys.readouterr()
    assert code == 2, (out, err)
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == kept


# --------------------------------------------------------------------------------------------
# Permission faults, as an unprivileged user (a forked child of this process drops root)
# --------------------------------------------------------------------------------------------
def _in_child(fn: Callable[[], int], cwd: Path, env: dict[str, str | None]) -> tuple[int, str, str]:
    """Run ``fn`` in a forked child, as an unprivileged user if we are root: code, out, err.

    What the commands import lazily is imported here first: the unprivileged child may not be
    allowed to read the interpreter's own library folder.
    """
    import gzip  # noqa: F401 - matplotlib's animation writers want it

    import pyarrow.parquet  # noqa: F401 - what the sweep commands import lazily
    import tqdm  # noqa: F401

    import apfnav.bench
    import apfnav.sweep.rows
    import apfnav.sweep.store_figures
    import apfnav.viz.animate
    import apfnav.viz.field
    import apfnav.viz.report  # noqa: F401

    out_r, out_w = os.pipe()
    err_r, err_w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child
        code = 99
        try:
            os.close(out_r)
            os.close(err_r)
            sys.stdout = os.fdopen(out_w, "w")
            sys.stderr = os.fdopen(err_w, "w")
            for key, value in env.items():
                if value is None:
                    os.environ.pop(key, None)
                else:
                    os.environ[key] = value
            if os.geteuid() == 0:
                os.setgroups([])
                os.setgid(NOBODY)
                os.setuid(NOBODY)
            os.chdir(cwd)
            code = fn()
        except BaseException:
            import traceback

            traceback.print_exc()
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
    os.close(out_w)
    os.close(err_w)
    with os.fdopen(out_r) as fo, os.fdopen(err_r) as fe:
        out, err = fo.read(), fe.read()
    _, status = os.waitpid(pid, 0)
    return os.waitstatus_to_exitcode(status), out, err


@pytest.fixture
def place() -> Iterator[Path]:
    """A folder the unprivileged user may use, with an unsearchable and a read-only folder.

    In the system's temporary folder (pytest's own is private to this user).
    """
    tmp_path = Path(tempfile.mkdtemp(prefix="apfnav-faults-"))
    tmp_path.chmod(0o777)
    locked = tmp_path / "locked"
    locked.mkdir()
    (locked / "s.toml").write_text(SCENARIO)
    locked.chmod(0o000)
    readonly = tmp_path / "readonly"
    readonly.mkdir()
    (readonly / "s.toml").write_text(SCENARIO)
    readonly.chmod(0o555)
    (tmp_path / "kept.json").write_text("a read-only file\n")
    (tmp_path / "kept.json").chmod(0o444)
    (tmp_path / "kept.html").write_text("a read-only file\n")
    (tmp_path / "kept.html").chmod(0o444)
    # a sweep spec, its store, and a copy missing a chunk whose chunks folder is read-only
    from apfnav import sweep

    (tmp_path / "spec.json").write_text(SPEC)
    sweep.run(sweep.load_spec(tmp_path / "spec.json"), tmp_path / "store", chunk=1)
    shutil.copytree(tmp_path / "store", tmp_path / "rostore")
    (tmp_path / "rostore" / "chunks" / "chunk-000001.parquet").unlink()
    (tmp_path / "rostore" / "chunks").chmod(0o555)
    yield tmp_path
    for sub in (locked, readonly, tmp_path / "rostore" / "chunks"):
        sub.chmod(0o755)
    shutil.rmtree(tmp_path)


PERMISSION: list[tuple[list[str], str]] = [
    (["run", "locked/s.toml"], "Permission denied"),
    (["batch", "locked", "--out", "o.jsonl"], "Permission denied"),
    (["batch", "locked/s.toml", "--out", "o.jsonl"], "Permission denied"),
    (["run", "readonly/s.toml", "--json", "readonly/r.json"], "not writable"),
    (["batch", "readonly", "--out", "readonly/r.jsonl"], "not writable"),
    (["reproduce", "--out", "readonly/figures"], "not writable"),
    (["reproduce", "--out", "locked/figures"], "cannot write"),
    (["run", "paper-1", "--json", "kept.json"], "not writable"),
    (["animate", "locked/s.toml", "--out", "a.gif"], "Permission denied"),
    (["field", "locked/s.toml", "--out", "f.png"], "Permission denied"),
    (["field", "paper-1", "--out", "readonly/f.png"], "not writable"),
    (["report", "readonly/s.toml", "--out", "kept.html"], "not writable"),
    (["bench", "sarog", "--out", "readonly/b"], "not writable"),
    (["bench", "sarog", "--out", "locked/b"], "Permission denied"),
    (["sweep", "locked/s.toml", "--out", "s"], "Permission denied"),
    (["sweep", "spec.json", "--out", "readonly/store"], "not writable"),
    (["sweep", "spec.json", "--out", "locked/store"], "Permission denied"),
    (["sweep", "spec.json", "--out", "rostore"], "not writable"),
    (["sweep", "--status", "locked"], "Permission denied"),
    (["sweep", "report", "store", "--out", "readonly/r"], "not writable"),
    (["sweep", "report", "locked", "--out", "r"], "Permission denied"),
]


@pytest.mark.parametrize(
    ("argv", "needle"), PERMISSION, ids=lambda v: " ".join(v) if isinstance(v, list) else None
)
def test_fault_matrix_permissions(place: Path, argv: list[str], needle: str) -> None:
    def denied() -> int:
        return int(os.access(place / "locked", os.R_OK))

    if _in_child(denied, place, {})[0] != 0:  # pragma: no cover
        pytest.skip("this user cannot be denied a permission")
    code, out, err = _in_child(lambda: main(argv), place, {})
    assert "Traceback" not in err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], err
    assert out == ""  # refused before running anything
    assert not (place / "o.jsonl").exists()
    assert (place / "kept.json").read_text() == "a read-only file\n"
    assert not (place / "s").exists() and not (place / "r").exists()
    assert sorted(p.name for p in (place / "rostore" / "chunks").iterdir()) == [
        "chunk-000000.parquet"
    ]


def test_no_writable_numba_cache_falls_back_with_a_warning(place: Path) -> None:
    from apfnav.physics import _cache

    def fallback() -> int:
        import numba

        folder = _cache.ensure_cache_dir()
        assert folder is not None and folder == numba.config.CACHE_DIR
        return 0

    locked = str(place / "locked")
    env: dict[str, str | None] = {"NUMBA_CACHE_DIR": None, "HOME": locked, "XDG_CACHE_HOME": locked}
    code, _, err = _in_child(fallback, place, env)
    if code != 0 and "AssertionError" in err and os.geteuid() != 0:  # pragma: no cover
        pytest.skip("the package folder is writable by this user")
    assert code == 0, err
    warnings = err.strip().splitlines()
    assert len(warnings) == 1 and warnings[0].startswith("apfnav: warning:")
    assert "NUMBA_CACHE_DIR" in warnings[0]


def test_a_reader_that_leaves_ends_the_command_with_141() -> None:
    import subprocess

    proc = subprocess.Popen(
        [sys.executable, "-m", "apfnav", "run", "paper-2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # as `| head -0` does
    err = proc.stderr.read()
    proc.stderr.close()
    assert proc.wait(timeout=600) == 141
    assert "Traceback" not in err and "Exception ignored" not in err


def _guided_files(folder: Path) -> tuple[Path, Path]:
    # paper-1 as a file, and the same with the grid guide
    plain = folder / "plain.toml"
    plain.write_text(SCENARIO)
    guided = folder / "guided.toml"
    guided.write_text(
        SCENARIO.replace('method = "perpendicular"', 'guide = "grid"\nmethod = "perpendicular"', 1)
    )
    return plain, guided


@pytest.fixture
def broken_guide(monkeypatch: pytest.MonkeyPatch) -> str:
    # a bug inside the engine: the guide's route raises a ValueError (as it once did on
    # polygons, converting a NaN to an integer)
    from apfnav.engine import grid_route

    message = "cannot convert float NaN to integer"

    def broken(scenario: object) -> None:
        raise ValueError(message)

    monkeypatch.setattr(grid_route, "grid_path", broken)
    return message


@pytest.mark.parametrize("command", ["run", "animate"])
def test_a_value_error_inside_the_engine_is_a_bug_not_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], broken_guide: str, command: str
) -> None:
    _, guided = _guided_files(tmp_path)
    argv = [command, str(guided)]
    if command == "animate":
        argv += ["--out", str(tmp_path / "a.gif")]
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 70, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "internal error (a bug" in err and f"ValueError: {broken_guide}" in err
    assert not (tmp_path / "a.gif").exists()


def test_a_batch_writes_the_others_when_one_scenario_fails_in_the_engine(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], broken_guide: str
) -> None:
    plain, guided = _guided_files(tmp_path)
    out_path = tmp_path / "o.jsonl"
    code = main(["batch", str(plain), str(guided), "paper-2", "--out", str(out_path)])
    out, err = capsys.readouterr()
    assert code == 1, err
    records = [json.loads(line) for line in out_path.read_text().splitlines()]
    assert [r["scenario"] for r in records] == ["paper-1", "paper-2"]
    lines = err.splitlines()
    assert len(lines) == 2 and "Traceback" not in err
    assert lines[0].startswith(f"apfnav: error: {guided}: internal error (a bug")
    assert f"ValueError: {broken_guide}" in lines[0]
    assert "1 of 3 scenarios failed" in lines[1]
    assert "2 scenarios ->" in out
    # every scenario failing: nothing written, exit 70
    alone = tmp_path / "alone.jsonl"
    assert main(["batch", str(guided), "--out", str(alone)]) == 70
    assert not alone.exists()
    assert f"{guided}: internal error" in capsys.readouterr().err
