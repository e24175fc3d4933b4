"""Public names declared in one place and imported on first use (a package's public tier).

The pattern of scikit-image's ``lazy_loader``, written with the module ``__getattr__`` and
``__dir__`` of PEP 562: a package lists each public name beside the module that defines it,
and :func:`attach` gives back the three module attributes that serve them. Nothing is
imported until a name is asked for, so importing a tier costs nothing (``apfnav.sweep`` does
not load Dask, ``apfnav.viz`` not matplotlib, ``apfnav.laws`` not the compiler).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["attach"]


def attach(
    package: str, homes: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]], list[str]]:
    """The ``__getattr__``, ``__dir__`` and ``__all__`` of a package whose names load lazily.

    Parameters
    ----------
    package : str
        The package's name (its ``__name__``).
    homes : mapping of str to str
        Each public name -> the module that defines it; a name whose home is
        ``package + "." + name`` is that submodule itself.

    Returns
    -------
    tuple
        ``(__getattr__, __dir__, __all__)``, to assign at the package's top level. A name
        is imported on first use and kept in the package's namespace; an unknown name raises
        ``AttributeError`` as Python's own lookup would.
    """
    public = sorted(homes)

    def getattr_(name: str) -> Any:
        home = homes.get(name)
        if home is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module = importlib.import_module(home)
        value = module if home == f"{package}.{name}" else getattr(module, name)
        setattr(sys.modules[package], name, value)
        return value

    def dir_() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(public))

    return getattr_, dir_, public
