"""Numba's on-disk cache for apfnav, invalidated by a change to any compiled module.

Numba stamps a cached function with the hash of its own source file only: after an edit of
``physics/scalar.py`` alone, the cached ``kernel.run`` (which has the laws compiled into it)
would keep running the old laws, silently. For apfnav's functions the stamp here is the hash of
every module of the package that compiles code, so any such edit recompiles everything that could
depend on it. It changes nothing else (where the cache lives, other packages' functions).

Loading an apfnav function from the cache also skips the step Numba takes first, for every
function it loads: the import of every lowering registry it has (its whole NumPy, linear
algebra, random, typed-container and SciPy-BLAS support, about 0.35 s of a warm start). Those
registries are for compiling; loading links compiled object code and needs only Numba's runtime,
which is started as before. A compile, of apfnav's functions or anyone's, still imports them
first (Numba's compiler does so itself). The one exception is a NumPy ufunc's wrapper, which
Numba compiles after loading its kernel without that step: :func:`ready_to_compile` takes it
before apfnav builds one.

Both rely on private names of Numba (:data:`PRIVATE_NAMES`, checked on the installed Numba by
``tests/test_cache_guard.py``; the ``numba`` range in ``pyproject.toml`` is what that test
ran on). If this Numba's caching internals differ from what this module knows (a name missing,
or Numba's own cache load written differently), the part that relies on them steps aside, and
one warning line on standard error says so, once per process: without the lean load Numba
loads the cache as it always does (a warm start about 0.3 s slower); without the stamp it
stamps by each function's own file (after an edit of one compiled module, delete the
package's ``__pycache__`` folders). Results are the same either way.
"""

from __future__ import annotations

import functools
import hashlib
import sys
import tempfile
from pathlib import Path
from typing import Any

__all__ = [
    "PRIVATE_NAMES",
    "ensure_cache_dir",
    "install",
    "missing_names",
    "package_digest",
    "ready_to_compile",
]

_PACKAGE = Path(__file__).resolve().parent.parent  # the apfnav package folder


def package_digest(folder: Path = _PACKAGE) -> str:
    """SHA-256 of the package's modules that use Numba, in every subpackage, in path order.

    Every module of the physics subpackage counts too, compiled or not: the compiled code
    reads plain-Python constants from there (:mod:`apfnav.physics.schema`) and has their values
    compiled in.

    Parameters
    ----------
    folder : Path, optional
        The package folder (default: apfnav's own).

    Returns
    -------
    str
        The hex digest.
    """
    h = hashlib.sha256()
    for path in sorted(folder.rglob("*.py")):
        data = path.read_bytes()
        name = path.relative_to(folder).as_posix()
        if b"numba" in data or name.startswith("physics/"):
            h.update(name.encode() + b"\0" + data + b"\0")
    return h.hexdigest()


_digest = functools.lru_cache(maxsize=None)(package_digest)

#: The private names of Numba the stamp relies on (the lean load needs them too).
STAMP_NAMES = (
    "numba.core.caching.CacheImpl._locator_classes",  # _CacheImpl before Numba 0.60
    "numba.core.caching.UserProvidedCacheLocator.from_function",
    "numba.core.caching.InTreeCacheLocator.from_function",
    "numba.core.caching.UserWideCacheLocator.from_function",
    "numba.core.caching.UserWideCacheLocator.get_source_stamp",
)
#: The private names of Numba the lean load relies on (and :func:`ready_to_compile`).
LEAN_NAMES = (
    "numba.core.caching.Cache.load_overload",
    "numba.core.caching.Cache._load_overload",
    "numba.core.caching.Cache._guard_against_spurious_io_errors",
    "numba.core.caching.CacheImpl.locator",
    "numba.core.runtime.rtsys.initialize",
    "numba.core.registry.cpu_target",
    "numba.core.base.BaseContext.refresh",
    "numba.core.compiler_lock.global_compiler_lock",
)
#: Every private name of Numba this module relies on.
PRIVATE_NAMES = STAMP_NAMES + LEAN_NAMES
#: What Numba's own ``Cache.load_overload`` calls, in order: the lean load is that body
#: without the first call (the registries' import), so it is used only while the body is this.
LOAD_CALLS = ("refresh", "_guard_against_spurious_io_errors", "_load_overload")
_LOAD_BODY = "numba.core.caching.Cache.load_overload (its body calls other names)"

#: The names found missing when :func:`install` ran (empty: everything in place).
stepped_aside: tuple[str, ...] = ()


def _resolve(dotted: str) -> object:
    import importlib

    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            found: object = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for i, name in enumerate(parts[cut:]):
            if name == "CacheImpl" and i == 0 and not hasattr(found, name):
                name = "_CacheImpl"  # the name before Numba 0.60
            found = getattr(found, name)
        return found
    raise ImportError(dotted)


def missing_names() -> list[str]:
    """The names of :data:`PRIVATE_NAMES` this Numba lacks, and whether its cache load changed.

    Returns
    -------
    list of str
        Each missing name, in the order of :data:`PRIVATE_NAMES`; last, a note on
        ``Cache.load_overload`` when it calls anything but :data:`LOAD_CALLS`. Empty when the
        shortcut fits this Numba.
    """
    missing = []
    for dotted in PRIVATE_NAMES:
        try:
            _resolve(dotted)
        except (ImportError, AttributeError):
            missing.append(dotted)
    try:
        load: Any = _resolve("numba.core.caching.Cache.load_overload")
        load = getattr(load, "apfnav_original", load)
        if tuple(load.__code__.co_names) != LOAD_CALLS:
            missing.append(_LOAD_BODY)
    except (ImportError, AttributeError):
        pass  # already named
    return missing


class _PackageStamp:
    """Mixin for a Numba cache locator: apfnav functions only, stamped with the package."""

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> Any:
        module = str(getattr(py_func, "__module__", "") or "")
        if module != "apfnav" and not module.startswith("apfnav."):
            return None
        return super().from_function(py_func, py_file)  # type: ignore[misc]

    def get_source_stamp(self) -> Any:
        return (super().get_source_stamp(), _digest())  # type: ignore[misc]


def _lean_load(original: Any) -> Any:
    """Numba's ``Cache.load_overload``, without the registries' import for apfnav functions."""

    def load_overload(self: Any, sig: Any, target_context: Any) -> Any:
        locator = getattr(getattr(self, "_impl", None), "locator", None)
        if not isinstance(locator, _PackageStamp):
            return original(self, sig, target_context)
        from numba.core.runtime import rtsys

        rtsys.initialize(target_context)  # the runtime the loaded code calls into
        with self._guard_against_spurious_io_errors():
            return self._load_overload(sig, target_context)

    load_overload.apfnav_lean = True  # type: ignore[attr-defined]
    load_overload.apfnav_original = original  # type: ignore[attr-defined]
    return load_overload


def ready_to_compile() -> None:
    """Import the compiler's registries now, as Numba's own cache load would have done.

    Call before building a NumPy ufunc from a cached kernel (its wrapper is compiled after the
    kernel's lean load, and Numba takes this step for the kernel's compile, not the wrapper's).
    """
    from numba.core.compiler_lock import global_compiler_lock
    from numba.core.registry import cpu_target

    with global_compiler_lock:  # as Numba refreshes it: never beside another compile
        cpu_target.target_context.refresh()


def _step_aside(missing: list[str], stamp: bool) -> None:
    """Say once, on one line, which part of the shortcut this Numba left out, and why."""
    global stepped_aside
    if stepped_aside:
        return
    stepped_aside = tuple(missing)
    import numba

    what = (
        "Numba's own cache load is used (a warm start is about 0.3 s slower)"
        if stamp
        else "Numba's own cache stamps are used (after an edit of apfnav's compiled modules,"
        " delete their __pycache__ folders)"
    )
    sys.stderr.write(
        f"apfnav: warning: Numba {numba.__version__} lacks what apfnav's cache shortcut relies"
        f" on ({'; '.join(missing)}): {what}\n"
    )


def install() -> bool:
    """Put the package-stamped locators first in Numba's list, and the lean load (once).

    Either part steps aside, with one warning line (once), when a private name of Numba it
    relies on is missing (:func:`missing_names`).

    Returns
    -------
    bool
        ``True`` if the stamped locators are in place, ``False`` if this Numba's caching
        differs (Numba's own stamps are used).
    """
    missing = missing_names()
    stamp = not any(name in missing for name in STAMP_NAMES)
    if not stamp:
        _step_aside(missing, stamp)
        return False
    from numba.core import caching

    impl: Any = getattr(caching, "CacheImpl", None) or caching._CacheImpl
    if not any(issubclass(c, _PackageStamp) for c in impl._locator_classes):
        bases = [
            caching.UserProvidedCacheLocator,
            caching.InTreeCacheLocator,
            caching.UserWideCacheLocator,
        ]
        ours = [type(f"Apfnav{b.__name__}", (_PackageStamp, b), {}) for b in bases]
        impl._locator_classes = ours + list(impl._locator_classes)
    if missing:
        _step_aside(missing, stamp)
        return True
    cache: Any = caching.Cache
    if not getattr(cache.load_overload, "apfnav_lean", False):
        cache.load_overload = _lean_load(cache.load_overload)
    return True


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def ensure_cache_dir() -> str | None:
    """Give Numba a cache folder it can write when it would find none (a warning says so).

    Numba caches next to the modules (``__pycache__``) or in the user's cache folder under
    ``$HOME``; when neither can be written and ``NUMBA_CACHE_DIR`` is not set, it refuses
    to compile a cached function at import ("no locator available"). apfnav then points it
    at a fresh temporary folder (compiled code is not kept between runs).

    Returns
    -------
    str or None
        The temporary folder, or ``None`` when nothing had to change.
    """
    import os

    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    compiled = {
        p.parent / "__pycache__" for p in _PACKAGE.rglob("*.py") if b"numba" in p.read_bytes()
    }
    if all(_writable(folder) for folder in compiled):
        return None
    try:
        from numba.misc.appdirs import AppDirs

        user = Path(AppDirs(appname="numba", appauthor=False).user_cache_dir)
        if _writable(user):
            return None
    except Exception:  # pragma: no cover - another Numba
        pass
    import numba

    folder = tempfile.mkdtemp(prefix="apfnav-numba-cache-")
    numba.config.CACHE_DIR = folder
    sys.stderr.write(
        "apfnav: warning: neither the package's __pycache__ nor the user's cache folder is"
        f" writable; compiling into {folder} (set NUMBA_CACHE_DIR to keep compiled code)\n"
    )
    return folder


install()
ensure_cache_dir()
