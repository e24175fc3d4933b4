"""Scenario arguments of the commands: a built-in name or a file, refused early when missing.

A missing file or an unknown built-in name is found here with the standard library only
(:func:`check_scenario_args`), before a command imports the engine and its compiler.
"""

from __future__ import annotations

import difflib
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from apfnav.cli.common import InputError

if TYPE_CHECKING:  # the layers below are imported by the functions that use them
    from apfnav.world.files import Document
    from apfnav.world.scenario import Scenario

__all__ = ["check_scenario_args", "resolve_document", "resolve_scenario"]


def resolve_scenario(arg: str) -> Scenario:
    """Return the scenario named by a command-line argument: a built-in name or a file.

    Parameters
    ----------
    arg : str
        ``paper-1``, ``paper-2`` or the path of a TOML, YAML or JSON scenario file.

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ScenarioError
        If ``arg`` is neither an existing file nor a built-in name, or the file is not a
        valid scenario.

    Examples
    --------
    >>> resolve_scenario("paper-2").robot_names
    ['leader', 'follower']
    """
    return resolve_document(arg).scenario


def resolve_document(arg: str) -> Document:
    """As :func:`resolve_scenario`, with what a result file recorded (for the replay check).

    A built-in name always means the built-in scenario, even if a file or folder of that
    name exists (write ``./paper-1`` for the file).

    Parameters
    ----------
    arg : str
        ``paper-1``, ``paper-2`` or the path of a scenario or result file.

    Returns
    -------
    Document
        The scenario and, for a result file, its record.

    Raises
    ------
    ScenarioError
        As :func:`resolve_scenario`.
    """
    from apfnav.world.files import Document, load_document
    from apfnav.world.registry import BUILTIN, builtin
    from apfnav.world.scenario import ScenarioError

    if arg in BUILTIN:
        return Document(builtin(arg))
    reason = _missing(arg)
    if reason is not None:
        raise ScenarioError(reason, source=arg if arg else "''")
    return load_document(Path(arg))


def _missing(arg: str) -> str | None:
    """Why ``arg`` names no scenario (no such file, no such built-in), or ``None``."""
    from apfnav.world.registry import BUILTIN  # the standard library only

    if arg in BUILTIN:
        return None
    if arg == "":
        return "an empty scenario argument"
    try:
        os.stat(arg)
    except FileNotFoundError:
        if Path(arg).suffix:
            return "cannot read the file: No such file or directory"
        close = difflib.get_close_matches(arg, list(BUILTIN), n=1, cutoff=0.6)
        hint = f"did you mean {close[0]!r}? " if close else ""
        return (
            f"no such file, and no built-in scenario of that name; {hint}"
            f"built-in: {', '.join(BUILTIN)} (see 'apfnav list')"
        )
    except OSError:
        pass  # load_document names the reason
    return None


def check_scenario_args(args: Sequence[str]) -> None:
    """Refuse a missing scenario file or an unknown built-in name before loading the engine.

    The check needs the standard library only, so that such an error is reported at once,
    without importing the compiler.

    Parameters
    ----------
    args : sequence of str
        The scenario arguments (files or built-in names).

    Raises
    ------
    InputError
        For the first argument that names no file and no built-in scenario, naming it.
    """
    for arg in args:
        reason = _missing(arg)
        if reason is not None:
            raise InputError(f"{arg or repr(arg)}: {reason}")
