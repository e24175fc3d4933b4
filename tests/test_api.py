"""Meta-tests of the public API, in the spirit of python-control's ``docstrings_test``.

Every public function of ``apfnav`` and ``apfnav.laws`` has a numpydoc docstring whose
Parameters section documents exactly the parameters of its signature (grouped names such as
``q, q_o, k_r`` count for each) and whose Returns section exists; gains and the other
optional settings are keyword-only, and no function swallows unknown keywords (the run
overrides, ``**overrides`` typed as the fields of :class:`apfnav.RunOptions`, reject any other).
"""

from __future__ import annotations

import dataclasses
import inspect
import re
from collections.abc import Callable
from typing import Any

import pytest

import apfnav
from apfnav import laws as public_laws
from apfnav.physics import laws

_SECTION = re.compile(r"^(?P<title>[A-Z][A-Za-z ]+)\n-{3,}$", re.MULTILINE)


def _public_functions(module: Any) -> list[tuple[str, Callable[..., Any]]]:
    return [
        (f"{module.__name__}.{name}", obj)
        for name in module.__all__
        if inspect.isfunction(obj := getattr(module, name))
    ]


FUNCTIONS = _public_functions(apfnav) + _public_functions(public_laws)
IDS = [name for name, _ in FUNCTIONS]


def sections(doc: str) -> dict[str, str]:
    """Split a numpydoc docstring into ``{title: body}``.

    >>> sections("Summary.\\n\\nParameters\\n----------\\nx : int\\n    A number.\\n")
    {'Parameters': 'x : int\\n    A number.'}
    """
    text = inspect.cleandoc(doc)
    found = list(_SECTION.finditer(text))
    out = {}
    for i, match in enumerate(found):
        end = found[i + 1].start() if i + 1 < len(found) else len(text)
        out[match["title"]] = text[match.end() : end].strip("\n")
    return out


def documented_names(body: str) -> list[str]:
    """Names of a Parameters section: the unindented lines, grouped names split.

    >>> documented_names("q, q_o : array_like\\n    Points.\\nk_r : float\\n**kwargs\\n    More.")
    ['q', 'q_o', 'k_r', 'kwargs']
    """
    names = []
    for line in body.splitlines():
        if not line.strip() or line[0].isspace():
            continue
        head = line.split(" : ", 1)[0]
        names += [n.strip().lstrip("*") for n in head.split(",") if n.strip()]
    return names


def _parameters(func: Callable[..., Any]) -> list[inspect.Parameter]:
    return list(inspect.signature(func).parameters.values())


def test_the_api_lists_are_not_empty() -> None:
    # The meta-tests below would pass vacuously on an empty list.
    assert {"simulate", "load_scenario", "parse_scenario", "builtin"} <= {
        name.rsplit(".", 1)[1]
        for name in IDS
        if name.startswith("apfnav.") and ".laws." not in name
    }
    assert len([n for n in IDS if ".laws." in n]) >= 11


def test_every_public_function_of_laws_is_exported() -> None:
    defined = {
        name
        for name, obj in vars(laws).items()
        if inspect.isfunction(obj) and obj.__module__ == laws.__name__ and name[0] != "_"
    }
    assert defined <= set(laws.__all__)


@pytest.mark.parametrize(("name", "func"), FUNCTIONS, ids=IDS)
def test_numpydoc_documents_every_parameter(name: str, func: Callable[..., Any]) -> None:
    doc = inspect.getdoc(func)
    assert doc, f"{name} has no docstring"
    assert doc.splitlines()[0].strip(), f"{name}: the docstring starts with a summary line"
    parts = sections(doc)
    assert "Returns" in parts, f"{name}: no Returns section"
    assert parts["Returns"].strip(), f"{name}: empty Returns section"
    expected = [p.name for p in _parameters(func)]
    if not expected:
        assert "Parameters" not in parts, f"{name}: documents parameters it does not have"
        return
    assert "Parameters" in parts, f"{name}: no Parameters section"
    documented = documented_names(parts["Parameters"])
    missing = [p for p in expected if p not in documented]
    extra = [p for p in documented if p not in expected]
    assert not missing, f"{name}: undocumented parameters {missing}"
    assert not extra, f"{name}: documents parameters not in its signature {extra}"
    assert len(documented) == len(set(documented)), f"{name}: a parameter documented twice"


GAINS = {"k_a", "k_r"}
#: The one typed ``**keyword`` allowed: the fields of RunOptions, any other name refused.
OVERRIDES = "Unpack[RunOverrides]"
TAKING_OVERRIDES = [(n, f) for n, f in FUNCTIONS if OVERRIDES in str(inspect.signature(f))]


@pytest.mark.parametrize(("name", "func"), FUNCTIONS, ids=IDS)
def test_gains_and_options_are_keyword_only(name: str, func: Callable[..., Any]) -> None:
    for p in _parameters(func):
        if p.name in GAINS:
            assert p.kind is p.KEYWORD_ONLY, f"{name}: gain {p.name} must be keyword-only"
        if p.default is not p.empty:
            assert p.kind is p.KEYWORD_ONLY, f"{name}: option {p.name} must be keyword-only"


@pytest.mark.parametrize(("name", "func"), FUNCTIONS, ids=IDS)
def test_no_keyword_is_silently_ignored(name: str, func: Callable[..., Any]) -> None:
    kinds = {p.kind for p in _parameters(func) if p.annotation != OVERRIDES}
    assert inspect.Parameter.VAR_KEYWORD not in kinds, f"{name} accepts any **keyword"
    assert inspect.Parameter.VAR_POSITIONAL not in kinds, f"{name} accepts any *argument"


def test_a_misspelt_gain_is_an_error() -> None:
    with pytest.raises(TypeError, match="k_A"):
        laws.attraction([0.0, 0.0], [1.0, 0.0], k_A=2.0)  # type: ignore[call-arg]
    with pytest.raises(TypeError, match="positional"):
        laws.repulsion([0.0, 0.0], [1.0, 0.0], 100.0)  # type: ignore[misc]


def test_the_run_overrides_are_the_fields_of_run_options() -> None:
    import dataclasses

    from apfnav.engine.options import RunOverrides

    assert [n for n, _ in TAKING_OVERRIDES] == ["apfnav.simulate", "apfnav.simulate_batch"]
    fields = {f.name: f.type for f in dataclasses.fields(apfnav.RunOptions)}
    typed = {k: v.__forward_arg__ for k, v in RunOverrides.__annotations__.items()}
    assert fields == typed
    assert len(fields) == 8


@pytest.mark.parametrize(("name", "func"), TAKING_OVERRIDES, ids=[n for n, _ in TAKING_OVERRIDES])
def test_a_misspelt_override_is_an_error(name: str, func: Callable[..., Any]) -> None:
    scenario = apfnav.builtin("paper-1")
    arg = scenario if name == "apfnav.simulate" else [scenario]
    with pytest.raises(TypeError, match="'iteration'"):
        func(arg, iteration=5)
    with pytest.raises(TypeError, match="options must be a RunOptions, not dict"):
        func(arg, options={"iterations": 5})


def test_run_options_and_keywords_run_the_same() -> None:
    import numpy as np

    s = apfnav.builtin("paper-1")
    options = apfnav.RunOptions(method="classic", iterations=40)
    by_object = apfnav.simulate(s, options=options)
    by_keywords = apfnav.simulate(s, method="classic", iterations=40)
    assert (by_object.method, by_object.iterations) == ("classic", 40)
    assert np.array_equal(by_object.trajectory, by_keywords.trajectory)
    # a keyword replaces the option's field; None keeps it
    assert apfnav.simulate(s, options=options, iterations=20, side=None).iterations == 20
    batch = apfnav.simulate_batch([s], options=options, record="metrics")
    assert batch.summary(0)["status"] == by_object.status
    assert batch.batch.scenarios is not None
    assert batch.batch.scenarios[0] == by_object.scenario
    with pytest.raises(ValueError, match="method override scenarios, not a packed batch"):
        apfnav.simulate_batch(batch.batch, options=apfnav.RunOptions(method="classic"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.iterations = 5  # type: ignore[misc]
