"""The README's examples are run: ``python`` blocks as doctests (or as scripts when they hold
no ``>>>`` prompt), ``console`` blocks through ``main(argv)`` with their output compared, and
the ``toml`` schema block validated as a scenario.
"""

from __future__ import annotations

import doctest
import re
import shlex
from pathlib import Path

import pytest

from apfnav.cli import main
from apfnav.world.scenario import parse_scenario, parse_text

README = Path(__file__).resolve().parents[1] / "README.md"
_FENCE = re.compile(r"^```(?P<lang>\w+)\n(?P<body>.*?)^```$", re.MULTILINE | re.DOTALL)


def blocks(lang: str) -> list[str]:
    """The bodies of the README's fenced blocks of one language, in order."""
    text = README.read_text("utf-8")
    return [m["body"] for m in _FENCE.finditer(text) if m["lang"] == lang]


def test_readme_starts_with_the_two_set_up_commands() -> None:
    text = README.read_text("utf-8")
    first_section = text.split("\n## ")[1]
    assert first_section.startswith("Set-up\n")
    commands = [line.split("#")[0].strip() for line in blocks("sh")[0].splitlines()]
    assert commands == ["make demo", "make test"]


@pytest.mark.parametrize("index", range(len(blocks("python"))))
def test_python_blocks_run(
    index: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)  # examples may write into out/
    body = blocks("python")[index]
    if ">>>" not in body:
        exec(compile(body, f"README.md python block {index}", "exec"), {})
        return
    test = doctest.DocTestParser().get_doctest(body, {}, f"README[{index}]", str(README), 0)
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


def _console_sessions() -> list[tuple[str, str]]:
    sessions = []
    for body in blocks("console"):
        for chunk in re.split(r"^\$ ", body, flags=re.MULTILINE)[1:]:
            command, _, output = chunk.partition("\n")
            sessions.append((command, output))
    return sessions


@pytest.mark.parametrize(("command", "output"), _console_sessions())
def test_console_blocks_show_the_real_output(
    command: str, output: str, capsys: pytest.CaptureFixture[str]
) -> None:
    program, *argv = shlex.split(command)
    assert program == "apfnav"
    assert main(argv) == 0
    assert capsys.readouterr().out == output


def _toml_block(marker: str) -> str:
    # the README's toml block holding `marker` (the schema, the methods, the sweep spec)
    return next(b for b in blocks("toml") if marker in b)


def test_the_schema_block_is_a_valid_scenario() -> None:
    schema = _toml_block('name = "paper-2"')
    scenario = parse_scenario(parse_text(schema, "toml", source="README"), source="README")
    assert scenario.name == "paper-2"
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
