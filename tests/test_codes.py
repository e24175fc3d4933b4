"""The integer codes, named once in plain Python (``apfnav.physics.codes``).

The values are those the compiled loop and the golden results were made with; the old names
in the modules that used to define them are the same objects; the module loads neither NumPy
nor Numba.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

from apfnav.physics import codes

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "apfnav"


def test_the_codes_keep_their_values() -> None:
    assert codes.SIDE_CODES == {"right": 1, "left": -1, None: 0, "classic": 0}
    assert codes.STEER_SIDE_CODES == {"right": 1, "left": -1, None: 0, "classic": 0, "auto": 2}
    assert codes.LAW_CODES == {"paper": 0, "tangential": 1, "khatib": 2}
    assert codes.ESCAPE_CODES == {"none": 0, "switch": 1, "follow": 2}
    assert codes.STALL_KINDS == (None, "standstill", "oscillation", "no_progress")
    assert [codes.STALL_KINDS[c] for c in (codes.STALL_STANDSTILL, codes.STALL_NO_PROGRESS)] == [
        "standstill",
        "no_progress",
    ]
    assert codes.STATUSES == ("collided", "stalled", "reached", "max_iterations")
    named = [codes.STATUS_COLLIDED, codes.STATUS_STALLED, codes.STATUS_REACHED]
    assert [codes.STATUSES[c] for c in named] == ["collided", "stalled", "reached"]
    assert codes.STATUSES[codes.STATUS_MAX_ITERATIONS] == "max_iterations"
    assert codes.GUIDE_STATUSES == ("route", "no_route", "not_used")
    assert codes.OBSTACLE_KINDS == ("disc", "polygon", "moving")


def test_the_old_names_are_the_same_objects() -> None:
    from apfnav.analysis import status
    from apfnav.physics import force, kernel, laws, schema, steer
    from apfnav.sweep import design

    assert laws.SIDE_CODES is codes.SIDE_CODES
    assert steer.ESCAPE_CODES is codes.ESCAPE_CODES and steer.SIDE_AUTO == codes.SIDE_AUTO
    assert force.LAW_CODES is codes.LAW_CODES and kernel.LAW_CODES is codes.LAW_CODES
    assert schema.STALL_KINDS is codes.STALL_KINDS
    assert status.STATUSES is codes.STATUSES and status.GUIDE_STATUSES is codes.GUIDE_STATUSES
    assert design.SIDE_CODES is codes.STEER_SIDE_CODES


def test_the_codes_are_plain_python() -> None:
    tree = ast.parse((PACKAGE / "physics" / "codes.py").read_text("utf-8"))
    imported = {
        (n.module or "") if isinstance(n, ast.ImportFrom) else a.name
        for n in ast.walk(tree)
        if isinstance(n, ast.Import | ast.ImportFrom)
        for a in n.names
    }
    assert imported == {"__future__", "typing"}
    probe = "import sys, apfnav.physics.codes; print(sorted({'numba', 'numpy'} & set(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert out.stdout == "[]\n"


def test_no_module_defines_a_code_table_of_its_own() -> None:
    # every ``*_CODES`` table is defined in codes.py; elsewhere only imported (or aliased)
    for path in PACKAGE.rglob("*.py"):
        if path.name == "codes.py":
            continue
        for node in ast.walk(ast.parse(path.read_text("utf-8"))):
            if isinstance(node, ast.Assign | ast.AnnAssign):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                for t in targets:
                    if isinstance(t, ast.Name) and t.id.endswith("_CODES"):
                        assert isinstance(node.value, ast.Name), f"{path}: {t.id}"
