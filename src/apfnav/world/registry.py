"""Built-in scenarios: the paper's and those beyond it, by name and version."""

from __future__ import annotations

import tomllib
from importlib import resources
from typing import TYPE_CHECKING, NamedTuple

if TYPE_CHECKING:
    from apfnav.world.scenario import Scenario

__all__ = ["BUILTIN", "Entry", "builtin", "catalogue"]

#: Names of the built-in scenarios, and their files in the package.
BUILTIN: dict[str, str] = {
    "paper-1": "paper-1.toml",
    "paper-2": "paper-2.toml",
    # beyond the paper: robots and worlds
    "unicycle-pair": "unicycle-pair.toml",
    "polygon-corridor": "polygon-corridor.toml",
    "moving-crossing": "moving-crossing.toml",
    "v-formation": "v-formation.toml",
}


class Entry(NamedTuple):
    """A line of :func:`catalogue`: what ``apfnav list`` shows of a built-in scenario."""

    name: str
    version: int
    description: str


def _text(name: str) -> str:
    return resources.files("apfnav.world.scenarios").joinpath(BUILTIN[name]).read_text("utf-8")


def builtin(name: str) -> Scenario:
    """Return a built-in scenario by name.

    Parameters
    ----------
    name : str
        One of :data:`BUILTIN` (``"paper-1"``, ``"paper-2"``, ``"unicycle-pair"``,
        ``"polygon-corridor"``, ``"moving-crossing"``, ``"v-formation"``).

    Returns
    -------
    Scenario
        The scenario.

    Raises
    ------
    KeyError
        If there is no such scenario.

    Examples
    --------
    >>> builtin("paper-2").robot_names
    ['leader', 'follower']
    """
    from apfnav.world.scenario import parse_scenario, parse_text

    if name not in BUILTIN:
        raise KeyError(f"no built-in scenario {name!r}; built-in: {', '.join(BUILTIN)}")
    source = f"built-in {name}"
    return parse_scenario(parse_text(_text(name), "toml", source=source), source=source)


def catalogue() -> list[Entry]:
    """Name, version and description of every built-in scenario, in :data:`BUILTIN` order.

    Read from the files' top-level keys without building the scenarios (so ``apfnav list``
    loads neither the scenario model nor NumPy); the values are those of :func:`builtin`,
    which the tests check.

    Returns
    -------
    list of Entry
        One entry per built-in scenario.

    Examples
    --------
    >>> catalogue()[0].name, catalogue()[0].version
    ('paper-1', 1)
    """
    found = []
    for name in BUILTIN:
        data = tomllib.loads(_text(name))
        found.append(Entry(data["name"], data["version"], data["description"]))
    return found
