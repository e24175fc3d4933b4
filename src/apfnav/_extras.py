"""The optional dependencies: which extra of ``pip install`` brings what, checked before use.

``pip install apfnav`` installs what simulations, batches, benchmarks and figures need. The
sweeps' Dask, distributed and pyarrow come with ``apfnav[sweep]``, the HTML report's Jinja2
with ``apfnav[report]`` (``apfnav[dev]`` brings both). Their modules are imported only inside
the functions that use them; those functions, and the commands built on them, first call
:func:`require`, so a missing extra is one clear error naming it (exit 2 on the command line)
rather than an ``ImportError`` from deep inside. Plain Python: any layer may import it.
"""

from __future__ import annotations

import importlib.util

__all__ = ["EXTRAS", "MissingExtraError", "require"]

#: The modules each optional extra provides.
EXTRAS: dict[str, tuple[str, ...]] = {
    "sweep": ("dask", "distributed", "pyarrow"),
    "report": ("jinja2",),
}

#: What needs each extra, as its error message says.
_USER = {"sweep": "apfnav sweep", "report": "apfnav report"}


class MissingExtraError(ImportError):
    """An optional dependency is not installed; the message names the extra that brings it."""


def _installed(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):  # a parent that fails, or a module without a spec
        return False


def require(extra: str, user: str | None = None) -> None:
    """Raise :class:`MissingExtraError` unless every module of an optional extra is installed.

    Nothing is imported: the check only finds the modules.

    Parameters
    ----------
    extra : {"sweep", "report"}
        The extra (a key of :data:`EXTRAS`).
    user : str, optional
        What needs it, for the message; by default ``apfnav sweep`` or ``apfnav report``.

    Raises
    ------
    MissingExtraError
        ``"<user> needs the '<extra>' extra: pip install 'apfnav[<extra>]'"``, with the first
        missing module as its ``name``.

    Examples
    --------
    >>> require("sweep")  # installed: nothing happens
    >>> import sys
    >>> saved = sys.modules.pop("jinja2", None)
    >>> sys.modules["jinja2"] = None  # what an uninstalled module looks like to an import
    >>> try:
    ...     require("report")
    ... except MissingExtraError as err:
    ...     print(err)
    ... finally:
    ...     del sys.modules["jinja2"]
    ...     if saved is not None:
    ...         sys.modules["jinja2"] = saved
    apfnav report needs the 'report' extra: pip install 'apfnav[report]'
    """
    missing = [m for m in EXTRAS[extra] if not _installed(m)]
    if missing:
        who = user or _USER[extra]
        raise MissingExtraError(
            f"{who} needs the {extra!r} extra: pip install 'apfnav[{extra}]'", name=missing[0]
        )
