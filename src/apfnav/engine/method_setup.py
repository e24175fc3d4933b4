"""A scenario's method, as the codes and gains the compiled loop reads (beyond the paper).

The paper's methods are a fixed side (or none) with the perpendicular force always on; the
options beyond it (``side = "auto"``, ``gate``, ``goal_scaling``, ``escape``, ``guide``) are
resolved here, once per run, into plain numbers, and the grid guide's route is computed
(:mod:`apfnav.engine.grid_route`). For the paper's methods the numbers select exactly the paper's
arithmetic (see :mod:`apfnav.physics.steer`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from apfnav.analysis.status import NOT_GUIDED, GuideOutcome
from apfnav.physics.codes import ESCAPE_CODES, SIDE_CLASSIC, STEER_SIDE_CODES
from apfnav.physics.structs import GATE_OFF
from apfnav.world.scenario import Scenario

__all__ = ["ESCAPE_SHARE", "ESCAPE_TRAVEL", "MethodSetting", "escape_setting", "method_setting"]

#: Automatic ``escape_progress``: this share of the leader's start–goal distance.
ESCAPE_SHARE = 0.04
#: Largest automatic ``escape_window`` (a longer one never fires in a valid run).
MAX_WINDOW = 10_000_000
#: Automatic ``escape_window``: the iterations it takes to travel this many times
#: ``escape_progress`` at full speed (``k_a * dt``, or ``max_step`` if smaller).
ESCAPE_TRAVEL = 15.0


@dataclass(frozen=True)
class MethodSetting:
    """The method of one run as numbers (see :mod:`apfnav.physics.steer`).

    Attributes
    ----------
    side : int
        ``+1`` right, ``-1`` left, ``0`` classic, :data:`~apfnav.physics.codes.SIDE_AUTO`.
    gate_cos : float
        Cosine of the gate angle, or :data:`~apfnav.physics.steer.GATE_OFF`.
    goal_scaling : bool
        Whether each obstacle's force is scaled by ``ρ_g / (ρ_g + d)``.
    escape : int
        ``0`` none, ``1`` switch, ``2`` follow (:data:`~apfnav.physics.codes.ESCAPE_CODES`).
    escape_window : int
        Iterations between two checks of the escape rule (at least 1).
    escape_progress : float
        Least approach to the goal over a window of a robot that is not stuck.
    route : ndarray, shape (P, 2)
        The guide's route, start first, goal last (no rows without a guide).
    lookahead : float
        The guide's look-ahead distance (0 without a guide or without a route).
    guide : GuideOutcome
        What the guide found: ``route`` (and its length), ``no_route`` (the leader then
        follows the plain goal attraction: no route rows, look-ahead 0) or ``not_used``.
    """

    side: int
    gate_cos: float
    goal_scaling: bool
    escape: int
    escape_window: int
    escape_progress: float
    route: NDArray[np.float64]
    lookahead: float
    guide: GuideOutcome = NOT_GUIDED

    @property
    def guided(self) -> bool:
        """Whether the leader tracks a guide route."""
        return self.lookahead > 0.0


def escape_setting(scenario: Scenario) -> tuple[int, float]:
    """The escape rule's window and progress, the automatic ones filled in.

    Parameters
    ----------
    scenario : Scenario
        The scenario.

    Returns
    -------
    tuple of (int, float)
        ``(escape_window, escape_progress)``.

    Examples
    --------
    >>> from apfnav import builtin
    >>> escape_setting(builtin("paper-1"))  # 4% of 141.4; 15 times that at 2 per iteration
    (43, 5.656854249492381)
    """
    o = scenario.options
    leader = scenario.leader
    progress = o.escape_progress
    if progress <= 0.0:
        progress = ESCAPE_SHARE * math.dist(leader.start, scenario.goal.position)
    window = o.escape_window
    if window <= 0:
        step = min(leader.k_a * scenario.dt, leader.max_step)
        travel = ESCAPE_TRAVEL * progress / step if progress > 0 else 1.0
        window = int(min(max(1.0, math.ceil(travel)), MAX_WINDOW))
    return int(window), float(progress)


def method_setting(scenario: Scenario) -> MethodSetting:
    """Resolve a scenario's method into the numbers of the compiled loop.

    Parameters
    ----------
    scenario : Scenario
        The scenario (``method``, ``side``, ``gate``, ``goal_scaling``, ``escape``,
        ``guide`` and ``options``).

    Returns
    -------
    MethodSetting
        The setting; with ``guide = "grid"`` its route is computed here.

    Examples
    --------
    >>> from apfnav import builtin
    >>> m = method_setting(builtin("paper-1"))
    >>> m.side, m.gate_cos, m.escape, m.guided, m.guide.status
    (1, -2.0, 0, False, 'not_used')
    """
    side = SIDE_CLASSIC if scenario.method == "classic" else STEER_SIDE_CODES[scenario.side]
    gate_cos = GATE_OFF
    if scenario.gate == "aligned":
        gate_cos = math.cos(math.radians(scenario.options.gate_angle))
    window, progress = escape_setting(scenario)
    if scenario.guide == "grid":
        from apfnav.engine import grid_route  # SciPy, loaded only for a guided run

        route, outcome = grid_route.grid_path(scenario)
        lookahead = grid_route.lookahead(scenario) if outcome.status == "route" else 0.0
    else:
        route, outcome = np.zeros((0, 2)), NOT_GUIDED
        lookahead = 0.0
    return MethodSetting(
        side=side,
        gate_cos=gate_cos,
        goal_scaling=scenario.goal_scaling,
        escape=ESCAPE_CODES[scenario.escape],
        escape_window=window,
        escape_progress=progress,
        route=route,
        lookahead=lookahead,
        guide=outcome,
    )
