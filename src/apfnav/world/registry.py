"""Built-in scenarios: the paper's and those beyond it, by name and version."""

from __future__ import annotations

from importlib import resources

from apfnav.world.scenario import Scenario, parse_scenario, parse_text

__all__ = ["BUILTIN", "builtin"]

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
    if name not in BUILTIN:
        raise KeyError(f"no built-in scenario {name!r}; built-in: {', '.join(BUILTIN)}")
    text = resources.files("apfnav.world.scenarios").joinpath(BUILTIN[name]).read_text("utf-8")
    source = f"built-in {name}"
    return parse_scenario(parse_text(text, "toml", source=source), source=source)
