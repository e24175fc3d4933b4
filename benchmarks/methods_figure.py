"""The README's figure of the methods beyond the paper: the same scenes, every method side by side.

Two scenes: PythonRobotics' potential-field example with apfnav's default gains (no cutoff),
where the paper's always-on rotation circles the goal, and a U of discs across the straight
way, which no local rule of the paper leaves. Each panel is one method's run, drawn by
:func:`apfnav.viz.plotting.plot_paths` with its end status in the title.

Run: ``python benchmarks/methods_figure.py [OUT.png]`` (default ``docs/methods.png``).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

from apfnav import simulate
from apfnav.viz.canvas import save_figure
from apfnav.viz.plotting import plot_paths
from apfnav.world.scenario import Scenario, parse_scenario

#: The methods drawn, as scenario overrides (the first two are the paper's).
METHODS: dict[str, dict[str, Any]] = {
    "classic": {"method": "classic"},
    "perpendicular-right": {"side": "right"},
    "auto": {"side": "auto"},
    "auto + gate + goal scaling": {"side": "auto", "gate": "aligned", "goal_scaling": True},
    "+ escape: switch": {
        "side": "auto",
        "gate": "aligned",
        "goal_scaling": True,
        "escape": "switch",
    },
    "+ escape: follow": {
        "side": "auto",
        "gate": "aligned",
        "goal_scaling": True,
        "escape": "follow",
    },
    "+ guide: grid": {
        "side": "auto",
        "gate": "aligned",
        "goal_scaling": True,
        "escape": "switch",
        "guide": "grid",
    },
}


def scenes() -> dict[str, Scenario]:
    """The two scenes of the figure."""
    pythonrobotics = parse_scenario(
        {
            "name": "pythonrobotics",
            "iterations": 200,
            "goal": {"position": [30.0, 30.0]},
            "robots": [{"name": "leader", "role": "leader", "start": [0.0, 10.0]}],
            "obstacles": [
                {"position": p} for p in ([15.0, 25.0], [5.0, 15.0], [20.0, 26.0], [25.0, 25.0])
            ],
        }
    )
    wall = [[12.0, y] for y in np.arange(-4.0, 4.01, 0.5)]
    wall += [[x, s * 4.0] for x in np.arange(8.0, 11.9, 0.5) for s in (1, -1)]
    u_trap = parse_scenario(
        {
            "name": "u-trap",
            "iterations": 1500,
            "dt": 0.05,
            "forces": {"k_r": 0.05, "safety_distance": 0.2, "influence_radius": 1.0},
            "goal": {"position": [20.0, 0.0], "tolerance": 0.3},
            "robots": [{"name": "leader", "role": "leader", "start": [0.0, 0.0], "max_step": 0.1}],
            "obstacles": [{"position": [float(x), float(y)], "radius": 0.2} for x, y in wall],
            "detection": {"progress_window": 200, "progress_threshold": 0.25},
        }
    )
    return {"pythonrobotics": pythonrobotics, "u-trap": u_trap}


def main(out: str = "docs/methods.png") -> Path:
    """Draw the figure and write it (atomically) to ``out``."""
    import matplotlib.pyplot as plt

    rows = scenes()
    fig, axes = plt.subplots(
        len(rows), len(METHODS), figsize=(2.6 * len(METHODS), 2.8 * len(rows)), squeeze=False
    )
    for r, scenario in enumerate(rows.values()):
        for c, (label, overrides) in enumerate(METHODS.items()):
            result = simulate(scenario.with_overrides(**overrides))
            plot_paths(result, ax=axes[r, c], title=f"{label}\n{result.status}", legend=False)
            axes[r, c].title.set_fontsize(8)
            axes[r, c].tick_params(labelsize=6)
    fig.tight_layout()
    return Path(save_figure(fig, out))


if __name__ == "__main__":
    print(main(*sys.argv[1:2]))
