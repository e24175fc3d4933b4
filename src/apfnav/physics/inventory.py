"""What of apfnav is compiled and ready in this process, loaded or compiled.

A specialisation is one compiled function for one list of argument types. ``apfnav warmup``
lists those that Python calls; the benchmark report counts them, with the number Numba
compiles from an empty cache (:func:`apfnav.physics._notice.compiled`, which also counts
the compiled functions that others call). Functions compiled only to be inlined into
their callers have none of their own.
"""

from __future__ import annotations

import sys

import numba

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401

__all__ = ["specialisations"]


def specialisations() -> list[tuple[str, str]]:
    """Every compiled specialisation of an apfnav function ready in this process.

    After a cache load these are the functions called from Python (a cached function
    carries the compiled functions it calls); after a compile, those callees too.

    Returns
    -------
    list of (str, str)
        ``(module.function, argument types)``, sorted; a NumPy ufunc built from an apfnav
        function gives one entry per loop type.

    Examples
    --------
    >>> from apfnav.physics import laws
    >>> _ = laws.unit([1.0, 0.0])
    >>> ("apfnav.physics.ufuncs._unit_gu", "dd->d") in specialisations()
    True
    """
    found: set[tuple[str, str]] = set()
    seen: set[int] = set()
    for name, module in list(sys.modules.items()):
        if not name.startswith("apfnav.") or module is None:
            continue
        for obj in list(vars(module).values()):
            if id(obj) in seen:
                continue
            seen.add(id(obj))
            if isinstance(obj, numba.core.registry.CPUDispatcher):
                where = f"{obj.py_func.__module__}.{obj.py_func.__qualname__}"
                found.update((where, str(sig)) for sig in obj.signatures)
            # a ufunc of the laws, once built (apfnav.physics.ufuncs._Deferred)
            types = getattr(getattr(obj, "_ufunc", None), "types", None)
            func = getattr(obj, "_func", None)
            if isinstance(types, list) and func is not None:
                where = f"{func.__module__}.{func.__qualname__}"
                found.update((where, str(t)) for t in types)
    return sorted(found)
