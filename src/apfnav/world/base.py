"""The vocabulary of a scenario: its bounded numbers and names, its limits, its error.

Every number of a scenario is finite and within :data:`LIMIT`; every name printable; and
every refusal a :class:`ScenarioError` naming the file, the field and the reason. The
parts (:mod:`apfnav.world.parts`), the scenario (:mod:`apfnav.world.model`) and the checks
(:mod:`apfnav.world.checks`) are written in these terms.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, Strict

__all__ = [
    "LIMIT",
    "MAX_DOCUMENT_BYTES",
    "MAX_YAML_NODES",
    "RESERVED_NAMES",
    "ROBOT_NAME_PATTERN",
    "ScenarioError",
]

#: Largest magnitude of any number in a scenario; a positive gain, step, tolerance or
#: speed limit is also at least ``1 / LIMIT``, and a coordinate is 0 or at least that in
#: magnitude. Within these bounds no force, position or metric of a run can overflow (the
#: largest push is ``k_r / epsilon**2 <= 1e36``), so a valid scenario gives finite results.
LIMIT = 1e12
#: Largest scenario (or result) file read, in bytes.
MAX_DOCUMENT_BYTES = 16 * 2**20
#: Largest YAML document, in nodes once every alias is expanded (defeats "billion laughs").
MAX_YAML_NODES = 1_000_000


def not_tiny(v: float) -> float:
    if v < 1 / LIMIT:
        raise ValueError(f"must be at least {1 / LIMIT:g}")
    return v


def _resolved(v: float) -> float:
    # a coordinate of magnitude below 1e-154 squares to zero; 1 / LIMIT is the resolution
    if v != 0.0 and abs(v) < 1 / LIMIT:
        raise ValueError(f"must be 0 or at least {1 / LIMIT:g} in magnitude")
    return v


Finite = Annotated[
    float, Strict(), Field(allow_inf_nan=False, ge=-LIMIT, le=LIMIT), AfterValidator(_resolved)
]


Positive = Annotated[
    float, Strict(), Field(allow_inf_nan=False, gt=0.0, le=LIMIT), AfterValidator(not_tiny)
]
NonNegative = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=0.0, le=LIMIT)]
Position = tuple[Finite, Finite]
#: What a robot name may be: letters, digits, ``_``, ``.``, ``-`` and inner spaces, not
#: ``goal`` (the leader's target). So a name never reads as an obstacle (``obstacles[0]``)
#: or as the goal in ``target`` and ``violated``, and never breaks a printed line.
ROBOT_NAME_PATTERN = r"^\w(?:[\w .-]*[\w.-])?$"
#: Names a robot may not have.
RESERVED_NAMES = frozenset({"goal"})


def _robot_name(v: str) -> str:
    if v in RESERVED_NAMES:
        raise ValueError("the name is reserved (it names the leader's target)")
    if not re.fullmatch(ROBOT_NAME_PATTERN, v):
        raise ValueError("a robot name is letters, digits, '_', '.', '-' and inner spaces")
    return v


def _printable_name(v: str) -> str:
    if not v.isprintable():
        raise ValueError("must be printable text, without control characters")
    return v


Name = Annotated[
    str, Strict(), Field(min_length=1, max_length=200), AfterValidator(_printable_name)
]
RobotName = Annotated[
    str, Strict(), Field(min_length=1, max_length=200), AfterValidator(_robot_name)
]


class ScenarioError(ValueError):
    """A scenario that cannot be used, with where and why.

    Parameters
    ----------
    reason : str
        What is wrong.
    field : str, optional
        Field path, for example ``robots[1].min_distance``; empty for the whole document.
    source : str, optional
        The file (or built-in name) the scenario came from.
    """

    def __init__(self, reason: str, *, field: str = "", source: str = "") -> None:
        self.reason = printable(reason)
        self.field = printable(field)
        self.source = printable(source)
        super().__init__(str(self))

    def __str__(self) -> str:
        where = self.source or "<scenario>"
        if self.field:
            where = f"{where}: {self.field}"
        return f"{where}: {self.reason}"


def printable(text: str) -> str:
    # one line of printable text: control characters, line breaks and lone surrogates escaped
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)


class Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


def none_is_infinite(v: Any) -> Any:
    # ``null`` (or a missing key) means infinite; NaN is refused before the number checks
    if v is None:
        return math.inf
    if isinstance(v, float) and math.isnan(v):
        raise ValueError("must be a number or infinite, not NaN")
    return v
