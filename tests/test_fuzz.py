"""Generative test of the loader: 10,000+ hostile documents, only ``ScenarioError`` comes out.

The documents come from a seeded generator (``numpy.random.default_rng``), so every run
feeds the same ones: valid scenarios with values replaced by wrong ones, keys dropped,
renamed or added, serialised as JSON or YAML; TOML, YAML and JSON texts cut, spliced and
sprinkled with hostile tokens; and random bytes. Each goes through ``parse_text`` and
``parse_scenario`` as ``load_scenario`` does; a document that happens to be valid must
round-trip through its resolved parameters.
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
import yaml

from apfnav.world.registry import builtin
from apfnav.world.scenario import ScenarioError, parse_scenario, parse_text

SEED = 20260613
N_STRUCTURED = 5_000
N_TEXT = 4_000
N_BYTES = 1_500

VALID: list[dict[str, Any]] = [
    builtin("paper-1").parameters(),
    builtin("paper-2").parameters(),
    {
        "name": "trio",
        "goal": {"position": [20.0, 5.0], "tolerance": 1.0},
        "robots": [
            {"name": "a", "role": "leader", "start": [0.0, 0.0], "max_step": 1.0},
            {"name": "b", "role": "follower", "follows": "a", "start": [-3.0, 0.0]},
            {"name": "c", "role": "follower", "follows": "b", "start": [-6.0, 0.0]},
        ],
        "obstacles": [{"position": [10.0, 1.0], "radius": 0.5}],
        "detection": {"stop_at_stall": True},
    },
]

WRONG: list[Any] = [
    None,
    True,
    False,
    0,
    -1,
    1,
    2**63,
    10**400,
    0.0,
    -0.0,
    -1.0,
    5e-324,
    1e-300,
    1e300,
    -1e300,
    math.inf,
    -math.inf,
    math.nan,
    "",
    "x" * 300,
    "leader",
    "follower",
    "right",
    "classic",
    "1.0",
    "nan",
    "\x00",
    "\ud800",
    [],
    [1.0],
    [1.0, 2.0, 3.0],
    [math.nan, 0.0],
    [[0.0, 0.0]],
    ["a", "b"],
    {},
    {"position": [0.0, 0.0]},
    {"name": "z", "role": "leader", "start": [0.0, 0.0]},
    [{}],
    [[[[[]]]]],
]
KEYS = ["name", "robots", "goal", "k_r", "follows", "start", "x", "", "1", "detection", "\n"]
TOKENS = [
    "[",
    "]",
    "{",
    "}",
    '"',
    "'",
    "=",
    ":",
    ",",
    "\n",
    "\x00",
    "\t",
    "nan",
    "inf",
    "1e999",
    "-",
    "9" * 5000,
    "&a ",
    "*a",
    "<<: *a\n",
    "!!python/object/apply:os.system ['true'] ",
    "!!binary ",
    "!!set ",
    "---\n",
    "[[robots]]\n",
    "[goal]\n",
    "1979-05-27T07:32:00Z",
    "\\u0000",
    "\ud800",
]


def _paths(doc: Any, prefix: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _paths(v, (*prefix, i))


def _mutate(doc: dict[str, Any], rng: np.random.Generator) -> Any:
    doc = copy.deepcopy(doc)
    for _ in range(int(rng.integers(1, 4))):
        paths = list(_paths(doc))[1:]
        path = paths[int(rng.integers(len(paths)))]
        parent: Any = doc
        for p in path[:-1]:
            parent = parent[p]
        key = path[-1]
        action = int(rng.integers(5))
        if action == 0 and isinstance(parent, dict):
            del parent[key]
        elif action == 1 and isinstance(parent, dict):
            parent[KEYS[int(rng.integers(len(KEYS)))]] = parent.pop(key)
        elif action == 2 and isinstance(parent, dict):
            parent[KEYS[int(rng.integers(len(KEYS)))]] = copy.deepcopy(
                WRONG[int(rng.integers(len(WRONG)))]
            )
        elif action == 3 and isinstance(parent[key], float):
            parent[key] = float(parent[key]) * float(rng.choice([-1.0, 0.0, 1e-9, 1e9, 1e300]))
        else:
            parent[key] = copy.deepcopy(WRONG[int(rng.integers(len(WRONG)))])
    return doc


def _serialise(doc: Any, rng: np.random.Generator) -> tuple[str, str]:
    if rng.random() < 0.5:
        return json.dumps(doc), "json"
    try:
        return yaml.safe_dump(doc, allow_unicode=bool(rng.random() < 0.5)), "yaml"
    except yaml.YAMLError:  # a lone surrogate cannot be written as YAML
        return json.dumps(doc), "json"


def _texts(rng: np.random.Generator) -> Iterator[tuple[str, str]]:
    sources = [
        ("json", json.dumps(VALID[1], indent=1)),
        ("yaml", yaml.safe_dump(VALID[2])),
        ("toml", '# paper-1\nname = "p"\niterations = 5\n[goal]\nposition = [9.0, 9.0]\n'),
        (
            "toml",
            'name = "t"\n[forces]\nk_r = 1.0\n[goal]\nposition = [5.0, 0.0]\n'
            '[[robots]]\nname = "l"\nrole = "leader"\nstart = [0.0, 0.0]\n'
            '[[robots]]\nname = "f"\nrole = "follower"\nfollows = "l"\nstart = [-1.0, 0.0]\n'
            "[[obstacles]]\nposition = [2.5, 0.5]\n",
        ),
    ]
    for _ in range(N_TEXT):
        fmt, text = sources[int(rng.integers(len(sources)))]
        for _ in range(int(rng.integers(1, 4))):
            at = int(rng.integers(len(text) + 1))
            action = int(rng.integers(4))
            if action == 0:
                text = text[:at]
            elif action == 1:
                text = text[:at] + TOKENS[int(rng.integers(len(TOKENS)))] + text[at:]
            elif action == 2:
                end = min(len(text), at + int(rng.integers(1, 20)))
                text = text[:at] + text[end:]
            else:
                text = text[:at] + text[at:] * 2
        fmt = fmt if rng.random() < 0.8 else ["json", "yaml", "toml"][int(rng.integers(3))]
        yield text, fmt


def _documents() -> Iterator[tuple[str, str]]:
    rng = np.random.default_rng(SEED)
    for _ in range(N_STRUCTURED):
        yield _serialise(_mutate(VALID[int(rng.integers(len(VALID)))], rng), rng)
    yield from _texts(rng)
    for _ in range(N_BYTES):
        data = rng.integers(0, 256, size=int(rng.integers(0, 400)), dtype=np.uint8).tobytes()
        yield data.decode("latin-1"), ["json", "yaml", "toml"][int(rng.integers(3))]


def test_the_loader_raises_only_scenario_errors() -> None:
    count = accepted = 0
    for text, fmt in _documents():
        count += 1
        try:
            scenario = parse_scenario(parse_text(text, fmt, source="fuzz"), source="fuzz")
        except ScenarioError as err:
            assert "\n" not in str(err) and str(err).isprintable()
            continue
        except Exception as err:  # pragma: no cover - the failure report
            pytest.fail(f"{type(err).__name__}: {err} for the {fmt} document {text[:500]!r}")
        accepted += 1
        assert parse_scenario(scenario.parameters()) == scenario
    assert count >= 10_000
    assert 0 < accepted < count  # the generator reaches both sides
