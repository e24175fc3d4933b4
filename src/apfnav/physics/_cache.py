"""Numba's on-disk cache for apfnav, invalidated by a change to any compiled module.

Numba stamps a cached function with the hash of its own source file only: after an edit of
``physics/scalar.py`` alone, the cached ``kernel.run`` (which has the laws compiled into it)
would keep running the old laws, silently. For apfnav's functions the stamp here is the hash of
every module of the package that compiles code, so any such edit recompiles everything that could
depend on it. It changes nothing else (where the cache lives, other packages' functions), and
if Numba's caching internals ever differ from what this expects, it steps aside.

Loading an apfnav function from the cache also skips the step Numba takes first, for every
function it loads: the import of every lowering registry it has (its whole NumPy, linear
algebra, random, typed-container and SciPy-BLAS support, about 0.35 s of a warm start). Those
registries are for compiling; loading links compiled object code and needs only Numba's runtime,
which is started as before. A compile, of apfnav's functions or anyone's, still imports them
first (Numba's compiler does so itself). The one exception is a NumPy ufunc's wrapper, which
Numba compiles after loading its kernel without that step: :func:`ready_to_compile` takes it
before apfnav builds one.
"""

from __future__ import annotations

import functools
import hashlib
import sys
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["ensure_cache_dir", "install", "package_digest", "ready_to_compile"]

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


def install() -> bool:
    """Put the package-stamped locators first in Numba's list, and the lean load (once).

    Returns
    -------
    bool
        ``True`` if they are in place, ``False`` if this Numba's caching differs.
    """
    try:
        from numba.core import caching

        impl: Any = getattr(caching, "CacheImpl", None) or caching._CacheImpl
        if any(issubclass(c, _PackageStamp) for c in impl._locator_classes):
            return True
        bases = [
            caching.UserProvidedCacheLocator,
            caching.InTreeCacheLocator,
            caching.UserWideCacheLocator,
        ]
        ours = [type(f"Apfnav{b.__name__}", (_PackageStamp, b), {}) for b in bases]
        cache: Any = caching.Cache
        original = cache.load_overload
        impl._locator_classes = ours + list(impl._locator_classes)
        from numba.core.runtime import rtsys

        methods = ("_guard_against_spurious_io_errors", "_load_overload")
        lean = callable(getattr(rtsys, "initialize", None)) and all(
            callable(getattr(cache, m, None)) for m in methods
        )
        if lean and not getattr(original, "apfnav_lean", False):
            cache.load_overload = _lean_load(original)
    except (ImportError, AttributeError, TypeError):  # pragma: no cover - another Numba
        return False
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
