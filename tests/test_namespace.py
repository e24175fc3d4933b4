"""The public tiers of the package, pinned: every public name of each, nothing more.

The top level (``apfnav``) and each subpackage users touch (``apfnav.laws``, ``apfnav.bench``,
``apfnav.sweep``, ``apfnav.viz``) declare their public names in one place, imported on first
use. Adding or removing a public name is a decision: it fails here until the list below (and
the CHANGELOG) says so. Every other module is the package's own.
"""

from __future__ import annotations

import ast
import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "apfnav"

#: Every public name of every tier.
PUBLIC = {
    "apfnav": [
        "BUILTIN",
        "BatchResult",
        "Navigator",
        "Result",
        "RobotResult",
        "RunOptions",
        "Scenario",
        "ScenarioBatch",
        "ScenarioError",
        "__version__",
        "bench",
        "builtin",
        "laws",
        "load_scenario",
        "parse_scenario",
        "simulate",
        "simulate_batch",
        "sweep",
        "viz",
        "with_method",
    ],
    "apfnav.laws": [
        "SIDE_CODES",
        "attraction",
        "attraction_potential",
        "follower_attraction",
        "obstacle_force",
        "perpendicular",
        "perpendicular_direction",
        "repulsion",
        "repulsion_magnitude",
        "repulsion_potential",
        "side_code",
        "total_force",
        "unit",
        "warm",
    ],
    "apfnav.bench": [
        "BenchResult",
        "Case",
        "METHODS",
        "Method",
        "Run",
        "SUITES",
        "Suite",
        "barn",
        "build_suite",
        "register",
        "run",
    ],
    "apfnav.sweep": [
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
    ],
    "apfnav.viz": [
        "animation",
        "build_report",
        "force_field",
        "plot_field",
        "plot_follower_distance",
        "plot_goal_distance",
        "plot_paths",
        "plot_run",
        "plot_scene",
        "plot_success",
        "potential_field",
        "render_report",
        "replay_record",
        "save_animation",
        "save_field_figure",
        "save_gallery",
        "save_paths_figure",
        "save_success_figure",
        "write_report",
    ],
}

TIERS = sorted(PUBLIC)


def _fresh(code: str) -> list[object]:
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=600, check=False
    )
    assert out.returncode == 0, out.stderr
    value: list[object] = json.loads(out.stdout.splitlines()[-1])
    return value


@pytest.mark.parametrize("tier", TIERS)
def test_each_tier_declares_exactly_its_public_names(tier: str) -> None:
    module = importlib.import_module(tier)
    assert list(module.__all__) == PUBLIC[tier]
    assert set(PUBLIC[tier]) <= set(dir(module))


@pytest.mark.parametrize("tier", TIERS)
def test_every_public_name_is_its_home_modules_object(tier: str) -> None:
    module = importlib.import_module(tier)
    homes: dict[str, str] = module._HOME
    for name in PUBLIC[tier]:
        home = importlib.import_module(homes[name])
        expected = home if homes[name] == f"{tier}.{name}" else getattr(home, name)
        assert getattr(module, name) is expected, name
        # the home is a module of the layers (or a tier itself): one definition per name
        assert homes[name] in TIERS or not homes[name].startswith("apfnav.laws"), name


@pytest.mark.parametrize("tier", TIERS)
def test_an_unknown_name_is_an_attribute_error_naming_it(tier: str) -> None:
    module = importlib.import_module(tier)
    with pytest.raises(AttributeError, match=f"module '{tier}' has no attribute 'nonesuch'"):
        _ = module.nonesuch
    with pytest.raises(ImportError, match="nonesuch"):
        exec(f"from {tier} import nonesuch", {})


def test_importing_every_tier_loads_nothing_else() -> None:
    heavy = ["numba", "matplotlib", "dask", "distributed", "pyarrow", "jinja2", "pydantic"]
    loaded, modules = _fresh(
        "import json, sys\n"
        "import apfnav, apfnav.laws, apfnav.bench, apfnav.sweep, apfnav.viz\n"
        f"heavy = sorted({{m.split('.')[0] for m in sys.modules}} & set({heavy!r}))\n"
        "mine = sorted(m for m in sys.modules if m.startswith('apfnav'))\n"
        "print(json.dumps([heavy, mine]))"
    )
    assert loaded == []
    assert modules == sorted([*TIERS, "apfnav._lazy"])


def test_from_apfnav_import_laws_gives_the_public_laws() -> None:
    from apfnav import laws
    from apfnav.engine import forces
    from apfnav.physics import laws as physics_laws

    assert laws.__name__ == "apfnav.laws"  # the real subpackage, not an alias of another
    assert laws.total_force is forces.total_force
    assert laws.obstacle_force is physics_laws.obstacle_force
    force = laws.obstacle_force([0.0, 0.0], [3.0, 4.0], k_r=1.0, radius=0.0, epsilon=0.0)
    # eq (7) at d = 5, d_s = 0: k_r / d**2 = 1/25, pointing away from the obstacle
    assert force.tolist() == pytest.approx([-0.6 / 25, -0.8 / 25])


def test_the_physics_laws_no_longer_hand_over_to_the_engine() -> None:
    from apfnav.physics import laws as physics_laws

    assert "total_force" not in physics_laws.__all__
    assert not hasattr(physics_laws, "__getattr__")


def _is_module(root: Path, dotted: str) -> bool:
    path = root.parent.joinpath(*dotted.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def private_imports(root: Path) -> list[str]:
    """Every underscore name one module of the package imports from another.

    ``from apfnav.x import _name`` where ``_name`` is not a module: a private helper used
    across modules (a private *module*, such as ``physics/_cache.py``, is the package's own).
    """
    found = []
    for path in sorted(root.rglob("*.py")):
        tree = ast.parse(path.read_text("utf-8"))
        for node in ast.walk(tree):
            if not (isinstance(node, ast.ImportFrom) and node.level == 0 and node.module):
                continue
            if node.module.split(".")[0] != "apfnav":
                continue
            for alias in node.names:
                name = alias.name
                private = name.startswith("_") and not name.startswith("__")
                if private and not _is_module(root, f"{node.module}.{name}"):
                    found.append(f"{path.relative_to(root).as_posix()}: {node.module}.{name}")
    return found


#: Underscore names imported across modules today (102 before the tiers): no more. Most are
#: the compiled physics (its scalar laws, re-exported by ``physics/laws.py`` for the kernels,
#: and the navigator's one-step entry, ``physics/stepper.py``, which runs the loop's own
#: ``_advance``: 4); lower it as they go.
MAX_PRIVATE_IMPORTS = 89


def test_underscore_names_imported_across_modules_do_not_grow() -> None:
    found = private_imports(PACKAGE)
    assert len(found) <= MAX_PRIVATE_IMPORTS, "\n".join(found)
    # the count is pinned: lower MAX_PRIVATE_IMPORTS with every one removed
    assert len(found) == MAX_PRIVATE_IMPORTS, len(found)


def test_a_new_private_import_is_counted(tmp_path: Path) -> None:
    copy = tmp_path / "apfnav"
    (copy / "world").mkdir(parents=True)
    (copy / "physics").mkdir()
    (copy / "physics" / "_cache.py").write_text("", "utf-8")
    (copy / "world" / "x.py").write_text(
        "from apfnav.physics import _cache\n"  # a private module: not counted
        "from apfnav.physics.scalar import _lit, unit\n"  # _lit: counted
        "from apfnav.world.base import __all__\n",  # a dunder: not counted
        "utf-8",
    )
    assert private_imports(copy) == ["world/x.py: apfnav.physics.scalar._lit"]
