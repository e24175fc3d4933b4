"""The overrides of a run, bundled: one typed, frozen object that travels together.

:func:`apfnav.simulate`, :func:`apfnav.simulate_batch`, :func:`apfnav.engine.simulate.resolve`
and :meth:`apfnav.ScenarioBatch.from_scenarios` take a :class:`RunOptions` (``options=``) and
the same settings as keyword arguments, which build one (a keyword replaces the option's
field). ``None`` keeps the scenario's own value.
"""

from __future__ import annotations

import dataclasses
from typing import Literal, TypedDict

__all__ = ["RunOptions", "RunOverrides", "run_options"]


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class RunOptions:
    """What a run overrides in its scenario (``None``: the scenario's own value).

    Parameters
    ----------
    method : str, optional
        Runs the scenario as this method runs it: ``classic``, ``perpendicular`` (the
        scenario's side, or ``side``) or any named method of
        :data:`apfnav.world.method_names.NAMES` (``perpendicular-right``, ``auto``,
        ``apfnav-local``, ``random-escape``, ..., as ``apfnav bench`` runs them).
    side : {"right", "left", "auto"}, optional
        The perpendicular side (with no method, ``classic`` or ``perpendicular``: the other
        methods set their own).
    iterations : int, optional
        The number of iterations.
    stall_window : int, optional
        Window, in iterations, of the stall detector (``detection.stall_window``, 10
        unless set).
    stall_threshold : float, optional
        A robot whose total displacement over the final window is below this, away from
        its target, is stalled (``detection.stall_threshold``, 0.01).
    oscillation_period : int, optional
        Longest cycle recognised as an oscillation (``detection.oscillation_period``, 4).
    oscillation_tolerance : float, optional
        Distance within which a position repeats the one a period before
        (``detection.oscillation_tolerance``, 1e-3).
    stop_at_stall : bool, optional
        Stop at the first iteration where some robot is stalled and every robot is stalled
        or at rest (``detection.stop_at_stall``, false).

    Examples
    --------
    >>> from apfnav import RunOptions, builtin, simulate
    >>> options = RunOptions(method="classic", iterations=50)
    >>> options.given()
    {'method': 'classic', 'iterations': 50}
    >>> simulate(builtin("paper-1"), options=options).status
    'stalled'
    """

    method: str | None = None
    side: Literal["right", "left", "auto"] | None = None
    iterations: int | None = None
    stall_window: int | None = None
    stall_threshold: float | None = None
    oscillation_period: int | None = None
    oscillation_tolerance: float | None = None
    stop_at_stall: bool | None = None

    def given(self) -> dict[str, object]:
        """The fields set (not ``None``), by name, in the order of the fields.

        Returns
        -------
        dict
            ``{name: value}`` of every field that overrides the scenario.
        """
        return {
            f.name: v for f in dataclasses.fields(self) if (v := getattr(self, f.name)) is not None
        }


class RunOverrides(TypedDict, total=False):
    """The fields of :class:`RunOptions`, as the keyword arguments of the functions taking it."""

    method: str | None
    side: Literal["right", "left", "auto"] | None
    iterations: int | None
    stall_window: int | None
    stall_threshold: float | None
    oscillation_period: int | None
    oscillation_tolerance: float | None
    stop_at_stall: bool | None


#: Nothing overridden: every scenario as it is.
NONE = RunOptions()


def run_options(options: RunOptions | None, overrides: RunOverrides) -> RunOptions:
    """One :class:`RunOptions` from an ``options=`` argument and keyword overrides.

    Parameters
    ----------
    options : RunOptions or None
        The bundled options (``None``: none).
    overrides : dict
        Keyword arguments naming fields of :class:`RunOptions`; each set one (not ``None``)
        replaces the field of ``options``.

    Returns
    -------
    RunOptions
        The options of the run.

    Raises
    ------
    TypeError
        If ``options`` is not a :class:`RunOptions`, or a keyword names no field (the
        message names it).
    """
    if options is None:
        options = NONE
    elif not isinstance(options, RunOptions):
        raise TypeError(f"options must be a RunOptions, not {type(options).__name__}")
    if not overrides:
        return options
    unknown = sorted(set(overrides) - set(RunOverrides.__annotations__))
    if unknown:
        raise TypeError(f"unexpected keyword argument {unknown[0]!r}")
    given = {k: v for k, v in overrides.items() if v is not None}
    return dataclasses.replace(options, **given) if given else options  # type: ignore[arg-type]
