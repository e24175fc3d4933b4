"""Say so on stderr when compiling apfnav's kernels takes more than a second.

The compiled laws and loops are cached on disk (``cache=True``), so only the first run after
installation (or after a change of the source or of Numba) compiles them; that takes tens of
seconds and would otherwise look like a hang (``apfnav warmup`` does it once, at install).

The notice follows Numba's own compile events, which are sent only when Numba really
compiles, never when it loads a function from the cache: a ``numba:compile`` event for each
function compiled and a ``numba:run_pass`` event for each compiler pass (the only events
a ufunc's compile sends). A watcher thread starts with the first such event of an apfnav
function and prints one line, once per process, if apfnav code is still being compiled
:data:`DELAY` seconds later. Loading the cache, however long it takes (two processes
loading it at once), prints nothing.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import Any

from numba.core import event

__all__ = ["DELAY", "MESSAGE", "compiled", "start"]

DELAY = 1.0
MESSAGE = "apfnav: compiling kernels (first run after installation or an update)…"
#: A compile counts as still going on if one of its events is this recent (seconds).
_GAP = 0.25

_state: dict[str, Any] = {"announced": False, "depth": 0, "last": 0.0, "watching": False}
_guard = threading.Lock()
#: What was compiled in this process: (module, function, argument types), one per specialisation.
_compiled: set[tuple[str, str, str]] = set()


def compiled() -> int:
    """How many specialisations of apfnav functions Numba compiled in this process.

    Loads from the cache are not counted; a ufunc's core counts once per signature.

    Returns
    -------
    int
        The number of (function, argument types) pairs compiled.
    """
    return len(_compiled)


def _busy() -> bool:
    # an apfnav compile is under way (an event started and not ended, or one just now)
    return bool(_state["depth"] > 0 or time.perf_counter() - _state["last"] < _GAP)


def _watch() -> None:
    t0 = time.perf_counter()
    while True:
        time.sleep(0.05)
        with _guard:
            if not _busy():
                _state["watching"] = False
                return
            if time.perf_counter() - t0 >= DELAY:
                if not _state["announced"]:
                    _state["announced"] = True
                    print(MESSAGE, file=sys.stderr, flush=True)
                _state["watching"] = False
                return


def _ours(ev: event.Event) -> bool:
    # whether the event is about one of apfnav's functions
    data = ev.data or {}
    if ev.kind == "numba:run_pass":
        module = data.get("module") or ""
    else:
        dispatcher = data.get("dispatcher")
        module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
    return bool(str(module).startswith("apfnav"))


class _Listener(event.Listener):  # type: ignore[misc]
    def on_start(self, ev: event.Event) -> None:
        if not _ours(ev):
            return
        with _guard:
            _state["depth"] += 1
            _state["last"] = time.perf_counter()
            if ev.kind == "numba:run_pass":
                data = ev.data or {}
                _compiled.add(
                    (str(data.get("module")), str(data.get("qualname")), str(data.get("args")))
                )
            if _state["announced"] or _state["watching"]:
                return
            _state["watching"] = True
        threading.Thread(target=_watch, name="apfnav-compile-notice", daemon=True).start()

    def on_end(self, ev: event.Event) -> None:
        if _ours(ev):
            with _guard:
                _state["depth"] = max(0, _state["depth"] - 1)
                _state["last"] = time.perf_counter()


def start() -> None:
    """Listen to Numba's compile events (once per process)."""
    if not _state.get("started"):
        _state["started"] = True
        listener = _Listener()
        event.register("numba:compile", listener)
        event.register("numba:run_pass", listener)


start()
