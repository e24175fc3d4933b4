"""The force laws of the paper, eqs (1)–(13), written once.

Every law exists exactly once, as a scalar function compiled with Numba (the ``_*_xy``
functions of :mod:`apfnav.physics.scalar`). The compiled simulation loops (the obstacle sum of
:mod:`apfnav.physics.force` that :mod:`apfnav.physics.kernel` runs, and the scenario lanes of
:mod:`apfnav.physics.lanes`) call those scalar functions directly, and the public functions of
this module expose the very same scalar code as NumPy generalized ufuncs over arrays shaped
``(..., 2)``: one robot, a team, a batch of scenarios or a grid for a field plot. There is no
second copy of the physics.

Conventions (see the interpretation of the paper, section 1):

* ``unit(0) = 0``: no law ever returns NaN.
* ``d`` is the distance from the robot to the obstacle's *boundary* (centre distance minus
  ``radius``); ``d_s`` is the safety distance; ``eps`` keeps eq (7) finite.
* Inside the safety distance (``d - d_s <= 0``) the gap is clamped at 0, so the push is the
  largest the law gives, ``k_r / eps**2``.
* Beyond a finite ``influence_radius`` (``d > influence_radius``) an obstacle exerts no force;
  at exactly ``d == influence_radius`` it still acts.
* ``side`` is ``+1`` for *right*, ``-1`` for *left* and ``0`` for the classic APF (no
  perpendicular force).

Valid domain of the public functions (outside it they raise ``ValueError`` or ``TypeError``
naming the argument): every coordinate finite; every vector they normalise (``v`` of
:func:`unit`, ``target - q``, ``q - q_o``) zero or with its largest component between
:data:`VECTOR_MIN` and :data:`VECTOR_MAX` in magnitude; gains, ``min_distance``,
``safety_distance``, ``radius`` and ``epsilon`` finite and ``>= 0`` (``epsilon = 0`` is the
law without its guard: infinite at the boundary); ``influence_radius > 0``, ``inf`` allowed.

The laws themselves are compiled scalar functions in :mod:`apfnav.physics.scalar`, broadcast
as ufuncs by :mod:`apfnav.physics.ufuncs`; this module is their public, checked NumPy API and
re-exports the compiled names the kernels import from here.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401
from apfnav.physics.codes import SIDE_CODES as SIDE_CODES
from apfnav.physics.domain import VECTOR_MAX as VECTOR_MAX
from apfnav.physics.domain import VECTOR_MIN as VECTOR_MIN
from apfnav.physics.domain import _normalisable as _normalisable
from apfnav.physics.domain import _param as _param
from apfnav.physics.domain import _radius as _radius
from apfnav.physics.domain import _vec as _vec

# The compiled scalar laws and the ufuncs, re-exported: the kernels, the measures and the
# shapes import them from this module (``from apfnav.physics.laws import _lit, ...``).
from apfnav.physics.scalar import _TINY as _TINY
from apfnav.physics.scalar import _TINY32 as _TINY32
from apfnav.physics.scalar import _attraction_xy as _attraction_xy
from apfnav.physics.scalar import _follower_attraction_xy as _follower_attraction_xy
from apfnav.physics.scalar import _jit as _jit
from apfnav.physics.scalar import _lit as _lit
from apfnav.physics.scalar import _lit_overload as _lit_overload
from apfnav.physics.scalar import _obstacle_force_xy as _obstacle_force_xy
from apfnav.physics.scalar import _obstacle_turn_force_xy as _obstacle_turn_force_xy
from apfnav.physics.scalar import _perpendicular_xy as _perpendicular_xy
from apfnav.physics.scalar import _repulsion_magnitude as _repulsion_magnitude
from apfnav.physics.scalar import _repulsion_per_distance as _repulsion_per_distance
from apfnav.physics.scalar import _tiny as _tiny
from apfnav.physics.scalar import _tiny_overload as _tiny_overload
from apfnav.physics.scalar import _unit_xy as _unit_xy
from apfnav.physics.ufuncs import _DEFERRED as _DEFERRED
from apfnav.physics.ufuncs import _attraction_gu as _attraction_gu
from apfnav.physics.ufuncs import _Deferred as _Deferred
from apfnav.physics.ufuncs import _follower_attraction_gu as _follower_attraction_gu
from apfnav.physics.ufuncs import _gufunc as _gufunc
from apfnav.physics.ufuncs import _obstacle_force_gu as _obstacle_force_gu
from apfnav.physics.ufuncs import _perpendicular_gu as _perpendicular_gu
from apfnav.physics.ufuncs import _repulsion_magnitude_uf as _repulsion_magnitude_uf
from apfnav.physics.ufuncs import _ufunc as _ufunc
from apfnav.physics.ufuncs import _unit_gu as _unit_gu
from apfnav.physics.ufuncs import warm as warm

__all__ = [
    "SIDE_CODES",
    "attraction",
    "attraction_potential",
    "follower_attraction",
    "obstacle_force",
    "perpendicular",
    "perpendicular_direction",
    "repulsion",
    "repulsion_magnitude",
    "repulsion_potential",
    "side_code",
    "unit",
    "warm",
]


def side_code(side: str | None) -> int:
    """Return the integer code of a perpendicular side.

    Parameters
    ----------
    side : {"right", "left", None, "classic"}
        ``"right"`` turns a robot heading at an obstacle to its own right (eq 10, first case),
        ``"left"`` to its left; ``None`` or ``"classic"`` means no perpendicular force.

    Returns
    -------
    int
        ``+1`` for right, ``-1`` for left, ``0`` for none.

    Examples
    --------
    >>> side_code("right"), side_code("left"), side_code(None)
    (1, -1, 0)
    """
    try:
        return SIDE_CODES[side]
    except KeyError:
        raise ValueError(f"side must be 'right', 'left' or None, not {side!r}") from None


def unit(v: ArrayLike) -> NDArray[np.float64]:
    """Unit vector ``v / |v|`` along the last axis, with ``unit(0) = 0``.

    Parameters
    ----------
    v : array_like, shape (..., 2)
        Vectors.

    Returns
    -------
    ndarray, shape (..., 2)
        The unit vectors; a zero vector maps to the zero vector (never NaN).

    Examples
    --------
    >>> unit([3.0, 4.0])
    array([0.6, 0.8])
    >>> unit([0.0, 0.0])
    array([0., 0.])
    """
    arr = _vec(v, "v")
    _normalisable(arr, "v")
    return np.asarray(_unit_gu(arr, 0.0))


def attraction(q: ArrayLike, target: ArrayLike, *, k_a: float = 1.0) -> NDArray[np.float64]:
    """Leader attraction, eqs (1) and (4): ``F_a1 = k_a1 * unit(q_g - q_l)``.

    Parameters
    ----------
    q : array_like, shape (..., 2)
        Robot positions ``q_l``.
    target : array_like, shape (..., 2)
        Goal ``q_g`` (broadcast against ``q``).
    k_a : float, optional
        Attractive gain ``k_a1`` (force units). Default 1.

    Returns
    -------
    ndarray, shape (..., 2)
        The force. Its magnitude is ``k_a`` everywhere except at the goal itself, where it
        is zero (``unit(0) = 0``).

    Examples
    --------
    >>> attraction([0.0, 0.0], [100.0, 100.0], k_a=1.0)
    array([0.70710678, 0.70710678])
    >>> attraction([5.0, 5.0], [5.0, 5.0])
    array([0., 0.])
    """
    q_, t_ = _vec(q, "q"), _vec(target, "target")
    _normalisable(t_ - q_, "target - q")
    return np.asarray(_attraction_gu(q_, t_, _param(k_a, "k_a")))


def follower_attraction(
    q: ArrayLike, leader: ArrayLike, *, k_a: float = 1.0, min_distance: float = 0.0
) -> NDArray[np.float64]:
    """Follower attraction, eqs (2), (3) and (5).

    ``F_a2 = k_a2 * unit(q_l - q_f)`` if ``l = |q_l - q_f| >= l_s``, else ``0``.

    Parameters
    ----------
    q : array_like, shape (..., 2)
        Follower positions ``q_f``.
    leader : array_like, shape (..., 2)
        Position of the robot followed, ``q_l``.
    k_a : float, optional
        Attractive gain ``k_a2``. Default 1.
    min_distance : float, optional
        ``l_s``: below it the attraction is off; at exactly ``l == l_s`` it is on. Default 0.

    Returns
    -------
    ndarray, shape (..., 2)
        The force.

    Examples
    --------
    >>> follower_attraction([0.0, 0.0], [2.0, 0.0], k_a=1.0, min_distance=2.0)
    array([1., 0.])
    >>> follower_attraction([0.0, 0.0], [1.999, 0.0], k_a=1.0, min_distance=2.0)
    array([0., 0.])
    """
    q_, l_ = _vec(q, "q"), _vec(leader, "leader")
    _normalisable(l_ - q_, "leader - q")
    return np.asarray(
        _follower_attraction_gu(q_, l_, _param(k_a, "k_a"), _param(min_distance, "min_distance"))
    )


def obstacle_force(
    q: ArrayLike,
    q_o: ArrayLike,
    *,
    k_r: float = 100.0,
    side: str | None = None,
    radius: ArrayLike = 0.0,
    safety_distance: float = 0.0,
    epsilon: float = 1e-3,
    influence_radius: float = math.inf,
) -> NDArray[np.float64]:
    """Force of one obstacle on a robot: ``F_r`` (eq 7) plus ``F_p`` (eq 11) for a side.

    This is the summand of eqs (8), (9), (12) and (13).

    Parameters
    ----------
    q : array_like, shape (..., 2)
        Robot positions ``q_r``.
    q_o : array_like, shape (..., 2)
        Obstacle centres ``q_o`` (broadcast against ``q``).
    k_r : float, optional
        Repulsive gain. Default 100.
    side : {"right", "left", None}, optional
        Perpendicular side of eq (10); ``None`` (default) is the classic APF.
    radius : array_like, optional
        Obstacle radius; ``d = |q_r - q_o| - radius``. Default 0 (point obstacles).
    safety_distance : float, optional
        ``d_s``. Inside it (``d <= d_s``) the gap is clamped at 0. Default 0.
    epsilon : float, optional
        ``eps`` of eq (7). Default 1e-3.
    influence_radius : float, optional
        Beyond it (``d > influence_radius``) the force is zero. Default: infinite.

    Returns
    -------
    ndarray, shape (..., 2)
        ``F_r + F_p``. At ``q == q_o`` the direction is ``unit(0) = 0``: the force is zero.

    Examples
    --------
    Robot at the origin, obstacle at (50, 50), turning right (south-east):

    >>> obstacle_force([0.0, 0.0], [50.0, 50.0], k_r=100.0, side="right")
    array([ 0.        , -0.02828347])
    """
    q_, o_ = _vec(q, "q"), _vec(q_o, "q_o")
    _normalisable(q_ - o_, "q - q_o")
    return np.asarray(
        _obstacle_force_gu(
            q_,
            o_,
            _radius(radius),
            _param(k_r, "k_r"),
            _param(safety_distance, "safety_distance"),
            _param(epsilon, "epsilon"),
            _param(influence_radius, "influence_radius", positive=True, inf=True),
            side_code(side),
        )
    )


def repulsion(
    q: ArrayLike,
    q_o: ArrayLike,
    *,
    k_r: float = 100.0,
    radius: ArrayLike = 0.0,
    safety_distance: float = 0.0,
    epsilon: float = 1e-3,
    influence_radius: float = math.inf,
) -> NDArray[np.float64]:
    """Repulsion, eqs (6) and (7): ``F_r = k_r / (d - d_s + eps)^2 * unit(q_r - q_o)``.

    Parameters
    ----------
    q, q_o, k_r, radius, safety_distance, epsilon, influence_radius
        As in :func:`obstacle_force`.

    Returns
    -------
    ndarray, shape (..., 2)
        The force, pointing from the obstacle to the robot. Inside the safety distance its
        magnitude is ``k_r / eps**2``; beyond a finite influence radius it is zero.

    Examples
    --------
    >>> repulsion([3.0, 4.0], [0.0, 0.0], k_r=100.0, epsilon=0.0)
    array([2.4, 3.2])
    >>> repulsion([1.0, 0.0], [0.0, 0.0], k_r=1.0, safety_distance=2.0, epsilon=0.5)
    array([4., 0.])
    """
    return obstacle_force(
        q,
        q_o,
        k_r=k_r,
        side=None,
        radius=radius,
        safety_distance=safety_distance,
        epsilon=epsilon,
        influence_radius=influence_radius,
    )


def perpendicular_direction(d_o: ArrayLike, *, side: str = "right") -> NDArray[np.float64]:
    """Perpendicular direction of eq (10).

    Right: ``d_p = (-d_o.y, d_o.x)``; left: ``d_p = (d_o.y, -d_o.x)``.

    Parameters
    ----------
    d_o : array_like, shape (..., 2)
        Obstacle directions (eq 6).
    side : {"right", "left"}
        Which side to turn to.

    Returns
    -------
    ndarray, shape (..., 2)
        ``d_o`` rotated by +90° (right) or -90° (left).

    Examples
    --------
    >>> perpendicular_direction([1.0, 0.0], side="right") + 0.0
    array([0., 1.])
    >>> perpendicular_direction([1.0, 0.0], side="left")
    array([ 0., -1.])
    """
    s = side_code(side)
    if s == 0:
        raise ValueError("side must be 'right' or 'left'")
    return np.asarray(_perpendicular_gu(_vec(d_o, "d_o"), s))


def perpendicular(
    q: ArrayLike,
    q_o: ArrayLike,
    *,
    side: str = "right",
    k_r: float = 100.0,
    radius: ArrayLike = 0.0,
    safety_distance: float = 0.0,
    epsilon: float = 1e-3,
    influence_radius: float = math.inf,
) -> NDArray[np.float64]:
    """Perpendicular force, eq (11): ``F_p = k_r / (d - d_s + eps)^2 * d_p``.

    It has the magnitude of ``F_r`` (eq 7) and the direction of eq (10). Computed as
    ``obstacle_force(side) - repulsion`` so that it is the same law the simulation uses.

    Parameters
    ----------
    q, q_o, k_r, radius, safety_distance, epsilon, influence_radius
        As in :func:`obstacle_force`.
    side : {"right", "left"}
        Which side to turn to.

    Returns
    -------
    ndarray, shape (..., 2)
        The force.

    Examples
    --------
    >>> perpendicular([3.0, 4.0], [0.0, 0.0], k_r=100.0, epsilon=0.0, side="right")
    array([-3.2,  2.4])
    """
    if side_code(side) == 0:
        raise ValueError("side must be 'right' or 'left'")
    both = obstacle_force(
        q,
        q_o,
        k_r=k_r,
        side=side,
        radius=radius,
        safety_distance=safety_distance,
        epsilon=epsilon,
        influence_radius=influence_radius,
    )
    radial = repulsion(
        q,
        q_o,
        k_r=k_r,
        radius=radius,
        safety_distance=safety_distance,
        epsilon=epsilon,
        influence_radius=influence_radius,
    )
    return np.asarray(both - radial)


def attraction_potential(
    q: ArrayLike, target: ArrayLike, *, k_a: float = 1.0
) -> NDArray[np.float64]:
    """Potential of the attraction: ``U_a = k_a * |q_g - q|``, so ``F_a = -grad U_a``.

    Parameters
    ----------
    q, target : array_like, shape (..., 2)
        Robot positions and goal.
    k_a : float, optional
        Attractive gain.

    Returns
    -------
    ndarray, shape (...)
        The potential (energy units).

    Examples
    --------
    >>> float(attraction_potential([0.0, 0.0], [3.0, 4.0], k_a=2.0))
    10.0
    """
    diff = _vec(target, "target") - _vec(q, "q")
    return np.asarray(_param(k_a, "k_a") * np.hypot(diff[..., 0], diff[..., 1]))


def repulsion_potential(
    q: ArrayLike,
    q_o: ArrayLike,
    *,
    k_r: float = 100.0,
    radius: ArrayLike = 0.0,
    safety_distance: float = 0.0,
    epsilon: float = 1e-3,
) -> NDArray[np.float64]:
    """Potential of the repulsion outside the safety distance: ``U_r = k_r / (d - d_s + eps)``.

    ``F_r = -grad U_r`` wherever ``d > d_s`` (no influence cutoff; the cutoff makes the
    potential discontinuous).

    Parameters
    ----------
    q, q_o, k_r, radius, safety_distance, epsilon
        As in :func:`obstacle_force`.

    Returns
    -------
    ndarray, shape (...)
        The potential.

    Examples
    --------
    >>> float(repulsion_potential([3.0, 4.0], [0.0, 0.0], k_r=100.0, epsilon=0.0))
    20.0
    """
    diff = _vec(q, "q") - _vec(q_o, "q_o")
    d = np.hypot(diff[..., 0], diff[..., 1]) - _radius(radius)
    k_r, d_s = _param(k_r, "k_r"), _param(safety_distance, "safety_distance")
    return np.asarray(k_r / (d - d_s + _param(epsilon, "epsilon")))


def repulsion_magnitude(
    d: ArrayLike,
    *,
    k_r: float = 100.0,
    safety_distance: float = 0.0,
    epsilon: float = 1e-3,
    influence_radius: float = math.inf,
) -> NDArray[np.float64]:
    """Magnitude of eq (7) as a function of the boundary distance ``d``.

    Parameters
    ----------
    d : array_like
        Distances to the obstacle's boundary.
    k_r, safety_distance, epsilon, influence_radius
        As in :func:`obstacle_force`.

    Returns
    -------
    ndarray
        ``k_r / (max(d - d_s, 0) + eps)^2``, or 0 where ``d > influence_radius``.

    Examples
    --------
    >>> repulsion_magnitude([0.0, 1.0, 3.0], k_r=1.0, epsilon=1.0, influence_radius=2.0)
    array([1.  , 0.25, 0.  ])
    """
    return np.asarray(
        _repulsion_magnitude_uf(
            np.asarray(d, dtype=np.float64),
            _param(k_r, "k_r"),
            _param(safety_distance, "safety_distance"),
            _param(epsilon, "epsilon"),
            _param(influence_radius, "influence_radius", positive=True, inf=True),
        )
    )
