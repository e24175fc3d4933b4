"""Signals as exceptions, so that every interrupted command cleans up and exits by its signal.

:func:`exit_on_signals` (installed by the ``apfnav`` command) turns SIGINT, SIGTERM and SIGHUP
into :class:`Interrupted` (without it, SIGINT is Python's own ``KeyboardInterrupt``). Both derive
from ``BaseException``: ``except Exception`` does not swallow them, and the atomic writes of
:mod:`apfnav.io.atomic` remove their temporary files on the way out. The command then exits with
``128 + signal number`` (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["Interrupted", "deferred", "exit_code", "exit_on_signals", "signal_name"]

#: Signals turned into :class:`Interrupted` by :func:`exit_on_signals`.
CAUGHT = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupted(BaseException):
    """A catchable signal arrived (SIGINT, SIGTERM or SIGHUP).

    Parameters
    ----------
    signum : int
        The signal number.
    """

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(signal_name(self.signum))


def signal_name(signum: int) -> str:
    """The name of a signal, for example ``"SIGTERM"``.

    Parameters
    ----------
    signum : int
        The signal number.

    Returns
    -------
    str
        Its name, or ``"signal N"`` if it has none.
    """
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def exit_code(err: BaseException) -> int:
    """The exit code of a process ended by ``err``: ``128 + signal``.

    Parameters
    ----------
    err : KeyboardInterrupt or Interrupted
        The exception.

    Returns
    -------
    int
        130 for ``KeyboardInterrupt`` (SIGINT), ``128 + signum`` for :class:`Interrupted`.
    """
    if isinstance(err, Interrupted):
        return 128 + err.signum
    return 128 + signal.SIGINT


def _raise(signum: int, frame: object) -> None:
    raise Interrupted(signum)


def exit_on_signals() -> bool:
    """Make SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted` (main thread only).

    A signal that is ignored (SIGHUP under ``nohup``, SIGINT in a background job of a
    non-interactive shell) stays ignored.

    Returns
    -------
    bool
        ``True`` if the handlers are in place (``False`` outside the main thread).
    """
    if threading.current_thread() is not threading.main_thread():
        return False
    for signum in CAUGHT:
        if signal.getsignal(signum) is not signal.SIG_IGN:
            signal.signal(signum, _raise)
    return True


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold back the caught signals while the block runs; one that came is handled after it.

    For a step that must not be cut in the middle (several files moved into place). Outside
    the main thread, or where the platform cannot block signals, it does nothing.
    """
    if threading.current_thread() is not threading.main_thread() or not hasattr(
        signal, "pthread_sigmask"
    ):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, CAUGHT)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
