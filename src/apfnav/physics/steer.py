"""Which way, and how much, the perpendicular force turns: the paper's fixed side and the
rules beyond the paper (automatic side, gating), written once.

The paper's perpendicular force (eq 11) always turns the same way, to the side picked by
hand. :func:`_turn` gives the *turn* of one obstacle, the factor of ``F_p`` in
``F_r + turn * F_p`` (see ``_obstacle_turn_force_xy`` in :mod:`apfnav.physics.scalar`):

* a fixed side (the paper): ``+1`` right, ``-1`` left, ``0`` classic, whatever the geometry;
* **automatic side** (``side = "auto"``, beyond the paper): with ``a = q_t - q`` the way to
  the target and ``b = q_o - q`` the way to the obstacle, the robot passes an obstacle on
  its left side of the way (``cross(a, b) > 0``) on the right, and one on its right side on
  the left: the side that shortens its way round. At exact alignment (``cross(a, b) == 0``
  in floating point) it turns right, the paper's side. The rule is evaluated per obstacle
  and per step; mirroring a scene negates every cross product exactly, so away from exact
  alignment a mirrored scene gives the mirrored path, bit for bit;
* **gating** (``gate = "aligned"``, beyond the paper): the turn is multiplied by a weight
  that is 1 when the obstacle lies exactly on the way to the target, falls linearly in
  ``cos(angle(a, b))`` to 0 at the gate angle, and is 0 for obstacles off the way by more
  than that, and for obstacles whose boundary is farther than the target (nothing to go
  round). Open scenes and goals near obstacles then see the classic field, which does not
  orbit.

* **goal-scaled repulsion** (``goal_scaling = true``, beyond the paper; a bounded variant of
  the goal-distance factor of Ge & Cui, "New potential functions for mobile robot path
  planning", IEEE Trans. Robot. Autom. 16(5), 2000): the whole force of an obstacle
  (repulsion and perpendicular) is multiplied by ``ρ_g / (ρ_g + d)``, with ``ρ_g`` the
  robot's distance to its target and ``d`` its distance to the obstacle's boundary. It is 1
  at the boundary (full protection), and falls to 0 at the target, so a goal near an
  obstacle (GNRON) becomes reachable.

Codes (:mod:`apfnav.physics.codes`): :data:`SIDE_AUTO` extends the paper's side codes;
``gate_cos`` is the cosine of the gate angle, or :data:`GATE_OFF` for no gating.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401
from apfnav.physics.codes import ESCAPE_CODES as ESCAPE_CODES
from apfnav.physics.codes import SIDE_AUTO as SIDE_AUTO
from apfnav.physics.codes import STEER_SIDE_CODES
from apfnav.physics.laws import _lit, _obstacle_turn_force_xy, _unit_xy
from apfnav.physics.structs import GATE_OFF
from apfnav.physics.ufuncs import _gufunc

__all__ = [
    "ESCAPE_CODES",
    "FOLLOW_COS",
    "FOLLOW_SIN",
    "GATE_OFF",
    "SIDE_AUTO",
    "steered_force",
    "turn",
]

#: The pull of a robot following a boundary leans this far (30°) toward it, so the robot
#: settles where the repulsion balances ``k_a * FOLLOW_SIN`` instead of drifting off.
FOLLOW_COS = 0.8660254037844386
FOLLOW_SIN = 0.5

_jit = numba.njit(cache=True, inline="always", nogil=True)


@_jit
def _turn(
    ax: float, ay: float, rx: float, ry: float, radius: float, side: int, gate_cos: float
) -> float:
    # Turn of one obstacle: (ax, ay) = q_t - q, (rx, ry) = q - q_o, radius = the obstacle's
    # plus the robot's. See the module docstring.
    if side != SIDE_AUTO:
        s = _lit(side, ax)
    else:
        # cross(a, b) with b = -(rx, ry)
        s = _lit(1.0, ax) if ay * rx - ax * ry >= _lit(0.0, ax) else _lit(-1.0, ax)
    if gate_cos <= GATE_OFF or side == 0:
        return s
    na = math.sqrt(ax * ax + ay * ay)
    nb = math.sqrt(rx * rx + ry * ry)
    if na <= _lit(0.0, ax) or nb <= _lit(0.0, ax) or nb - radius > na:
        return _lit(0.0, ax)
    cos = -(ax * rx + ay * ry) / (na * nb)
    w = (cos - gate_cos) / (_lit(1.0, ax) - gate_cos)
    w = _lit(0.0, ax) if w < _lit(0.0, ax) else w
    w = _lit(1.0, ax) if w > _lit(1.0, ax) else w
    return s * w


@_jit
def _follow_xy(rx: float, ry: float, k_a: float, side: int) -> tuple[float, float]:
    # the pull of a robot following a boundary: k_a along the repulsion (rx, ry) turned to
    # the side (eq 10's rotation applied to the summed repulsion)
    ux, uy = _unit_xy(rx, ry)
    s = _lit(side, rx)
    c = _lit(FOLLOW_COS, rx)
    n = _lit(FOLLOW_SIN, rx)
    return k_a * (c * (-s * uy) - n * ux), k_a * (c * (s * ux) - n * uy)


@_jit
def _goal_scale(rho_g: float, d: float) -> float:
    # rho_g / (rho_g + d), 1 at (and inside) the obstacle's boundary
    zero = _lit(0.0, d)
    d = zero if d < zero else d
    total = rho_g + d
    return _lit(1.0, d) if total <= zero else rho_g / total


@_gufunc(
    ["void(float64[:], float64[:], float64[:], float64, int64, float64, float64[:])"],
    "(n),(n),(n),(),(),()->()",
)
def _turn_gu(
    q: NDArray[np.float64],
    q_o: NDArray[np.float64],
    target: NDArray[np.float64],
    radius: float,
    side: int,
    gate_cos: float,
    out: NDArray[np.float64],
) -> None:
    out[0] = _turn(
        target[0] - q[0], target[1] - q[1], q[0] - q_o[0], q[1] - q_o[1], radius, side, gate_cos
    )


@_gufunc(
    [
        "void(float64[:], float64[:], float64[:], float64, float64, float64, float64, float64,"
        " int64, float64, float64[:])"
    ],
    "(n),(n),(n),(),(),(),(),(),(),()->(n)",
)
def _steered_gu(
    q: NDArray[np.float64],
    q_o: NDArray[np.float64],
    target: NDArray[np.float64],
    radius: float,
    k_r: float,
    safety_distance: float,
    epsilon: float,
    influence_radius: float,
    side: int,
    gate_cos: float,
    out: NDArray[np.float64],
) -> None:
    rx = q[0] - q_o[0]
    ry = q[1] - q_o[1]
    t = _turn(target[0] - q[0], target[1] - q[1], rx, ry, radius, side, gate_cos)
    out[0], out[1] = _obstacle_turn_force_xy(
        rx, ry, radius, k_r, safety_distance, epsilon, influence_radius, t
    )


def _codes(side: str | None, gate_angle: float | None) -> tuple[int, float]:
    codes = STEER_SIDE_CODES
    if side not in codes:
        raise ValueError(f"side must be 'right', 'left', 'auto' or None, not {side!r}")
    if gate_angle is None:
        return codes[side], GATE_OFF
    if not 0.0 < gate_angle <= 90.0:
        raise ValueError(f"gate_angle must be in (0, 90] degrees, not {gate_angle!r}")
    return codes[side], math.cos(math.radians(gate_angle))


def turn(
    q: ArrayLike,
    q_o: ArrayLike,
    target: ArrayLike,
    *,
    side: str | None = "auto",
    gate_angle: float | None = None,
    radius: ArrayLike = 0.0,
) -> NDArray[np.float64]:
    """Turn of the perpendicular force of obstacle ``q_o`` on a robot at ``q`` (beyond the paper).

    Parameters
    ----------
    q, q_o, target : array_like, shape (..., 2)
        Robot, obstacle centre and the robot's target (goal or robot followed).
    side : {"right", "left", "auto", None}, optional
        Fixed side (the paper), the automatic side (default) or the classic APF (``None``).
    gate_angle : float, optional
        Gate angle in degrees; ``None`` (default) for no gating.
    radius : array_like, optional
        The obstacle's radius plus the robot's (only the gate reads it).

    Returns
    -------
    ndarray, shape (...)
        The factor of ``F_p``: ``+1`` right, ``-1`` left, between them when gated.

    Examples
    --------
    Heading east, an obstacle slightly to the left is passed on the right, one slightly to
    the right on the left, an exactly aligned one on the right:

    >>> turn([0.0, 0.0], [[5.0, 0.1], [5.0, -0.1], [5.0, 0.0]], [10.0, 0.0]).tolist()
    [1.0, -1.0, 1.0]
    >>> float(turn([0.0, 0.0], [5.0, 5.0], [10.0, 0.0], gate_angle=30.0))  # 45° off: no turn
    0.0
    """
    code, gate_cos = _codes(side, gate_angle)
    return np.asarray(
        _turn_gu(
            np.asarray(q, dtype=np.float64),
            np.asarray(q_o, dtype=np.float64),
            np.asarray(target, dtype=np.float64),
            np.asarray(radius, dtype=np.float64),
            code,
            gate_cos,
        )
    )


def steered_force(
    q: ArrayLike,
    q_o: ArrayLike,
    target: ArrayLike,
    *,
    side: str | None = "auto",
    gate_angle: float | None = None,
    k_r: float = 100.0,
    radius: ArrayLike = 0.0,
    safety_distance: float = 0.0,
    epsilon: float = 1e-3,
    influence_radius: float = math.inf,
) -> NDArray[np.float64]:
    """Force of one obstacle, ``F_r + turn * F_p``, with the turn of :func:`turn`.

    With a fixed side and no gate this is :func:`apfnav.physics.laws.obstacle_force`, bit
    for bit.

    Parameters
    ----------
    q, q_o, target : array_like, shape (..., 2)
        Robot, obstacle centre and target.
    side, gate_angle
        As in :func:`turn`.
    k_r, radius, safety_distance, epsilon, influence_radius
        As in :func:`apfnav.physics.laws.obstacle_force` (``radius`` is the obstacle's plus
        the robot's).

    Returns
    -------
    ndarray, shape (..., 2)
        The force.

    Examples
    --------
    >>> steered_force([0.0, 0.0], [50.0, 50.0], [100.0, 100.0], side="right")
    array([ 0.        , -0.02828347])
    """
    code, gate_cos = _codes(side, gate_angle)
    return np.asarray(
        _steered_gu(
            np.asarray(q, dtype=np.float64),
            np.asarray(q_o, dtype=np.float64),
            np.asarray(target, dtype=np.float64),
            np.asarray(radius, dtype=np.float64),
            float(k_r),
            float(safety_distance),
            float(epsilon),
            float(influence_radius),
            code,
            gate_cos,
        )
    )
