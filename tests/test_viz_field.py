"""The field figure: the simulation's own forces on a grid, the potential they derive from,
and the SAROG trap and its escape in paper scenario 1 (issue 11, item 2)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from apfnav import Result, builtin, parse_scenario, simulate
from apfnav.cli import main
from apfnav.viz.field import force_field, grid_points, plot_field, potential_field


@pytest.fixture(scope="module")
def s2() -> Result:
    return simulate(builtin("paper-2"))


@pytest.mark.parametrize("robot", [0, 1])
def test_field_at_each_recorded_position_is_the_recorded_force(s2: Result, robot: int) -> None:
    s = s2.scenario
    # every robot of the team at once, one snapshot per iteration: (iterations, 2)
    field = np.array(
        [
            force_field(
                s, s2.trajectory[k, robot], robot=robot, positions=s2.trajectory[k], side="right"
            )
            for k in range(s2.iterations)
        ]
    )
    moving = slice(None) if robot == 1 else slice(0, s2.robots[0].reached_at)  # leader holds
    np.testing.assert_allclose(field[moving], s2.force[moving, robot], rtol=1e-12, atol=1e-14)
    assert s2.robots[0].reached_at == 46  # the held leader's recorded force is 0 from here


def test_classic_field_is_minus_the_gradient_of_the_potential() -> None:
    s = builtin("paper-2")
    snap = np.array([r.start for r in s.robots])
    pts = np.array([[5.0, 30.0], [35.0, 10.0], [15.0, 14.0], [-8.0, -3.0]])
    h = 1e-6
    for i in range(2):
        grad = np.stack(
            [
                (
                    potential_field(s, pts + h * e, robot=i, positions=snap)  # type: ignore[operator]
                    - potential_field(s, pts - h * e, robot=i, positions=snap)
                )
                / (2 * h)
                for e in np.eye(2)
            ],
            axis=-1,
        )
        force = force_field(s, pts, robot=i, positions=snap, side=None)
        np.testing.assert_allclose(-grad, force, rtol=1e-5, atol=1e-7)


def test_potential_is_undefined_inside_safety_distances_and_with_a_cutoff() -> None:
    data = {
        "name": "disc",
        "forces": {"safety_distance": 1.0},
        "goal": {"position": [10.0, 0.0]},
        "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0]}],
        "obstacles": [{"position": [5.0, 0.0], "radius": 1.0}],
    }
    s = parse_scenario(data)
    u = potential_field(s, [[5.0, 1.9], [5.0, 2.1], [0.0, 0.0]])
    assert u is not None
    assert np.isnan(u[0]) and np.isfinite(u[1:]).all()
    cut = parse_scenario({**data, "forces": {"influence_radius": 3.0}})
    assert potential_field(cut, [[0.0, 0.0]]) is None


def test_grid_points_cover_the_bounds() -> None:
    x, y, pts = grid_points((-1.0, 3.0, 0.0, 2.0), resolution=9)
    assert (x[0], x[-1], y[0], y[-1]) == (-1.0, 3.0, 0.0, 2.0)
    np.testing.assert_array_equal(pts[..., 0], np.broadcast_to(x, pts.shape[:2]))
    np.testing.assert_array_equal(pts[..., 1], np.broadcast_to(y[:, None], pts.shape[:2]))


def test_paper_1_shows_the_trap_and_the_escape() -> None:
    s = builtin("paper-1")
    art = plot_field(s, resolution=61)
    classic, perp = art.panels
    assert (classic.method, perp.method, perp.side) == ("classic", "perpendicular", "right")
    # each panel draws the run of its method
    for panel in art.panels:
        run = simulate(s, method=panel.method, side="right")  # type: ignore[arg-type]
        np.testing.assert_array_equal(panel.path.get_xydata(), run.trajectory[:, 0])
        np.testing.assert_array_equal(panel.end.get_xydata(), run.trajectory[-1:, 0])
    # the trap: the classic run stalls on the diagonal in front of obstacle (30, 30), where
    # the classic force vanishes: a local minimum of the potential
    trap = classic.result.trajectory[-1, 0]
    assert classic.result.status == "stalled"
    assert trap[0] == trap[1] < 30.0
    assert np.hypot(*force_field(s, trap)) < 1e-12
    assert "local minimum" in str(classic.end.get_label())
    # the escape: the perpendicular run leaves the diagonal and reaches the goal
    assert perp.result.status == "reached"
    off = np.abs(perp.result.trajectory[:, 0, 0] - perp.result.trajectory[:, 0, 1])
    assert off.max() > 5.0
    # the streamlines of each panel follow its own field, and the heat map is the potential
    assert len(classic.streams.lines.get_segments()) > 100
    assert classic.shows == "potential" and art.potential is not None
    np.testing.assert_array_equal(
        np.ma.filled(classic.image.get_array(), np.nan), art.potential, strict=False
    )
    x, y = art.x, art.y
    pts = np.stack(np.meshgrid(x, y), axis=-1)
    np.testing.assert_array_equal(perp.force, force_field(s, pts, side="right"))


def test_cli_field_writes_a_valid_svg(tmp_path: Path) -> None:
    out = tmp_path / "field.svg"
    assert main(["field", "paper-1", "--out", str(out), "--resolution", "41"]) == 0
    assert ET.parse(out).getroot().tag == "{http://www.w3.org/2000/svg}svg"
    assert [p.name for p in tmp_path.iterdir()] == ["field.svg"]


def test_cli_field_pdf_of_one_follower(tmp_path: Path) -> None:
    out = tmp_path / "f.pdf"
    argv = ["field", "paper-2", "--robot", "follower", "--at", "30", "--method", "perpendicular"]
    assert main([*argv, "--resolution", "31", "--out", str(out)]) == 0
    assert out.read_bytes().startswith(b"%PDF")


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["field", "paper-1", "--out", "f.gif"], "not a .png, .svg or .pdf"),
        (["field", "paper-2", "--robot", "nobody", "--out", "f.png"], "no robot 'nobody'"),
        (["field", "nowhere.toml", "--out", "f.png"], "nowhere.toml"),
    ],
)
def test_cli_field_bad_input(
    argv: list[str],
    needle: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
