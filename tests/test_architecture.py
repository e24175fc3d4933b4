"""The layers of the package: imports point inward only (README, "Architecture").

Every module of ``src/apfnav`` is parsed (nothing is imported) and each ``import`` of an
apfnav module, at the top or inside a function, is checked against the order of the layers
below. The physics imports NumPy and Numba only; nothing below ``viz`` imports matplotlib;
nothing below ``cli`` imports click.
"""

from __future__ import annotations

import ast
import shutil
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "apfnav"

#: The layers, innermost first. A module may import its own layer and the ones before it.
LAYERS = ("io", "physics", "world", "analysis", "engine", "viz", "paper", "bench", "sweep", "cli")

#: Upward imports that are allowed, each with its reason: (importing module, imported layer).
ALLOWED_UP = {
    # Result.plot only hands over to the plotting module (python-control's pattern), lazily
    ("apfnav.analysis.result", "viz"),
}

#: Subpackages of the facade, beside ``apfnav/__init__.py``: public tiers that declare names
#: of the layers (``apfnav.laws``: the physics' laws and the engine's ``total_force``); no
#: layer imports them.
FACADE_PACKAGES = {"laws"}

#: Third-party packages each layer may import (besides the standard library and NumPy).
THIRD_PARTY_ONLY = {"physics": {"numpy", "numba"}, "io": set()}
#: Packages that only the layers from the named one up may import.
FROM_LAYER = {"matplotlib": "viz", "jinja2": "viz", "click": "cli"}


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def layer_of(module: str) -> str | None:
    """The layer of an apfnav module, ``None`` for the package's own top files."""
    parts = module.split(".")
    if len(parts) < 2:
        return None
    name = parts[1]
    if name in LAYERS:
        return name
    return None  # apfnav/__init__, __main__, laws/: the facade around the layers


def imports_of(path: Path) -> list[tuple[str, int]]:
    """Every module imported by the file at ``path`` (absolute names), with its line.

    Imports under ``if TYPE_CHECKING:`` are left out: they never run.
    """
    tree = ast.parse(path.read_text("utf-8"), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            node.body = []
    found: list[tuple[str, int]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module in ("apfnav", *(f"apfnav.{x}" for x in LAYERS)):
                # from apfnav.physics import laws: the modules named
                found += [(f"{node.module}.{alias.name}", node.lineno) for alias in node.names]
            else:
                found.append((node.module, node.lineno))
    return found


#: Top-level modules of the package that any layer may import (they import no layer).
BASE = {"apfnav._version", "apfnav._extras", "apfnav._lazy"}


def violations(root: Path) -> list[str]:
    """Every import of the package at ``root`` that breaks the layering, as messages."""
    problems: list[str] = []
    for path in sorted(root.rglob("*.py")):
        module = _module_name(path, root)
        mine = layer_of(module)
        if mine is None:
            continue
        rank = LAYERS.index(mine)
        for name, line in imports_of(path):
            where = f"{path.relative_to(root.parent)}:{line}"
            top = name.split(".")[0]
            if top == "apfnav":
                theirs = layer_of(name)
                if name in BASE:
                    continue
                if theirs is None:
                    if mine != "cli":  # the facade imports every layer: only cli sits above it
                        problems.append(f"{where}: {module} imports the facade {name}")
                elif LAYERS.index(theirs) > rank and (module, theirs) not in ALLOWED_UP:
                    problems.append(f"{where}: {module} ({mine}) imports {name} ({theirs})")
                continue
            if top in sys.stdlib_module_names or top == "__future__":
                continue
            only = THIRD_PARTY_ONLY.get(mine)
            if only is not None and top not in only:
                problems.append(f"{where}: {module} ({mine}) imports {top}")
            floor = FROM_LAYER.get(top)
            if floor is not None and rank < LAYERS.index(floor):
                problems.append(f"{where}: {module} ({mine}) imports {top}")
    return problems


def test_every_import_points_inward() -> None:
    assert violations(PACKAGE) == []


def test_every_subpackage_is_a_layer() -> None:
    folders = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert folders <= set(LAYERS) | FACADE_PACKAGES
    assert folders >= FACADE_PACKAGES
    # the top of the package holds only the facade, its lazy loader, the version and the
    # check of the optional extras;
    # the command line is the package cli/, on top of every layer
    tops = {p.name for p in PACKAGE.glob("*.py")}
    assert tops == {"__init__.py", "__main__.py", "_extras.py", "_lazy.py", "_version.py"}
    assert "cli" in folders
    # a facade subpackage is its __init__.py alone: the code it names lives in the layers
    for name in FACADE_PACKAGES:
        assert [p.name for p in (PACKAGE / name).glob("*.py")] == ["__init__.py"]


@pytest.mark.parametrize(
    ("target", "line", "expected"),
    [
        ("physics/laws.py", "from apfnav.world import scenario", "imports apfnav.world"),
        ("world/model.py", "from apfnav.engine.simulate import simulate", "imports apfnav.engine"),
        ("engine/batch.py", "import matplotlib.pyplot", "imports matplotlib"),
        ("analysis/result.py", "import click", "imports click"),
        ("physics/grid.py", "import pydantic", "imports pydantic"),
        ("io/atomic.py", "import numpy", "imports numpy"),
        ("world/registry.py", "from apfnav import simulate", "imports the facade"),
        ("physics/laws.py", "from apfnav import laws", "imports the facade"),
        ("engine/forces.py", "from apfnav.laws import attraction", "imports the facade"),
        ("physics/laws.py", "from apfnav.engine.forces import total_force", "apfnav.engine"),
    ],
)
def test_an_upward_import_is_caught(tmp_path: Path, target: str, line: str, expected: str) -> None:
    copy = tmp_path / "apfnav"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert violations(copy) == []
    path = copy / target
    path.write_text(path.read_text("utf-8") + f"\n\ndef _late() -> None:\n    {line}\n", "utf-8")
    found = violations(copy)
    assert len(found) == 1
    assert expected in found[0]
    assert target in found[0]


def test_the_readme_architecture_matches_the_folders() -> None:
    readme = (PACKAGE.parents[1] / "README.md").read_text("utf-8")
    section = readme.split("## Architecture", 1)[1].split("\n## ", 1)[0]
    listed = [
        line.split("`")[1].removeprefix("apfnav.").removesuffix("/").removesuffix(".py")
        for line in section.splitlines()
        if line.startswith(("- `", "1. `")) or (line[:1].isdigit() and "`" in line)
    ]
    assert listed == list(LAYERS)


def test_the_cache_stamp_covers_every_compiled_module_in_every_subpackage(tmp_path: Path) -> None:
    from apfnav.physics import _cache

    copy = tmp_path / "apfnav"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = _cache.package_digest(copy)
    assert before == _cache.package_digest(PACKAGE)
    compiled = sorted(
        p.relative_to(copy).as_posix() for p in copy.rglob("*.py") if b"numba" in p.read_bytes()
    )
    assert {
        "physics/scalar.py",  # the laws, compiled
        "physics/ufuncs.py",  # the laws as NumPy ufuncs (laws.py, their checked API, calls them)
        "physics/kernel.py",
        "physics/metrics.py",
        "physics/structs.py",  # the tables' dtypes are compiled into every signature
    } <= set(compiled)
    for name in compiled:  # an edit of any compiled module, wherever it lives, changes it
        path = copy / name
        original = path.read_bytes()
        path.write_bytes(original + b"\n# edited\n")
        assert _cache.package_digest(copy) != before, name
        path.write_bytes(original)
    (copy / "cli" / "__init__.py").write_text("# not compiled: no effect\n", "utf-8")
    assert _cache.package_digest(copy) == before


#: Longest module, in lines: "no module over about 500 lines" (split by concept, not by size).
MAX_MODULE_LINES = 520


def too_long(root: Path, limit: int = MAX_MODULE_LINES) -> dict[str, int]:
    """The modules of the package at ``root`` longer than ``limit`` lines, with their length."""
    found = {}
    for path in sorted(root.rglob("*.py")):
        lines = len(path.read_text("utf-8").splitlines())
        if lines > limit:
            found[path.relative_to(root).as_posix()] = lines
    return found


def test_no_module_is_over_about_500_lines() -> None:
    assert too_long(PACKAGE) == {}


def test_a_long_module_is_caught(tmp_path: Path) -> None:
    copy = tmp_path / "apfnav"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert too_long(copy) == {}
    path = copy / "world" / "registry.py"
    text = path.read_text("utf-8")
    padding = MAX_MODULE_LINES + 1 - len(text.splitlines())
    path.write_text(text + "\n" * padding, "utf-8")
    assert too_long(copy)["world/registry.py"] == MAX_MODULE_LINES + 1
    assert set(too_long(copy)) == {"world/registry.py"}


def shared_names(root: Path) -> dict[str, list[str]]:
    """Module file names (``__init__.py`` aside) used more than once under ``root``."""
    where: dict[str, list[str]] = {}
    for path in sorted(root.rglob("*.py")):
        if path.name != "__init__.py" and "__pycache__" not in path.parts:
            where.setdefault(path.name, []).append(path.relative_to(root).as_posix())
    return {name: paths for name, paths in where.items() if len(paths) > 1}


def test_no_two_modules_share_a_name() -> None:
    # a name says where a thing lives: `lanes.py` alone, not one in engine/ and one in physics/
    assert shared_names(PACKAGE) == {}


def test_a_shared_module_name_is_caught(tmp_path: Path) -> None:
    copy = tmp_path / "apfnav"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(copy / "physics" / "guide.py", copy / "engine" / "guide.py")
    assert shared_names(copy) == {"guide.py": ["engine/guide.py", "physics/guide.py"]}


def test_the_readme_index_names_files_that_exist() -> None:
    readme = (PACKAGE.parents[1] / "README.md").read_text("utf-8")
    section = readme.split("## Architecture", 1)[1].split("\n## ", 1)[0]
    index = section.split("Where things live", 1)[1]
    rows = [line for line in index.splitlines() if line.startswith("| ") and "`" in line]
    named = [f for row in rows for f in row.split("|")[2].split("`")[1::2]]
    assert len(named) > 40
    assert [f for f in named if not (PACKAGE / f).is_file()] == []


#: Decorators of the compiled kernels (Numba's and the project's wrappers of it).
COMPILED_DECORATORS = {
    "njit",
    "jit",
    "_jit",
    "_inline",
    "_loop_jit",
    "overload",
    "vectorize",
    "guvectorize",
}

#: Longest signature outside the compiled kernels, in parameters (``self`` and ``cls`` aside).
MAX_PARAMETERS = 8

#: The functions over it, each with why (module path: function). Bundle, then shorten this.
MANY_PARAMETERS = {
    # a robot's fields from every table a run may carry (Result's and a batch's, one reader)
    "analysis/fields.py:robot_fields": 9,
    # the public benchmark call: suites, methods, output folder and its run settings
    "bench/runner.py:run": 11,
    # one metric scene of the suites: its name, geometry and detection, built in one call
    "bench/suites.py:_metric_scene": 10,
    # click commands: click passes each option of the command as one keyword
    "cli/bench.py:bench_cmd": 9,
    "cli/pictures.py:animate_cmd": 11,
    # the public batch call: the run's options bundled (RunOptions), its execution keywords
    "engine/batch.py:simulate_batch": 10,
    # the packed tables of a batch, a range of it and the layout's thresholds
    "engine/lane_blocks.py:plan": 9,
    # the public Monte Carlo builder: each padded array of a batch is one keyword
    "engine/packing.py:from_arrays": 18,
}


def _decorators(node: ast.FunctionDef | ast.AsyncFunctionDef) -> set[str]:
    names = set()
    for decorator in node.decorator_list:
        target = decorator.func if isinstance(decorator, ast.Call) else decorator
        while isinstance(target, ast.Attribute):
            names.add(target.attr)
            target = target.value
        if isinstance(target, ast.Name):
            names.add(target.id)
    return names


def long_signatures(root: Path, limit: int = MAX_PARAMETERS) -> dict[str, int]:
    """Functions outside the compiled kernels with more than ``limit`` parameters.

    A compiled kernel is a function under a Numba decorator, or any function of a compiled
    module of ``physics/`` (one that imports Numba or uses those decorators): their tables
    and scratch arrays go one by one, as the compiler takes them.
    """
    found = {}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        tree = ast.parse(path.read_text("utf-8"))
        functions = [
            n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)
        ]
        used = set().union(*(_decorators(f) for f in functions)) if functions else set()
        if rel.startswith("physics/") and (
            b"numba" in path.read_bytes() or used & COMPILED_DECORATORS
        ):
            continue
        for node in functions:
            if _decorators(node) & COMPILED_DECORATORS:
                continue
            a = node.args
            names = [x.arg for x in (*a.posonlyargs, *a.args, *a.kwonlyargs)]
            if names[:1] in (["self"], ["cls"]):
                names = names[1:]
            count = len(names) + (a.vararg is not None) + (a.kwarg is not None)
            if count > limit:
                found[f"{rel}:{node.name}"] = count
    return found


def test_no_function_outside_the_kernels_takes_more_than_8_parameters() -> None:
    # the run overrides travel as one RunOptions; the list above only shrinks
    assert long_signatures(PACKAGE) == MANY_PARAMETERS


def test_a_long_signature_is_caught(tmp_path: Path) -> None:
    copy = tmp_path / "apfnav"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    path = copy / "world" / "registry.py"
    extra = "def _late(a, b, c, d, e, f, g, h, *, i=0) -> None:\n    pass\n"
    path.write_text(path.read_text("utf-8") + "\n\n" + extra, "utf-8")
    kernel = copy / "physics" / "kernel.py"  # a compiled module: its functions are kernels
    kernel.write_text(kernel.read_text("utf-8") + "\n\n" + extra, "utf-8")
    assert long_signatures(copy) == {**MANY_PARAMETERS, "world/registry.py:_late": 9}
