"""Compiled work that a signal can interrupt.

The compiled loops release the GIL but never return to Python until they are done, so a
signal handler (Ctrl-C, SIGTERM) would wait for them. :func:`interruptible` runs such work in
a worker thread and waits for it in short slices on the main thread, which therefore handles
a signal within a fraction of a second: the exception (``KeyboardInterrupt`` or
:class:`apfnav.io.signals.Interrupted`) propagates at once, the command cleans up and exits.
The worker is a daemon thread: when the process exits it goes with it; in a Python session
that catches the exception, it finishes its (discarded) work in the background.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TypeVar

__all__ = ["interruptible"]

T = TypeVar("T")

#: Seconds between two looks at pending signals while compiled work runs.
POLL = 0.05
#: Work of at most this many robot–obstacle interactions is run in the caller's thread: it
#: ends within about a millisecond, sooner than a worker thread starts (which costs a
#: paper-sized run several times its own time).
QUICK = 100_000


def interruptible(work: Callable[[], T], *, size: int | None = None) -> T:
    """Run ``work()`` so that signals are handled while it runs; return its value.

    Off the main thread (where no signal handler runs anyway), or when ``size`` says the
    work is quick, it is simply called.

    Parameters
    ----------
    work : callable
        A function of no arguments (normally one that calls compiled code).
    size : int, optional
        Interactions the work computes; at most :data:`QUICK` runs it directly.

    Returns
    -------
    Any
        What ``work`` returned; an exception it raised is raised here.
    """
    if (size is not None and size <= QUICK) or (
        threading.current_thread() is not threading.main_thread()
    ):
        return work()
    box: dict[str, object] = {}

    def target() -> None:
        try:
            box["value"] = work()
        except BaseException as err:  # handed to the caller below
            box["error"] = err

    worker = threading.Thread(target=target, name="apfnav-compiled", daemon=True)
    worker.start()
    while worker.is_alive():
        worker.join(POLL)
    if "error" in box:
        raise box["error"]  # type: ignore[misc]
    return box["value"]  # type: ignore[return-value]
