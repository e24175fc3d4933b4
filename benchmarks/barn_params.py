"""``python -m benchmarks.barn_params --worlds DIR``: how the BARN gains were chosen.

Sweeps the repulsive gain ``k_r``, the influence reach beyond the safety distance and the
time step ``dt`` of :data:`apfnav.bench.barn.PARAMETERS` on a folder of BARN world files (the
project chose on worlds 0-149 only), with the paper's three methods, and prints success and
collision rates per setting as a Markdown table. The chosen setting is the one with the best
mean success of the three methods among those with no collision for any of them, taken from
the middle of a plateau rather than a single best cell (see the README, "Benchmarks").
"""

from __future__ import annotations

import argparse
import itertools

from apfnav.bench import barn
from apfnav.bench.cases import Case
from apfnav.bench.methods import configure
from apfnav.engine.batch import simulate_batch

GRID = {
    "k_r": (0.005, 0.01, 0.02, 0.05, 0.1),
    "influence_reach": (0.3, 0.6, 1.0),
    "dt": (0.05, 0.02),
}
METHODS = ("classic", "perpendicular-right", "perpendicular-left")


def sweep(worlds: str | None) -> list[dict[str, float]]:
    """Success and collision rate of each method for every setting of :data:`GRID`."""
    files = barn.world_files(worlds)
    rows = []
    for values in itertools.product(*GRID.values()):
        p = dict(zip(GRID, values, strict=True))
        cases = [Case("barn", f.stem, 0, barn.load_world(f, parameters=p)) for f in files]
        row: dict[str, float] = dict(p)
        for m in METHODS:
            out = simulate_batch([configure(m, c) for c in cases], record="metrics")
            status = [out.status(b) for b in range(len(cases))]
            row[f"{m} success"] = status.count("reached") / len(status)
            row[f"{m} collided"] = status.count("collided") / len(status)
        rows.append(row)
    return rows


def main() -> None:
    """Print the sweep as a Markdown table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", default=None, help="folder of BARN world files")
    args = parser.parse_args()
    rows = sweep(args.worlds)
    keys = list(rows[0])
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for row in rows:
        print("| " + " | ".join(f"{row[k]:g}" for k in keys) + " |")


if __name__ == "__main__":
    main()
