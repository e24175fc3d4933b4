"""The compiled physics: the world as named tables (:mod:`apfnav.physics.structs`), the force
laws, the time loop, the spatial index and the compiled measures (clearance, violations,
stalls), with Numba's cache handling; beyond the paper, the planar geometry, polygon and moving
obstacles, unicycle kinematics and formation offsets. Imports NumPy and Numba only.

Importing this package loads nothing: :mod:`apfnav.physics.schema` (the metric columns and
the stall defaults) is plain Python and is read by the scenario model without the compiler.
Every module here that compiles code imports :mod:`apfnav.physics._cache` (apfnav's cache
stamp) and :mod:`apfnav.physics._notice` (the compile notice) before its first compiled
function, so neither is ever missing when something is compiled or loaded from the cache
(``tests/test_startup.py`` checks each such module in a fresh interpreter).
"""

__all__: list[str] = []
