"""Seeing the modes: meshcat animations as self-contained pages or live, and headless-browser stills.

* :mod:`~srrr_pin.visualization.motion`: how a mode moves what is drawn (pure geometry);
* :mod:`~srrr_pin.visualization.scene`: the meshcat scene, static pages, the live server;
* :mod:`~srrr_pin.visualization.browser`: still frames through headless chromium.
"""

from .browser import CHROMIUM_FLAGS, find_chromium, render_png
from .motion import (
    DEFAULT_FRACTION,
    DISPLAY_PERIOD_S,
    KEYFRAMES_PER_PERIOD,
    ModeMotion,
    check_mode_numbers,
    check_scale,
    mode_motions,
    platform_frame,
    platform_motion,
    robot_size,
    rod_samples,
    rotation_between,
    segment_transform,
)
from .scene import (
    animate,
    animation_html,
    build_scene,
    close_visualizer,
    empty_scene_html,
    inline_html,
    page_commands,
    page_from_scene,
    serve,
    write_animation,
)

__all__ = [
    "CHROMIUM_FLAGS", "DEFAULT_FRACTION", "DISPLAY_PERIOD_S", "KEYFRAMES_PER_PERIOD", "ModeMotion", "animate",
    "animation_html", "build_scene", "check_mode_numbers", "check_scale", "close_visualizer", "empty_scene_html",
    "find_chromium", "inline_html", "mode_motions", "page_commands", "page_from_scene", "platform_frame",
    "platform_motion", "render_png", "robot_size", "rod_samples", "rotation_between", "segment_transform", "serve",
    "write_animation",
]
