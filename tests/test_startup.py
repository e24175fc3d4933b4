"""Instant start: what each entry point imports, checked in fresh interpreters.

``apfnav --help``, ``--version``, ``list`` and argument errors never load the compiler (nor
NumPy or pydantic); ``import apfnav`` loads no layer until a name is used; every module that
compiles code puts the cache stamp and the compile notice in place itself, since the physics
package no longer imports them (the scenario model reads its defaults from there). These are
facts about imports, not times: the times are in the benchmark report.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from apfnav.physics import _cache

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "apfnav"
HEAVY = ("numba", "llvmlite", "numpy", "pydantic")


def fresh(code: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """Run ``code`` in a new interpreter (its last line of standard output is JSON)."""
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, **(env or {})},
        check=False,
    )


def loaded_after(code: str) -> set[str]:
    """The heavy top-level packages in ``sys.modules`` after running ``code``."""
    probe = (
        f"import json, sys\n{code}\n"
        "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules} & set(%r))))" % (HEAVY,)
    )
    out = fresh(probe)
    assert out.returncode == 0, out.stderr
    return set(json.loads(out.stdout.splitlines()[-1]))


@pytest.mark.parametrize(
    ("argv", "code"),
    [
        (["--help"], 0),
        (["-h"], 0),
        (["--version"], 0),
        (["run", "--help"], 0),
        (["batch", "--help"], 0),
        ([], 2),  # bare apfnav: the help (as a usage error)
        (["run"], 2),  # missing argument
        (["run", "paper-1", "--bogus"], 2),  # unknown option
        (["run", "paper-1", "--method", "magic"], 2),  # bad choice
        (["run", "paper-1", "--iterations", "0"], 2),  # out of range
        (["batch", "paper-1", "--out", "x.jsonl", "--dtype", "float16"], 2),
        (["frobnicate"], 2),  # unknown command
    ],
)
def test_help_version_and_argument_errors_load_no_compiler(argv: list[str], code: int) -> None:
    run = (
        "import contextlib, io\nfrom apfnav.cli import main\nquiet = io.StringIO()\n"
        "with contextlib.redirect_stdout(quiet), contextlib.redirect_stderr(quiet):\n"
        f"    code = main({argv!r})\n"
        f"assert code == {code}, code\n"
    )
    assert loaded_after(run) == set()


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "no-such-scenario.toml"],
        ["run", "paper-3"],  # an unknown built-in name
        ["batch", "paper-1", "no-such-scenario.yaml", "--out", "x.jsonl"],
        ["animate", "no-such-scenario.toml", "--out", "x.gif"],
        ["field", "papr-1", "--out", "x.png"],
    ],
)
def test_a_missing_scenario_is_reported_without_loading_the_compiler(
    argv: list[str], tmp_path: Path
) -> None:
    run = (
        "import contextlib, io, os, sys\nfrom apfnav.cli import main\n"
        f"os.chdir({str(tmp_path)!r})\nerr = io.StringIO()\n"
        "with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):\n"
        f"    code = main({argv!r})\n"
        "print(json.dumps([code, err.getvalue()]))\n"
    )
    probe = (
        f"import json, sys\n{run}"
        "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules} & set(%r))))" % (HEAVY,)
    )
    out = fresh(probe)
    assert out.returncode == 0, out.stderr
    *_, result, loaded = out.stdout.splitlines()
    code, err = json.loads(result)
    assert code == 2
    (line,) = err.splitlines()  # one line naming the argument
    name = argv[2] if argv[0] == "batch" else argv[1]
    assert line.startswith(f"apfnav: error: {name}: ")
    assert "numba" not in json.loads(loaded) and "pydantic" not in json.loads(loaded)
    assert not list(tmp_path.iterdir())  # nothing written


def test_list_loads_no_compiler_and_shows_what_the_scenarios_say() -> None:
    assert loaded_after("from apfnav.cli import main\nmain(['list'])") == set()
    from apfnav.world.registry import BUILTIN, builtin, catalogue

    entries = catalogue()
    assert [e.name for e in entries] == list(BUILTIN)
    for entry in entries:
        s = builtin(entry.name)
        assert (entry.name, entry.version, entry.description) == (
            s.name,
            s.version,
            s.description,
        )


def test_import_apfnav_loads_no_layer_until_a_name_is_used() -> None:
    assert loaded_after("import apfnav") == set()
    out = fresh(
        "import json, sys, apfnav\n"
        "before = sorted(m for m in sys.modules if m.startswith('apfnav.'))\n"
        "apfnav.Scenario\n"
        "middle = 'numba' in sys.modules\n"
        "apfnav.simulate\n"
        "print(json.dumps([before, middle, 'numba' in sys.modules]))"
    )
    before, middle, after = json.loads(out.stdout.splitlines()[-1])
    assert before == ["apfnav._lazy"]
    assert (middle, after) == (False, True)


@pytest.mark.parametrize("module", ["apfnav.world.model", "apfnav.world.registry"])
def test_the_scenario_model_loads_no_compiler(module: str) -> None:
    assert "numba" not in loaded_after(f"import {module}")


def test_the_result_objects_load_no_compiler() -> None:
    assert "numba" not in loaded_after("import apfnav.analysis.result")


def test_the_facade_names_are_the_modules_objects_in_any_import_order() -> None:
    out = fresh(
        "import json\n"
        "from apfnav.engine import simulate as new\n"
        "import apfnav.laws\n"
        "import apfnav\n"
        "import apfnav.engine.batch as batch\n"
        "from apfnav.physics import laws\n"
        "print(json.dumps([apfnav.simulate is new.simulate,"
        " apfnav.simulate_batch is batch.simulate_batch, callable(apfnav.simulate),"
        " set(apfnav.__all__) <= set(dir(apfnav)), apfnav.laws.unit is laws.unit]))"
    )
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.splitlines()[-1]) == [True, True, True, True, True]


@pytest.mark.parametrize(
    "old", ["apfnav.simulate", "apfnav.metrics", "apfnav.plotting", "apfnav.scenario"]
)
def test_the_module_paths_of_version_0_1_are_gone(old: str) -> None:
    # the CHANGELOG names what replaces each; apfnav.simulate stays the function
    out = fresh(f"import importlib\nimportlib.import_module({old!r})")
    assert out.returncode == 1
    assert f"ModuleNotFoundError: No module named {old!r}" in out.stderr


def _compiled_modules() -> list[str]:
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name in ("_cache.py", "_notice.py") or b"numba" not in path.read_bytes():
            continue
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        found.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return found


def test_the_compiled_modules_are_found() -> None:
    assert {
        "apfnav.physics.scalar",
        "apfnav.physics.ufuncs",
        "apfnav.physics.kernel",
        "apfnav.physics.metrics",
    } <= set(_compiled_modules())


@pytest.mark.parametrize("module", _compiled_modules())
def test_every_compiled_module_puts_the_stamp_and_the_notice_in_place(module: str) -> None:
    out = fresh(
        f"import json, {module}\n"
        "from numba.core import caching\n"
        "from apfnav.physics import _cache, _notice\n"
        "impl = getattr(caching, 'CacheImpl', None) or caching._CacheImpl\n"
        "first = impl._locator_classes[0]\n"
        "print(json.dumps([issubclass(first, _cache._PackageStamp),"
        " bool(_notice._state.get('started'))]))"
    )
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.splitlines()[-1]) == [True, True]


def test_the_cache_stamp_covers_the_plain_python_constants_of_the_physics(
    tmp_path: Path,
) -> None:
    import shutil

    copy = tmp_path / "apfnav"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = _cache.package_digest(copy)
    schema = copy / "physics" / "schema.py"
    assert b"numba" not in schema.read_bytes()  # covered for being physics, not for the word
    schema.write_text(schema.read_text("utf-8") + "\nSTALL_WINDOW = 11\n", "utf-8")
    assert _cache.package_digest(copy) != before


_UNIT = (
    "from apfnav.physics import _notice\n"
    "_notice.DELAY = 0.0\n"
    "from apfnav.physics import laws\n"
    "print(laws.unit([3.0, 4.0]))\n"
)


def test_the_compile_notice_shows_when_numba_compiles_and_never_on_a_cache_load(
    tmp_path: Path,
) -> None:
    env = {"NUMBA_CACHE_DIR": str(tmp_path)}  # an empty cache of its own
    first = fresh(_UNIT, env)
    assert first.returncode == 0, first.stderr
    assert first.stderr.count("apfnav: compiling kernels") == 1
    assert any(tmp_path.rglob("*.nbi"))
    # a cache load, even with the compiler lock held elsewhere meanwhile: no notice
    second = fresh(
        "import threading, time\n"
        "from numba.core.compiler_lock import global_compiler_lock\n"
        "def hold():\n"
        "    with global_compiler_lock:\n"
        "        time.sleep(0.5)\n"
        "threading.Thread(target=hold).start()\n" + _UNIT,
        env,
    )
    assert second.returncode == 0, second.stderr
    assert second.stdout.strip() == "[0.6 0.8]"
    assert second.stderr == ""
