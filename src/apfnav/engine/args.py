"""Argument checks of the public engine functions: a ``TypeError`` or ``ValueError`` naming the
argument, never an ``AttributeError`` from inside. NumPy integer and float scalars are
accepted wherever Python numbers are (``bool`` is not a number here).
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any

import numpy as np

from apfnav.world.scenario import Scenario

__all__ = ["as_bool", "as_choice", "as_float", "as_int", "as_scenario", "as_scenarios"]


def as_scenario(value: Any, name: str = "scenario") -> Scenario:
    """``value`` if it is a :class:`~apfnav.Scenario`, else a ``TypeError`` saying what to pass.

    Parameters
    ----------
    value : Any
        The argument.
    name : str, optional
        Its name, for the message.

    Returns
    -------
    Scenario
        ``value``.
    """
    if isinstance(value, Scenario):
        return value
    hint = ""
    if isinstance(value, str):
        hint = f"; for a built-in or a file use apfnav.builtin({value!r}) or apfnav.load_scenario"
    raise TypeError(f"{name} must be a Scenario, not {type(value).__name__}{hint}")


def as_scenarios(value: Any, name: str = "scenarios") -> list[Scenario]:
    """A sequence of scenarios as a list, each checked by :func:`as_scenario`.

    Parameters
    ----------
    value : Any
        The argument.
    name : str, optional
        Its name, for the message.

    Returns
    -------
    list of Scenario
        The scenarios.
    """
    if isinstance(value, Scenario):
        raise TypeError(f"{name} must be a sequence of Scenario (a list), not one Scenario")
    if isinstance(value, str | bytes) or not isinstance(value, Sequence):
        raise TypeError(f"{name} must be a sequence of Scenario, not {type(value).__name__}")
    return [as_scenario(s, f"{name}[{i}]") for i, s in enumerate(value)]


def as_int(value: Any, name: str, *, minimum: int | None = None) -> int | None:
    """An optional integer argument (Python or NumPy integer), as ``int``.

    Parameters
    ----------
    value : Any
        The argument, or ``None``.
    name : str
        Its name, for the message.
    minimum : int, optional
        Smallest value allowed.

    Returns
    -------
    int or None
        The value.
    """
    if value is None:
        return None
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, not {type(value).__name__}")
    out = int(value)
    if minimum is not None and out < minimum:
        raise ValueError(f"{name} must be at least {minimum}, not {out}")
    return out


def as_float(value: Any, name: str) -> float | None:
    """An optional real argument (Python or NumPy integer or float), as ``float``.

    Parameters
    ----------
    value : Any
        The argument, or ``None``.
    name : str
        Its name, for the message.

    Returns
    -------
    float or None
        The value (its range is checked with the scenario's).
    """
    if value is None:
        return None
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a number, not {type(value).__name__}")
    return float(value)


def as_bool(value: Any, name: str) -> bool | None:
    """An optional boolean argument (``bool`` or ``numpy.bool_``).

    Parameters
    ----------
    value : Any
        The argument, or ``None``.
    name : str
        Its name, for the message.

    Returns
    -------
    bool or None
        The value.
    """
    if value is None:
        return None
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False, not {type(value).__name__}")
    return bool(value)


def as_choice(value: Any, name: str, choices: Sequence[str]) -> Any:
    """An optional string argument that must be one of ``choices``.

    Parameters
    ----------
    value : Any
        The argument, or ``None``.
    name : str
        Its name, for the message.
    choices : sequence of str
        The allowed values.

    Returns
    -------
    str or None
        The value.
    """
    if value is None:
        return None
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a string, not {type(value).__name__}")
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, choices))}, not {value!r}")
    return value
