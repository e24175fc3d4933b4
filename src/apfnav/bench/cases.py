"""One benchmark case, its seed, and exactly aligned lines in floating point.

A case is reproducible from ``(suite, case, seed)``: the suite's builder makes the same
scenario from the same three, and any randomness of the case (the disc field of ``clutter``,
the steps of a random escape) comes from :func:`case_seed` of them.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass

import numpy as np

from apfnav.world.scenario import Scenario

__all__ = ["Case", "case_seed", "exact_direction", "round_mantissa"]


@dataclass(frozen=True)
class Case:
    """One scenario of a suite, with what its measures need beyond the scenario.

    Attributes
    ----------
    suite : str
        The suite's name.
    case : str
        The case's name, unique within its suite (for example ``h030-paper-n3-solo``).
    seed : int
        The seed the suite was built with (the ``--seed`` of ``apfnav bench``).
    scenario : Scenario
        The scenario, before a method configures it.
    optimal_path_length : float or None
        BARN only: the world's reference path length, in metres (for the score).
    team : bool
        Success needs every robot at its target (``barn-team``), not only the run's status.
    """

    suite: str
    case: str
    seed: int
    scenario: Scenario
    optimal_path_length: float | None = None
    team: bool = False

    @property
    def case_seed(self) -> int:
        """The seed of this case's own randomness, :func:`case_seed` of its three names."""
        return case_seed(self.suite, self.case, self.seed)


def case_seed(suite: str, case: str, seed: int) -> int:
    """A 32-bit seed for one case, from the suite, the case and the benchmark seed.

    Parameters
    ----------
    suite, case : str
        Names of the suite and the case.
    seed : int
        The benchmark seed (non-negative).

    Returns
    -------
    int
        The same number for the same three on every machine and Python version.

    Examples
    --------
    >>> case_seed("clutter", "d0.10-s03", 0) == case_seed("clutter", "d0.10-s03", 0)
    True
    >>> case_seed("clutter", "d0.10-s03", 0) != case_seed("clutter", "d0.10-s03", 1)
    True
    """
    key = zlib.crc32(f"{suite}/{case}".encode())
    return int(np.random.SeedSequence([seed, key]).generate_state(1)[0])


def round_mantissa(x: float, bits: int = 26) -> float:
    """``x`` rounded to ``bits`` significant bits.

    A product of such a number and an integer below ``2**(53 - bits)`` is exact in float64,
    which is what keeps the points of an aligned case exactly on their line.

    Examples
    --------
    >>> round_mantissa(1.0), round_mantissa(0.0)
    (1.0, 0.0)
    >>> math.sqrt(2.0) - round_mantissa(math.sqrt(2.0)) != 0.0
    True
    """
    if x == 0.0:
        return 0.0
    m, e = math.frexp(x)
    return math.ldexp(round(m * 2**bits), e - bits)


def exact_direction(heading_deg: int, length: float) -> tuple[float, float]:
    """A direction of about ``length`` at ``heading_deg``, exact along integer multiples.

    Multiples of 45° are exact by symmetry (a zero component, or ``|x| == |y|``, which the
    laws keep bit for bit through every step); other headings are rounded to 26 significant
    bits, so that ``t * u`` is exact for every integer ``0 <= t < 2**27`` and all such points
    lie exactly on the line through the origin along ``u``.

    Parameters
    ----------
    heading_deg : int
        Heading in degrees, counter-clockwise from +x.
    length : float
        Approximate length of the direction vector.

    Returns
    -------
    tuple of float
        ``(ux, uy)``.

    Examples
    --------
    >>> exact_direction(45, math.sqrt(2.0))
    (1.0, 1.0)
    >>> exact_direction(90, 2.0), exact_direction(180, 2.0)
    ((0.0, 2.0), (-2.0, 0.0))
    """
    h = heading_deg % 360
    if h % 90 == 0:
        a = round_mantissa(length)
        return {0: (a, 0.0), 90: (0.0, a), 180: (-a, 0.0), 270: (0.0, -a)}[h]
    if h % 45 == 0:
        a = round_mantissa(length / math.sqrt(2.0))
        sx = 1.0 if h in (45, 315) else -1.0
        sy = 1.0 if h in (45, 135) else -1.0
        return sx * a, sy * a
    rad = math.radians(h)
    return round_mantissa(length * math.cos(rad)), round_mantissa(length * math.sin(rad))
