"""Test-suite configuration: the tests marked ``slow``.

``make test`` runs every test but these on a developer's machine (under ten minutes on two
cores); CI runs them too (``make test SLOW=1``, from ``.ci/run``), and so does
``pytest -m slow``. A test is slow here because of what it starts, not because it is less
important: a Dask cluster, a browser, child processes interrupted by signals, property-based
fuzzing, or the compile of the benchmark's reference kernels in both precisions.
"""

from __future__ import annotations

import pytest

#: Test files whose every test is slow, with the reason.
SLOW_FILES = {
    "test_sweep_dask.py": "starts local Dask clusters and kills workers",
    "test_signals.py": "interrupts long runs in child processes",
    "test_bench_reference.py": "compiles the benchmark's reference kernels, both precisions",
    "test_fuzz.py": "property-based fuzzing of the loaders",
}
#: Single slow tests (file name, test name prefix): the browser tests of the report.
SLOW_TESTS = {
    ("test_viz_report.py", "test_report_renders_in_chromium"),
    ("test_viz_report.py", "test_single_run_report_renders_in_chromium"),
}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark the tests of :data:`SLOW_FILES` and :data:`SLOW_TESTS` ``slow``."""
    for item in items:
        name = item.path.name
        test = item.name.split("[")[0]
        if name in SLOW_FILES or (name, test) in SLOW_TESTS:
            item.add_marker(pytest.mark.slow)
