"""Compiled calls without the per-call dispatch, for arguments whose types are known.

Numba's dispatcher finds the type of every argument on every call before it picks the
compiled code: about 0.15 µs per array, and a call of the kernel takes eleven (a named tuple
of obstacle tables among them), which is a fifth of a paper-sized run. apfnav's own tables
keep their types while they live (a scenario's tables, a packed batch: built once, never
re-typed), so their types can be worked out once and named by a key.

:class:`Direct` wraps a compiled function: called with such a key and the arguments, it calls
the compiled entry point that Numba's own dispatch chose the first time that key was seen,
and falls back to the ordinary call (which compiles, or loads from the cache) whenever the
key is new or Numba's dispatch picked no exact match. The result is the same call either
way: the same compiled code on the same arguments. :func:`type_key` computes a key that
determines the Numba types of arrays, tuples of them and Python scalars.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Any

import numpy as np

__all__ = ["Direct", "type_key"]


#: Every argument structure seen, numbered in order (see :func:`type_key`).
_KEYS: dict[object, int] = {}


def type_key(value: Any) -> int:
    """A number naming the compiled type of an argument: equal numbers, equal types.

    An array's type is decided by its class, dtype, number of dimensions, layout (C- or
    F-contiguous or neither), whether it is writeable and whether it is aligned; a tuple's by
    its class and its items'; any other value's by its class (the arguments here are Python
    ints, floats and bools, which always get the same type). Each such structure gets a
    number when first seen (a small int: cheap to hash, unlike a nested tuple of dtypes).

    Parameters
    ----------
    value : object
        An argument: an array, a (named) tuple of arguments, or a scalar.

    Returns
    -------
    int
        The number.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.zeros((3, 2))
    >>> type_key(a) == type_key(np.ones((4, 2))), type_key(a) == type_key(a.T)
    (True, False)
    """
    structure = _structure(value)
    return _KEYS.setdefault(structure, len(_KEYS))


def _structure(value: Any) -> object:
    if isinstance(value, np.ndarray):
        f = value.flags
        return (
            type(value),
            value.dtype,
            value.ndim,
            f.c_contiguous,
            f.f_contiguous,
            f.writeable,
            f.aligned,
        )
    if isinstance(value, tuple):
        return (type(value), tuple(_structure(v) for v in value))
    return type(value)


class Direct:
    """A compiled function, called through the entry point of its overload for a known key.

    Parameters
    ----------
    dispatcher : callable
        A compiled function (a Numba dispatcher; anything else, such as the plain Python
        function when compilation is disabled, is always called as it is).

    Examples
    --------
    >>> import numpy as np
    >>> from apfnav.physics import kernel
    >>> from apfnav.engine.scenario_tables import to_arrays
    >>> from apfnav import builtin
    >>> a = to_arrays(builtin("paper-1"))
    >>> run = Direct(kernel.run)
    >>> out = [np.empty((11, 1, 2)), np.empty((10, 1, 2)), np.empty((11, 1))]
    >>> run(a.type_key, a.robots, a.obstacles, a.scalars, *out)  # Numba's dispatch
    10
    >>> run(a.type_key, a.robots, a.obstacles, a.scalars, *out)  # its choice, directly
    10
    """

    def __init__(self, dispatcher: Callable[..., Any]) -> None:
        self._dispatcher = dispatcher
        self._entries: dict[Hashable, Callable[..., Any] | None] = {}

    def __call__(self, key: Hashable, *args: Any) -> Any:
        """Call the compiled function on ``args``, whose types ``key`` determines.

        Parameters
        ----------
        key : Hashable
            Equal for arguments of equal compiled types (as :func:`type_key` of the
            arguments is; the caller computes it once and keeps it with the arguments).
        *args
            The arguments.

        Returns
        -------
        Any
            What the compiled function returns.
        """
        entry = self._entries.get(key)
        if entry is not None:
            return entry(*args)
        out = self._dispatcher(*args)  # compiled, or loaded from the cache, if need be
        if key not in self._entries:
            self._entries[key] = self._exact(args)
        return out

    def _exact(self, args: tuple[Any, ...]) -> Callable[..., Any] | None:
        # the entry point of the overload compiled for exactly these argument types (the
        # one Numba's dispatch picks first), or None
        overloads = getattr(self._dispatcher, "overloads", None)
        typeof = getattr(self._dispatcher, "typeof_pyval", None)
        if not isinstance(overloads, dict) or typeof is None:
            return None
        found = overloads.get(tuple(typeof(a) for a in args))
        entry: Callable[..., Any] | None = getattr(found, "entry_point", None)
        return entry
