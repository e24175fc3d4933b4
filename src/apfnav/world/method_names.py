"""The named methods: one vocabulary for every command, the library and the benchmarks.

A method name stands for a scenario's options (``method``, ``side``, ``gate``,
``goal_scaling``, ``escape``, ``guide``, a ``[baseline]`` law, ...): :func:`with_method`
returns the scenario as that method runs it. ``apfnav run``/``batch``/``animate``
``--method``, :func:`apfnav.simulate` ``method=`` and ``apfnav bench --methods`` take the
same names (:data:`NAMES`), and ``apfnav bench`` configures its cases with this function, so
a method runs the same everywhere. Two names are kept from the paper's vocabulary:
``classic`` (also a method here) and ``perpendicular``, the perpendicular force on the
scenario's own side (or the side given), of which ``perpendicular-right`` and
``perpendicular-left`` are the fixed sides.

The names are plain Python (this module imports nothing at run time), so the command line
checks them without loading the scenario model.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from apfnav.world.model import Scenario

__all__ = ["ALIASES", "GUIDE_REPULSION", "LOCAL", "NAMES", "SIDED", "with_method"]

#: The named methods, in the benchmarks' order (the bench methods registered by apfnav).
NAMES = (
    "classic",
    "perpendicular-right",
    "perpendicular-left",
    "tangential",
    "khatib",
    "random-escape",
    "auto",
    "auto-gated",
    "apfnav-local",
    "apfnav-follow",
    "apfnav-guide",
)
#: Names kept from the paper's vocabulary that are not methods of their own:
#: ``perpendicular`` keeps the scenario's side (or takes ``side``).
ALIASES = ("perpendicular",)
#: The methods that take a side (``side=`` / ``--side``): the others set their own.
SIDED = ("classic", "perpendicular")
#: The guided method's repulsion: this share of the scenario's ``k_r``. With a global route
#: the repulsion is only the local safety layer; at full strength it pushes the robot off a
#: route that keeps to the middle of narrow passages (chosen on the BARN worlds 0–149: 0.1
#: reached 145 of 150, full strength fewer; the same share on every suite). A world with
#: moving discs, which are not on the route's map, keeps the full ``k_r``.
GUIDE_REPULSION = 0.1
#: The options of apfnav's local method: automatic side, gated, goal-scaled, escape by
#: switching sides.
LOCAL: dict[str, object] = {
    "method": "perpendicular",
    "side": "auto",
    "gate": "aligned",
    "goal_scaling": True,
    "escape": "switch",
}


def _options(s: Scenario, name: str, seed: int) -> dict[str, Any]:
    if name == "classic":
        return {"method": "classic"}
    if name in ("perpendicular-right", "perpendicular-left"):
        return {"method": "perpendicular", "side": name.removeprefix("perpendicular-")}
    if name == "tangential":
        baseline = {"law": "tangential", "tangential_gain": 0.5 * s.leader.k_a}
        return {"method": "perpendicular", "side": "right", "baseline": baseline}
    if name == "khatib":
        baseline = {"law": "khatib", "quadratic_radius": 2.0 * s.goal.tolerance}
        return {"method": "classic", "baseline": baseline}
    if name == "random-escape":
        baseline = {"random_steps": 2 * s.detection.stall_window, "seed": seed}
        return {"method": "classic", "baseline": baseline}
    if name == "auto":
        return {"method": "perpendicular", "side": "auto"}
    if name == "auto-gated":
        return {"method": "perpendicular", "side": "auto", "gate": "aligned"}
    if name == "apfnav-local":
        return dict(LOCAL)
    if name == "apfnav-follow":
        return {**LOCAL, "escape": "follow"}
    # apfnav-guide: the route keeps away from what is on its map, so the repulsion is only
    # the local safety layer there; a moving disc is not on the map (the route cannot see
    # it), so in a world with moving discs the repulsion keeps its full strength
    if any(o.kind == "moving" for o in s.obstacles):
        return {**LOCAL, "guide": "grid"}
    forces = {**s.forces.model_dump(), "k_r": s.forces.k_r * GUIDE_REPULSION}
    return {**LOCAL, "guide": "grid", "forces": forces}


def with_method(scenario: Scenario, name: str, *, seed: int | None = None) -> Scenario:
    """The scenario as method ``name`` runs it.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    name : str
        One of :data:`NAMES`, or ``perpendicular`` (the perpendicular force on the scenario's
        own side).
    seed : int, optional
        The random escape's seed (``random-escape``); default the scenario's
        ``baseline.seed``. ``apfnav bench`` gives each case's own.

    Returns
    -------
    Scenario
        A new, validated scenario (the same object for ``perpendicular`` on a perpendicular
        scenario).

    Raises
    ------
    ValueError
        If there is no such method (naming the known ones).

    Examples
    --------
    >>> from apfnav.world.registry import builtin
    >>> s = with_method(builtin("paper-1"), "apfnav-local")
    >>> s.method, s.side, s.gate, s.escape
    ('perpendicular', 'auto', 'aligned', 'switch')
    >>> with_method(builtin("paper-1"), "perpendicular-left").side
    'left'
    """
    if name == "perpendicular":
        if scenario.method == "perpendicular":
            return scenario
        return scenario.with_overrides(method="perpendicular")
    if name not in NAMES:
        raise ValueError(
            f"method must be one of {', '.join(map(repr, NAMES + ALIASES))}, not {name!r}"
        )
    options = _options(scenario, name, scenario.baseline.seed if seed is None else seed)
    return scenario.with_overrides(**options)
