"""Offscreen rendering of recorded trajectories to MP4 or GIF: trajectory -> frames -> video.

Replaying a learned agent is the application's (``mlac.app.render.render_agent``); this
package imports nothing of ``mlac.app``.
"""

from render.trajectory import Recorder, Trajectory, record_episode
from render.video import RenderError, frame_times, overlay_labels, render_frames, write_video

__all__ = [
    "Recorder",
    "RenderError",
    "Trajectory",
    "frame_times",
    "overlay_labels",
    "record_episode",
    "render_frames",
    "write_video",
]
