"""The valid domain of the public force laws, checked: one clear error naming the argument.

The public functions of :mod:`apfnav.physics.laws` (which re-exports every name here) check
their arguments with these before they call a compiled law: every coordinate finite; every
vector they normalise zero or with its largest component between :data:`VECTOR_MIN` and
:data:`VECTOR_MAX` in magnitude; every gain, distance and radius a finite number ``>= 0``.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["VECTOR_MAX", "VECTOR_MIN"]

#: Domain of the laws: a vector that is normalised (``v`` of :func:`unit`, a robot-target or
#: robot-obstacle difference) is zero or has its largest component within
#: ``[VECTOR_MIN, VECTOR_MAX]``; below it ``x**2 + y**2`` underflows (``unit`` would not be a
#: unit vector), above it overflows. Valid scenarios stay far inside (1e-12 to 1e12).
VECTOR_MIN = 1e-150
VECTOR_MAX = 1e150


def _vec(a: ArrayLike, name: str = "vector") -> NDArray[np.float64]:
    try:
        arr = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be an array of numbers shaped (..., 2)") from None
    if arr.ndim == 0 or arr.shape[-1] != 2:
        raise ValueError(f"{name}: expected an array shaped (..., 2), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite (no NaN or infinity)")
    return arr


def _normalisable(diff: NDArray[np.float64], name: str) -> None:
    size = np.max(np.abs(diff), axis=-1)
    bad = (size != 0.0) & ((size < VECTOR_MIN) | (size > VECTOR_MAX))
    if bad.any():
        raise ValueError(
            f"{name}: a nonzero vector must have a component of magnitude between"
            f" {VECTOR_MIN:g} and {VECTOR_MAX:g} (got {float(size[bad].flat[0]):.3g})"
        )


def _param(value: Any, name: str, *, positive: bool = False, inf: bool = False) -> float:
    # a scalar parameter of a law: a real number >= 0 (> 0 if positive), finite unless inf
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a number, not {type(value).__name__}")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not inf) or v < 0.0 or (positive and v == 0.0):
        bound = "> 0" if positive else ">= 0"
        raise ValueError(
            f"{name} must be {bound}{' (inf allowed)' if inf else ' and finite'}, not {v}"
        )
    return v


def _radius(radius: ArrayLike) -> NDArray[np.float64]:
    r = np.asarray(radius, dtype=np.float64)
    if not (np.isfinite(r).all() and (r >= 0.0).all()):
        raise ValueError("radius must be finite and >= 0")
    return r
