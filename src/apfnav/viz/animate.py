"""Animations of a run: robots moving over the scene, with trails, a counter and forces.

:func:`animation` draws the artists of a run, and :meth:`AnimationArtists.movie` animates
them with :class:`matplotlib.animation.FuncAnimation`; :func:`save_animation` writes the
frames atomically, a GIF with pillow or an MP4 with ffmpeg (when matplotlib finds an ffmpeg
writer; otherwise :class:`MissingWriterError` says what is missing).

Frame ``n`` shows the positions ``trajectory[frames[n]]``: every iteration (the start
included) or every ``every``-th, and always the last position (see :func:`frame_indices`).
Each robot is a disc of its radius (robots without a radius, as in the paper, are a marker
at the centre; a ``radius`` field on the scenario's robots is drawn when present); each
unicycle robot has an arrow of its heading (``heading`` in the legend) when the result records
headings (a ``heading`` array, shape ``(iterations + 1, R)``, in radians; a holonomic robot's
heading is not drawn, as it does not steer it), under the force arrows, and obstacles move
when the result records their positions (an ``obstacle_trajectory`` array, shape
``(iterations + 1, M, 2)``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from apfnav.io.atomic import atomic_path
from apfnav.viz.canvas import figure
from apfnav.viz.scene import SceneArtists, outside_legend, plot_scene, robot_colour

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.animation import FuncAnimation
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle
    from matplotlib.quiver import Quiver
    from matplotlib.text import Text

    from apfnav.analysis.result import Result

__all__ = [
    "ANIMATION_SUFFIXES",
    "AnimationArtists",
    "MissingWriterError",
    "animation",
    "check_animation_path",
    "frame_indices",
    "save_animation",
]

#: The animation formats written, chosen by the file's suffix.
ANIMATION_SUFFIXES = (".gif", ".mp4")


class MissingWriterError(RuntimeError):
    """The movie writer a format needs is not installed (the message names it)."""


def frame_indices(positions: int, every: int = 1) -> list[int]:
    """The positions shown, one per frame: ``0, every, 2 every, ...`` and the last one.

    Parameters
    ----------
    positions : int
        Number of positions in the trajectory (iterations + 1).
    every : int, optional
        Show every ``every``-th position. Default 1 (every iteration).

    Returns
    -------
    list of int
        Indices into the trajectory, increasing, the last position always included.

    Examples
    --------
    >>> frame_indices(5), frame_indices(10, every=4)
    ([0, 1, 2, 3, 4], [0, 4, 8, 9])
    """
    if every < 1:
        raise ValueError(f"every must be at least 1, not {every}")
    frames = list(range(0, positions, every))
    if frames[-1] != positions - 1:
        frames.append(positions - 1)
    return frames


@dataclass
class AnimationArtists:
    """What :func:`animation` drew, and the frame it shows now.

    Attributes
    ----------
    figure : Figure
        The figure.
    ax : Axes
        The axes.
    frames : list of int
        The trajectory index shown by each frame.
    scene : SceneArtists
        Obstacles and goal.
    centres : list of Line2D
        One marker per robot, in scenario order; its data are the robot's position.
    discs : list of Circle or None
        The disc of each robot's radius (``None`` for a robot of radius 0).
    trails : list of Line2D
        Each robot's recent path (the last ``trail`` positions, or all so far).
    headings : Quiver or None
        Heading arrows of the unicycle robots (in the order of :attr:`heading_robots`), when
        the result records headings and the scenario has a unicycle.
    heading_robots : list of int
        The robots that have a heading arrow, in scenario order.
    forces : Quiver or None
        Force arrows (length ``dt * F``: the step the force asks for), if drawn.
    counter : Text
        The iteration and time.
    """

    figure: Figure
    ax: Axes
    frames: list[int]
    scene: SceneArtists
    counter: Text
    centres: list[Line2D] = field(default_factory=list)
    discs: list[Circle | None] = field(default_factory=list)
    trails: list[Line2D] = field(default_factory=list)
    headings: Quiver | None = None
    heading_robots: list[int] = field(default_factory=list)
    forces: Quiver | None = None
    _draw: Callable[[int], None] | None = None

    def update(self, n: int) -> None:
        """Show frame ``n`` (trajectory index ``frames[n]``).

        Parameters
        ----------
        n : int
            The frame.
        """
        assert self._draw is not None
        self._draw(n)

    def movie(self, fps: int = 10) -> FuncAnimation:
        """The matplotlib animation of these artists: frame ``n`` calls :meth:`update`.

        Parameters
        ----------
        fps : int, optional
            Frames per second.

        Returns
        -------
        FuncAnimation
            The animation, to save (or show) right away.
        """
        from matplotlib.animation import FuncAnimation

        count = len(self.frames)
        return FuncAnimation(
            self.figure,
            self.update,
            frames=lambda: (n for n in range(count)),  # a new generator per pass, lazily
            save_count=count,
            cache_frame_data=False,
            interval=1000.0 / fps,
            repeat=False,
        )


def _radius(robot: Any) -> float:
    return float(getattr(robot, "radius", 0.0) or 0.0)


def _optional(result: Result, name: str) -> NDArray[np.float64] | None:
    value = getattr(result, name, None)
    return None if value is None else np.asarray(value, dtype=np.float64)


def animation(
    result: Result,
    *,
    every: int = 1,
    trail: int | None = None,
    field: bool = False,
    forces: bool = False,
    dpi: float = 80.0,
) -> AnimationArtists:
    """Build the animation of a run (nothing is written).

    Parameters
    ----------
    result : Result
        The run.
    every : int, optional
        Show every ``every``-th position (:func:`frame_indices`). Default 1.
    trail : int, optional
        Trail length in positions; default the whole path so far.
    field : bool, optional
        Draw as a background the leader's classic potential of the goal and the obstacles
        (its teammates left out: they move), log-scaled (see
        :func:`apfnav.viz.field.potential_field`; the force magnitude when no potential
        exists).
    forces : bool, optional
        Draw each robot's force as an arrow of length ``dt * F``.
    dpi : float, optional
        Resolution of the frames.

    Returns
    -------
    AnimationArtists
        The artists, showing frame 0 (:meth:`AnimationArtists.movie` animates them).
    """
    from matplotlib.patches import Circle

    from apfnav.viz.sampling import scene_bounds

    s = result.scenario
    traj = result.trajectory
    frames = frame_indices(traj.shape[0], every)
    fig = figure(figsize=(7.6, 5.6), dpi=dpi)
    ax = fig.add_subplot()
    moving = _optional(result, "obstacle_trajectory")
    heading = _optional(result, "heading")
    paths = [traj] if moving is None else [traj, moving]
    bounds = scene_bounds(s, paths)
    if field:
        _background(ax, result, bounds)
    scene = plot_scene(ax, s)
    counter = ax.text(
        0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize="small", family="monospace"
    )
    out = AnimationArtists(figure=fig, ax=ax, frames=frames, scene=scene, counter=counter)
    for i, robot in enumerate(s.robots):
        colour = robot_colour(i)
        (line,) = ax.plot([], [], color=colour, linewidth=1.4, alpha=0.8, zorder=4)
        out.trails.append(line)
        r = _radius(robot)
        disc = None
        if r > 0.0:
            disc = Circle((0.0, 0.0), r, facecolor=colour, edgecolor="k", alpha=0.7, zorder=5)
            ax.add_patch(disc)
        out.discs.append(disc)
        (centre,) = ax.plot(
            [],
            [],
            linestyle="none",
            marker="o",
            markersize=7 if r == 0.0 else 2,
            color=colour,
            markeredgecolor="k",
            label=robot.name,
            zorder=6,
        )
        out.centres.append(centre)
    zeros = np.zeros(len(s.robots))
    out.heading_robots = [i for i, r in enumerate(s.robots) if r.kinematics == "unicycle"]
    steered = out.heading_robots
    if heading is not None and steered:
        out.headings = ax.quiver(
            traj[0, steered, 0],
            traj[0, steered, 1],
            zeros[steered],
            zeros[steered],
            angles="xy",
            scale=None,
            color="0.3",
            width=0.003,
            zorder=7,
            label="heading",
        )
    if forces:
        out.forces = ax.quiver(
            traj[0, :, 0],
            traj[0, :, 1],
            zeros,
            zeros,
            angles="xy",
            scale_units="xy",
            scale=1.0,
            color="crimson",
            width=0.004,
            zorder=8,
            label="force × dt",
        )
    ax.set_xlim(bounds[0], bounds[1])
    ax.set_ylim(bounds[2], bounds[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.grid(True, linewidth=0.4, alpha=0.4)
    side = "" if result.side is None else f" ({result.side})"
    ax.set_title(f"{s.name}: {result.method}{side}")
    outside_legend(ax)
    span = max(bounds[1] - bounds[0], bounds[3] - bounds[2])

    def draw(n: int) -> None:
        k = frames[n]
        lo = 0 if trail is None else max(0, k + 1 - trail)
        for i in range(len(s.robots)):
            out.trails[i].set_data(traj[lo : k + 1, i, 0], traj[lo : k + 1, i, 1])
            out.centres[i].set_data([traj[k, i, 0]], [traj[k, i, 1]])
            disc = out.discs[i]
            if disc is not None:
                disc.set_center((float(traj[k, i, 0]), float(traj[k, i, 1])))
        if moving is not None:
            _move_obstacles(scene, moving[k])
        if out.headings is not None and heading is not None:
            length = 0.05 * span
            angle = heading[k, steered]
            out.headings.set_offsets(traj[k, steered])
            out.headings.set_UVC(length * np.cos(angle), length * np.sin(angle))
        if out.forces is not None:
            f = result.force[k] if k < result.force.shape[0] else np.zeros_like(traj[k])
            out.forces.set_offsets(traj[k])
            out.forces.set_UVC(s.dt * f[:, 0], s.dt * f[:, 1])
        counter.set_text(f"iteration {k:>{len(str(frames[-1]))}}/{frames[-1]}  t = {k * s.dt:g}")

    out._draw = draw
    draw(0)
    fig.canvas.draw()  # lay the figure out once; the frames only move artists inside the axes
    fig.set_layout_engine("none")
    return out


def _move_obstacles(scene: SceneArtists, centres: NDArray[np.float64]) -> None:
    for artist, c in zip(scene.obstacles, centres, strict=True):
        if hasattr(artist, "set_center"):
            artist.set_center((float(c[0]), float(c[1])))
        elif hasattr(artist, "set_data"):
            artist.set_data([c[0]], [c[1]])
        # a polygon does not move


def _background(ax: Axes, result: Result, bounds: tuple[float, float, float, float]) -> None:
    """The leader's classic potential of goal and obstacles (or |F|), log-scaled."""
    from matplotlib.colors import LogNorm

    from apfnav.viz.sampling import force_field, grid_points, potential_field

    s = result.scenario
    *_, pts = grid_points(bounds, 81)
    heat = potential_field(s, pts, teammates=False)
    if heat is None:
        f = force_field(s, pts, side=result.side, teammates=False)
        heat = np.hypot(f[..., 0], f[..., 1])
    heat = np.where(heat > 0, heat, np.nan)
    finite = heat[np.isfinite(heat)]
    if finite.size == 0:
        return
    lo, hi = (float(v) for v in np.percentile(finite, [1.0, 97.0]))
    ax.imshow(
        heat,
        origin="lower",
        extent=bounds,
        norm=LogNorm(vmin=lo, vmax=max(hi, 10.0 * lo)),
        cmap="viridis",
        alpha=0.5,
        interpolation="nearest",
        zorder=0,
    )


def _gif_writer_class() -> Any:
    from matplotlib.animation import AbstractMovieWriter

    class GifWriter(AbstractMovieWriter):
        """A GIF written with pillow frame by frame, as the animation draws it.

        Each frame is taken from the canvas as the animation has just drawn it (matplotlib's
        ``PillowWriter`` draws every frame twice more and keeps them all until the end), and
        only the region that changed since the previous frame is written, with its own
        256-colour palette, left in place over the previous one. The writer holds the
        previous frame's pixels and nothing else: its memory does not grow with the frames.
        """

        #: The open output file, set by :func:`save_animation` before it saves.
        stream: Any = None

        def setup(self, fig: Any, outfile: Any, dpi: float | None = None) -> None:
            super().setup(fig, outfile, dpi)
            self._file: Any = self.stream
            self._previous: NDArray[np.uint8] | None = None

        def grab_frame(self, **savefig_kwargs: Any) -> None:
            from PIL import GifImagePlugin, Image

            canvas: Any = self.fig.canvas  # an Agg canvas (figure() makes one)
            rgb = np.asarray(canvas.buffer_rgba())[..., :3].copy()
            ms = round(1000 / self.fps)
            if self._previous is None:
                first = Image.fromarray(rgb, "RGB").convert("P", palette=Image.Palette.ADAPTIVE)
                header, _ = GifImagePlugin.getheader(first, info={"loop": 0, "duration": ms})
                self._file.writelines(header)
                box = (0, 0, int(rgb.shape[1]), int(rgb.shape[0]))
            else:
                box = _changed_box(self._previous, rgb)
            x0, y0, x1, y1 = box
            region = Image.fromarray(np.ascontiguousarray(rgb[y0:y1, x0:x1]), "RGB")
            frame = region.convert("P", palette=Image.Palette.ADAPTIVE)
            self._file.writelines(
                GifImagePlugin.getdata(
                    frame, offset=(x0, y0), duration=ms, disposal=1, include_color_table=True
                )
            )
            self._file.flush()
            self._previous = rgb

        def finish(self) -> None:
            # also on the way out of an interrupted save (no frame yet: nothing to end)
            if self._previous is not None:
                self._file.write(b";")  # the GIF trailer
                self._file.flush()

    return GifWriter


def _changed_box(before: NDArray[np.uint8], after: NDArray[np.uint8]) -> tuple[int, int, int, int]:
    """The box ``(x0, y0, x1, y1)`` of the pixels that differ (one pixel if none does)."""
    changed = np.any(before != after, axis=-1)
    rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
    if rows.size == 0:
        return (0, 0, 1, 1)
    return (int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1)


def _writer(path: Path, fps: int) -> Any:
    from matplotlib import animation as mpl_animation

    suffix = path.suffix.lower()
    if suffix == ".gif":
        return _gif_writer_class()(fps=fps)
    if suffix == ".mp4":
        if not mpl_animation.writers.is_available("ffmpeg"):
            raise MissingWriterError(
                f"{path}: writing .mp4 needs ffmpeg, which matplotlib cannot find"
                " (install the ffmpeg program, or write a .gif)"
            )
        return mpl_animation.FFMpegWriter(fps=fps)
    raise ValueError(f"{str(path)!r} is not a .gif or .mp4 file")


def check_animation_path(path: str | Path) -> None:
    """Refuse, before any work, an animation file that cannot be written by its suffix.

    Parameters
    ----------
    path : str or Path
        The output file.

    Raises
    ------
    ValueError
        If the suffix is neither ``.gif`` nor ``.mp4``.
    MissingWriterError
        If it is ``.mp4`` and no ffmpeg writer is available.
    """
    _writer(Path(path), 10)


def save_animation(
    result: Result,
    path: str | Path,
    *,
    fps: int = 10,
    progress: Callable[[int], object] | None = None,
    **kwargs: Any,
) -> Path:
    """Write the animation of a run atomically: ``.gif`` (pillow) or ``.mp4`` (ffmpeg).

    Parameters
    ----------
    result : Result
        The run.
    path : str or Path
        Output file; the format follows the suffix.
    fps : int, optional
        Frames per second.
    progress : callable, optional
        Called with 1 after each frame is written (for a progress bar).
    **kwargs
        Passed on to :func:`animation` (``every``, ``trail``, ``field``, ``forces``, ``dpi``).

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ValueError
        If the suffix is neither ``.gif`` nor ``.mp4`` (nothing is written).
    MissingWriterError
        If the format's writer is not installed (nothing is written).
    """
    final = Path(path)
    writer = _writer(final, fps)
    art = animation(result, **kwargs)

    def tick(i: int, n: int) -> None:
        if progress is not None:
            progress(1)

    with atomic_path(final, suffix=final.suffix) as tmp, open(tmp, "wb") as stream:
        writer.stream = stream  # where the GIF writer writes (ffmpeg opens the file itself)
        art.movie(fps).save(str(tmp), writer=writer, progress_callback=tick)
    return final
