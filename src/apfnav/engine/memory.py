"""What a run will need, estimated before anything is allocated, and the limit it must fit.

A run keeps its whole trajectory and forces (``simulate``, ``record="full"``): 32 bytes per
robot and iteration in float64. :func:`check_memory` refuses, with :class:`MemoryLimitError`
(a ``ValueError``), a run whose estimate exceeds :func:`memory_limit`: the smaller of
:data:`MAX_RUN_BYTES` and 80 % of the memory the system reports available.
"""

from __future__ import annotations

import os

__all__ = [
    "JSON_BYTES_PER_POSITION",
    "MAX_RUN_BYTES",
    "MemoryLimitError",
    "available_memory",
    "check_memory",
    "human_bytes",
    "memory_limit",
]

#: Largest memory one run (or one batch) may plan to use, whatever the machine has.
MAX_RUN_BYTES = 16 * 2**30
#: Bytes of result JSON per robot position (``[x, y]`` indented, and the follower distance),
#: an upper estimate of what ``Result.to_json`` writes.
JSON_BYTES_PER_POSITION = 96
#: Bytes of memory per robot position while the result JSON is built (Python lists, then text;
#: measured: about 500 per position for a one-robot run, peak resident size over 10**6).
JSON_MEMORY_PER_POSITION = 512


class MemoryLimitError(ValueError):
    """A run that would need more memory than :func:`memory_limit` allows."""


def available_memory() -> int | None:
    """Memory the system reports available, in bytes (``None`` if it does not say).

    Returns
    -------
    int or None
        ``MemAvailable`` of ``/proc/meminfo`` on Linux, else free pages times page size.
    """
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError, AttributeError):
        return None


def memory_limit() -> int:
    """The most a run may plan to allocate, in bytes.

    Returns
    -------
    int
        ``min(MAX_RUN_BYTES, 0.8 * available_memory())``.
    """
    free = available_memory()
    return MAX_RUN_BYTES if free is None else min(MAX_RUN_BYTES, int(0.8 * free))


def human_bytes(n: float) -> str:
    """``n`` bytes in a short human form (``"1.5 GB"``).

    Parameters
    ----------
    n : float
        A number of bytes.

    Returns
    -------
    str
        With the largest unit that keeps the number at least 1 (decimal units).

    Examples
    --------
    >>> human_bytes(1_500_000_000), human_bytes(12)
    ('1.5 GB', '12 B')
    """
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if n < 1000 or unit == "PB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1000
    raise AssertionError("unreachable")  # pragma: no cover


def check_memory(needed: int, what: str, hint: str) -> None:
    """Refuse a run whose estimated memory exceeds :func:`memory_limit`.

    Parameters
    ----------
    needed : int
        Estimated bytes.
    what : str
        What needs it, for the message (``"100 robots x 10000000 iterations"``).
    hint : str
        How to need less, for the message.

    Raises
    ------
    MemoryLimitError
        If ``needed`` exceeds the limit.
    """
    limit = memory_limit()
    if needed > limit:
        raise MemoryLimitError(
            f"{what} needs about {human_bytes(needed)} of memory, more than the limit of"
            f" {human_bytes(limit)} (the smaller of {human_bytes(MAX_RUN_BYTES)} and 80% of"
            f" the available memory); {hint}"
        )
