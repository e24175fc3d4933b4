"""Values derived from a scenario, computed once per scenario object.

Scenarios are frozen: what is derived from one (its compiled tables, its parameters, its
robot names) stays valid while it lives, so the engine and the results keep it in a
:class:`ScenarioCache` instead of deriving it again for every run or record.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from typing import TYPE_CHECKING, Generic, TypeVar

if TYPE_CHECKING:  # pragma: no cover
    from apfnav.world.model import Scenario

__all__ = ["ScenarioCache"]

T = TypeVar("T")


class ScenarioCache(Generic[T]):
    """Values derived from a scenario, kept while the scenario object lives.

    Keyed by identity (a scenario is frozen, and hashing it would walk every field), each
    entry holds a weak reference to its scenario and goes when the scenario goes; a new
    object at a reused address is never mistaken for the old one.

    Examples
    --------
    >>> from apfnav import builtin
    >>> cache: ScenarioCache[int] = ScenarioCache()
    >>> s = builtin("paper-1")
    >>> cache.get(s, lambda s: len(s.obstacles)), len(cache)
    (3, 1)
    >>> del s
    >>> len(cache)
    0
    """

    def __init__(self) -> None:
        self._entries: dict[int, tuple[weakref.ref[Scenario], T]] = {}

    def __len__(self) -> int:
        return len(self._entries)

    def get(self, scenario: Scenario, build: Callable[[Scenario], T]) -> T:
        """The value of ``scenario``: the kept one, or ``build(scenario)``, then kept.

        Parameters
        ----------
        scenario : Scenario
            The scenario.
        build : callable
            Computes the value from the scenario (called once per scenario object).

        Returns
        -------
        object
            The value.
        """
        key = id(scenario)
        entry = self._entries.get(key)
        if entry is not None and entry[0]() is scenario:
            return entry[1]
        value = build(scenario)
        entries = self._entries

        def forget(ref: weakref.ref[Scenario]) -> None:
            if entries.get(key, (None,))[0] is ref:
                del entries[key]

        self._entries[key] = (weakref.ref(scenario, forget), value)
        return value
