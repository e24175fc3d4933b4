"""Force laws of the literature's APF baselines, written once (not the paper's method).

The benchmark (``apfnav bench``) compares the paper's perpendicular force with the usual
fixes found in textbooks, tutorials and peer code. Each is a scalar function compiled with
Numba (the ``_*_xy`` functions, for the compiled loops) and a NumPy generalized ufunc over
arrays shaped ``(..., 2)`` built on that very function, as in :mod:`apfnav.physics.laws`:

* :func:`tangential`: a tangential (circumferential, "vortex") field, always on within the
  influence radius and always turning the same way, with its own gain (De Luca & Oriolo,
  "Local incremental planning for nonholonomic mobile robots", ICRA 1994; the usual
  "rotational" fix of APF tutorials).
* :func:`firas`: Khatib's FIRAS repulsion, ``η (1/ρ − 1/ρ0) / ρ² · ∇ρ`` within ``ρ0``
  (O. Khatib, "Real-time obstacle avoidance for manipulators and mobile robots", IJRR 5(1),
  1986, eq 19), with :func:`conic_quadratic_attraction`, the textbook attraction (Choset et
  al., "Principles of Robot Motion", MIT Press 2005, section 4.1): quadratic near the goal,
  conic beyond.
* :func:`random_direction`: the seeded random steps of a random escape (Barraquand &
  Latombe, "Robot motion planning: a distributed representation approach", IJRR 10(6),
  1991: on a local minimum, random walks), a pure function of a seed and a step counter.

Conventions as in :mod:`apfnav.physics.laws`: ``d`` is the distance to the obstacle's
boundary, the gap ``d − d_s`` is clamped at 0 inside the safety distance, ``unit(0) = 0``;
``side`` is ``+1`` right, ``−1`` left.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401
from apfnav.physics.laws import _lit, _perpendicular_xy, _tiny, _unit_xy, side_code
from apfnav.physics.ufuncs import _gufunc

__all__ = ["conic_quadratic_attraction", "firas", "random_direction", "tangential"]

_jit = numba.njit(cache=True, inline="always", nogil=True)
_MASK32 = 0xFFFFFFFF


# --------------------------------------------------------------------------------------------
# Scalar laws
# --------------------------------------------------------------------------------------------
@_jit
def _tangential_xy(
    rx: float,
    ry: float,
    radius: float,
    k_t: float,
    safety_distance: float,
    influence_radius: float,
    side: int,
) -> tuple[float, float]:
    # k_t (1 - gap / rho0) t, t = d_p(unit(q - q_o)), for d <= rho0; zero beyond
    c = math.sqrt(rx * rx + ry * ry)
    zero = _lit(0.0, c)
    one = _lit(1.0, c)
    ux, uy = _unit_xy(rx, ry)
    tx, ty = _perpendicular_xy(ux, uy, side)
    d = c - radius
    gap = d - safety_distance
    gap = zero if gap < zero else gap
    fade = one - gap / influence_radius  # 1 when the radius is infinite
    m = zero if d > influence_radius else k_t * fade
    return m * tx, m * ty


@_jit
def _firas_xy(
    rx: float,
    ry: float,
    radius: float,
    eta: float,
    safety_distance: float,
    epsilon: float,
    influence_radius: float,
) -> tuple[float, float]:
    # Khatib (1986): eta (1/rho - 1/rho0) / rho^2 * grad rho, rho = max(d - d_s, 0) + eps
    c = math.sqrt(rx * rx + ry * ry)
    zero = _lit(0.0, c)
    one = _lit(1.0, c)
    ux, uy = _unit_xy(rx, ry)
    d = c - radius
    gap = d - safety_distance
    gap = zero if gap < zero else gap
    rho = gap + epsilon
    m = eta * (one / rho - one / influence_radius) / (rho * rho)
    m = zero if d > influence_radius else m
    return m * ux, m * uy


@_jit
def _conic_quadratic_xy(dx: float, dy: float, k_a: float, d_star: float) -> tuple[float, float]:
    # -grad of the conic/quadratic potential: k_a (q_g - q) / max(|q_g - q|, d*)
    n = math.sqrt(dx * dx + dy * dy)
    s = d_star if n < d_star else n
    s = max(s, _tiny(dx))
    return k_a * (dx / s), k_a * (dy / s)


@_jit
def _mix32(x: int) -> int:
    # a 32-bit integer hash (xor-shift-multiply); every product stays below 2**63
    x = x & _MASK32
    x = x ^ (x >> 16)
    x = (x * 0x45D9F3B) & _MASK32
    x = x ^ (x >> 16)
    x = (x * 0x45D9F3B) & _MASK32
    return x ^ (x >> 16)


@_jit
def _random_unit_xy(seed: int, k: int) -> tuple[float, float]:
    # a unit vector at a uniform angle, a pure function of (seed, k)
    x = _mix32(_mix32(seed) ^ _mix32(k * 0x9E37 + 0x7F4A))
    angle = 2.0 * math.pi * (x / 4294967296.0)
    return math.cos(angle), math.sin(angle)


# --------------------------------------------------------------------------------------------
# Generalized ufuncs and the public functions
# --------------------------------------------------------------------------------------------
@_gufunc(
    ["void(float64[:], float64[:], float64, float64, float64, float64, int64, float64[:])"],
    "(n),(n),(),(),(),(),()->(n)",
)
def _tangential_gu(q, q_o, radius, k_t, d_s, infl, side, out):  # type: ignore[no-untyped-def]
    out[0], out[1] = _tangential_xy(q[0] - q_o[0], q[1] - q_o[1], radius, k_t, d_s, infl, side)


@_gufunc(
    ["void(float64[:], float64[:], float64, float64, float64, float64, float64, float64[:])"],
    "(n),(n),(),(),(),(),()->(n)",
)
def _firas_gu(q, q_o, radius, eta, d_s, eps, infl, out):  # type: ignore[no-untyped-def]
    out[0], out[1] = _firas_xy(q[0] - q_o[0], q[1] - q_o[1], radius, eta, d_s, eps, infl)


@_gufunc(
    ["void(float64[:], float64[:], float64, float64, float64[:])"],
    "(n),(n),(),()->(n)",
)
def _conic_quadratic_gu(q, goal, k_a, d_star, out):  # type: ignore[no-untyped-def]
    out[0], out[1] = _conic_quadratic_xy(goal[0] - q[0], goal[1] - q[1], k_a, d_star)


@_gufunc(["void(int64, int64, float64[:], float64[:])"], "(),(),(n)->(n)")
def _random_gu(seed, k, _dummy, out):  # type: ignore[no-untyped-def]
    out[0], out[1] = _random_unit_xy(seed, k)


def _vec(a: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 2:
        raise ValueError(f"expected an array shaped (..., 2), got shape {arr.shape}")
    return arr


def tangential(
    q: ArrayLike,
    q_o: ArrayLike,
    *,
    k_t: float,
    side: str = "right",
    radius: ArrayLike = 0.0,
    safety_distance: float = 0.0,
    influence_radius: float = math.inf,
) -> NDArray[np.float64]:
    """Tangential (vortex) field of one obstacle: ``k_t (1 − gap / ρ0) · d_p``.

    ``d_p`` is the paper's perpendicular direction (eq 10) of ``unit(q − q_o)``, so
    ``side="right"`` turns a robot heading at the obstacle to its right, like the paper's
    ``F_p``; unlike it, the magnitude is the field's own gain ``k_t``, fading linearly from
    ``k_t`` at the safety distance (gap 0) to 0 at the influence radius ``ρ0`` and zero
    beyond; it is always ``k_t`` with an infinite radius. A baseline from the literature
    (De Luca & Oriolo, 1994), not the paper's method.

    Parameters
    ----------
    q, q_o : array_like, shape (..., 2)
        Robot positions and obstacle centres.
    k_t : float
        The field's gain (force units).
    side : {"right", "left"}, optional
        The turning side. Default right.
    radius : array_like, optional
        Obstacle radius. Default 0.
    safety_distance : float, optional
        ``d_s``; the gap ``d − d_s`` is clamped at 0 inside it. Default 0.
    influence_radius : float, optional
        ``ρ0``: zero for ``d > ρ0``. Default infinite.

    Returns
    -------
    ndarray, shape (..., 2)
        The force; zero at ``q == q_o``.

    Examples
    --------
    >>> tangential([0.0, 0.0], [0.0, 2.0], k_t=1.0, influence_radius=4.0)
    array([0.5, 0. ])
    >>> tangential([0.0, 0.0], [0.0, 5.0], k_t=1.0, influence_radius=4.0)
    array([0., 0.])
    """
    return np.asarray(
        _tangential_gu(
            _vec(q),
            _vec(q_o),
            np.asarray(radius, dtype=np.float64),
            float(k_t),
            float(safety_distance),
            float(influence_radius),
            side_code(side),
        )
    )


def firas(
    q: ArrayLike,
    q_o: ArrayLike,
    *,
    eta: float,
    influence_radius: float,
    radius: ArrayLike = 0.0,
    safety_distance: float = 0.0,
    epsilon: float = 1e-3,
) -> NDArray[np.float64]:
    """Khatib's FIRAS repulsion: ``η (1/ρ − 1/ρ0) / ρ² · ∇ρ`` for ``d <= ρ0``, else 0.

    The force of the potential ``U = η/2 (1/ρ − 1/ρ0)²`` (Khatib 1986, eq 19; zero at and
    beyond ``ρ0``), with ``ρ = max(d − d_s, 0) + ε`` the gap to the obstacle's safety disc and
    ``∇ρ = unit(q − q_o)``. A baseline from the literature, not the paper's method.

    Parameters
    ----------
    q, q_o : array_like, shape (..., 2)
        Robot positions and obstacle centres.
    eta : float
        ``η``, the repulsive gain.
    influence_radius : float
        ``ρ0``, the distance of influence (infinite: ``1/ρ0 = 0``).
    radius : array_like, optional
        Obstacle radius. Default 0.
    safety_distance : float, optional
        ``d_s``. Default 0.
    epsilon : float, optional
        ``ε``, keeps the law finite at the safety distance. Default 1e-3.

    Returns
    -------
    ndarray, shape (..., 2)
        The force (pointing away from the obstacle).

    Examples
    --------
    >>> firas([0.0, 0.0], [-1.0, 0.0], eta=2.0, influence_radius=2.0, epsilon=0.0)
    array([1., 0.])
    >>> firas([0.0, 0.0], [-2.0, 0.0], eta=2.0, influence_radius=2.0, epsilon=0.0)
    array([0., 0.])
    """
    return np.asarray(
        _firas_gu(
            _vec(q),
            _vec(q_o),
            np.asarray(radius, dtype=np.float64),
            float(eta),
            float(safety_distance),
            float(epsilon),
            float(influence_radius),
        )
    )


def conic_quadratic_attraction(
    q: ArrayLike, goal: ArrayLike, *, k_a: float = 1.0, d_star: float = 1.0
) -> NDArray[np.float64]:
    """The textbook attraction: ``k_a (q_g − q) / max(|q_g − q|, d*)``.

    Quadratic within ``d*`` of the goal (potential ``k_a |q − q_g|² / (2 d*)``, a force
    that vanishes at the goal), conic beyond (constant magnitude ``k_a``, as the paper's
    eq 1); continuous at ``d*`` (Choset et al. 2005, section 4.1).

    Parameters
    ----------
    q, goal : array_like, shape (..., 2)
        Robot positions and the goal.
    k_a : float, optional
        The conic part's magnitude. Default 1.
    d_star : float, optional
        ``d*``, where quadratic turns conic. Default 1.

    Returns
    -------
    ndarray, shape (..., 2)
        The force.

    Examples
    --------
    >>> conic_quadratic_attraction([0.0, 0.0], [10.0, 0.0], k_a=2.0, d_star=4.0)
    array([2., 0.])
    >>> conic_quadratic_attraction([0.0, 0.0], [1.0, 0.0], k_a=2.0, d_star=4.0)
    array([0.5, 0. ])
    """
    return np.asarray(_conic_quadratic_gu(_vec(q), _vec(goal), float(k_a), float(d_star)))


def random_direction(seed: ArrayLike, k: ArrayLike) -> NDArray[np.float64]:
    """A unit vector at a uniform random angle, a pure function of ``(seed, k)``.

    The random escape's step ``k`` of a case seeded ``seed``: the same numbers on every
    machine, in the compiled loop and here, with no generator state to carry.

    Parameters
    ----------
    seed, k : array_like of int
        Case seed (32 bits) and step counter (non-negative), broadcast together.

    Returns
    -------
    ndarray, shape (..., 2)
        Unit vectors.

    Examples
    --------
    >>> v = random_direction(7, [0, 1, 2])
    >>> np.allclose(np.hypot(v[:, 0], v[:, 1]), 1.0), bool(np.all(v[0] != v[1]))
    (True, True)
    >>> bool(np.all(random_direction(7, 3) == random_direction(7, 3)))
    True
    """
    s = np.asarray(seed, dtype=np.int64)
    n = np.asarray(k, dtype=np.int64)
    if np.any(s < 0) or np.any(n < 0):
        raise ValueError("seed and k must be non-negative")
    shape = np.broadcast_shapes(s.shape, n.shape)
    return np.asarray(_random_gu(s, n, np.zeros((*shape, 2))))
