"""Pictures: figures of runs. matplotlib is imported inside the functions that draw.

The names below are the public tier of the pictures, each imported on first use (importing
``apfnav.viz`` loads neither matplotlib nor the compiler): the figures of a run
(:mod:`apfnav.viz.plotting`), the force field (:mod:`apfnav.viz.field`), animations
(:mod:`apfnav.viz.animate`), the benchmark figures (:mod:`apfnav.viz.benchfig`), the HTML
report (:mod:`apfnav.viz.report`) and the replay of a record (:mod:`apfnav.viz.replay`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from apfnav import _lazy

if TYPE_CHECKING:
    from apfnav.viz.animate import animation as animation
    from apfnav.viz.animate import save_animation as save_animation
    from apfnav.viz.benchfig import plot_run as plot_run
    from apfnav.viz.benchfig import plot_success as plot_success
    from apfnav.viz.benchfig import save_gallery as save_gallery
    from apfnav.viz.benchfig import save_success_figure as save_success_figure
    from apfnav.viz.field import force_field as force_field
    from apfnav.viz.field import plot_field as plot_field
    from apfnav.viz.field import potential_field as potential_field
    from apfnav.viz.field import save_field_figure as save_field_figure
    from apfnav.viz.plotting import plot_follower_distance as plot_follower_distance
    from apfnav.viz.plotting import plot_goal_distance as plot_goal_distance
    from apfnav.viz.plotting import plot_paths as plot_paths
    from apfnav.viz.plotting import plot_scene as plot_scene
    from apfnav.viz.plotting import save_paths_figure as save_paths_figure
    from apfnav.viz.replay import replay_record as replay_record
    from apfnav.viz.report import build_report as build_report
    from apfnav.viz.report import render_report as render_report
    from apfnav.viz.report import write_report as write_report

#: Public name -> the module that defines it, imported on first use. (The function
#: ``apfnav.viz.replay.replay`` is not here: its name is its module's.)
_HOME = {
    "animation": "apfnav.viz.animate",
    "build_report": "apfnav.viz.report",
    "force_field": "apfnav.viz.field",
    "plot_field": "apfnav.viz.field",
    "plot_follower_distance": "apfnav.viz.plotting",
    "plot_goal_distance": "apfnav.viz.plotting",
    "plot_paths": "apfnav.viz.plotting",
    "plot_run": "apfnav.viz.benchfig",
    "plot_scene": "apfnav.viz.plotting",
    "plot_success": "apfnav.viz.benchfig",
    "potential_field": "apfnav.viz.field",
    "render_report": "apfnav.viz.report",
    "replay_record": "apfnav.viz.replay",
    "save_animation": "apfnav.viz.animate",
    "save_field_figure": "apfnav.viz.field",
    "save_gallery": "apfnav.viz.benchfig",
    "save_paths_figure": "apfnav.viz.plotting",
    "save_success_figure": "apfnav.viz.benchfig",
    "write_report": "apfnav.viz.report",
}

__getattr__, __dir__, __all__ = _lazy.attach(__name__, _HOME)
