"""``settling_iteration``: the follower's settling at (or within one step above) ``l_s``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav.analysis.follow import settling_iteration


def test_settles_when_it_first_comes_down_and_stays_in_the_band() -> None:
    # down to l_s = 2 at iteration 3, then chatters 1.5..2.9, inside l_s + band = 3
    d = [9.0, 6.0, 3.0, 2.0, 2.9, 1.5, 2.4, 1.9]
    assert settling_iteration(d, 2.0, 1.0) == 3  # at exactly l_s counts as down
    assert settling_iteration(d, 2.0, 0.0) == 7  # strict: only the last point stays <= 2
    assert settling_iteration(d, 2.0, 0.9) == 3  # 2.9 is exactly on the band's edge


def test_leaving_the_band_restarts_the_clock() -> None:
    d = [5.0, 1.0, 3.5, 2.5, 1.8, 2.7]
    assert settling_iteration(d, 2.0, 1.0) == 4  # 3.5 at iteration 2 leaves the band
    assert settling_iteration(d, 2.0, 1.5) == 1  # a wider band keeps it


def test_never_settles() -> None:
    assert settling_iteration([5.0, 4.0, 3.0, 2.1], 2.0, 1.0) is None  # never down to l_s
    assert settling_iteration([5.0, 1.0, 4.0], 2.0, 1.0) is None  # leaves the band at the end
    assert settling_iteration([5.0, 1.0, math.nan, 1.0], 2.0, 1.0) == 3  # NaN is not settled
    assert settling_iteration(np.array([1.0, 1.0, math.nan]), 2.0, 1.0) is None


def test_below_l_s_from_the_start() -> None:
    assert settling_iteration([0.5, 0.0, 1.0], 2.0, 0.0) == 0


@pytest.mark.parametrize(
    ("distance", "min_distance", "band", "match"),
    [
        ([[1.0, 2.0]], 2.0, 1.0, "one-dimensional"),
        ([1.0], math.nan, 1.0, "min_distance"),
        ([1.0], 2.0, -0.5, "band"),
        ([1.0], 2.0, math.inf, "band"),
    ],
)
def test_bad_arguments(distance: object, min_distance: float, band: float, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        settling_iteration(distance, min_distance, band)
