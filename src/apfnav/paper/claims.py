"""The paper's claims, measured on the runs of a reproduction, as a table.

One row per claim of the paper (section 3 of apfnav's interpretation): the claim stated
precisely, the value measured, PASS or FAIL. :func:`evaluate_claims` takes the results of the
runs named in :data:`RUNS`; :func:`apfnav.paper.reproduction.reproduce` makes them and writes
the table.

One departure from the paper is built in and stated in the table (claim
``S2-right-distance-settles``): the follower cannot stay at or below ``l_s`` for good under the
laws as written, so it counts as settled within one follower step of ``l_s`` (see
:mod:`apfnav.analysis.follow`).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from apfnav.analysis.follow import settling_iteration
from apfnav.analysis.result import Result
from apfnav.world.scenario import Scenario

__all__ = [
    "RUNS",
    "Claim",
    "ClaimTable",
    "evaluate_claims",
    "hold_iteration",
    "line_coordinates",
    "pass_margin",
]

#: The runs the claims are measured on: key -> (built-in scenario, method). Perpendicular runs
#: go right.
RUNS: dict[str, tuple[str, Literal["classic", "perpendicular"]]] = {
    "paper-1/classic": ("paper-1", "classic"),
    "paper-1/right": ("paper-1", "perpendicular"),
    "paper-2/classic": ("paper-2", "classic"),
    "paper-2/right": ("paper-2", "perpendicular"),
}

#: Reference distance from the classic stall point to the first obstacle (interpretation §3).
_STALL_GAP_REFERENCE = 10.5
_STALL_GAP_TOLERANCE = 0.5
#: Band, in iterations, for the leader's hold in scenario 2 (interpretation §3).
_HOLD_BAND = (40, 65)


@dataclass(frozen=True)
class Claim:
    """One row of the claims table.

    Attributes
    ----------
    id : str
        Short identifier, for example ``S1-classic-stall``.
    scenario : str
        Built-in scenario name.
    method : str
        ``classic`` or ``perpendicular right``.
    claim : str
        What the paper (or the interpretation's acceptance) claims, stated precisely.
    measured : str
        The value measured in this run.
    passed : bool
        Whether the measurement meets the claim.
    """

    id: str
    scenario: str
    method: str
    claim: str
    measured: str
    passed: bool

    @property
    def result(self) -> str:
        """``"PASS"`` or ``"FAIL"``."""
        return "PASS" if self.passed else "FAIL"


_COLUMNS = ("id", "scenario", "method", "claim", "measured", "result")


@dataclass(frozen=True)
class ClaimTable:
    """The claims of the paper with their measured values.

    Attributes
    ----------
    rows : tuple of Claim
        One row per claim.
    """

    rows: tuple[Claim, ...]

    @property
    def all_passed(self) -> bool:
        """``True`` if every claim passed (and there is at least one)."""
        return bool(self.rows) and all(row.passed for row in self.rows)

    def _cells(self, row: Claim) -> tuple[str, ...]:
        return (row.id, row.scenario, row.method, row.claim, row.measured, row.result)

    def to_markdown(self) -> str:
        """Return the table as GitHub-flavoured Markdown, with a one-line summary above it.

        Returns
        -------
        str
            The Markdown text, ending in a newline.
        """
        passed = sum(row.passed for row in self.rows)
        lines = [
            "# apfnav reproduce: the paper's claims",
            "",
            f"{passed} of {len(self.rows)} claims PASS.",
            "",
            "| " + " | ".join(_COLUMNS) + " |",
            "|" + "|".join("---" for _ in _COLUMNS) + "|",
        ]
        for row in self.rows:
            cells = (c.replace("|", "\\|").replace("\n", " ") for c in self._cells(row))
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def to_csv(self) -> str:
        """Return the table as CSV (RFC 4180 quoting), a header row first.

        Returns
        -------
        str
            The CSV text.
        """
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(_COLUMNS)
        for row in self.rows:
            writer.writerow(self._cells(row))
        return buf.getvalue()


# --------------------------------------------------------------------------------------------
# Geometry and time-series measurements (pure NumPy post-processing of trajectories)
# --------------------------------------------------------------------------------------------
def line_coordinates(
    points: ArrayLike, start: ArrayLike, goal: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Coordinates of points along and across the directed line from ``start`` to ``goal``.

    Parameters
    ----------
    points : array_like, shape (..., 2)
        Points.
    start, goal : array_like, shape (2,)
        The line, directed from ``start`` to ``goal`` (distinct points).

    Returns
    -------
    along : ndarray, shape (...)
        Signed distance of each point's projection from ``start``, towards ``goal``.
    across : ndarray, shape (...)
        Signed lateral offset: positive on the left of the direction of travel, negative on
        the right.

    Examples
    --------
    >>> along, across = line_coordinates([[1.0, 0.0], [0.0, 1.0]], [0.0, 0.0], [1.0, 1.0])
    >>> np.round(along, 4).tolist(), np.round(across, 4).tolist()
    ([0.7071, 0.7071], [-0.7071, 0.7071])
    """
    p = np.asarray(points, dtype=np.float64)
    s = np.asarray(start, dtype=np.float64)
    g = np.asarray(goal, dtype=np.float64)
    u = (g - s) / np.hypot(*(g - s))
    rel = p - s
    along = rel[..., 0] * u[0] + rel[..., 1] * u[1]
    across = u[0] * rel[..., 1] - u[1] * rel[..., 0]
    return np.asarray(along), np.asarray(across)


def pass_margin(
    path: ArrayLike, start: ArrayLike, goal: ArrayLike, obstacles: ArrayLike
) -> tuple[float, int]:
    """Largest lateral offset of a path while it passes the obstacles, and how many points.

    The points considered are those whose projection on the start–goal line lies within the
    span of the obstacles' projections. A negative margin means every such point lies
    strictly on the right of the direction of travel; a positive one, that some point lies
    on the left.

    Parameters
    ----------
    path : array_like, shape (K, 2)
        Positions.
    start, goal : array_like, shape (2,)
        The start–goal line.
    obstacles : array_like, shape (M, 2)
        Obstacle centres (M >= 1).

    Returns
    -------
    margin : float
        Largest signed offset of the points in the span (``nan`` if there are none).
    count : int
        Number of points in the span.

    Examples
    --------
    Heading north-east past obstacles at (2, 2) and (3, 3), two points lie in their span,
    both on the right (below the diagonal):

    >>> margin, count = pass_margin(
    ...     [[0, 0], [3, 2], [3.2, 2.6], [5, 5]], [0, 0], [5, 5], [[2, 2], [3, 3]]
    ... )
    >>> round(margin, 4), count
    (-0.4243, 2)
    """
    along, across = line_coordinates(path, start, goal)
    o_along, _ = line_coordinates(np.asarray(obstacles, dtype=np.float64), start, goal)
    inside = (along >= o_along.min()) & (along <= o_along.max())
    count = int(inside.sum())
    return (float(across[inside].max()) if count else math.nan), count


def hold_iteration(distance: ArrayLike, tolerance: float) -> int | None:
    """First iteration from which a distance stays within ``tolerance`` to the end.

    Parameters
    ----------
    distance : array_like, shape (K,)
        Distance per iteration.
    tolerance : float
        Threshold (inclusive).

    Returns
    -------
    int or None
        The iteration, or ``None`` if the last distance is beyond the tolerance.

    Examples
    --------
    >>> hold_iteration([5.0, 1.0, 3.0, 1.5, 1.5], 2.0)
    3
    >>> hold_iteration([5.0, 1.0, 3.0], 2.0) is None
    True
    """
    return settling_iteration(distance, tolerance, 0.0)


def _f(v: float) -> str:
    return f"{v:.4g}" if abs(v) < 1e-3 and v != 0.0 else f"{v:.3f}"


def _opt(v: int | None) -> str:
    return "none" if v is None else str(v)


class _Rows:
    """Collects the claims of one scenario; knows its start–goal line and obstacles."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.start = np.asarray(scenario.leader.start, dtype=np.float64)
        self.goal = np.asarray(scenario.goal.position, dtype=np.float64)
        self.obstacles = np.array([o.position for o in scenario.obstacles], dtype=np.float64)
        self.rows: list[Claim] = []

    def add(self, id_: str, method: str, claim: str, measured: str, passed: bool) -> None:
        self.rows.append(Claim(id_, self.scenario.name, method, claim, measured, bool(passed)))

    def right_side(self, id_: str, result: Result, robot: int) -> None:
        r = result.robots[robot]
        margin, count = pass_margin(r.trajectory, self.start, self.goal, self.obstacles)
        self.add(
            id_,
            "perpendicular right",
            f"the {r.name} passes the obstacles on the right of the start–goal line: every"
            " path point whose projection on the line lies within the span of the obstacles'"
            " projections has a strictly negative signed lateral offset (right of the"
            " direction of travel)",
            f"{count} points in the span; largest offset {_f(margin)}",
            count > 0 and margin < 0.0,
        )


def _claims_scenario_1(classic: Result, right: Result) -> list[Claim]:
    s = classic.scenario
    rows = _Rows(s)
    add = rows.add
    start, goal, obstacles = rows.start, rows.goal, rows.obstacles
    tol = s.goal.tolerance

    lead = classic.leader
    path = lead.trajectory
    add(
        "S1-classic-fails",
        "classic",
        f"Fig. 2: classic APF is not within {tol:g} units of the goal after"
        f" {classic.iterations} iterations",
        f"final distance {_f(lead.final_distance)}; reached_at {_opt(lead.reached_at)}",
        lead.reached_at is None and lead.final_distance > tol,
    )
    moved = float(np.hypot(*np.diff(path[-11:], axis=0).T).sum())
    add(
        "S1-classic-stall",
        "classic",
        "it stalls: moves less than 0.01 in total over the last 10 iterations (status 'stalled')",
        f"moved {_f(moved)}; status {lead.status}",
        moved < 0.01 and lead.status == "stalled",
    )
    same = int(np.count_nonzero(path[:, 0] == path[:, 1]))
    add(
        "S1-classic-diagonal",
        "classic",
        "it stays on the start–goal diagonal: x == y bit-identical at every position",
        f"x == y at {same} of {path.shape[0]} positions",
        same == path.shape[0],
    )
    along, across = line_coordinates(path[-1], start, goal)
    o_along, _ = line_coordinates(obstacles, start, goal)
    first = int(np.argmin(o_along))
    gap = float(o_along[first] - along)
    add(
        "S1-classic-stall-point",
        "classic",
        "it stalls on the line before the first obstacle, about"
        f" {_STALL_GAP_REFERENCE:g} units before it (reference runs;"
        f" ±{_STALL_GAP_TOLERANCE:g})",
        f"{_f(gap)} before obstacles[{first}] at {tuple(s.obstacles[first].position or ())};"
        f" lateral offset {float(across):g}",
        gap > 0.0
        and abs(gap - _STALL_GAP_REFERENCE) <= _STALL_GAP_TOLERANCE
        and float(across) == 0.0,
    )
    lead = right.leader
    add(
        "S1-right-reaches",
        "perpendicular right",
        f"Fig. 3: within {tol:g} units of the goal by iteration {right.iterations}"
        " (reference runs: first at iteration 64)",
        "never within tolerance"
        if lead.reached_at is None
        else f"first within {tol:g} at iteration {lead.reached_at};"
        f" final distance {_f(lead.final_distance)}",
        lead.reached_at is not None and lead.status == "reached",
    )
    rows.right_side("S1-right-side", right, s.leader_index)
    add(
        "S1-right-safe",
        "perpendicular right",
        "never inside any obstacle's safety distance (least clearance over every segment > 0)",
        f"min clearance {_f(lead.min_clearance)}",
        lead.min_clearance > 0.0,
    )
    return rows.rows


def _claims_scenario_2(classic: Result, right: Result) -> list[Claim]:
    s = right.scenario
    rows = _Rows(s)
    add = rows.add
    tol = s.goal.tolerance
    li = s.leader_index
    fi, follower = next((i, r) for i, r in enumerate(s.robots) if r.follows is not None)
    l_s = follower.min_distance
    band = s.dt * follower.k_a

    hold = hold_iteration(right.goal_distance, tol)
    lo, hi = _HOLD_BAND
    add(
        "S2-right-leader-holds",
        "perpendicular right",
        f"Figs. 4, 5: the leader is within {tol:g} units of the goal and stays there from an"
        f" iteration in [{lo}, {hi}] (paper: after more than 50 iterations)",
        "never holds"
        if hold is None
        else f"holds from iteration {hold} at distance {_f(float(right.goal_distance[-1]))}",
        hold is not None and lo <= hold <= hi,
    )
    d = right.leader_follower_distance[follower.name]
    arrival = right.leader.reached_at
    peak = int(np.argmax(d))
    low = int(np.argmin(d[: peak + 1]))
    rising = bool(np.all(np.diff(d[low : peak + 1]) > 0.0))
    near_arrival = arrival is not None and abs(peak - arrival) <= 2
    add(
        "S2-right-distance-grows",
        "perpendicular right",
        "Fig. 6: the leader–follower distance grows while the leader travels: it rises at"
        " every iteration from its early minimum to its peak, the peak is above the starting"
        " distance and within 2 iterations of the leader's arrival",
        f"rises from {_f(float(d[low]))} (iteration {low}) to {_f(float(d[peak]))}"
        f" (iteration {peak}); start {_f(float(d[0]))}; leader arrives at {arrival}",
        rising and near_arrival and d[peak] > d[0],
    )
    below = np.flatnonzero(d[peak:] <= l_s)
    down = peak + int(below[0]) if below.size else None
    falling = down is not None and bool(np.all(np.diff(d[peak : down + 1]) < 0.0))
    add(
        "S2-right-distance-falls",
        "perpendicular right",
        f"then it falls at every iteration from the peak until it is at most l_s = {l_s:g}",
        "never at most l_s after the peak"
        if down is None
        else f"falls to {_f(float(d[down]))} at iteration {down}",
        falling,
    )
    settled = settling_iteration(d, l_s, band)
    after = d[settled:] if settled is not None else d[:0]
    add(
        "S2-right-distance-settles",
        "perpendicular right",
        f"and settles by iteration {right.iterations} (paper: 'unchanged at 2 units after"
        " more than 70 iterations'). DEPARTURE: with the laws as written the distance cannot"
        " stay <= l_s for good (attraction off below l_s, obstacles still push), it chatters"
        " around l_s by up to one follower step; settled = first iteration at which it is"
        f" <= l_s and from which on it stays within one follower step (dt*k_a2 = {band:g}) of"
        f" l_s or below l_s, i.e. <= l_s + dt*k_a2 = {l_s + band:g}",
        "never settles"
        if settled is None
        else f"settles at iteration {settled}; afterwards between {_f(float(after.min()))}"
        f" and {_f(float(after.max()))}",
        settled is not None and settled <= right.iterations,
    )
    rows.right_side("S2-right-leader-side", right, li)
    rows.right_side("S2-right-follower-side", right, fi)
    lead, fol = right.robots[li], right.robots[fi]
    add(
        "S2-right-safe",
        "perpendicular right",
        "no safety violation for either robot (least obstacle clearance over every segment > 0)",
        f"min clearance: {lead.name} {_f(lead.min_clearance)}, {fol.name} {_f(fol.min_clearance)}",
        lead.min_clearance > 0.0 and fol.min_clearance > 0.0 and right.status != "collided",
    )
    add(
        "S2-right-no-collision",
        "perpendicular right",
        "the robots never collide (least leader–follower distance over every segment > 0)",
        f"least distance {_f(fol.min_robot_distance)}",
        fol.min_robot_distance > 0.0,
    )
    lead = classic.leader
    add(
        "S2-classic-fails",
        "classic",
        "classic APF: the leader does not reach the goal",
        f"reached_at {_opt(lead.reached_at)}; final distance {_f(lead.final_distance)};"
        f" status {lead.status}",
        lead.reached_at is None,
    )
    return rows.rows


def evaluate_claims(runs: Mapping[str, Result]) -> ClaimTable:
    """Measure every claim of the paper on the runs of :data:`RUNS`.

    Parameters
    ----------
    runs : mapping of str to Result
        The results, by key of :data:`RUNS`.

    Returns
    -------
    ClaimTable
        One row per claim.
    """
    rows = _claims_scenario_1(runs["paper-1/classic"], runs["paper-1/right"])
    rows += _claims_scenario_2(runs["paper-2/classic"], runs["paper-2/right"])
    return ClaimTable(tuple(rows))
