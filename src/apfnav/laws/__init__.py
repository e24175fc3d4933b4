"""The force laws of the paper over NumPy arrays, and the simulation's own total force.

The public tier of the laws: each law of :mod:`apfnav.physics.laws` (the paper's eqs (1)-(13),
compiled once and broadcast over arrays shaped ``(..., 2)``, their arguments checked) and
:func:`total_force` (:mod:`apfnav.engine.forces`: the time loop's composition of every law
for a scenario), imported on first use: ``from apfnav import laws`` loads nothing.

Examples
--------
>>> from apfnav import laws
>>> laws.attraction([0.0, 0.0], [3.0, 4.0], k_a=2.0).round(6).tolist()
[1.2, 1.6]
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from apfnav import _lazy

if TYPE_CHECKING:
    from apfnav.engine.forces import total_force as total_force
    from apfnav.physics.laws import SIDE_CODES as SIDE_CODES
    from apfnav.physics.laws import attraction as attraction
    from apfnav.physics.laws import attraction_potential as attraction_potential
    from apfnav.physics.laws import follower_attraction as follower_attraction
    from apfnav.physics.laws import obstacle_force as obstacle_force
    from apfnav.physics.laws import perpendicular as perpendicular
    from apfnav.physics.laws import perpendicular_direction as perpendicular_direction
    from apfnav.physics.laws import repulsion as repulsion
    from apfnav.physics.laws import repulsion_magnitude as repulsion_magnitude
    from apfnav.physics.laws import repulsion_potential as repulsion_potential
    from apfnav.physics.laws import side_code as side_code
    from apfnav.physics.laws import unit as unit
    from apfnav.physics.laws import warm as warm

_LAWS = "apfnav.physics.laws"

#: Public name -> the module that defines it.
_HOME = {
    "SIDE_CODES": _LAWS,
    "attraction": _LAWS,
    "attraction_potential": _LAWS,
    "follower_attraction": _LAWS,
    "obstacle_force": _LAWS,
    "perpendicular": _LAWS,
    "perpendicular_direction": _LAWS,
    "repulsion": _LAWS,
    "repulsion_magnitude": _LAWS,
    "repulsion_potential": _LAWS,
    "side_code": _LAWS,
    "total_force": "apfnav.engine.forces",
    "unit": _LAWS,
    "warm": _LAWS,
}

__getattr__, __dir__, __all__ = _lazy.attach(__name__, _HOME)
