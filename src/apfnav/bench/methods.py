"""The methods a benchmark compares, by name: how each configures a case's scenario.

A method is a name, a one-line description, where it comes from (``paper``, ``baseline``
from the literature, or ``apfnav``'s own beyond the paper) and a function that takes a case
and returns its scenario as the method runs it. The physics of every method lives in the
compiled laws (:mod:`apfnav.physics.laws`); a method only selects and parameterises it, so no
method has a copy of the physics of its own.

New methods are added with :func:`register` (the methods beyond the paper add theirs this
way); ``apfnav bench --methods`` takes any registered name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

from apfnav.bench.cases import Case
from apfnav.world.method_names import GUIDE_REPULSION, LOCAL, with_method
from apfnav.world.scenario import Scenario

__all__ = ["GUIDE_REPULSION", "LOCAL", "METHODS", "Method", "configure", "register"]

Origin = Literal["paper", "baseline", "apfnav"]


@dataclass(frozen=True)
class Method:
    """A benchmarked method.

    Attributes
    ----------
    name : str
        As ``--methods`` takes it.
    description : str
        One line (the README's table of methods repeats it).
    origin : {"paper", "baseline", "apfnav"}
        The paper's method, a baseline from the literature, or apfnav's own beyond the paper.
    apply : callable
        ``apply(case) -> Scenario``: the case's scenario as this method runs it.
    """

    name: str
    description: str
    origin: Origin
    apply: Callable[[Case], Scenario]


#: The registered methods, by name, in registration order.
METHODS: dict[str, Method] = {}


def register(method: Method, *, replace: bool = False) -> Method:
    """Add a method to :data:`METHODS`.

    Parameters
    ----------
    method : Method
        The method.
    replace : bool, optional
        Allow replacing a method of the same name (default: an error).

    Returns
    -------
    Method
        The method, so that ``register`` can be used on a definition.

    Raises
    ------
    ValueError
        If the name is taken (and ``replace`` is false) or not a valid name.
    """
    if not method.name or "," in method.name or method.name != method.name.strip():
        raise ValueError(f"invalid method name {method.name!r}")
    if method.name in METHODS and not replace:
        raise ValueError(f"method {method.name!r} is already registered")
    METHODS[method.name] = method
    return method


def configure(name: str, case: Case) -> Scenario:
    """The scenario of ``case`` as method ``name`` runs it.

    Parameters
    ----------
    name : str
        A registered method.
    case : Case
        The case.

    Returns
    -------
    Scenario
        The configured scenario.

    Raises
    ------
    KeyError
        If there is no such method.

    Examples
    --------
    >>> from apfnav.bench.suites import build_suite
    >>> case = build_suite("peers")[2]
    >>> s = configure("perpendicular-left", case)
    >>> s.method, s.side, configure("classic", case).method
    ('perpendicular', 'left', 'classic')
    """
    if name not in METHODS:
        raise KeyError(f"no method {name!r}; methods: {', '.join(METHODS)}")
    return METHODS[name].apply(case)


def _named(name: str) -> Callable[[Case], Scenario]:
    # the case's scenario as the named method runs it, with the case's own random seed
    def apply(case: Case) -> Scenario:
        return with_method(case.scenario, name, seed=case.case_seed)

    return apply


#: What each named method is, and where it comes from (the configurations themselves are
#: :func:`apfnav.world.method_names.with_method`'s, the same for every command).
_DESCRIPTIONS: tuple[tuple[str, str, Origin], ...] = (
    (
        "classic",
        "the classic APF: attraction and repulsion (eqs 8, 9)",
        "paper",
    ),
    (
        "perpendicular-right",
        "the paper's perpendicular force, turning right (eqs 10-13)",
        "paper",
    ),
    (
        "perpendicular-left",
        "the paper's perpendicular force, turning left (its mirror image)",
        "paper",
    ),
    (
        "tangential",
        "classic APF plus a tangential (vortex) field turning right, gain k_a / 2, fading to 0"
        " at the influence radius (De Luca & Oriolo 1994)",
        "baseline",
    ),
    (
        "khatib",
        "Khatib's FIRAS repulsion (eta = k_r, rho0 = influence radius) with the conic/quadratic"
        " attraction, quadratic within twice the goal tolerance (Khatib 1986)",
        "baseline",
    ),
    (
        "random-escape",
        "classic APF; on a standstill, 2 x stall_window steps in random directions seeded per"
        " case (Barraquand & Latombe 1991)",
        "baseline",
    ),
    (
        "auto",
        "the perpendicular force with the automatic side (per obstacle and step)",
        "apfnav",
    ),
    (
        "auto-gated",
        "automatic side, the perpendicular force gated to near alignment",
        "apfnav",
    ),
    (
        "apfnav-local",
        "automatic side, gated, goal-scaled repulsion, escape by switching sides",
        "apfnav",
    ),
    (
        "apfnav-follow",
        "as apfnav-local, escape by boundary following (Bug2's leave rule)",
        "apfnav",
    ),
    (
        "apfnav-guide",
        "apfnav-local tracking a shortest route on an inflated grid, a tenth of k_r (full with"
        " moving discs)",
        "apfnav",
    ),
)
for _name, _description, _origin in _DESCRIPTIONS:
    register(Method(_name, _description, _origin, _named(_name)))
