"""Post-processing of a follower's distance to the robot it follows (pure NumPy).

The paper (section IV-B, figure 6) says the leader–follower distance "is unchanged at 2 units
after more than 70 iterations". With the laws as written that cannot hold exactly: once the
follower is closer than ``l_s`` its attraction is off (eq 5), the obstacles keep pushing it,
and it crosses back over ``l_s`` by up to one step before the attraction pulls it in again. It
chatters around ``l_s``. :func:`settling_iteration` therefore measures settling with a band
of one follower step (``dt * k_a2``) above ``l_s``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["settling_iteration"]


def settling_iteration(distance: ArrayLike, min_distance: float, band: float) -> int | None:
    """First iteration from which a follower has settled at (or below) its minimum distance.

    Settled at iteration ``k`` means: ``distance[k] <= min_distance`` (it has come down to
    ``l_s``), and from ``k`` on every distance stays within ``band`` of ``l_s`` or below it,
    that is in ``[l_s - band, l_s + band]`` or under ``l_s``; together: ``distance[j] <=
    min_distance + band`` for every ``j >= k``. With ``band = 0`` this is "at most ``l_s``
    for good". apfnav uses ``band = dt * k_a2``, one follower step (see the module docstring).

    Parameters
    ----------
    distance : array_like, shape (N + 1,)
        Leader–follower distance per position, the start first.
    min_distance : float
        The follower's minimum distance ``l_s``.
    band : float
        Tolerance above ``l_s`` allowed after settling; ``>= 0``.

    Returns
    -------
    int or None
        The settling iteration, or ``None`` if the follower never settles. A NaN distance
        counts as not settled.

    Raises
    ------
    ValueError
        If ``distance`` is not one-dimensional, or ``min_distance`` or ``band`` is not a
        finite number (``band`` also not negative).

    Examples
    --------
    >>> settling_iteration([5.0, 3.0, 1.5, 2.5, 1.8], 2.0, 1.0)
    2
    >>> settling_iteration([5.0, 3.0, 1.5, 2.5, 1.8], 2.0, 0.0)  # strict: at most l_s
    4
    >>> settling_iteration([5.0, 3.0, 1.5, 3.5, 1.8], 2.0, 1.0)  # 3.5 leaves the band
    4
    >>> settling_iteration([5.0, 3.0, 2.5], 2.0, 1.0) is None  # never down to l_s
    True
    >>> settling_iteration([], 2.0, 1.0) is None
    True
    """
    d = np.asarray(distance, dtype=np.float64)
    if d.ndim != 1:
        raise ValueError(f"distance must be one-dimensional, got shape {d.shape}")
    if not math.isfinite(min_distance):
        raise ValueError(f"min_distance must be finite, got {min_distance}")
    if not (math.isfinite(band) and band >= 0.0):
        raise ValueError(f"band must be finite and >= 0, got {band}")
    if d.size == 0:
        return None
    # Largest distance from each iteration to the end (NaN propagates: never settled before it).
    tail_max = np.maximum.accumulate(d[::-1])[::-1]
    settled = (d <= min_distance) & (tail_max <= min_distance + band)
    hits = np.flatnonzero(settled)
    return int(hits[0]) if hits.size else None
