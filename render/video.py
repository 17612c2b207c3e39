"""Rendering a recorded trajectory offscreen at a fixed frame rate, and writing MP4 or GIF."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import envs  # first: it selects MUJOCO_GL before mujoco is imported
from render.trajectory import Trajectory

GL_PACKAGES = (
    "no OpenGL context could be made for offscreen rendering (MUJOCO_GL={gl}): {error}. "
    "On Debian/Ubuntu install Mesa's EGL (apt-get install libegl1 libopengl0 libgl1-mesa-dri) "
    "or OSMesa (apt-get install libosmesa6 and set MUJOCO_GL=osmesa); on a GPU machine use "
    "MUJOCO_GL=egl with the NVIDIA driver"
)


#: A model states the unit of a joint's position or of an actuator's control in a custom
#: text element named ``unit:NAME``: ``<custom><text name="unit:motor" data="V"/></custom>``.
UNIT_TEXT = "unit:"
#: The overlay shows the positions of at most this many joints, and this many controls.
OVERLAY_JOINTS = OVERLAY_ACTUATORS = 2


class RenderError(ValueError):
    """Bad rendering options, or no way to render on this machine."""


@dataclass(frozen=True)
class Label:
    """A value the overlay shows.

    Attributes:
      name: The joint's or actuator's name in the model.
      unit: Its unit, "" where the model states none.
      index: Its joint's address in ``qpos``, or its actuator's index.
      wrapped: Shown wrapped to [-pi, pi) (an unlimited hinge, as its observation is).
    """

    name: str
    unit: str
    index: int
    wrapped: bool = False


def overlay_labels(model) -> tuple[tuple[Label, ...], tuple[Label, ...]]:
    """The joints (hinges and slides, in the model's order) and actuators the overlay shows,
    by their names in the model (``joint 1``, ``actuator 0`` where unnamed).  A unit is
    shown only where the model states it (``UNIT_TEXT``), and for a hinge, whose position
    MuJoCo measures in radians.

    Args:
      model: A ``mujoco.MjModel``.
    """
    import mujoco

    def unit(name: str, default: str = "") -> str:
        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, UNIT_TEXT + name) if name else -1
        if i < 0:
            return default
        start, size = int(model.text_adr[i]), int(model.text_size[i])
        return bytes(model.text_data[start : start + size]).rstrip(b"\0").decode()

    hinge, slide = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)
    joints = []
    for j in range(model.njnt):
        kind = int(model.jnt_type[j])
        if kind in (hinge, slide):
            name = model.joint(j).name or f"joint {j}"
            wrapped = kind == hinge and not bool(model.jnt_limited[j])
            default = "rad" if kind == hinge else ""
            joints.append(
                Label(name, unit(model.joint(j).name, default), int(model.jnt_qposadr[j]), wrapped)
            )
    actuators = [
        Label(model.actuator(a).name or f"actuator {a}", unit(model.actuator(a).name), a)
        for a in range(model.nu)
    ]
    return tuple(joints[:OVERLAY_JOINTS]), tuple(actuators[:OVERLAY_ACTUATORS])


def overlay_text(
    t: float,
    joints: Sequence[Label],
    actuators: Sequence[Label],
    qpos: np.ndarray,
    control: np.ndarray,
    episode_return: float,
) -> str:
    """The overlay's line: the time, the joints' positions, the applied controls and the
    return so far, e.g. ``t = 0.30 s   hinge -2.95 rad   motor +3.00 V   return -442.1``."""

    def shown(label: Label, value: float) -> str:
        if label.wrapped:
            value = (value + math.pi) % (2 * math.pi) - math.pi
        return f"{label.name} {value:+6.2f}" + (f" {label.unit}" if label.unit else "")

    parts = [f"t = {t:4.2f} s"]
    parts += [shown(label, float(qpos[label.index])) for label in joints]
    parts += [shown(label, float(control[label.index])) for label in actuators]
    return "   ".join([*parts, f"return {episode_return:8.1f}"])


def frame_times(duration: float, fps: float, slow_motion: float = 1.0) -> np.ndarray:
    """Simulated times of the frames: ``fps`` frames per second of video, each showing
    ``1 / (fps * slow_motion)`` simulated seconds later than the last."""
    if not (fps > 0 and math.isfinite(fps)):
        raise RenderError(f"fps must be a positive number, got {fps}")
    if not (slow_motion > 0 and math.isfinite(slow_motion)):
        raise RenderError(f"slow_motion must be a positive number, got {slow_motion}")
    step = 1.0 / (fps * slow_motion)
    return np.arange(math.floor(duration / step + 1e-9) + 1) * step


def render_frames(
    trajectory: Trajectory,
    camera: str | None = None,
    size: tuple[int, int] = (640, 480),
    fps: float = 30.0,
    slow_motion: float = 1.0,
    overlay: bool = True,
) -> Iterator[np.ndarray]:
    """Yields the frames (H x W x 3, uint8) of a trajectory, rendered offscreen.

    States between two control steps are interpolated linearly (quaternions renormalised),
    so the frame rate is independent of the control step.

    Raises:
      RenderError: For an unknown camera, a size beyond the model's offscreen buffer, or
        when no OpenGL context can be made.
    """
    import mujoco

    env = envs.make(trajectory.env, trajectory.task_kwargs, trajectory.environment_kwargs)
    model, data = env.physics.model.ptr, env.physics.data.ptr
    names = [model.camera(i).name for i in range(model.ncam)]
    if camera is None:  # "fixed" where the model has it, else its first camera, else free
        camera = "fixed" if "fixed" in names or not names else names[0]
    if camera not in names and not (camera == "fixed" and not names):
        raise RenderError(
            f"unknown camera {camera!r}; the model's cameras: {', '.join(names) or 'none'}"
        )
    camera_id = names.index(camera) if camera in names else -1  # -1: the free camera
    width, height = size
    limit = (model.vis.global_.offwidth, model.vis.global_.offheight)
    if width < 16 or height < 16 or width % 2 or height % 2:
        raise RenderError(f"size must be even and at least 16x16, got {width}x{height}")
    if width > limit[0] or height > limit[1]:
        raise RenderError(
            f"size {width}x{height} exceeds the model's offscreen buffer {limit[0]}x{limit[1]} "
            f"(<visual><global offwidth offheight> in the MJCF)"
        )
    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as e:  # GL failures come as several exception types
        import os

        raise RenderError(GL_PACKAGES.format(gl=os.environ.get("MUJOCO_GL"), error=e)) from None
    scene_flags = renderer.scene.flags
    scene_flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
    joints, actuators = overlay_labels(model)
    returns = np.concatenate(([0.0], np.cumsum(trajectory.rewards)))
    dt = trajectory.control_timestep
    last = len(trajectory.actions)
    try:
        for t in frame_times(trajectory.duration, fps, slow_motion):
            k = min(int(t / dt + 1e-9), last)
            frac = min(max(t / dt - k, 0.0), 1.0) if k < last else 0.0
            nxt = min(k + 1, last)
            data.qpos[:] = (1 - frac) * trajectory.qpos[k] + frac * trajectory.qpos[nxt]
            data.qvel[:] = (1 - frac) * trajectory.qvel[k] + frac * trajectory.qvel[nxt]
            mujoco.mj_normalizeQuat(model, data.qpos)
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera_id)
            frame = renderer.render()
            if overlay:
                u = trajectory.actions[min(k, last - 1)]
                text = overlay_text(t, joints, actuators, data.qpos, u, returns[k])
                frame = _draw_text(frame, text)
            yield frame
    finally:
        renderer.close()


#: The overlay's margin (pixels) and its smallest font size.
_MARGIN, _SMALLEST_FONT = 8, 8


def _fit_text(draw, text: str, width: int, size: int):
    """(font, lines): the overlay's line in the largest font from ``size`` down to
    ``_SMALLEST_FONT`` that fits ``width``; where even that is too wide, its parts (split at
    the overlay's three spaces) wrapped onto several lines."""
    from PIL import ImageFont

    def wide(line: str, font) -> float:
        return draw.textlength(line, font=font)

    for points in range(size, _SMALLEST_FONT - 1, -1):
        font = ImageFont.load_default(size=points)
        if wide(text, font) <= width:
            return font, [text]
    lines: list[str] = []
    for part in text.split("   "):
        if lines and wide(f"{lines[-1]}   {part}", font) <= width:
            lines[-1] += f"   {part}"
        else:
            lines.append(part)
    return font, lines


def _draw_text(frame: np.ndarray, text: str) -> np.ndarray:
    """The overlay drawn on a frame, white on black at the top left, within its width."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    width = frame.shape[1] - 2 * _MARGIN
    font, lines = _fit_text(draw, text, width, max(10, frame.shape[0] // 32))
    joined = "\n".join(lines)
    box = draw.multiline_textbbox((_MARGIN, 6), joined, font=font)
    draw.rectangle((box[0] - 4, box[1] - 3, box[2] + 4, box[3] + 3), fill=(0, 0, 0))
    draw.multiline_text((_MARGIN, 6), joined, fill=(255, 255, 255), font=font)
    return np.asarray(image)


def write_video(frames, path: str | Path, fps: float = 30.0) -> Path:
    """Writes frames to an MP4 (H.264, via imageio-ffmpeg) or an animated GIF; the folder
    is created."""
    import imageio.v2 as imageio

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".mp4", ".gif"):
        raise RenderError(f"video file must end in .mp4 or .gif, got {path.name}")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{suffix}")
    if suffix == ".mp4":
        with imageio.get_writer(
            tmp, fps=fps, codec="libx264", quality=7, macro_block_size=2, ffmpeg_log_level="error"
        ) as writer:
            for frame in frames:
                writer.append_data(frame)
    else:
        import imageio.v3 as iio

        iio.imwrite(tmp, list(frames), duration=1000.0 / fps, loop=0)
    tmp.replace(path)
    return path
