"""The sweep spec: a base scenario, axes by scenario field path, a design, the methods.

A spec file (TOML, YAML or JSON) reads::

    base = "paper-1"              # a built-in name, or a scenario file (relative to the spec)
    # or, instead of a base: suite = "sarog" (every case of a bench suite, see sweep.suite)
    design = "grid"               # "grid" (every combination) or "random" (samples draws)
    repeat = 4                    # grid: scenarios per combination (each its own draws)
    samples = 1000                # random: scenarios
    seed = 7                      # needed by any random draw
    methods = ["perpendicular", "classic"]
    record = "metrics"            # or "every:K", "full", as in simulate_batch

    [axes]
    "forces.k_r" = [1.0, 10.0, 100.0]
    "robots[0].start" = {random = "uniform", low = [-5.0, -5.0], high = [5.0, 5.0]}
    obstacles = {random = "discs", count = [4, 16, 64], low = [5.0, 5.0], high = [35.0, 35.0]}

Every problem is a :class:`SweepError` naming the file, the field and the reason, checked
before anything runs. The validated :class:`Spec` has a canonical JSON form (the base
scenario's every parameter included, so the spec does not depend on files any more) and its
hash, which a store records.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from apfnav.engine.batch import parse_record
from apfnav.sweep.axes import Axis, parse_axis
from apfnav.sweep.suite import SuiteBase, parse_suite, suite_methods
from apfnav.world.base import MAX_DOCUMENT_BYTES
from apfnav.world.method_names import ALIASES, NAMES
from apfnav.world.registry import BUILTIN, builtin
from apfnav.world.scenario import Scenario, ScenarioError, load_scenario, parse_scenario, parse_text

__all__ = ["Axis", "Spec", "SweepError", "load_spec", "parse_spec"]

#: Largest sweep, in scenarios.
MAX_SCENARIOS = 10**10
_FORMATS = {".toml": "toml", ".yaml": "yaml", ".yml": "yaml", ".json": "json"}
_KEYS = (
    "name",
    "base",
    "suite",
    "design",
    "samples",
    "repeat",
    "seed",
    "methods",
    "record",
    "axes",
)


class SweepError(ScenarioError):
    """A sweep spec or store that cannot be used: where (file, field) and why.

    Bad input, as the scenario schema's own :class:`~apfnav.ScenarioError` (its subclass):
    the command line prints it as one line and exits with code 2.

    Parameters
    ----------
    reason : str
        What is wrong.
    field : str, optional
        Field path in the spec, for example ``axes."forces.k_r"[2]``.
    source : str, optional
        The spec file or the store.
    """

    def __init__(self, reason: str, *, field: str = "", source: str = "") -> None:
        super().__init__(reason, field=field, source=source or "<sweep>")


@dataclass(frozen=True)
class Spec:
    """A validated sweep (see the module docstring).

    Attributes
    ----------
    name : str
        A label for reports.
    base : Scenario
        The scenario every point starts from (with a suite: its first case, the one the
        axis values are checked on).
    design : {"grid", "random"}
        Every combination of the listed values (``repeat`` times each), or ``samples``
        draws with every listed axis a uniform choice.
    samples, repeat : int
        Scenarios of a random design; scenarios per grid combination.
    seed : int or None
        Seed of every random draw.
    methods : tuple of str
        Each point runs once per method (the same draws for each: paired comparisons).
    record : str
        What to keep besides the metrics, as in :func:`apfnav.simulate_batch`.
    axes : tuple of Axis
        In the spec's order (a grid's last axis varies fastest).
    suite : SuiteBase or None
        A bench suite instead of a base: every case is crossed with the design (the case
        varies slowest: points ``c * per_case ... (c + 1) * per_case - 1`` are case ``c``).
    """

    name: str
    base: Scenario
    design: Literal["grid", "random"]
    samples: int
    repeat: int
    seed: int | None
    methods: tuple[str, ...]
    record: str
    axes: tuple[Axis, ...]
    suite: SuiteBase | None = None

    @property
    def per_case(self) -> int:
        """Design points of one case: the samples, or every combination ``repeat`` times."""
        if self.design == "random":
            return self.samples
        return math.prod(a.levels for a in self.axes) * self.repeat

    @property
    def cases(self) -> int:
        """Number of suite cases (1 for a base scenario)."""
        return 1 if self.suite is None else len(self.suite.cases)

    @property
    def points(self) -> int:
        """Number of design points (scenarios per method)."""
        return self.per_case * self.cases

    @property
    def robot_names(self) -> tuple[str, ...]:
        """The robots of the rows (a suite: every name of its cases, in order)."""
        return tuple(self.base.robot_names) if self.suite is None else self.suite.robot_names

    @property
    def total(self) -> int:
        """Number of scenarios: points times methods."""
        return self.points * len(self.methods)

    def canonical(self) -> dict[str, Any]:
        """The spec as JSON-ready data that :func:`parse_spec` reads back to an equal spec."""
        where = (
            {"base": self.base.parameters()}
            if self.suite is None
            else {"suite": self.suite.canonical()}
        )
        return {
            "name": self.name,
            **where,
            "design": self.design,
            "samples": self.samples,
            "repeat": self.repeat,
            "seed": self.seed,
            "methods": list(self.methods),
            "record": self.record,
            "axes": {a.path: a.canonical() for a in self.axes},
        }

    def canonical_json(self) -> str:
        """:meth:`canonical` as compact JSON (the axes keep their order; other keys sorted)."""
        data = self.canonical()
        axes = data.pop("axes")
        head = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
        tail = json.dumps(axes, separators=(",", ":"), allow_nan=False)
        return head[:-1] + ',"axes":' + tail + "}"

    @property
    def digest(self) -> str:
        """SHA-256 of :meth:`canonical_json`: a store refuses any other spec."""
        return hashlib.sha256(self.canonical_json().encode("utf-8")).hexdigest()


def load_spec(path: str | Path) -> Spec:
    """Read and validate a sweep spec file (``.toml``, ``.yaml``/``.yml`` or ``.json``).

    Parameters
    ----------
    path : str or Path
        The file; a base scenario file it names is found relative to it.

    Returns
    -------
    Spec
        The validated spec.

    Raises
    ------
    SweepError
        If the file cannot be read or is not a valid spec.
    """
    p = Path(path)
    source = str(path)
    fmt = _FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise SweepError(f"unknown format {p.suffix or '(no extension)'!r}", source=source)
    try:
        if not p.is_file():
            raise SweepError("no such file" if not p.exists() else "not a file", source=source)
        with p.open("rb") as fh:  # never more than the limit, and never cut to it
            raw = fh.read(MAX_DOCUMENT_BYTES + 1)
        if len(raw) > MAX_DOCUMENT_BYTES:
            raise SweepError(
                f"larger than the limit of {MAX_DOCUMENT_BYTES} bytes (not read)", source=source
            )
        data = parse_text(raw.decode("utf-8-sig"), fmt, source=source)
    except OSError as err:
        raise SweepError(f"cannot read: {err.strerror or err}", source=source) from None
    except UnicodeDecodeError:
        raise SweepError("not UTF-8 text", source=source) from None
    except SweepError:
        raise
    except ScenarioError as err:
        raise SweepError(err.reason, source=source) from None
    return parse_spec(data, source=source, folder=p.parent)


def parse_spec(data: Any, *, source: str = "<sweep>", folder: Path | None = None) -> Spec:
    """Validate a parsed spec document (or :meth:`Spec.canonical` data).

    Parameters
    ----------
    data : Any
        The document, a mapping.
    source : str, optional
        Where it came from, for error messages.
    folder : Path, optional
        Where a base scenario file named by a relative path is looked for.

    Returns
    -------
    Spec
        The validated spec.

    Raises
    ------
    SweepError
        Naming the field: an unknown key or field path, an empty axis, a random axis
        without a seed, a value the scenario schema refuses, ...

    Examples
    --------
    >>> spec = parse_spec({"base": "paper-1", "axes": {"forces.k_r": [1, 10, 100]}})
    >>> spec.total, spec.axes[0].values
    (3, (1.0, 10.0, 100.0))
    >>> parse_spec({"base": "paper-1", "axes": {"forces.kr": [1]}})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    apfnav.sweep.spec.SweepError: <sweep>: axes."forces.kr": unknown field path; did you ...
    """

    def fail(reason: str, field: str = "") -> SweepError:
        return SweepError(reason, field=field, source=source)

    if not isinstance(data, Mapping):
        raise fail(f"the document must be a table/mapping, not {type(data).__name__}")
    data = _plain(data)  # NumPy numbers and arrays, tuples: as the numbers and lists they hold
    for key in data:
        if key not in _KEYS:
            close = difflib.get_close_matches(str(key), _KEYS, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise fail(f"unknown key; {hint}valid keys: {', '.join(_KEYS)}", str(key))
    suite = None
    if "suite" in data:
        if "base" in data:
            raise fail("give a base scenario or a suite, not both", "suite")
        suite = parse_suite(data["suite"], fail)
        base = suite.build()[0].scenario
    else:
        base = _base(data.get("base"), folder, fail)
    design = data.get("design", "grid")
    if design not in ("grid", "random"):
        raise fail(f"must be 'grid' or 'random', not {design!r}", "design")
    samples = _count(data, "samples", 0 if design == "grid" else None, fail)
    repeat = _count(data, "repeat", 1, fail)
    if design == "random" and samples < 1:
        raise fail("a random design needs samples >= 1", "samples")
    if design == "grid" and "samples" in data and data["samples"] not in (0, None):
        raise fail("samples is for a random design; a grid repeats with 'repeat'", "samples")
    seed = data.get("seed")
    if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool) or seed < 0):
        raise fail(f"must be an integer >= 0, not {seed!r}", "seed")
    methods = data.get("methods", [base.method])
    if isinstance(methods, str):
        methods = [methods]
    known = (*NAMES, *ALIASES) if suite is None else suite_methods()
    named = "a bench method or 'perpendicular'"
    if not isinstance(methods, list) or not methods:
        raise fail(f"must be a non-empty list of {named}", "methods")
    for i, m in enumerate(methods):
        if m not in known or methods.index(m) != i:
            hint = f" ({', '.join(known)})"
            raise fail(f"must be {named}, once each, not {m!r}{hint}", f"methods[{i}]")
    record = data.get("record", "metrics")
    try:
        parse_record(record if isinstance(record, str) else "")
    except ValueError as err:
        raise fail(str(err), "record") from None
    raw_axes = data.get("axes", {})
    if not isinstance(raw_axes, Mapping):
        raise fail("must be a table of field path = values", "axes")
    if suite is not None and "obstacles" in raw_axes:
        raise fail(
            "a suite's cases bring their own obstacles; discs are for a base", 'axes."obstacles"'
        )
    # a listed value is checked on the base (without its obstacles if discs replace them)
    check = base.with_overrides(obstacles=[]) if "obstacles" in raw_axes else base
    axes = tuple(_axis(str(path), raw, base, check, suite, fail) for path, raw in raw_axes.items())
    if "obstacles" in raw_axes and any(a.path.startswith("obstacles[") for a in axes):
        raise fail("an 'obstacles' (discs) axis replaces every obstacle; drop obstacles[j] axes")
    needs_seed = design == "random" or any(a.random for a in axes)
    if needs_seed and seed is None:
        what = (
            "a random design"
            if design == "random"
            else f"axis {next(a for a in axes if a.random).path!r}"
        )
        raise fail(f"required: {what} draws random numbers", "seed")
    name = data.get("name", base.name if suite is None else suite.name)
    if not isinstance(name, str) or not name or len(name) > 200:
        raise fail("must be a non-empty string of at most 200 characters", "name")
    if not name.isprintable():
        raise fail("must be printable text, without control characters", "name")
    spec = Spec(name, base, design, samples, repeat, seed, tuple(methods), record, axes, suite)
    if not 1 <= spec.total <= MAX_SCENARIOS:
        raise fail(f"the sweep has {spec.total} scenarios; 1 to {MAX_SCENARIOS} allowed", "axes")
    return spec


def _plain(v: Any) -> Any:
    # what a caller of the Python API may pass for the numbers and lists of a document
    if isinstance(v, np.ndarray | np.generic):
        return v.tolist()
    if isinstance(v, Mapping):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_plain(x) for x in v]
    return v


def _base(raw: Any, folder: Path | None, fail: Any) -> Scenario:
    if raw is None:
        raise fail("required: a built-in scenario name or a scenario file", "base")
    try:
        if isinstance(raw, Mapping):
            if "suite" in raw:
                raise fail("a suite is the spec's own key (suite = NAME), not base's", "base.suite")
            return parse_scenario(raw, source="base")
        if not isinstance(raw, str):
            raise fail(f"must be a name, a file or a table, not {type(raw).__name__}", "base")
        path = Path(raw) if folder is None or Path(raw).is_absolute() else folder / raw
        if path.suffix.lower() in _FORMATS or path.exists():
            return load_scenario(path)
        if raw in BUILTIN:
            return builtin(raw)
        raise fail(f"no built-in scenario {raw!r} (built-in: {', '.join(BUILTIN)})", "base")
    except SweepError:
        raise
    except ScenarioError as err:
        raise fail(str(err), "base") from None


def _axis(
    path: str, raw: Any, base: Scenario, check: Scenario, suite: SuiteBase | None, fail: Any
) -> Axis:
    if suite is None:
        return parse_axis(path, raw, base, check, fail)
    # with a suite, an indexed path must exist in the case with the fewest robots (obstacles)
    where, case = suite.narrowest(path)
    return parse_axis(path, raw, case, case, fail, where=where)


def _count(data: Mapping[str, Any], key: str, default: int | None, fail: Any) -> int:
    v = data.get(key, default)
    if v is None and default is None:
        raise fail("required by a random design", key)
    if not isinstance(v, int) or isinstance(v, bool) or not 0 <= v <= MAX_SCENARIOS:
        raise fail(f"must be an integer in [0, {MAX_SCENARIOS}], not {v!r}", key)
    return v
