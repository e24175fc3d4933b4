"""The force laws of the paper, eqs (1)-(13), as compiled scalar functions: written once.

Every law exists exactly once, here, as a scalar function compiled with Numba (the ``_*_xy``
functions). The compiled loops (:mod:`apfnav.physics.kernel`, the measures, the baselines,
the shapes) inline them; :mod:`apfnav.physics.ufuncs` broadcasts the very same functions over
arrays for the public API of :mod:`apfnav.physics.laws`, which re-exports every name here.
The conventions and the valid domain are those of :mod:`apfnav.physics.laws`.

The laws are written once for both precisions: :func:`_lit` gives a literal in the floating
type of its argument, :func:`_tiny` the smallest normal number of that type.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numba.extending
import numpy as np
from numpy.typing import NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401

_jit = numba.njit(cache=True, inline="always", nogil=True)

#: Smallest normal float64. Dividing by ``max(norm, _TINY)`` instead of branching keeps the
#: laws branch-free (so the compiler may vectorise them and never evaluates ``0 / 0``), and is
#: bit-identical to dividing by the norm whenever the norm is a normal number.
_TINY = 2.2250738585072014e-308
#: Smallest normal float32, the same role in single precision.
_TINY32 = 1.1754943508222875e-38


def _lit(value: float, like: float | NDArray[Any]) -> float:
    """``value`` in the floating type of ``like`` (compiled: float32 stays float32).

    The laws are written once for both precisions: a bare literal such as ``0.0`` is a
    float64 in compiled code and would silently promote a float32 computation to float64.
    ``like`` may also be an array (its element type counts). In plain Python (the laws'
    ``.py_func``) this is the identity.
    """
    return value


def _tiny(like: float) -> float:
    """Smallest normal number of the floating type of ``like``."""
    return _TINY


@numba.extending.overload(_lit, inline="always")
def _lit_overload(value: Any, like: Any) -> Any:
    # The implementations carry the same annotations as the typing signature (numba checks).
    kind = like.dtype if isinstance(like, numba.types.Array) else like
    if isinstance(kind, numba.types.Float) and kind.bitwidth == 32:

        def lit32(value: Any, like: Any) -> Any:
            return np.float32(value)

        return lit32

    def lit64(value: Any, like: Any) -> Any:
        return np.float64(value)

    return lit64


@numba.extending.overload(_tiny, inline="always")
def _tiny_overload(like: Any) -> Any:
    if isinstance(like, numba.types.Float) and like.bitwidth == 32:

        def tiny32(like: Any) -> Any:
            return np.float32(_TINY32)

        return tiny32

    def tiny64(like: Any) -> Any:
        return _TINY

    return tiny64


# --------------------------------------------------------------------------------------------
# Scalar laws (the single source of the physics)
# --------------------------------------------------------------------------------------------
@_jit
def _unit_xy(vx: float, vy: float) -> tuple[float, float]:
    n = max(math.sqrt(vx * vx + vy * vy), _tiny(vx))
    return vx / n, vy / n


@_jit
def _attraction_xy(dx: float, dy: float, k_a: float) -> tuple[float, float]:
    # eqs (1), (4): F_a1 = k_a1 * unit(q_g - q_l), with (dx, dy) = q_g - q_l
    ux, uy = _unit_xy(dx, dy)
    return k_a * ux, k_a * uy


@_jit
def _follower_attraction_xy(
    dx: float, dy: float, k_a: float, min_distance: float
) -> tuple[float, float]:
    # eqs (2), (3), (5): F_a2 = k_a2 * unit(q_l - q_f) if l >= l_s else 0
    dist = math.sqrt(dx * dx + dy * dy)
    gain = k_a if dist >= min_distance else _lit(0.0, k_a)
    n = max(dist, _tiny(dx))
    return gain * (dx / n), gain * (dy / n)


@_jit
def _repulsion_per_distance(
    d: float,
    c: float,
    k_r: float,
    safety_distance: float,
    epsilon: float,
    influence_radius: float,
) -> float:
    # eq (7) magnitude over c: k_r / ((d - d_s + eps)^2 * c), the gap clamped at 0 inside d_s,
    # zero beyond the influence radius. Selects, not branches, so that the compiled obstacle
    # loop vectorises; one division where normalising the direction and the magnitude apart
    # takes three: the shared divide/square-root unit bounds the loop (1.6x the throughput).
    zero = _lit(0.0, d)
    gap = d - safety_distance
    gap = zero if gap < zero else gap
    s = gap + epsilon
    m = k_r / (s * s * c)
    return zero if d > influence_radius else m


@_jit
def _repulsion_magnitude(
    d: float, k_r: float, safety_distance: float, epsilon: float, influence_radius: float
) -> float:
    # eq (7) magnitude k_r / (d - d_s + eps)^2 (the law above with c = 1, exactly)
    m: float = _repulsion_per_distance(
        d, _lit(1.0, d), k_r, safety_distance, epsilon, influence_radius
    )
    return m


@_jit
def _perpendicular_xy(ux: float, uy: float, side: int) -> tuple[float, float]:
    # eq (10): right d_p = (-d_o.y, d_o.x); left d_p = (d_o.y, -d_o.x); classic: 0. Not in the
    # time loop (the paper's law there is _obstacle_turn_force_xy, d_p fused into it): the
    # ufunc of apfnav.laws.perpendicular_direction and the tangential baseline call it.
    s = _lit(side, ux)
    return -s * uy, s * ux


@_jit
def _obstacle_turn_force_xy(
    rx: float,
    ry: float,
    radius: float,
    k_r: float,
    safety_distance: float,
    epsilon: float,
    influence_radius: float,
    turn: float,
) -> tuple[float, float]:
    # eqs (6), (7), (10), (11): F_r + turn * F_p for the vector (rx, ry) = q_r - q_o, where
    # turn is +1 (right), -1 (left), 0 (classic) or, beyond the paper, any weight between.
    # F_r + F_p = |F_r| * (d_o + d_p) with d_o = (rx, ry) / c, so one gain g = |F_r| / c
    # multiplies (rx, ry) + d_p(rx, ry). At c == 0 the direction is unit(0) = 0: no force.
    c = math.sqrt(rx * rx + ry * ry)
    zero = _lit(0.0, c)
    inside = c > zero
    g = _repulsion_per_distance(
        c - radius, c if inside else _lit(1.0, c), k_r, safety_distance, epsilon, influence_radius
    )
    g = g if inside else zero
    px = -turn * ry
    py = turn * rx
    return g * (rx + px), g * (ry + py)


@_jit
def _obstacle_force_xy(
    rx: float,
    ry: float,
    radius: float,
    k_r: float,
    safety_distance: float,
    epsilon: float,
    influence_radius: float,
    side: int,
) -> tuple[float, float]:
    # the paper's law: the perpendicular side is fixed (eq 10, the turn of a side code)
    fx, fy = _obstacle_turn_force_xy(
        rx, ry, radius, k_r, safety_distance, epsilon, influence_radius, _lit(side, rx)
    )
    return fx, fy
