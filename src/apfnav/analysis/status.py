"""End statuses: the precedence of a robot's status and of a run's, from the metrics table;
and the grid guide's outcome of a run."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from apfnav.physics.codes import GUIDE_STATUSES as GUIDE_STATUSES
from apfnav.physics.codes import STATUS_STALLED
from apfnav.physics.codes import STATUSES as STATUSES
from apfnav.physics.codes import GuideStatus as GuideStatus
from apfnav.physics.codes import Status as Status
from apfnav.physics.schema import column

__all__ = [
    "GUIDE_STATUSES",
    "NOT_GUIDED",
    "STATUSES",
    "GuideOutcome",
    "GuideStatus",
    "Status",
    "run_status_codes",
    "status_codes",
]

# Status and STATUSES (every end status, in order of precedence), GuideStatus and
# GUIDE_STATUSES (the grid guide's outcomes) are named in apfnav.physics.codes.


def status_codes(table: NDArray[np.float64]) -> NDArray[np.int8]:
    """Each robot's end status from its metrics rows, as an index into :data:`STATUSES`.

    The one place the precedence of a robot's status is decided: a violation first
    (``collided``), then a final stall (``stalled``), then being at the target at the end
    (``reached``), else ``max_iterations``. :attr:`RobotResult.status` is this code.

    Parameters
    ----------
    table : ndarray, shape (..., len(METRIC_NAMES))
        Metrics rows of :func:`apfnav.physics.metrics.compute`.

    Returns
    -------
    ndarray of int8, shape (...)
        0 collided, 1 stalled, 2 reached, 3 max_iterations.

    Examples
    --------
    >>> from apfnav.physics.metrics import METRIC_NAMES, column
    >>> rows = np.full((2, len(METRIC_NAMES)), -1.0)
    >>> rows[0, column("at_target")] = 1.0
    >>> rows[1, column("stalled_at")] = 40.0
    >>> [STATUSES[c] for c in status_codes(rows)]
    ['reached', 'stalled']
    """
    t = np.asarray(table, dtype=np.float64)
    return np.select(
        [
            t[..., column("first_violation")] >= 0,
            t[..., column("stalled_at")] >= 0,
            t[..., column("at_target")] == 1.0,
        ],
        [0, 1, 2],
        3,
    ).astype(np.int8)


def run_status_codes(codes: NDArray[np.int8], leader: int | NDArray[np.int64]) -> NDArray[np.int8]:
    """The run's status from its robots' codes (:func:`status_codes`), as :attr:`Result.status`.

    ``collided`` if any robot collided, else ``stalled`` if any robot ends stalled, else the
    leader's status.

    Parameters
    ----------
    codes : ndarray of int8, shape (B, R)
        Every robot's code, one row per run.
    leader : int or ndarray of int, shape (B,)
        Index of the leader in each row.

    Returns
    -------
    ndarray of int8, shape (B,)
        The run's code, an index into :data:`STATUSES`.

    Examples
    --------
    >>> [STATUSES[c] for c in run_status_codes(np.array([[2, 1], [2, 3]], np.int8), 0)]
    ['stalled', 'reached']
    """
    c = np.asarray(codes, dtype=np.int8)
    worst = c.min(axis=-1)
    own = np.take_along_axis(
        c, np.broadcast_to(np.asarray(leader, dtype=np.int64), c.shape[:-1])[..., None], axis=-1
    )[..., 0]
    return np.where(worst <= STATUS_STALLED, worst, own).astype(np.int8)


class GuideOutcome(NamedTuple):
    """What the grid guide (``guide = "grid"``, beyond the paper) found for a run.

    Attributes
    ----------
    status : {"route", "no_route", "not_used"}
        See :data:`GUIDE_STATUSES`.
    route_length : float or None
        Length of the route's polyline, the leader's start to the goal (``None`` without a
        route).
    """

    status: GuideStatus
    route_length: float | None


#: The outcome of a run without a guide.
NOT_GUIDED = GuideOutcome("not_used", None)
