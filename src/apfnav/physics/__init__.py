"""The compiled physics: the world as named tables (:mod:`apfnav.physics.structs`), the force
laws, the time loop, the spatial index and the compiled measures (clearance, violations,
stalls), with Numba's cache handling; beyond the paper, the planar geometry, polygon and moving
obstacles, unicycle kinematics and formation offsets. Imports NumPy and Numba only.

Importing any module of this subpackage first runs this file, which puts apfnav's cache
stamp in place (:mod:`apfnav.physics._cache`) and the compile notice
(:mod:`apfnav.physics._notice`) before anything is compiled or loaded from the cache.
"""

from apfnav.physics import _cache, _notice

__all__ = ["_cache", "_notice"]
