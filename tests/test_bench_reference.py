"""The benchmark's independent fused kernel computes apfnav's motion (to 1e-12).

The benchmark reports apfnav's speed as a ratio against this kernel, so it must be the same
law: every layout and both precisions are checked against ``simulate_batch``.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from apfnav import ScenarioBatch, builtin, simulate_batch

ROOT = Path(__file__).resolve().parents[1]


def _load(name: str) -> ModuleType:
    # benchmarks/ is not installed; load its modules by path
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    return importlib.import_module(f"benchmarks.{name}")


def _cases() -> list[ScenarioBatch]:
    rng = np.random.default_rng(5)
    cases = [
        ScenarioBatch.from_scenarios([s.with_overrides(method=m)])
        for s in (builtin("paper-1"), builtin("paper-2"))
        for m in ("classic", "perpendicular")
    ]
    cases.append(
        ScenarioBatch.from_arrays(
            start=rng.uniform(0.0, 10.0, (70, 3, 2)),
            goal=[100.0, 100.0],
            obstacles=rng.uniform(20.0, 80.0, (70, 12, 2)),
            radius=rng.uniform(0.0, 1.0, (70, 12)),
            target=[-1, 0, 1],
            min_distance=2.0,
            max_step=2.0,
            safety_distance=0.2,
            influence_radius=15.0,
            side=rng.choice([1.0, -1.0, 0.0], 70),
            iterations=60,
        )
    )
    return cases


@pytest.mark.parametrize("layout", ["scenarios", "obstacles"])
def test_the_fused_reference_gives_apfnav_trajectories(layout: str) -> None:
    baselines, reference = _load("baselines"), _load("reference")
    for batch in _cases():
        out = simulate_batch(batch)
        expected = np.stack([out.trajectory(b) for b in range(len(batch))], axis=1)
        got = reference.fused_run(**baselines.padded(batch), layout=layout)
        assert got.shape == expected.shape
        assert np.abs(got - expected).max() <= 1e-12 * max(1.0, np.abs(expected).max())


@pytest.mark.parametrize("layout", ["scenarios", "obstacles"])
def test_the_fused_reference_in_float32_follows_apfnav_float32(layout: str) -> None:
    baselines, reference = _load("baselines"), _load("reference")
    batch = _cases()[-1]
    out = simulate_batch(batch, dtype="float32")
    expected = np.stack([out.trajectory(b) for b in range(len(batch))], axis=1)
    got = reference.fused_run(**baselines.padded(batch), layout=layout, dtype=np.float32)
    assert got.dtype == np.float32
    # two float32 summation orders: the same motion, not the same bits
    assert np.median(np.abs(got - expected)) <= 1e-3


def test_the_peak_probe_measures_a_positive_rate() -> None:
    reference = _load("reference")
    rate = reference.peak(seconds=0.05)
    assert 1e-3 < rate < 1e3  # G pairs/s: anything else is a broken probe
