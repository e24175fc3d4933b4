"""The README runs as written: every fenced block, in order, on a copy of the repository's layout.

Each ``sh``, ``console`` and ``python`` block is run, in the README's order, in one temporary
folder holding a copy of ``examples/`` (the working directory of a fresh clone's root):
``apfnav`` commands through ``main(argv)``, ``python`` commands as child processes, ``python``
blocks as doctests (or as scripts when they hold no ``>>>`` prompt). Every command must exit 0;
a ``console`` block shows its output after each ``$ `` line, and the command must print exactly
those lines. A block the fast tests leave out says so just above it, visibly, with its reason:
``<!-- readme-test: slow: REASON -->`` (run under the ``slow`` marker, in order with the
others) or ``<!-- readme-test: not run: REASON -->`` (what no test can run here: ``make``, a
cluster). ``<!-- readme-test: file examples/NAME -->`` above a data block says that it is that
file, byte for byte. Any other block, or a marker without its reason, fails
:func:`test_every_block_is_run_or_marked_with_a_reason`. The ``toml`` blocks are validated
below: as a scenario, a fragment of the schema's scenario, or a sweep spec.
"""

from __future__ import annotations

import doctest
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from apfnav.cli import main
from apfnav.world.scenario import parse_scenario, parse_text

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
_FENCE = re.compile(r"^```(?P<lang>\w+)\n(?P<body>.*?)^```$", re.MULTILINE | re.DOTALL)
_MARKER = re.compile(r"<!-- readme-test: (?P<kind>slow|not run|file)[: ]\s*(?P<why>.*?) -->")
#: The languages of the blocks that are run; the data blocks (``toml``) are validated.
RUN = ("sh", "console", "python")
DATA = ("toml",)


@dataclass(frozen=True)
class Block:
    """One fenced block of the README: its language, text, first line and marker."""

    lang: str
    body: str
    line: int
    kind: str | None  # "slow", "not run", "file" or None (no marker)
    why: str

    @property
    def label(self) -> str:
        return f"README.md:{self.line}:{self.lang}"


def all_blocks() -> list[Block]:
    """Every fenced block of the README, in order, with the marker on the line above it."""
    text = README.read_text("utf-8")
    found = []
    for m in _FENCE.finditer(text):
        before = text[: m.start()].rstrip("\n").rsplit("\n", 1)[-1]
        marker = _MARKER.search(before)
        line = text.count("\n", 0, m.start()) + 1
        kind, why = (marker["kind"], marker["why"].strip()) if marker else (None, "")
        found.append(Block(m["lang"], m["body"], line, kind, why))
    return found


def blocks(lang: str) -> list[str]:
    """The bodies of the README's fenced blocks of one language, in order."""
    return [b.body for b in all_blocks() if b.lang == lang]


def test_every_block_is_run_or_marked_with_a_reason() -> None:
    for block in all_blocks():
        assert block.lang in RUN + DATA, f"{block.label}: no test runs or checks {block.lang}"
        if block.kind in ("slow", "not run"):
            assert block.lang in RUN, f"{block.label}: only a command block is left out"
            assert len(block.why) > 10, f"{block.label}: {block.kind} needs its reason"
        if block.kind == "file":
            assert (ROOT / block.why).read_text("utf-8") == block.body, block.label
        if block.lang in DATA:
            assert block.kind in (None, "file"), block.label  # each is validated below
    # the set-up block's make targets and the cluster's block are the only ones not run
    left_out = [b for b in all_blocks() if b.kind == "not run"]
    assert [b.body.split()[0] for b in left_out] == ["make", "dask"]


def test_readme_starts_with_the_two_set_up_commands() -> None:
    text = README.read_text("utf-8")
    first_section = text.split("\n## ")[1]
    assert first_section.startswith("Set-up\n")
    commands = [line.split("#")[0].strip() for line in blocks("sh")[0].splitlines()]
    assert commands == ["make demo", "make test"]


def _runnable() -> list[object]:
    params: list[object] = []
    for block in all_blocks():
        if block.lang not in RUN or block.kind == "not run":
            continue
        marks = [pytest.mark.slow] if block.kind == "slow" else []
        params.append(pytest.param(block, id=f"line{block.line}-{block.lang}", marks=marks))
    return params


@pytest.fixture(scope="module")
def clone(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh clone's layout: a folder holding a copy of ``examples/``, shared in order."""
    root = tmp_path_factory.mktemp("clone")
    shutil.copytree(ROOT / "examples", root / "examples")
    return root


def _command(line: str, where: str, cwd: Path) -> tuple[int, str]:
    """Run one command line of a block; its exit code and what it printed."""
    program, *argv = shlex.split(line, comments=True)
    if program == "apfnav":
        return main(argv), ""
    assert program == "python", f"{where}: {program!r} is not run here; mark the block"
    done = subprocess.run(
        [sys.executable, *argv], cwd=cwd, capture_output=True, text=True, check=False
    )
    return done.returncode, done.stdout + done.stderr


def _normal(text: str) -> list[str]:
    return [" ".join(line.split()) for line in text.strip("\n").splitlines()]


@pytest.mark.parametrize("block", _runnable())
def test_the_readme_runs_in_order(
    block: Block,
    clone: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.chdir(clone)
    if block.lang == "python":
        _run_python(block, capsys)
        return
    sessions: list[tuple[str, str | None]]
    if block.lang == "console":
        chunks = re.split(r"^\$ ", block.body, flags=re.MULTILINE)
        assert not chunks[0].strip(), f"{block.label}: a console block starts with `$ `"
        sessions = [(c.partition("\n")[0], c.partition("\n")[2]) for c in chunks[1:]]
    else:
        sessions = [(line, None) for line in block.body.splitlines() if line.split("#")[0].strip()]
    for line, shown in sessions:
        capsys.readouterr()
        code, printed = _command(line, block.label, clone)
        printed += capsys.readouterr().out
        assert code == 0, f"{block.label}: `{line}` exited {code}: {printed[-2000:]}"
        if shown is not None:
            assert _normal(printed) == _normal(shown), f"{block.label}: `{line}`"


def _run_python(block: Block, capsys: pytest.CaptureFixture[str]) -> None:
    if ">>>" not in block.body:
        exec(compile(block.body, block.label, "exec"), {})
        return
    test = doctest.DocTestParser().get_doctest(block.body, {}, block.label, str(README), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    runner.run(test, out=print)
    report = capsys.readouterr().out
    assert runner.failures == 0, report
    assert runner.tries >= 5  # the library example is a real walk-through


def test_the_library_example_writes_its_json(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    body = blocks("python")[0]
    test = doctest.DocTestParser().get_doctest(body, {}, "README[0]", str(README), 0)
    doctest.DocTestRunner().run(test, out=lambda _: None)
    assert (tmp_path / "out" / "paper-1.json").read_text("utf-8").startswith("{")


def _toml_block(marker: str) -> str:
    # the README's toml block holding `marker` (the schema, the methods, the sweep spec)
    return next(b for b in blocks("toml") if marker in b)


def test_the_schema_block_is_paper_scenario_2() -> None:
    from apfnav import builtin

    schema = _toml_block('name = "paper-2"')
    scenario = parse_scenario(parse_text(schema, "toml", source="README"), source="README")
    assert scenario == builtin("paper-2")
    assert len(scenario.obstacles) == 4
    assert [r.role for r in scenario.robots] == ["leader", "follower"]
    assert scenario.robots[1].min_distance == 2.0
    assert scenario.forces.influence_radius == float("inf")


def test_the_block_beyond_the_paper_is_a_valid_scenario_that_reaches() -> None:
    from apfnav import simulate

    block = _toml_block('name = "beyond-the-paper"')
    scenario = parse_scenario(parse_text(block, "toml", source="README"), source="README")
    assert (scenario.side, scenario.gate, scenario.escape) == ("auto", "aligned", "switch")
    assert scenario.iterations == 2000 and scenario.leader.radius == 0.335
    result = simulate(scenario)
    assert result.status == "reached"
    assert result.leader.reached_at_time == result.leader.reached_at * 0.05  # type: ignore[operator]


def test_every_example_file_is_named_by_the_readme() -> None:
    text = README.read_text("utf-8")
    for entry in sorted((ROOT / "examples").iterdir()):
        assert f"examples/{entry.name}" in text, entry.name


def _fragments() -> list[str]:
    # the extension examples of "Robots and worlds beyond the paper": robots, obstacles, team
    return [
        b
        for b in blocks("toml")[1:]
        if b.lstrip().startswith(("[[robots]]", "[[obstacles]]", "[team]"))
    ]


@pytest.mark.parametrize("index", range(1, len(_fragments()) + 1))
def test_each_extension_block_validates_in_the_schema_scenario(index: int) -> None:
    # a fragment's robots replace the schema's of the same name (or join the team), its
    # obstacles join the schema's, its tables are set
    base = parse_text(_toml_block('name = "paper-2"'), "toml", source="README")
    fragment = parse_text(_fragments()[index - 1], "toml", source=f"README toml block {index}")
    assert isinstance(base, dict) and isinstance(fragment, dict) and fragment
    robots = {r["name"]: r for r in base["robots"]}
    for robot in fragment.pop("robots", []):
        robots[robot["name"]] = robot
    base["robots"] = list(robots.values())
    base["obstacles"] = base.get("obstacles", []) + fragment.pop("obstacles", [])
    base.update(fragment)
    scenario = parse_scenario(base, source=f"README toml block {index}")
    assert len(scenario.robots) >= 2


def test_the_sweep_block_is_a_valid_sweep_spec() -> None:
    from apfnav.sweep import parse_spec

    text = _toml_block('base = "paper-1"')
    spec = parse_spec(parse_text(text, "toml", source="README"), source="README")
    assert spec.total == 3 * 2 * 4 * 2  # k_r levels x disc counts x repeat x methods
    assert [a.path for a in spec.axes] == ["forces.k_r", "robots[0].start", "obstacles"]


def test_every_toml_block_is_validated() -> None:
    # a fragment (tested with the schema above), a sweep spec, or a whole scenario
    from apfnav.sweep import parse_spec

    fragments = _fragments()
    for index, body in enumerate(blocks("toml")):
        data = parse_text(body, "toml", source=f"README toml block {index}")
        assert isinstance(data, dict)
        if body in fragments:
            continue
        if "base" in data or "suite" in data:
            parse_spec(data, source=f"README toml block {index}")
        else:
            parse_scenario(data, source=f"README toml block {index}")
