"""The scalar laws as NumPy (generalized) ufuncs over ``(..., 2)``, built on first use.

Each ufunc here calls one compiled scalar law of :mod:`apfnav.physics.scalar` (no second copy
of the physics), broadcast by NumPy over one robot, a team, a batch of scenarios or a grid for
a field plot. The public functions of :mod:`apfnav.physics.laws` check their arguments and
call these.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

# the cache stamp and the compile notice, in place before anything here compiles
from apfnav.physics import _cache, _notice  # noqa: F401
from apfnav.physics.scalar import (
    _attraction_xy,
    _follower_attraction_xy,
    _obstacle_force_xy,
    _perpendicular_xy,
    _repulsion_magnitude,
    _unit_xy,
)

__all__ = ["warm"]


class _Deferred:
    """A NumPy ufunc built on its first call: compiled, or loaded from Numba's cache.

    Building the seven ufuncs below costs a third of a second even from a warm cache, and a
    simulation never calls them: they are built when a function of this module first needs
    them (``warm()`` builds them all, for ``apfnav warmup``).
    """

    def __init__(self, func: Any, build: Any) -> None:
        self._func = func
        self._build = build
        self._ufunc: Any = None

    def __call__(self, *args: Any) -> Any:
        ufunc = self._ufunc
        if ufunc is None:
            self.build()
            ufunc = self._ufunc
        return ufunc(*args)

    def build(self) -> None:
        """Build the ufunc now, if it is not built yet."""
        if self._ufunc is None:
            _cache.ready_to_compile()  # its wrapper is compiled even when its kernel is loaded
            self._ufunc = self._build()


_DEFERRED: list[_Deferred] = []


def _gufunc(signatures: list[str], layout: str) -> Any:
    """``numba.guvectorize(signatures, layout)``, built on first use."""

    def wrap(func: Any) -> _Deferred:
        deferred = _Deferred(
            func, lambda: numba.guvectorize(signatures, layout, cache=True, nopython=True)(func)
        )
        _DEFERRED.append(deferred)
        return deferred

    return wrap


def _ufunc(signatures: list[str]) -> Any:
    """``numba.vectorize(signatures)``, built on first use."""

    def wrap(func: Any) -> _Deferred:
        deferred = _Deferred(func, lambda: numba.vectorize(signatures, cache=True)(func))
        _DEFERRED.append(deferred)
        return deferred

    return wrap


def warm() -> int:
    """Build every ufunc of this module now (compiled, or loaded from the cache).

    Returns
    -------
    int
        How many ufuncs there are.
    """
    for deferred in _DEFERRED:
        deferred.build()
    return len(_DEFERRED)


@_gufunc(["void(float64[:], float64, float64[:])"], "(n),()->(n)")
def _unit_gu(v: NDArray[np.float64], _dummy: float, out: NDArray[np.float64]) -> None:
    out[0], out[1] = _unit_xy(v[0], v[1])


@_gufunc(["void(float64[:], int64, float64[:])"], "(n),()->(n)")
def _perpendicular_gu(d_o: NDArray[np.float64], side: int, out: NDArray[np.float64]) -> None:
    out[0], out[1] = _perpendicular_xy(d_o[0], d_o[1], side)


@_gufunc(
    ["void(float64[:], float64[:], float64, float64[:])"],
    "(n),(n),()->(n)",
)
def _attraction_gu(
    q: NDArray[np.float64], target: NDArray[np.float64], k_a: float, out: NDArray[np.float64]
) -> None:
    out[0], out[1] = _attraction_xy(target[0] - q[0], target[1] - q[1], k_a)


@_gufunc(
    ["void(float64[:], float64[:], float64, float64, float64[:])"],
    "(n),(n),(),()->(n)",
)
def _follower_attraction_gu(
    q: NDArray[np.float64],
    leader: NDArray[np.float64],
    k_a: float,
    min_distance: float,
    out: NDArray[np.float64],
) -> None:
    out[0], out[1] = _follower_attraction_xy(leader[0] - q[0], leader[1] - q[1], k_a, min_distance)


@_gufunc(
    [
        "void(float64[:], float64[:], float64, float64, float64, float64, float64, int64,"
        " float64[:])"
    ],
    "(n),(n),(),(),(),(),(),()->(n)",
)
def _obstacle_force_gu(
    q: NDArray[np.float64],
    q_o: NDArray[np.float64],
    radius: float,
    k_r: float,
    safety_distance: float,
    epsilon: float,
    influence_radius: float,
    side: int,
    out: NDArray[np.float64],
) -> None:
    out[0], out[1] = _obstacle_force_xy(
        q[0] - q_o[0],
        q[1] - q_o[1],
        radius,
        k_r,
        safety_distance,
        epsilon,
        influence_radius,
        side,
    )


@_ufunc(["float64(float64, float64, float64, float64, float64)"])
def _repulsion_magnitude_uf(
    d: float, k_r: float, safety_distance: float, epsilon: float, influence_radius: float
) -> float:
    m: float = _repulsion_magnitude(d, k_r, safety_distance, epsilon, influence_radius)
    return m
