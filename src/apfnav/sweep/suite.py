"""A bench suite as the base of a sweep: every case of it crossed with the axes and methods.

A spec names ``suite = "sarog"`` (or ``suite = {name = "clutter", seed = 3, cases =
["d0.10-*"]}``) instead of a base scenario. The suite is built from its name and seed, as
``apfnav bench`` builds it (:func:`apfnav.bench.build_suite`), on the client to check the
spec and on every worker to generate its scenarios, so only the spec travels. The canonical
spec holds the suite's name, version, seed, the names of the chosen cases and the SHA-256 of
their every parameter: a store made with one version of a suite refuses another.
"""

from __future__ import annotations

import difflib
import fnmatch
import functools
import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from apfnav.world.scenario import Scenario

if TYPE_CHECKING:  # pragma: no cover
    from apfnav.bench.cases import Case

__all__ = ["SuiteBase", "configured", "parse_suite", "suite_methods", "sweepable"]

_KEYS = ("name", "version", "seed", "cases", "cases_sha256")


def sweepable() -> tuple[str, ...]:
    """The suites a sweep may take: those built from their name and seed alone.

    The BARN suites read world files, which a worker may not have. (``apfnav.bench`` is
    imported here, not with the sweep: a sweep of a base scenario does not load it.)

    Returns
    -------
    tuple of str
        Names of :data:`apfnav.bench.suites.SUITES`.
    """
    from apfnav.bench.suites import SUITES

    return tuple(name for name in SUITES if not name.startswith("barn"))


@functools.lru_cache(maxsize=16)
def _build(name: str, seed: int) -> tuple[Case, ...]:
    from apfnav.bench.suites import build_suite

    return tuple(build_suite(name, seed=seed))


@dataclass(frozen=True)
class SuiteBase:
    """The suite of a sweep: which cases, of which version.

    Attributes
    ----------
    name : str
        One of :func:`sweepable`.
    version : int
        The suite's version (:attr:`apfnav.bench.suites.Suite.version`).
    seed : int
        The benchmark seed it is built with (``apfnav bench --seed``).
    cases : tuple of str
        The chosen cases' names, in the suite's order.
    digest : str
        SHA-256 of the chosen cases' parameters (:meth:`~apfnav.Scenario.parameters`).
    """

    name: str
    version: int
    seed: int
    cases: tuple[str, ...]
    digest: str

    def build(self) -> tuple[Case, ...]:
        """The chosen cases, in order (built once per process)."""
        chosen = set(self.cases)
        return tuple(c for c in _build(self.name, self.seed) if c.case in chosen)

    @property
    def robot_names(self) -> tuple[str, ...]:
        """Every robot name of the cases, in order of first appearance (the rows' columns)."""
        names: dict[str, None] = {}
        for c in self.build():
            names.update(dict.fromkeys(c.scenario.robot_names))
        return tuple(names)

    def narrowest(self, path: str) -> tuple[str, Scenario]:
        """The case with the fewest robots (``robots[i]...``) or obstacles, and its name.

        An axis path with an index must exist in this case to exist in every case.
        """
        robots = path.startswith("robots[")
        case = min(
            self.build(),
            key=lambda c: len(c.scenario.robots if robots else c.scenario.obstacles),
        )
        return f"suite case {case.case!r}", case.scenario

    def canonical(self) -> dict[str, Any]:
        """The JSON-ready definition, which :func:`parse_suite` reads back to an equal one."""
        return {
            "name": self.name,
            "version": self.version,
            "seed": self.seed,
            "cases": list(self.cases),
            "cases_sha256": self.digest,
        }


def _digest(cases: tuple[Case, ...]) -> str:
    data = [c.scenario.parameters() for c in cases]
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def parse_suite(raw: Any, fail: Any) -> SuiteBase:
    """Validate the ``suite`` of a spec: a name, or a table of name, seed, version, cases.

    Parameters
    ----------
    raw : Any
        ``"sarog"`` or ``{name, seed = 0, version, cases = [glob, ...], cases_sha256}``
        (``version`` and ``cases_sha256``, when given, must be those of this apfnav's suite).
    fail : callable
        Makes the error to raise from a reason and a field.

    Returns
    -------
    SuiteBase
        The suite and its chosen cases.

    Examples
    --------
    >>> from apfnav.sweep.spec import SweepError
    >>> s = parse_suite({"name": "sarog", "cases": ["h045-paper-*-solo"]}, SweepError)
    >>> s.version, s.cases[:2], len(s.cases)
    (1, ('h045-paper-n1-solo', 'h045-paper-n2-solo'), 5)
    """
    from apfnav.bench.suites import SUITES

    data = {"name": raw} if isinstance(raw, str) else raw
    if not isinstance(data, Mapping):
        raise fail(f"must be a suite name or a table, not {type(raw).__name__}", "suite")
    for key in data:
        if key not in _KEYS:
            raise fail(f"unknown key; valid keys: {', '.join(_KEYS)}", f"suite.{key}")
    name = data.get("name")
    field = "suite" if isinstance(raw, str) else "suite.name"
    names = sweepable()
    if name not in names:
        if isinstance(name, str) and name in SUITES:
            reason = f"suite {name!r} reads world files; a sweep takes {', '.join(names)}"
            raise fail(reason, field)
        close = difflib.get_close_matches(str(name), names, n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise fail(f"no suite {name!r}; {hint}suites: {', '.join(names)}", field)
    seed = data.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise fail(f"must be an integer >= 0, not {seed!r}", "suite.seed")
    version = SUITES[name].version
    if "version" in data and data["version"] != version:
        raise fail(
            f"version {data['version']!r} of suite {name!r} asked; this apfnav builds version"
            f" {version}",
            "suite.version",
        )
    every = _build(name, seed)
    patterns = data.get("cases", ["*"])
    if isinstance(patterns, str):
        patterns = [patterns]
    if not isinstance(patterns, list) or not patterns:
        raise fail(
            "must be a non-empty list of case names or patterns ('h0*-paper-*')", "suite.cases"
        )
    for i, p in enumerate(patterns):
        if not isinstance(p, str) or not any(fnmatch.fnmatchcase(c.case, p) for c in every):
            raise fail(f"matches no case of suite {name!r}: {p!r}", f"suite.cases[{i}]")
    chosen = tuple(c for c in every if any(fnmatch.fnmatchcase(c.case, p) for p in patterns))
    digest = _digest(chosen)
    if "cases_sha256" in data and data["cases_sha256"] != digest:
        raise fail(
            f"the cases of suite {name!r} version {version} differ from those this spec was"
            " made with",
            "suite.cases_sha256",
        )
    return SuiteBase(name, version, seed, tuple(c.case for c in chosen), digest)


def suite_methods() -> tuple[str, ...]:
    """The methods a suite sweep takes: the sweep's two and every bench method."""
    from apfnav.bench.methods import METHODS

    return ("classic", "perpendicular", *(m for m in METHODS if m != "classic"))


def configured(method: str, case: Case) -> Scenario:
    """The scenario of ``case`` as ``method`` runs it, before the axes set their values.

    Parameters
    ----------
    method : str
        ``"perpendicular"`` (the case's own side), or any bench method
        (:data:`apfnav.bench.methods.METHODS`: ``classic``, ``perpendicular-left``, ``auto``...).
    case : Case
        The suite case.

    Returns
    -------
    Scenario
        The configured scenario.
    """
    from apfnav.bench.methods import configure

    if method == "perpendicular":
        return case.scenario.with_overrides(method="perpendicular")
    return configure(method, case)
