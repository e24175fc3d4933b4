"""Say so on stderr when compiling apfnav's kernels takes more than a second.

The compiled laws and loops are cached on disk (``cache=True``), so only the first run after
installation (or after a change of the source or of Numba) compiles them; that takes tens of
seconds and would otherwise look like a hang. A watcher thread runs only while apfnav is being
imported or one of its functions is being compiled, and prints one line once per process if
the compiler is still busy after :data:`DELAY` seconds. With a warm cache nothing happens.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from typing import Any

from numba.core import event
from numba.core.compiler_lock import global_compiler_lock

__all__ = ["DELAY", "MESSAGE", "start"]

DELAY = 1.0
MESSAGE = "apfnav: compiling kernels (first run after installation or an update)…"

_state = {"announced": False, "compiling": 0}
_guard = threading.Lock()


def _compiler_busy() -> bool:
    # held by another thread: Numba is compiling (or loading a cache entry) right now
    lock: Any = global_compiler_lock._lock
    if lock.acquire(blocking=False):
        lock.release()
        return False
    return True


def _watch(until: Callable[[], bool]) -> None:
    def loop() -> None:
        t0 = time.perf_counter()
        while not until():
            time.sleep(0.05)
            if time.perf_counter() - t0 >= DELAY and _compiler_busy():
                with _guard:
                    if not _state["announced"]:
                        _state["announced"] = True
                        print(MESSAGE, file=sys.stderr, flush=True)
                return

    if not _state["announced"]:
        threading.Thread(target=loop, name="apfnav-compile-notice", daemon=True).start()


def _ours(ev: event.Event) -> bool:
    # whether the compile event is about one of apfnav's functions
    dispatcher = (ev.data or {}).get("dispatcher")
    module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
    return bool(module.startswith("apfnav"))


class _Listener(event.Listener):  # type: ignore[misc]
    def on_start(self, ev: event.Event) -> None:
        if not _ours(ev):
            return
        with _guard:
            _state["compiling"] += 1
            first = _state["compiling"] == 1
        if first:
            _watch(lambda: _state["compiling"] == 0)

    def on_end(self, ev: event.Event) -> None:
        if _ours(ev):
            with _guard:
                _state["compiling"] = max(0, _state["compiling"] - 1)


def _imported() -> bool:
    # the package's __init__ defines __all__ last
    return getattr(sys.modules.get("apfnav"), "__all__", None) is not None


def start() -> None:
    """Watch the package import (the laws' ufuncs compile then) and every later compile."""
    event.register("numba:compile", _Listener())
    _watch(_imported)


start()
