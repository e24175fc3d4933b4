"""The guard of the Numba cache shortcut (``apfnav.physics._cache``) on the installed Numba.

The shortcut (the package-wide cache stamp, the lean cache load) patches private names of
Numba. The first test fails loudly, naming each one, when the installed Numba lacks one of them
or has rewritten its cache load: the shortcut then steps aside at run time, and this test says
what to review before the ``numba`` range of ``pyproject.toml`` is widened. The others make
Numba's internals differ in a fresh interpreter and check that the shortcut steps aside with
one warning line, once, and that the results stay right (the golden run, bit for bit).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numba

from apfnav.physics import _cache

ROOT = Path(__file__).resolve().parents[1]
PYTHONPATH = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]


def fresh(code: str, **env: str) -> subprocess.CompletedProcess[str]:
    """Run ``code`` in a new interpreter with the worktree's package first on the path."""
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=900,
        env={
            **os.environ,
            "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), *PYTHONPATH]),
            **env,
        },
        check=False,
    )


def test_the_private_names_the_shortcut_relies_on_are_in_this_numba() -> None:
    missing = _cache.missing_names()
    assert missing == [], (
        f"Numba {numba.__version__} changed private names that apfnav.physics._cache relies on:"
        f" {'; '.join(missing)}. The shortcut steps aside on it (slower warm starts, or Numba's"
        " own per-file cache stamps): review _cache.py against this Numba and the numba range"
        " in pyproject.toml."
    )
    # and in this process the shortcut is in place, not stepped aside
    from numba.core import caching

    assert _cache.stepped_aside == ()
    assert getattr(caching.Cache.load_overload, "apfnav_lean", False)
    stamped = [c for c in caching.CacheImpl._locator_classes if issubclass(c, _cache._PackageStamp)]
    assert [c.__name__ for c in stamped] == [
        "ApfnavUserProvidedCacheLocator",
        "ApfnavInTreeCacheLocator",
        "ApfnavUserWideCacheLocator",
    ]


def test_the_numba_range_is_the_tested_one() -> None:
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))["project"]["dependencies"]
    (spec,) = [d for d in deps if d.startswith("numba")]
    found = re.fullmatch(r"numba>=(\d+)\.(\d+),<(\d+)\.(\d+)", spec)
    assert found, f"{spec}: the numba requirement needs an upper bound, the last Numba tested"
    low = (int(found[1]), int(found[2]))
    high = (int(found[3]), int(found[4]))
    installed = tuple(int(x) for x in numba.__version__.split(".")[:2])
    assert low <= installed < high, (
        f"Numba {numba.__version__} is outside {spec}: run this file on it, then move the range"
    )


def test_without_the_lean_load_numba_loads_as_usual_with_one_warning() -> None:
    # Numba's cache load written differently (here: wrapped): the lean load steps aside, the
    # stamp stays; the cache is loaded the ordinary way and the golden run is unchanged.
    code = (
        "import json, sys\n"
        "from numba.core import caching\n"
        "original = caching.Cache.load_overload\n"
        "def load_overload(self, sig, target_context):\n"
        "    return original(self, sig, target_context)\n"
        "caching.Cache.load_overload = load_overload\n"
        "from apfnav.physics import _cache\n"
        "import apfnav\n"
        "r = apfnav.simulate(apfnav.builtin('paper-1'))\n"
        "assert _cache.install()  # again: no second warning\n"
        "assert caching.Cache.load_overload is load_overload\n"
        "print(json.dumps([_cache.stepped_aside, json.loads(r.to_json())['robots']]))\n"
    )
    out = fresh(code)
    assert out.returncode == 0, out.stderr
    aside, robots = json.loads(out.stdout)
    assert aside == [_cache._LOAD_BODY]
    golden = json.loads((ROOT / "tests" / "data" / "golden" / "paper-1.json").read_text("utf-8"))
    assert robots == golden["robots"]
    warnings = [line for line in out.stderr.splitlines() if "cache shortcut" in line]
    assert warnings == [
        f"apfnav: warning: Numba {numba.__version__} lacks what apfnav's cache shortcut relies on"
        f" ({_cache._LOAD_BODY}): Numba's own cache load is used (a warm start is about 0.3 s"
        " slower)"
    ]


def test_without_a_locator_name_numba_stamps_its_own_way_with_one_warning(
    tmp_path: Path,
) -> None:
    # A locator class renamed: the stamp steps aside, Numba's own locators are used (in a
    # cache folder of this test's own, so the package's cache is left alone) and a compiled
    # law still gives its value.
    code = (
        "from numba.core import caching\n"
        "del caching.UserWideCacheLocator\n"
        "from apfnav.physics import _cache\n"
        "from apfnav.physics.scalar import _unit_xy\n"
        "assert not _cache.install()  # again: no second warning\n"
        "assert not any(issubclass(c, _cache._PackageStamp)"
        " for c in caching.CacheImpl._locator_classes)\n"
        "assert not getattr(caching.Cache.load_overload, 'apfnav_lean', False)\n"
        "print(_cache.stepped_aside, _unit_xy(3.0, 4.0))\n"
    )
    out = fresh(code, NUMBA_CACHE_DIR=str(tmp_path))
    assert out.returncode == 0, out.stderr
    name = "numba.core.caching.UserWideCacheLocator.from_function"
    stamp = "numba.core.caching.UserWideCacheLocator.get_source_stamp"
    assert out.stdout == f"{(name, stamp)!r} (0.6, 0.8)\n"
    warnings = [line for line in out.stderr.splitlines() if "cache shortcut" in line]
    assert len(warnings) == 1
    assert warnings[0].startswith(f"apfnav: warning: Numba {numba.__version__} lacks")
    assert f"({name}; {stamp}): Numba's own cache stamps are used" in warnings[0]
    assert any(tmp_path.rglob("*.nbi"))  # cached the ordinary way, in its own folder
