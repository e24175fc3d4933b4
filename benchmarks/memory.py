"""Peak memory of one batch, measured in a process of its own.

``python -m benchmarks.memory B RECORD SEED`` builds ``B`` paper-sized scenarios (a leader and
a follower, four obstacles, 100 iterations), runs them with ``record=RECORD`` and prints one
JSON line: the peak resident set size before and after the run.

The peak is ``VmHWM`` of ``/proc/self/status`` where there is one: ``resource.getrusage``'s
``ru_maxrss`` (reported too) starts from the parent's resident size at ``fork``, so a process
started by a large one would be charged with its parent's memory.
"""

from __future__ import annotations

import json
import resource
import sys
import time


def _rusage_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux


def _peak_mib() -> float:
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return _rusage_mib()


def main() -> None:
    """Run one measurement (arguments: B, record, seed) and print it as JSON."""
    n_scenarios, record, seed = int(sys.argv[1]), sys.argv[2], int(sys.argv[3])
    from apfnav import simulate_batch
    from benchmarks.cases import random_case

    batch = random_case(n_scenarios, 2, 4, seed=seed)
    simulate_batch(random_case(4, 2, 4, seed=seed), record=record)  # load the kernels
    before = _peak_mib()
    t = time.perf_counter()
    out = simulate_batch(batch, record=record)
    seconds = time.perf_counter() - t
    print(
        json.dumps(
            {
                "B": n_scenarios,
                "record": record,
                "seed": seed,
                "seconds": seconds,
                "peak_before_mib": before,
                "peak_mib": _peak_mib(),
                "ru_maxrss_mib": _rusage_mib(),
                "robots": int(out.metrics.shape[0]),
            }
        )
    )


if __name__ == "__main__":
    main()
