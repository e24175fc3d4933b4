"""The paper's two scenarios give the same result JSON, byte for byte, as committed.

The golden files in ``tests/data/golden/`` were written by ``apfnav run NAME --json`` before
the package was split into subpackages. Every later extension (new methods, robot models,
obstacle kinds, performance work) must leave them unchanged. ``apfnav_version`` changes with
each release and ``parameters`` gains the defaults of new schema fields, so those two keys
are compared separately: the version is ignored and every parameter recorded in the golden
file must still be there with the same value.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from apfnav import builtin, simulate

GOLDEN = Path(__file__).parent / "data" / "golden"
RUNS = {
    "paper-1": {},
    "paper-1-classic": {"method": "classic"},
    "paper-1-left": {"side": "left"},
    "paper-2": {},
    "paper-2-classic": {"method": "classic"},
    "paper-2-left": {"side": "left"},
}


def _outcome(doc: dict[str, Any]) -> str:
    rest = {k: v for k, v in doc.items() if k not in ("apfnav_version", "parameters")}
    return json.dumps(rest, allow_nan=False, indent=1)


def _contains(new: Any, old: Any) -> bool:
    if isinstance(old, dict):
        return isinstance(new, dict) and all(
            k in new and _contains(new[k], v) for k, v in old.items()
        )
    if isinstance(old, list):
        return isinstance(new, list) and len(new) == len(old) and all(map(_contains, new, old))
    return type(new) is type(old) and new == old


@pytest.mark.parametrize("name", sorted(RUNS))
def test_paper_runs_are_byte_identical_to_the_golden_json(name: str) -> None:
    golden = json.loads((GOLDEN / f"{name}.json").read_text("utf-8"))
    scenario = builtin(name.split("-")[0] + "-" + name.split("-")[1])
    result = simulate(scenario, **RUNS[name])
    new = json.loads(result.to_json())
    assert _outcome(new) == _outcome(golden)
    assert _contains(new["parameters"], golden["parameters"])


def test_the_golden_files_are_what_the_cli_writes() -> None:
    # the text of the committed file is exactly Result.to_json of its document
    for name in RUNS:
        text = (GOLDEN / f"{name}.json").read_text("utf-8")
        assert text == json.dumps(json.loads(text), allow_nan=False, indent=1) + "\n"
