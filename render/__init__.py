"""Offscreen rendering of learned policies and recorded trajectories to MP4 or GIF."""

from pathlib import Path

from render.trajectory import Recorder, Trajectory, record_episode
from render.video import RenderError, frame_times, render_frames, write_video

__all__ = [
    "Recorder",
    "RenderError",
    "Trajectory",
    "frame_times",
    "record_episode",
    "render_agent",
    "render_frames",
    "write_video",
]


def render_agent(
    agent_path: str | Path,
    out: str | Path,
    camera: str | None = None,
    size: tuple[int, int] = (640, 480),
    fps: float = 30.0,
    slow_motion: float = 1.0,
) -> tuple[Path, Trajectory]:
    """Replays the greedy final episode of a saved agent (``agent-seed<S>.npz``, or a run
    folder: its first seed) and writes the video; returns (video path, trajectory).

    The episode runs through the training's code path (``replay_final_episode``: the agent
    as it was at the start of its final episode, ``update`` and the greedy episode's
    learning included), so its return is the experiment's final return in ``returns.csv``.
    The agent's configuration names its environment (``envs.make``), which is rebuilt;
    ``camera`` None is the model's "fixed" camera, else its first, else MuJoCo's free
    camera.  The output folder is created.

    Raises:
      ValueError: For a missing or corrupt agent file; RenderError for bad options.
    """
    from mlac.app.experiment import agent_file, read_agent_file, replay_final_episode

    agent_path = agent_file(agent_path)
    config = read_agent_file(agent_path).config
    recorders: list[Recorder] = []

    def wrap(environment):
        recorders.append(Recorder(environment))
        return recorders[-1]

    replay_final_episode(agent_path, wrap=wrap)
    trajectory = recorders[0].trajectory(config.env, config.task_kwargs, config.environment_kwargs)
    frames = render_frames(trajectory, camera, size, fps, slow_motion)
    return write_video(frames, out, fps), trajectory
