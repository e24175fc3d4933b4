"""The benchmark data shipped in the package: complete, loadable, and in a plain install."""

from __future__ import annotations

import fnmatch
import json
import tomllib
from pathlib import Path

import apfnav
from apfnav.bench import barn

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = Path(apfnav.__file__).resolve().parent
#: The BARN worlds the suites and the README's numbers are of: 0-149.
WORLDS = 150


def test_the_default_worlds_are_the_packaged_ones() -> None:
    folder = barn.default_worlds()
    assert folder == PACKAGE / "bench" / "data" / "barn"
    assert folder.is_relative_to(PACKAGE)  # nothing outside the package, wherever installed
    assert (folder / "LICENSE-BARN").read_text("utf-8").startswith("MIT License")
    assert "Daffan/the-barn-challenge" in (folder / "README.md").read_text("utf-8")


def test_the_packaged_barn_worlds_are_complete() -> None:
    files = barn.world_files()
    assert [f.name for f in files] == [f"world_{i:03d}.json" for i in range(WORLDS)]
    cases = barn.cases(None)
    assert [c.case for c in cases] == [f"world_{i:03d}" for i in range(WORLDS)]
    for path, case in zip(files, cases, strict=True):
        w = json.loads(path.read_text("utf-8"))
        assert w["world"] == int(path.stem[-3:])
        assert len(case.scenario.obstacles) == len(w["obstacles"]) > 0
        assert case.optimal_path_length == w["optimal_path_length"] > 0


def test_the_test_copies_are_the_packaged_worlds() -> None:
    for name in ("world_000.json", "world_149.json", "LICENSE-BARN"):
        packaged = barn.default_worlds() / ("" if name.startswith("LICENSE") else "worlds") / name
        assert (ROOT / "tests" / "data" / "barn" / name).read_bytes() == packaged.read_bytes()


def _package_data_globs() -> list[str]:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))
    globs: list[str] = config["tool"]["setuptools"]["package-data"]["apfnav"]
    return globs


def test_a_plain_install_ships_every_data_file() -> None:
    # A non-editable install copies the modules and the package-data globs, nothing else:
    # every file of the package that is not a module must match one of them.
    src = ROOT / "src" / "apfnav"
    data = [
        p.relative_to(src).as_posix()
        for p in src.rglob("*")
        if p.is_file() and p.suffix != ".py" and "__pycache__" not in p.parts
    ]
    globs = _package_data_globs()
    assert len([d for d in data if d.startswith("bench/data/barn/worlds/")]) == WORLDS
    missing = [d for d in data if not any(fnmatch.fnmatch(d, g) for g in globs)]
    assert missing == []
    # and each glob matches something (no stale entry hiding a renamed folder)
    assert all(any(fnmatch.fnmatch(d, g) for d in data) for g in globs)
    assert "bench/data/barn/LICENSE-BARN" in globs  # the licence ships with the worlds
