"""Parameter sweeps: a spec of axes over a base scenario, run in chunks into a Parquet store.

:func:`run` runs (or resumes) a sweep here or on a Dask cluster, :func:`load` reads the
store back, :func:`status` counts what is done, and :mod:`apfnav.sweep.store_figures` draws it.

The names below are the public tier of the sweeps, each imported on first use (importing
``apfnav.sweep`` loads neither Dask nor pyarrow).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from apfnav import _lazy

if TYPE_CHECKING:
    from apfnav.sweep.design import scenario as scenario
    from apfnav.sweep.execution import RunSummary as RunSummary
    from apfnav.sweep.execution import run as run
    from apfnav.sweep.spec import Spec as Spec
    from apfnav.sweep.spec import SweepError as SweepError
    from apfnav.sweep.spec import load_spec as load_spec
    from apfnav.sweep.spec import parse_spec as parse_spec
    from apfnav.sweep.store import Store as Store
    from apfnav.sweep.store import load as load
    from apfnav.sweep.store import open_store as open_store

#: Public name -> the module that defines it, imported on first use.
_HOME = {
    "RunSummary": "apfnav.sweep.execution",
    "Spec": "apfnav.sweep.spec",
    "Store": "apfnav.sweep.store",
    "SweepError": "apfnav.sweep.spec",
    "load": "apfnav.sweep.store",
    "load_spec": "apfnav.sweep.spec",
    "open_store": "apfnav.sweep.store",
    "parse_spec": "apfnav.sweep.spec",
    "run": "apfnav.sweep.execution",
    "scenario": "apfnav.sweep.design",
}

__getattr__, __dir__, __all__ = _lazy.attach(__name__, _HOME)
