"""Headless rendering of a separation: the names other modules use.

The implementation is the `sepmj.views.video` package. The GL backend must be
chosen (`select_gl_backend`) before `mujoco` is imported; importing this module
does not import mujoco.
"""

from __future__ import annotations

from sepmj.views.video.gl import GL_PACKAGES, select_gl_backend
from sepmj.views.video.timeline import EVENT_NAMES, RenderSpec, event_times, frame_times


def __getattr__(name: str):
    # the renderer classes import mujoco: only on first use, after select_gl_backend
    if name in ("SeparationRenderer", "CompareRenderer"):
        from sepmj.views.video import compose

        return getattr(compose, name)
    if name == "write_video":
        from sepmj.views.video.encode import write_video

        return write_video
    raise AttributeError(name)


# also, imported on first use: SeparationRenderer, CompareRenderer, write_video


__all__ = [
    "EVENT_NAMES",
    "GL_PACKAGES",
    "RenderSpec",
    "event_times",
    "frame_times",
    "select_gl_backend",
]
