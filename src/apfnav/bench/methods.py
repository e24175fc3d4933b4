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
from apfnav.world.scenario import Scenario

__all__ = ["METHODS", "Method", "configure", "register"]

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


register(
    Method(
        "classic",
        "the classic APF: attraction and repulsion (eqs 8, 9)",
        "paper",
        lambda case: case.scenario.with_overrides(method="classic"),
    )
)
register(
    Method(
        "perpendicular-right",
        "the paper's perpendicular force, turning right (eqs 10-13)",
        "paper",
        lambda case: case.scenario.with_overrides(method="perpendicular", side="right"),
    )
)
register(
    Method(
        "perpendicular-left",
        "the paper's perpendicular force, turning left (its mirror image)",
        "paper",
        lambda case: case.scenario.with_overrides(method="perpendicular", side="left"),
    )
)


def _tangential(case: Case) -> Scenario:
    s = case.scenario
    baseline = {"law": "tangential", "tangential_gain": 0.5 * s.leader.k_a}
    return s.with_overrides(method="perpendicular", side="right", baseline=baseline)


def _khatib(case: Case) -> Scenario:
    s = case.scenario
    baseline = {"law": "khatib", "quadratic_radius": 2.0 * s.goal.tolerance}
    return s.with_overrides(method="classic", baseline=baseline)


def _random_escape(case: Case) -> Scenario:
    s = case.scenario
    steps = 2 * s.detection.stall_window
    baseline = {"random_steps": steps, "seed": case.case_seed}
    return s.with_overrides(method="classic", baseline=baseline)


register(
    Method(
        "tangential",
        "classic APF plus a tangential (vortex) field turning right, gain k_a / 2, fading to 0"
        " at the influence radius (De Luca & Oriolo 1994)",
        "baseline",
        _tangential,
    )
)
register(
    Method(
        "khatib",
        "Khatib's FIRAS repulsion (eta = k_r, rho0 = influence radius) with the conic/quadratic"
        " attraction, quadratic within twice the goal tolerance (Khatib 1986)",
        "baseline",
        _khatib,
    )
)
register(
    Method(
        "random-escape",
        "classic APF; on a standstill, 2 x stall_window steps in random directions seeded per"
        " case (Barraquand & Latombe 1991)",
        "baseline",
        _random_escape,
    )
)
