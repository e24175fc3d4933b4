"""Animations: frames and artists' data against the trajectory, GIF frame counts read back
with pillow, the writer checks of the CLI (issue 11, item 1)."""

from __future__ import annotations

import itertools
from pathlib import Path
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from PIL import Image

from apfnav import Result, builtin, simulate
from apfnav.cli import main
from apfnav.viz.animate import animation, frame_indices, save_animation


@pytest.fixture(scope="module")
def s2() -> Result:
    return simulate(builtin("paper-2"))


def test_frame_indices() -> None:
    assert frame_indices(101) == list(range(101))
    assert frame_indices(101, every=7) == [*range(0, 101, 7), 100]
    assert frame_indices(1) == [0]
    with pytest.raises(ValueError, match="every"):
        frame_indices(5, every=0)


def test_every_frame_draws_the_trajectory(s2: Result) -> None:
    art = animation(s2, forces=True)
    assert art.frames == list(range(s2.iterations + 1))
    for n in (0, 1, 17, 46, 100):
        art.update(n)
        k = art.frames[n]
        for i in range(2):
            np.testing.assert_array_equal(art.centres[i].get_xydata(), s2.trajectory[k : k + 1, i])
            np.testing.assert_array_equal(art.trails[i].get_xydata(), s2.trajectory[: k + 1, i])
        assert art.forces is not None
        expected = s2.force[k] if k < s2.iterations else np.zeros((2, 2))
        np.testing.assert_array_equal(art.forces.get_offsets(), s2.trajectory[k])
        np.testing.assert_array_equal(art.forces.U, s2.scenario.dt * expected[:, 0])
        np.testing.assert_array_equal(art.forces.V, s2.scenario.dt * expected[:, 1])
        assert f"iteration {k:>3}/100" in art.counter.get_text()
    assert art.discs == [None, None]  # the paper's robots have no radius: markers


def test_trail_and_every(s2: Result) -> None:
    art = animation(s2, every=10, trail=5)
    assert art.frames == [*range(0, 101, 10)]
    art.update(3)
    np.testing.assert_array_equal(art.trails[1].get_xydata(), s2.trajectory[26:31, 1])


def test_goal_tolerance_and_obstacles_are_drawn(s2: Result) -> None:
    art = animation(s2)
    assert art.scene.tolerance.get_radius() == s2.scenario.goal.tolerance
    assert tuple(art.scene.tolerance.center) == s2.scenario.goal.position
    drawn = [tuple(a.get_xydata()[0]) for a in art.scene.obstacles]  # type: ignore[attr-defined]
    assert drawn == [o.position for o in s2.scenario.obstacles]


def test_radius_headings_and_moving_obstacles_plug_in(s2: Result) -> None:
    """Robots with a radius, results with headings and moving obstacles (fields other
    issues add) are drawn when present: a stand-in result that has them."""
    s = s2.scenario
    robots = [
        SimpleNamespace(**{**r.model_dump(), "radius": 1.5, "kinematics": "unicycle"})
        for r in s.robots
    ]
    obstacles = [o.model_copy(update={"radius": 1.0}) for o in s.obstacles]
    scenario = s.model_copy(update={"robots": robots, "obstacles": obstacles})
    step = np.diff(s2.trajectory, axis=0, append=s2.trajectory[-1:])
    heading = np.arctan2(step[..., 1], step[..., 0])
    moving = (
        np.array([o.position for o in s.obstacles])[None] + np.linspace(0, 5, 101)[:, None, None]
    )
    fake = SimpleNamespace(
        scenario=scenario,
        trajectory=s2.trajectory,
        force=s2.force,
        method=s2.method,
        side=s2.side,
        heading=heading,
        obstacle_trajectory=moving,
    )
    art = animation(fake)  # type: ignore[arg-type]
    art.update(20)
    for i in range(2):
        disc = art.discs[i]
        assert disc is not None and disc.get_radius() == 1.5
        np.testing.assert_array_equal(disc.center, s2.trajectory[20, i])
    assert art.headings is not None
    np.testing.assert_allclose(
        np.arctan2(art.headings.V, art.headings.U), heading[20], rtol=0, atol=1e-12
    )
    centres = [a.center for a in art.scene.obstacles]  # type: ignore[attr-defined]
    np.testing.assert_array_equal(centres, moving[20])


def test_point_robots_get_no_heading_arrow(s2: Result) -> None:
    # the engine keeps a heading for every robot; a holonomic robot's means nothing drawn
    assert s2.heading is not None
    art = animation(s2, forces=True)
    assert art.headings is None
    assert art.forces is not None


def test_only_unicycles_get_heading_arrows_under_the_forces() -> None:
    s = builtin("unicycle-pair")
    robots = [s.robots[0], s.robots[1].model_copy(update={"kinematics": "holonomic"})]
    mixed = s.model_copy(update={"robots": robots})
    result = simulate(s)
    fake = SimpleNamespace(**{k: getattr(result, k) for k in ("trajectory", "force", "heading")})
    fake.scenario, fake.method, fake.side = mixed, result.method, result.side
    art = animation(fake, forces=True)  # type: ignore[arg-type]
    art.update(30)
    assert art.headings is not None and art.forces is not None
    np.testing.assert_array_equal(art.headings.get_offsets(), result.trajectory[30, :1])
    np.testing.assert_allclose(
        np.arctan2(art.headings.V, art.headings.U), result.heading[30, :1], atol=1e-12
    )
    assert art.forces.get_zorder() > art.headings.get_zorder()  # forces drawn over them
    labels = art.ax.get_legend_handles_labels()[1]
    assert "heading" in labels and "force × dt" in labels


def test_gif_has_one_frame_per_shown_position(s2: Result, tmp_path: Path) -> None:
    out = save_animation(s2, tmp_path / "run.gif", every=9, dpi=40.0)
    with Image.open(out) as gif:
        assert gif.format == "GIF"
        assert gif.n_frames == len(frame_indices(101, every=9)) == 13
    assert [p.name for p in tmp_path.iterdir()] == ["run.gif"]


def test_cli_animate_paper_2_one_frame_per_iteration(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "paper-2.gif"
    assert main(["animate", "paper-2", "--out", str(out)]) == 0
    with Image.open(out) as gif:
        assert gif.n_frames == 101  # 100 iterations and the start
        assert gif.info["duration"] == 100  # 10 frames per second
    captured = capsys.readouterr()
    assert captured.out == f"wrote {out} (101 frames)\n"
    assert captured.err == ""  # not a terminal: no progress bar


def test_cli_animate_progress_on_a_terminal(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import sys

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    out = tmp_path / "a.gif"
    assert main(["animate", "paper-2", "--every", "25", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "animating" in err and "5/5" in err


def test_cli_animate_replays_a_result_json(tmp_path: Path) -> None:
    js = tmp_path / "r.json"
    assert main(["run", "paper-1", "--method", "classic", "--json", str(js)]) == 0
    out = tmp_path / "r.gif"
    argv = ["animate", str(js), "--out", str(out), "--every", "20", "--field", "--dpi", "50"]
    assert main(argv) == 0
    with Image.open(out) as gif:
        assert gif.n_frames == 6
        assert gif.size == (380, 280)  # 7.6 x 5.6 inches at 50 dots per inch


def test_cli_mp4_without_ffmpeg_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from matplotlib import animation as mpl_animation

    monkeypatch.setattr(mpl_animation.writers, "is_available", lambda name: False)
    out = tmp_path / "run.mp4"
    assert main(["animate", "paper-2", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "ffmpeg" in err and ".mp4" in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["animate", "paper-2", "--out", "run.avi"], "not a .gif or .mp4"),
        (["animate", "paper-2", "--out", "run.gif", "--every", "0"], "--every"),
        (["animate", "nowhere", "--out", "run.gif"], "nowhere"),
    ],
)
def test_cli_animate_bad_input(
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


def test_result_animate(s2: Result, tmp_path: Path) -> None:
    art = s2.animate(every=50)
    assert art.frames == [0, 50, 100]
    path = s2.animate(tmp_path / "a.gif", every=50, dpi=30.0)
    with Image.open(path) as gif:
        assert gif.n_frames == 3


def test_atomic_path_keeps_the_suffix_a_writer_needs(tmp_path: Path) -> None:
    from apfnav.io.atomic import atomic_path

    with atomic_path(tmp_path / "run.gif", suffix=".gif") as tmp:
        assert tmp.suffix == ".gif" and tmp.parent == tmp_path and tmp.name != "run.gif"
        tmp.write_bytes(b"GIF89a")
    assert [p.name for p in tmp_path.iterdir()] == ["run.gif"]


# --- frames are streamed: written as they are drawn, none held (memory bounded in frames) ---


def _live_images() -> int:
    import gc

    count = 0
    for o in gc.get_objects():
        try:
            count += isinstance(o, Image.Image)
        except ReferenceError:  # a dead weak proxy (of another test's objects) among them
            continue
    return count


def test_gif_frames_are_written_as_they_are_drawn_and_not_held(s2: Result, tmp_path: Path) -> None:
    # a long run must not need memory proportional to frames x pixels: after frame k the
    # file already holds the frames before it, and the writer keeps no list of images
    sizes: list[int] = []
    held: list[int] = []
    final = tmp_path / "run.gif"

    def tick(_: int) -> None:
        (tmp,) = [p for p in tmp_path.iterdir() if p != final]  # the atomic write's file
        sizes.append(tmp.stat().st_size)
        if len(sizes) % 20 == 0:
            held.append(_live_images())

    before = _live_images()
    save_animation(s2, final, dpi=30.0, progress=tick)
    assert len(sizes) == 101
    # strictly growing: each frame reached the file when it was drawn (before the next one)
    assert all(b > a for a, b in itertools.pairwise(sizes))
    assert max(held) - before <= 4, held  # a frame or two in flight, never one per frame
    with Image.open(final) as gif:
        assert gif.n_frames == 101
        # the last frame decodes to what the figure showed: the robots at their end
        gif.seek(100)
        last = np.asarray(gif.convert("RGB"))
    art = animation(s2, dpi=30.0)
    art.update(len(art.frames) - 1)
    art.figure.canvas.draw()
    drawn = np.asarray(art.figure.canvas.buffer_rgba())[..., :3]
    assert last.shape == drawn.shape
    close = np.abs(last.astype(int) - drawn.astype(int)).max(axis=-1) <= 48
    assert close.mean() > 0.99  # a 256-colour palette per changed region


def test_an_animation_interrupted_before_its_first_frame_writes_nothing(
    s2: Result, tmp_path: Path
) -> None:
    # the writer's clean-up on the way out must not fail (there is no frame to write)
    from apfnav.io.signals import Interrupted

    def stop(_: int) -> None:
        raise Interrupted(15)

    with pytest.raises(Interrupted):
        save_animation(s2, tmp_path / "run.gif", dpi=30.0, progress=stop)
    assert list(tmp_path.iterdir()) == []
