"""Parameter sweeps: a spec of axes over a base scenario, run in chunks into a Parquet store.

:func:`run` runs (or resumes) a sweep here or on a Dask cluster, :func:`load` reads the
store back, :func:`status` counts what is done, and :mod:`apfnav.sweep.store_figures` draws it.
"""

from __future__ import annotations

from apfnav.sweep.design import scenario
from apfnav.sweep.execution import RunSummary, run
from apfnav.sweep.spec import Spec, SweepError, load_spec, parse_spec
from apfnav.sweep.store import Store, load, open_store

__all__ = [
    "RunSummary",
    "Spec",
    "Store",
    "SweepError",
    "load",
    "load_spec",
    "open_store",
    "parse_spec",
    "run",
    "scenario",
]
