"""One compile, at installation: after ``apfnav warmup`` no command compiles anything."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from apfnav.cli import main
from apfnav.engine.precompile import warm_scenarios, warmup

#: Counts Numba's compiler passes over apfnav code (sent only when it compiles, not loads).
_COUNTER = """
import json
from numba.core import event
seen = []
class Count(event.Listener):
    def on_start(self, ev):
        if str((ev.data or {}).get("module") or "").startswith("apfnav"):
            seen.append((ev.data["qualname"], ev.data["args"]))
    def on_end(self, ev):
        pass
event.register("numba:run_pass", Count())
from apfnav.cli import main
import sys
codes = [main(argv) for argv in ARGVS]
registries = "numba.np.arraymath" in sys.modules  # imported by Numba to compile, not to load
codes += [main(argv) for argv in EXTRA]  # the figures build ufuncs: they take that step
from apfnav.physics import laws  # a ufunc: its wrapper is compiled around the loaded kernel
import apfnav
nav = apfnav.Navigator(apfnav.builtin("unicycle-pair"))  # a navigator's step compiles nothing
nav.step([r.start for r in nav.scenario.robots])
magnitudes = laws.repulsion_magnitude([0.0, 1.0, 3.0], k_r=1.0, epsilon=1.0, influence_radius=2.0)
import numba, numpy as np
@numba.njit
def theirs(a):  # someone else's function, compiled after apfnav's loads
    return np.sum(np.sort(a)) + np.linalg.norm(a)
value = theirs(np.array([3.0, 4.0, 0.0]))
print(json.dumps([codes, sorted(set(seen)), registries, magnitudes.tolist(), value]))
"""


def test_after_warmup_run_batch_and_float32_compile_nothing(tmp_path: Path) -> None:
    done = warmup()
    names = {name for name, _ in done.specialisations}
    assert {"apfnav.physics.kernel.run", "apfnav.physics.metrics.compute"} <= names
    out = str(tmp_path / "out.jsonl")
    argvs = [
        ["run", "paper-1"],
        ["run", "paper-2", "--method", "classic", "--stop-at-stall"],
        ["run", "paper-1", "--json", str(tmp_path / "one.json")],
        ["batch", "paper-1", "paper-2", "--out", out],
        ["batch", "paper-1", "paper-2", "--out", out, "--record", "full"],
        ["batch", "paper-1", "paper-2", "--out", out, "--dtype", "float32"],
        ["batch", "paper-2", "--out", out, "--dtype", "float32", "--record", "every:7"],
        # nine of one shape: the scenario-lane layout
        ["batch", *["paper-2"] * 9, "--out", out],
        ["batch", *["paper-1"] * 9, "--out", out, "--dtype", "float32", "--record", "full"],
        # every obstacle kind, unicycles and formations
        *(["run", name] for name in ("polygon-corridor", "moving-crossing", "unicycle-pair")),
        ["run", "v-formation"],
    ]
    extra = [  # the field figure, the polygon's and the moving disc's included
        ["field", name, "--side", side, "--resolution", "11", "--out", fig]
        for name, side, fig in (
            ("polygon-corridor", "auto", str(tmp_path / "a.png")),
            ("moving-crossing", "left", str(tmp_path / "b.png")),
            ("paper-2", "right", str(tmp_path / "c.png")),
        )
    ]
    code = _COUNTER.replace("ARGVS", repr(argvs)).replace("EXTRA", repr(extra))
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=600, check=False
    )
    assert proc.returncode == 0, proc.stderr
    codes, compiled, registries, magnitudes, value = json.loads(proc.stdout.splitlines()[-1])
    assert codes == [0] * (len(argvs) + len(extra))
    assert compiled == []
    # loading from the cache skipped the compiler's registries; a compile still has them
    assert registries is False
    assert magnitudes == [1.0, 0.25, 0.0]
    assert value == 12.0
    assert "compiling kernels" not in proc.stderr


def test_a_second_warmup_compiles_nothing_and_lists_the_same_kernels() -> None:
    first = warmup()
    second = warmup()
    assert second.compiled == 0
    assert second.specialisations == first.specialisations or set(second.specialisations) <= set(
        first.specialisations
    )


def test_the_warmup_scenarios_collide_and_use_the_spatial_index() -> None:
    from apfnav import simulate
    from apfnav.physics.grid import GRID_MIN_OBSTACLES

    by_name = {s.name: s for s in warm_scenarios()}
    assert simulate(by_name["warmup-collision"]).status == "collided"
    crowded = by_name["warmup-grid"]
    assert len(crowded.obstacles) >= GRID_MIN_OBSTACLES
    assert crowded.forces.influence_radius < float("inf")


def test_the_warmup_command_reports_what_is_ready(capsys: object) -> None:
    assert main(["warmup", "--list"]) == 0
    text = capsys.readouterr().out  # type: ignore[attr-defined]
    assert text.startswith("apfnav warmup: ")
    assert "apfnav.physics.kernel.run (" in text
