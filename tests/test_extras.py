"""The optional extras: without them the core runs, and what needs them says which to install.

``pip install apfnav`` leaves out Dask, distributed, pyarrow (``apfnav[sweep]``) and Jinja2
(``apfnav[report]``). Each test runs a fresh interpreter in which those modules are blocked
(``sys.modules[name] = None``: ``import name`` then raises ``ImportError``, as when it is not
installed) and checks that simulations and ``apfnav run`` work, and that ``apfnav sweep``,
``apfnav report`` and ``apfnav bench --html`` exit 2 with one line naming the extra, before
anything is read or written; the Python API raises an ``ImportError`` of the same text.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from apfnav._extras import EXTRAS, MissingExtraError, require

ROOT = Path(__file__).resolve().parents[1]
SWEEP = "apfnav sweep needs the 'sweep' extra: pip install 'apfnav[sweep]'"
REPORT = "apfnav report needs the 'report' extra: pip install 'apfnav[report]'"
OPTIONAL = ("dask", "distributed", "pyarrow", "jinja2")
PYTHONPATH = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]


def blocked(code: str, *modules: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """Run ``code`` in a fresh interpreter where ``modules`` cannot be imported."""
    prelude = "import sys\n" + "".join(f"sys.modules[{m!r}] = None\n" for m in modules)
    return subprocess.run(
        [sys.executable, "-c", prelude + code],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=cwd,
        env={**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), *PYTHONPATH])},
        check=False,
    )


def cli(args: list[str], *modules: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``apfnav ARGS`` (through :func:`apfnav.cli.main`) with ``modules`` blocked."""
    return blocked(f"from apfnav.cli import main\nsys.exit(main({args!r}))", *modules, cwd=cwd)


def _spec(folder: Path) -> Path:
    base = {
        "name": "tiny",
        "iterations": 20,
        "goal": {"position": [20.0, 20.0]},
        "robots": [{"name": "leader", "role": "leader", "start": [0.0, 0.0]}],
        "obstacles": [{"position": [10.0, 10.0], "radius": 1.0}],
    }
    path = folder / "spec.json"
    path.write_text(json.dumps({"base": base, "axes": {"forces.k_r": [10.0, 100.0]}}), "utf-8")
    return path


@pytest.mark.parametrize("module", ["dask", "distributed", "pyarrow"])
@pytest.mark.parametrize("sub", [[], ["run"], ["status"], ["report"]])
def test_sweep_without_its_extra_exits_2_naming_it(
    tmp_path: Path, module: str, sub: list[str]
) -> None:
    spec = _spec(tmp_path)
    args = {
        (): [str(spec), "--out", "store"],
        ("run",): ["run", str(spec), "--out", "store"],
        ("status",): ["status", "store"],
        ("report",): ["report", "store", "--out", "figures"],
    }[tuple(sub)]
    out = cli(["sweep", *args], module, cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert out.stderr == f"apfnav: error: {SWEEP}\n"
    assert out.stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.json"]  # nothing written


def test_sweep_help_needs_no_extra(tmp_path: Path) -> None:
    out = cli(["sweep", "--help"], *OPTIONAL, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "Needs the 'sweep' extra" in " ".join(out.stdout.split())


def test_report_without_its_extra_exits_2_naming_it(tmp_path: Path) -> None:
    run = cli(["run", "paper-1", "--json", "paper-1.json"], *OPTIONAL, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    out = cli(["report", "paper-1.json", "--out", "report.html"], "jinja2", cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert out.stderr == f"apfnav: error: {REPORT}\n"
    assert not (tmp_path / "report.html").exists()


def test_bench_html_without_the_report_extra_exits_2_before_running(tmp_path: Path) -> None:
    args = ["bench", "sarog", "--limit", "1", "--out", "b", "--html"]
    out = cli(args, "jinja2", cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert out.stderr == (
        "apfnav: error: apfnav bench --html needs the 'report' extra:"
        " pip install 'apfnav[report]'\n"
    )
    assert not (tmp_path / "b").exists()


def test_the_core_runs_without_any_extra(tmp_path: Path) -> None:
    code = (
        "import apfnav\n"
        "r = apfnav.simulate(apfnav.builtin('paper-1'))\n"
        "b = apfnav.simulate_batch([apfnav.builtin('paper-1'), apfnav.builtin('paper-2')])\n"
        "print(r.status, r.leader.reached_at, [s['status'] for s in b.summaries()])\n"
        f"print(sorted(m for m in {OPTIONAL!r} if sys.modules.get(m) is not None))\n"
    )
    out = blocked(code, *OPTIONAL, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    import apfnav

    r = apfnav.simulate(apfnav.builtin("paper-1"))
    b = apfnav.simulate_batch([apfnav.builtin("paper-1"), apfnav.builtin("paper-2")])
    status = [s["status"] for s in b.summaries()]
    assert out.stdout.splitlines() == [f"{r.status} {r.leader.reached_at} {status}", "[]"]


def test_apfnav_run_without_any_extra(tmp_path: Path) -> None:
    out = cli(["run", "paper-1", "--json", "r.json"], *OPTIONAL, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    golden = json.loads((ROOT / "tests" / "data" / "golden" / "paper-1.json").read_text("utf-8"))
    got = json.loads((tmp_path / "r.json").read_text("utf-8"))
    assert got["robots"] == golden["robots"]


@pytest.mark.parametrize(
    ("args", "written"),
    [
        (["bench", "sarog", "--limit", "1", "--out", "b"], "b/summary.json"),
        (["field", "paper-1", "--out", "f.png", "--resolution", "21"], "f.png"),
        (["batch", "paper-1", "paper-2", "--out", "b.jsonl"], "b.jsonl"),
    ],
)
def test_bench_batch_and_figures_without_any_extra(
    tmp_path: Path, args: list[str], written: str
) -> None:
    out = cli(args, *OPTIONAL, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / written).stat().st_size > 0


@pytest.mark.parametrize(
    ("call", "module", "message"),
    [
        ("from apfnav import sweep; sweep.run(SPEC, 'store')", "pyarrow", SWEEP),
        ("from apfnav import sweep; sweep.open_store('store')", "dask", SWEEP),
        ("from apfnav import sweep; sweep.load('store')", "distributed", SWEEP),
        ("from apfnav.sweep.store_figures import report; report('store', 'f')", "pyarrow", SWEEP),
        ("from apfnav.viz.report import write_report as w; w([], 'r.html')", "jinja2", REPORT),
    ],
)
def test_the_api_raises_an_import_error_of_the_same_text(
    tmp_path: Path, call: str, module: str, message: str
) -> None:
    code = (
        f"SPEC = {str(_spec(tmp_path))!r}\n"
        "try:\n"
        f"    {call}\n"
        "except ImportError as err:\n"
        "    print(type(err).__name__, err.name, str(err), sep='|')\n"
    )
    out = blocked(code, module, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout == f"MissingExtraError|{module}|{message}\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.json"]


def test_require_finds_installed_extras_and_names_the_first_missing_module(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    require("sweep")  # the test environment has every extra
    require("report")
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(MissingExtraError, match=r"^apfnav sweep needs the 'sweep' extra") as err:
        require("sweep")
    assert err.value.name == "distributed"
    assert isinstance(err.value, ImportError)


def test_the_extras_are_declared_as_the_check_knows_them() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))["project"]
    core = " ".join(project["dependencies"]).lower()
    for module in OPTIONAL:
        assert module not in core, module  # not a hard requirement
    extras = project["optional-dependencies"]
    assert extras["sweep"] == ["dask[distributed]>=2024.1", "pyarrow>=15"]
    assert extras["report"] == ["Jinja2>=3.1"]
    assert "apfnav[sweep,report]" in extras["dev"]  # the dev install keeps everything
    assert EXTRAS == {"sweep": ("dask", "distributed", "pyarrow"), "report": ("jinja2",)}
